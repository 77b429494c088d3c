"""`bpmpipe init`: a campaign config for any rock, centred on its targets by the scaling."""

import copy

import pytest
import yaml
from snakemake.utils import update_config

from bpmpipe.campaign.config import validate_config
from bpmpipe.campaign.rockconfig import RELATIVE_HALF_WIDTH, SCALING, rock_config
from bpmpipe.cli.main import main
from bpmpipe.errors import FileInputError, InputError
from conftest import REPO, SCHEMA

LDB = REPO / "config" / "lab" / "lac_du_bonnet.yaml"

#: the far rock of issue #13: UCS 30 MPa, E 8 GPa, nu 0.15, BTS 3 MPa
FAR_ROCK = """\
format: bpmpipe-lab/1
rock: Far sandstone
units: {stress: MPa, modulus: GPa, length: mm}
specimens:
  - id: far-ucs
    test: ucs
    results: {ucs: {mean: 30, sd: 3}, young: {mean: 8, sd: 0.8}, poisson: 0.15}
  - id: far-bts
    test: bts
    results: {bts: 3}
"""


@pytest.fixture
def far_rock(tmp_path):
    path = tmp_path / "far_rock.yaml"
    path.write_text(FAR_ROCK)
    return path


def merged(text, default_config):
    """The rock's config merged over config/config.yaml, as Snakemake merges --configfile."""
    config = copy.deepcopy(default_config)
    update_config(config, yaml.safe_load(text))
    return validate_config(config, SCHEMA)


@pytest.mark.parametrize("size", sorted(SCALING))
def test_far_rock_config_is_centred_on_its_targets(far_rock, default_config, size):
    campaign = merged(rock_config(far_rock, size=size), default_config)
    k1, k2 = SCALING[size]
    assert campaign.targets == {"ucs": 3.0e7, "young": 8.0e9}
    assert campaign.target_sd == {"ucs": 3.0e6, "young": 8.0e8}
    # the lab data's other features are diagnostic; Lac du Bonnet's sigma_ci/UCS does
    # not leak in from config/config.yaml
    assert campaign.diagnostic == {"poisson": 0.15, "bts": 3.0e6}
    for factor, target, k, kind in (("bond.tensile_strength", 3.0e7, k1, "strength"),
                                    ("bond.cohesion", 3.0e7, k1, "strength"),
                                    ("bond.effective_modulus", 8.0e9, k2, "modulus")):
        low, high = campaign.factors[factor]
        assert k * (low + high) / 2 == pytest.approx(target, rel=1e-6)
        assert (high - low) / (high + low) == pytest.approx(RELATIVE_HALF_WIDTH[kind],
                                                            rel=1e-5)
    assert campaign.factors["bond.friction_angle"] == (0.0, 60.0)
    # the same design as the default campaign's (or the CI size's)
    assert len(campaign.design_table()) == (29 if size == "ci" else 32)
    # the CI size carries config/ci.yaml's settings (a command-line --configfile replaces
    # the profile's): they must agree
    if size == "ci":
        ci = yaml.safe_load((REPO / "config" / "ci.yaml").read_text())
        for section in ("specimen", "test", "design", "validation"):
            for key, value in ci[section].items():
                assert campaign.config[section][key] == value, (section, key)
    assert campaign.name == "far_sandstone" + ("_ci" if size == "ci" else "")


def test_lac_du_bonnet_gives_back_the_default_targets(default_config):
    campaign = merged(rock_config(LDB), default_config)
    assert campaign.targets == {"ucs": 2.0e8, "young": 6.9e10}
    assert campaign.target_sd == {"ucs": 2.2e7, "young": 5.8e9}
    assert campaign.diagnostic == pytest.approx({"poisson": 0.26, "bts": 9.3e6,
                                                 "ci_ratio": 0.4})


def test_init_command_writes_once_and_refuses_to_overwrite(far_rock, tmp_path, capsys):
    out = tmp_path / "far.yaml"
    assert main(["init", "--lab", str(far_rock), "--out", str(out)]) == 0
    assert f"k1 = {SCALING['default'][0]:g}" in out.read_text()
    assert main(["init", "--lab", str(far_rock), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err


def test_lab_data_without_a_modulus_is_refused(tmp_path):
    path = tmp_path / "no_modulus.yaml"
    path.write_text(FAR_ROCK.replace(", young: {mean: 8, sd: 0.8}", ""))
    with pytest.raises(FileInputError, match="young"):
        rock_config(path)


def test_bad_scaling_named(far_rock):
    with pytest.raises(InputError, match="scaling k2"):
        rock_config(far_rock, scaling=(1.0, 0.0))


@pytest.mark.parametrize("size", sorted(SCALING))
def test_bts_as_a_target_adds_a_brazilian_test_to_every_design_run(far_rock, default_config,
                                                                  size):
    text = rock_config(far_rock, size=size, targets=["ucs", "young", "bts"])
    campaign = merged(text, default_config)
    assert campaign.targets == {"ucs": 3.0e7, "young": 8.0e9, "bts": 3.0e6}
    assert campaign.target_sd == {"ucs": 3.0e6, "young": 8.0e8}  # the BTS has no sd here
    # the BTS is no longer diagnostic, and Lac du Bonnet's does not leak in
    assert campaign.diagnostic == {"poisson": 0.15}
    assert campaign.tests == ("ucs", "bts")
    assert "bts" in campaign.responses
    if size == "ci":  # one design section: the CI settings' and the tests together
        assert campaign.config["design"]["center_points"] == 3


def test_init_refuses_a_target_the_lab_data_lack_or_no_test_measures(tmp_path, far_rock,
                                                                    capsys):
    no_bts = tmp_path / "no_bts.yaml"
    no_bts.write_text(FAR_ROCK.split("  - id: far-bts")[0])
    with pytest.raises(FileInputError, match="a bts result"):
        rock_config(no_bts, targets=["ucs", "young", "bts"])
    out = tmp_path / "far.yaml"
    assert main(["init", "--lab", str(far_rock), "--out", str(out),
                 "--targets", "ucs,young,friction_angle"]) == 2
    assert "targets = 'friction_angle'" in capsys.readouterr().err
    assert not out.exists()


#: the far rock with two triaxial tests at 5 MPa, one at 10 MPa and a stated mean and sd
#: (no replicate count) at 15 MPa
FAR_ROCK_TRIAXIAL = FAR_ROCK + """\
  - id: far-tx5a
    test: triaxial
    confining: 5
    results: {sigma1: 52}
  - id: far-tx5b
    test: triaxial
    confining: 5
    results: {sigma1: 56}
  - id: far-tx10
    test: triaxial
    confining: 10
    results: {sigma1: 75}
  - id: far-tx15
    test: triaxial
    confining: 15
    results: {sigma1: {mean: 90, sd: 4}}
"""


@pytest.mark.parametrize("size", sorted(SCALING))
def test_the_triaxial_peak_as_a_target_sets_the_labs_confining_stress(tmp_path,
                                                                      default_config, size):
    path = tmp_path / "far_triaxial.yaml"
    path.write_text(FAR_ROCK_TRIAXIAL)
    text = rock_config(path, size=size, targets=["sigma1"])
    campaign = merged(text, default_config)
    # the confining stress with most specimens: 5 MPa (mean of 52 and 56 MPa)
    assert campaign.targets == pytest.approx({"ucs": 3.0e7, "young": 8.0e9, "sigma1": 5.4e7})
    assert campaign.tests == ("ucs", "triaxial")
    assert campaign.physics["test.confining_stress"] == 5.0e6
    if size == "ci":  # one test section: the CI settings' and the confining stress
        assert campaign.physics["test.relax_steps"] == 1000
