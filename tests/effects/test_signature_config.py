"""The ``signatures`` section of a campaign configuration: defaults and its checks."""

from pathlib import Path

import pytest
import yaml

from bpmpipe.campaign.config import ConfigError, validate_config

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def _config(**signatures):
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    if signatures:
        config["signatures"] = signatures
    return config


def test_the_defaults_are_every_effect_at_five_seeds_on_ucs():
    config = _config()
    del config["signatures"]
    section = validate_config(config, SCHEMA).config["signatures"]
    assert section == {"effects": [], "levels": {}, "tests": "ucs", "seeds": 5,
                       "first_seed": None, "interactions": []}


def test_the_default_campaign_measures_every_effect_on_all_three_tests():
    section = validate_config(_config(), SCHEMA).config["signatures"]
    assert section == {"effects": [], "levels": {}, "tests": "ucs,bts,triaxial:1.0e+7",
                       "seeds": 5, "first_seed": None, "interactions": []}


@pytest.mark.parametrize("section, key", [
    ({"effects": ["nope"]}, "signatures: unknown effect 'nope'"),
    ({"levels": {"platen_friction": [0.25, 0.9]}}, "signatures.levels.platen_friction"),
    ({"tests": "ucs,foo"}, "signatures.tests = 'ucs,foo'"),
    ({"seeds": 1}, "signatures.seeds = 1"),
    ({"levels": {"loading_rate": [0]}}, "signatures.levels.loading_rate.0 = 0: must be > 0"),
    ({"interactions": ["flaws+resolution"]}, "signatures.interactions: 'flaws+resolution'"),
    ({"interactions": ["flaws+flaws"]}, "signatures.interactions: 'flaws+flaws'"),
    ({"effects": ["flaws", "interlocking"], "interactions": ["flaws+heterogeneity"]},
     "signatures.interactions: 'flaws+heterogeneity'"),
    ({"interactions": ["flaws+interlocking", "interlocking+flaws"]},
     "each pair once"),
    ({"interactions": ["flaws,interlocking"]}, "signatures.interactions.0"),
])
def test_a_bad_signatures_section_names_its_key(section, key):
    with pytest.raises(ConfigError) as error:
        validate_config(_config(**section), SCHEMA)
    assert any(key in problem for problem in error.value.problems), error.value.problems
