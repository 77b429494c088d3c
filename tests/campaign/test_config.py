"""Campaign configuration: schema in step with the parameter table, errors that name the key."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bpmpipe.campaign.config import ConfigError, validate_config
from bpmpipe.campaign.layout import PHYSICS_SECTIONS
from bpmpipe.params import SPECS
from conftest import SCHEMA, copy_workflow

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


def problems_of(config):
    with pytest.raises(ConfigError) as caught:
        validate_config(config, SCHEMA)
    return caught.value.problems


def test_default_config_is_valid_and_filled(default_config):
    campaign = validate_config(default_config, SCHEMA)
    assert campaign.name == "lac_du_bonnet"
    assert campaign.targets == {"ucs": 2.0e8, "young": 6.9e10}
    assert list(campaign.factors) == ["bond.tensile_strength", "bond.cohesion",
                                      "bond.effective_modulus", "bond.friction_angle",
                                      "bond.stiffness_ratio"]
    assert len(campaign.design_table()) == 16 + 10 + 6
    # seeds 1..6 carry the design (centre c01 on the common seed 1); 8 reserved after them
    assert campaign.validation_seeds() == list(range(7, 15))
    # factors and the seed are set per run, never in the physics files
    assert not set(campaign.physics) & (set(campaign.factors) | {"specimen.seed"})


def test_defaults_are_filled_in(default_config):
    del default_config["design"], default_config["validation"]
    campaign = validate_config(default_config, SCHEMA)
    assert campaign.design["center_points"] == 6
    assert campaign.validation["replicates"] == "power"
    assert campaign.validation["power"] == 0.8 and campaign.validation["max_replicates"] == 8
    assert campaign.design["blocks"] == 1
    assert campaign.validation["tolerance"]["ucs"] == 0.05


def _leaf_keys(prefix, node):
    """The dotted keys of a schema object's leaves (nested objects, as in ``effect``)."""
    if node.get("type") != "object":
        return {prefix}
    return {key for name, child in node["properties"].items()
            for key in _leaf_keys(f"{prefix}.{name}", child)}


def test_schema_physics_sections_list_exactly_the_parameter_table():
    schema = yaml.safe_load(SCHEMA.read_text())
    in_schema = {key for section in PHYSICS_SECTIONS
                 for key in _leaf_keys(section, schema["properties"][section])}
    assert in_schema == set(SPECS)


def test_missing_factor_range_names_the_factor(default_config):
    del default_config["factors"]["bond.cohesion"]["high"]
    (problem,) = problems_of(default_config)
    assert problem.startswith("factors[bond.cohesion]: missing 'high'")
    assert "Pa" in problem


def test_low_not_below_high_names_the_factor(default_config):
    default_config["factors"]["bond.friction_angle"] = {"low": 40.0, "high": 40.0}
    (problem,) = problems_of(default_config)
    assert problem == "factors[bond.friction_angle]: low = 40 must be < high = 40 deg"


def test_non_positive_target_names_the_target(default_config):
    default_config["targets"]["young"] = 0.0
    (problem,) = problems_of(default_config)
    assert problem == "targets.young = 0.0: must be > 0 Pa"


def test_unknown_key_is_rejected_with_the_allowed_keys(default_config):
    default_config["design"]["centre_points"] = 6
    (problem,) = problems_of(default_config)
    assert problem.startswith("design.centre_points: unknown key; allowed here: alpha,")


def test_unknown_physics_parameter_is_rejected(default_config):
    default_config["bond"]["strength"] = 1.0
    (problem,) = problems_of(default_config)
    assert problem.startswith("bond.strength: unknown key")


def test_exponent_without_sign_gets_a_yaml_hint(default_config):
    default_config["targets"]["ucs"] = "2e8"
    (problem,) = problems_of(default_config)
    assert "targets.ucs = '2e8': must be of type number" in problem
    assert "2.0e+8" in problem


def test_every_problem_is_reported_at_once(default_config):
    default_config["targets"]["ucs"] = -1.0
    default_config["campaign_name"] = "x"
    assert len(problems_of(default_config)) == 2


@pytest.mark.parametrize("edit, expected", [
    (lambda c: c["factors"].update({"bond.nonsense": {"low": 0.0, "high": 1.0}}),
     "factors[bond.nonsense]: not a numeric bpmpipe parameter"),
    (lambda c: c["bond"].update({"cohesion": 1.0e8}),
     "bond.cohesion: is a design factor"),
    (lambda c: c["specimen"].update({"seed": 3}),
     "specimen.seed: not set in the config"),
    (lambda c: c["material"].update({"damping": 1.5}),
     "material.damping = 1.5 is not allowed"),
    (lambda c: c["optimize"].update({"rule": "max-bond.nonsense"}),
     "optimize.rule = 'max-bond.nonsense'"),
    (lambda c: c["validation"].update({"first_seed": 5}),
     "validation.first_seed = 5"),
    (lambda c: c["design"].update({"levels": "factorial"}),
     "factors[bond.friction_angle] = -30.0: must be in [0, 90) deg (run a07)"),
    (lambda c: c["design"].update({"fraction": "half"}) or c["factors"].pop("bond.cohesion"),
     "design.fraction = 'half'"),
])
def test_semantic_problems_name_the_key(default_config, edit, expected):
    edit(default_config)
    problems = problems_of(default_config)
    assert any(p.startswith(expected) for p in problems), problems


def write_bad_config(tmp_path, edit):
    """A copy of the workflow whose config/config.yaml has been changed by ``edit``."""
    root = copy_workflow(tmp_path / "workflow")
    path = root / "config" / "config.yaml"
    config = yaml.safe_load(path.read_text())
    edit(config)
    path.write_text(yaml.safe_dump(config))
    return root


@pytest.mark.parametrize("edit, message", [
    (lambda c: c["factors"]["bond.cohesion"].pop("low"),
     "factors[bond.cohesion]: missing 'low'"),
    (lambda c: c["factors"]["bond.tensile_strength"].update(low=3.0e8, high=2.0e8),
     "factors[bond.tensile_strength]: low = 3e+08 must be < high = 2e+08 Pa"),
    (lambda c: c["targets"].update(ucs=-2.0e8),
     "targets.ucs = -200000000.0: must be > 0 Pa"),
    (lambda c: c.update(lab_targets={"ucs": 2.0e8}),
     "lab_targets: unknown key"),
])
def test_snakemake_stops_before_any_job_on_a_bad_config(tmp_path, edit, message):
    root = write_bad_config(tmp_path, edit)
    done = subprocess.run([SNAKEMAKE, "-n", "--cores", "1"], cwd=root, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode != 0
    output = done.stdout + done.stderr  # Snakemake prints the parse error on stdout
    assert "invalid campaign configuration" in output
    assert message in output
    assert not (root / "results").exists()


def test_a_target_no_design_run_measures_is_refused_with_the_way_out(default_config):
    default_config["targets"]["friction_angle"] = 45.0
    (problem,) = problems_of(default_config)
    assert problem.startswith("targets.friction_angle = 45.0: no virtual test")
    assert "under diagnostic" in problem


def test_a_target_of_a_test_the_design_does_not_run_names_the_test_to_add(default_config):
    default_config["targets"]["bts"] = 9.3e6
    del default_config["diagnostic"]["bts"]
    (problem,) = problems_of(default_config)
    assert problem == ("targets.bts = 9300000.0: measured by the bts test, which design.tests "
                       "= ['ucs'] does not run; add bts to design.tests or give it under "
                       "diagnostic:")
    default_config["design"]["tests"] = ["ucs", "bts"]
    campaign = validate_config(default_config, SCHEMA)
    assert campaign.tests == ("ucs", "bts")
    assert list(campaign.responses) == ["ucs", "young", "poisson", "bts"]
    assert campaign.validation["tolerance"]["bts"] == 0.10
    assert "tests" not in campaign.design_table().columns


@pytest.mark.parametrize(("change", "message"), [
    ({"design": {"tests": ["bts"]}},
     "design.tests = ['bts']: must include ucs (every campaign runs the UCS test"),
    ({"design": {"tests": ["ucs", "envelope"]}},
     "design.tests.1 = 'envelope': one of ucs, bts, triaxial"),
    ({"fit": {"transform": {"bts": "log"}}},
     "fit.transform.bts: for a response this campaign does not fit: design.tests = ['ucs'] "
     "does not run the bts test"),
    ({"validation": {"tolerance": {"sigma1": 0.2}}},
     "validation.tolerance.sigma1: for a response this campaign does not fit: design.tests = "
     "['ucs'] does not run the triaxial test"),
    ({"fit": {"transform": {"ci_ratio": "log"}}},
     "fit.transform.ci_ratio: for a response this campaign does not fit: it is fitted only "
     "when it is a target (targets.ci_ratio)"),
])
def test_settings_of_a_test_the_campaign_does_not_run_are_refused(default_config, change,
                                                                  message):
    for section, values in change.items():
        for key, value in values.items():
            if isinstance(value, dict):
                default_config[section].setdefault(key, {}).update(value)
            else:
                default_config[section][key] = value
    problems = problems_of(default_config)
    assert any(problem.startswith(message) for problem in problems), problems


def test_ci_ratio_is_fitted_only_as_a_target(default_config):
    assert "ci_ratio" not in validate_config(default_config, SCHEMA).responses
    default_config["targets"]["ci_ratio"] = 0.4
    (problem,) = problems_of(default_config)  # still listed as diagnostic too
    assert problem.startswith("diagnostic.ci_ratio: also a target")
    default_config["diagnostic"]["ci_ratio"] = None
    campaign = validate_config(default_config, SCHEMA)
    assert list(campaign.responses) == ["ucs", "young", "poisson", "ci_ratio"]
    assert campaign.tests == ("ucs",) and campaign.validation["tolerance"]["ci_ratio"] == 0.10


def test_a_campaign_without_other_tests_keeps_its_arguments(default_config):
    """No default of an optional test's response leaks into a UCS-only campaign (its fit
    and validation arguments, hence its finished jobs, stay as they were)."""
    campaign = validate_config(default_config, SCHEMA)
    assert campaign.tests == ("ucs",)
    for name in ("bts", "sigma1", "ci_ratio"):
        assert name not in campaign.fit["transform"]
        assert name not in campaign.validation["tolerance"]
    # the record of config/campaign.yaml is what it was before design.tests existed
    assert "tests" not in campaign.record()["design"]
    assert "tests" in campaign.config["design"]
    default_config["design"]["tests"] = ["ucs", "bts"]
    assert validate_config(default_config, SCHEMA).record()["design"]["tests"] == ["ucs", "bts"]


def test_a_feature_is_fitted_or_diagnostic_not_both(default_config):
    default_config["targets"]["poisson"] = 0.26
    (problem,) = problems_of(default_config)
    assert problem.startswith("diagnostic.poisson: also a target")


def test_the_split_is_what_the_config_says(default_config):
    campaign = validate_config(default_config, SCHEMA)
    assert campaign.split() == {"targets": {"ucs": 2.0e8, "young": 6.9e10},
                                "target_sd": {"ucs": 2.2e7, "young": 5.8e9},
                                "diagnostic": {"poisson": 0.26, "bts": 9.3e6, "ci_ratio": 0.4}}
