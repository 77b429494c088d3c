"""The flat-joint calibration campaign (config/flat_joint.yaml, docs/flat-joint.md): it
validates merged over config/config.yaml, as ``--configfile`` merges it, with its own five
factors only, and a dry run plans the default campaign's design of 32 runs on 6 packings
with flat joints and the installation gap 0.6.  The dry run reads the workflow only (no
job runs; about 6 s)."""

import copy
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from snakemake.utils import update_config

from bpmpipe.campaign.config import ConfigError, validate_config
from conftest import REPO, SCHEMA, copy_workflow

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
FLAT_JOINT = REPO / "config" / "flat_joint.yaml"
FACTORS = ["bond.effective_modulus", "bond.stiffness_ratio", "bond.fj_tensile_strength",
           "bond.fj_cohesion", "bond.fj_friction_angle"]


def merged(default_config, override):
    config = copy.deepcopy(default_config)
    update_config(config, override)
    return config


def test_the_flat_joint_campaign_validates_with_its_own_five_factors(default_config):
    campaign = validate_config(merged(default_config, yaml.safe_load(FLAT_JOINT.read_text())),
                               SCHEMA)
    assert campaign.name == "lac_du_bonnet_fj"
    assert list(campaign.factors) == FACTORS
    assert campaign.factors["bond.fj_cohesion"] == (6.0e7, 1.6e8)
    assert campaign.physics["bond.model"] == "flat_joint"
    assert campaign.physics["bond.fj_fraction"] == 1.0
    assert campaign.physics["specimen.install_gap_ratio"] == 0.6
    # the parallel-bond campaign's targets and design: the two fits compare
    assert campaign.targets == {"ucs": 2.0e8, "young": 6.9e10}
    assert len(campaign.design_table()) == 16 + 10 + 6
    # the design centre is the measured point that meets the targets (the file's comment)
    centre = {name: (low + high) / 2 for name, (low, high) in campaign.factors.items()}
    assert centre == pytest.approx({"bond.effective_modulus": 9.5e10,
                                    "bond.stiffness_ratio": 2.5,
                                    "bond.fj_tensile_strength": 7.0e6,
                                    "bond.fj_cohesion": 1.1e8,
                                    "bond.fj_friction_angle": 35.0})
    # the physics file of every run, and the specimens' file, say flat joint and gap 0.6
    assert campaign.physics_sections()["bond"]["model"] == "flat_joint"
    assert campaign.specimen_sections()["specimen"]["install_gap_ratio"] == 0.6


def test_a_null_factor_is_taken_out_and_a_bad_one_is_still_named(default_config):
    override = {"factors": {"bond.tensile_strength": None, "bond.cohesion": None,
                            "bond.friction_angle": None}, "design": {"fraction": "full"}}
    campaign = validate_config(merged(default_config, override), SCHEMA)
    assert list(campaign.factors) == ["bond.effective_modulus", "bond.stiffness_ratio"]
    # a factor left without a range is still an error that names it
    override["factors"]["bond.fj_cohesion"] = {"low": 6.0e7}
    with pytest.raises(ConfigError) as caught:
        validate_config(merged(default_config, override), SCHEMA)
    assert any(p.startswith("factors[bond.fj_cohesion]: missing 'high'")
               for p in caught.value.problems)


def test_a_dry_run_plans_the_flat_joint_design(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    result = subprocess.run([SNAKEMAKE, "--configfile", "config/flat_joint.yaml", "-n"],
                            cwd=root, capture_output=True, text=True, timeout=300)
    out = result.stdout + result.stderr
    assert result.returncode == 0, out[-3000:]
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", out, re.MULTILINE))
    assert counts["simulate"] == "32" and counts["specimen"] == "6"
    commands = re.findall(r"bpmpipe\.campaign simulate (.*)", out)
    assert len(commands) == 32
    for command in commands:
        assert re.findall(r"--set ([\w.]+)=", command) == FACTORS
        assert "results/lac_du_bonnet_fj/" in command
    physics = re.search(r"write-config --json '(.*)' --out \S+/physics\.yaml", out).group(1)
    assert '"model": "flat_joint"' in physics and '"install_gap_ratio": 0.6' in physics
