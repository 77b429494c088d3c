"""Command line: bad input gives exit code 2, a one-line message naming the parameter,
value and allowed range, and no output file; good input writes a readable run file."""

import json
import subprocess
import sys

import pytest

from bpmpipe.data.runfile import read_run, run_parameters


def bpmpipe(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "bpmpipe", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


@pytest.mark.parametrize(("setting", "names"), [
    ("bond.effective_modulus=0", ["bond.effective_modulus", "0", "(0, inf)"]),
    ("contact.effective_modulus=-5e9", ["contact.effective_modulus", "-5e+09", "(0, inf)"]),
    ("bond.tensile_strength=-1", ["bond.tensile_strength", "-1", "(0, inf)"]),
    ("bond.cohesion=0", ["bond.cohesion", "0", "(0, inf)"]),
    ("bond.stiffness_ratio=0", ["bond.stiffness_ratio", "0", "(0, inf)"]),
    ("contact.stiffness_ratio=-1", ["contact.stiffness_ratio", "-1", "(0, inf)"]),
    ("bond.friction_angle=90", ["bond.friction_angle", "90", "[0, 90)"]),
    ("bond.friction_angle=-1", ["bond.friction_angle", "-1", "[0, 90)"]),
    ("bond.radius_multiplier=0", ["bond.radius_multiplier", "0", "(0, inf)"]),
    ("specimen.resolution=5", ["specimen.resolution", "5", "[6, inf)"]),
    ("no.such_key=1", ["no.such_key", "unknown parameter"]),
    ("bond.cohesion=abc", ["bond.cohesion", "abc", "not a number"]),
    ("specimen.match_ends=yes", ["specimen.match_ends", "yes", "true or false"]),
])
def test_bad_parameter_exits_2_with_one_line_and_writes_nothing(tmp_path, setting, names):
    out = tmp_path / "run.nc"
    result = bpmpipe("ucs", "--set", setting, "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for name in names:
        assert name in lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("content", [None, b"not a netCDF file", b"\x89HDF\r\n\x1a\n broken"])
def test_missing_or_corrupt_specimen_exits_2(tmp_path, content):
    specimen = tmp_path / "specimen.nc"
    if content is not None:
        specimen.write_bytes(content)
    out = tmp_path / "run.nc"
    result = bpmpipe("ucs", "--specimen", str(specimen), "--out", str(out))
    assert result.returncode == 2
    assert "specimen file" in result.stderr and str(specimen) in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_genesis_then_ucs_writes_a_complete_run_file(tmp_path):
    specimen = tmp_path / "specimen.nc"
    small = ["--set", "specimen.resolution=6", "--quiet"]
    g = bpmpipe("genesis", "--seed", "3", "--out", str(specimen), "--json", *small)
    assert g.returncode == 0, g.stderr
    assert json.loads(g.stdout)["seed"] == 3
    out = tmp_path / "run.nc"
    u = bpmpipe("ucs", "--specimen", str(specimen), "--out", str(out), "--json", *small,
                "--set", "bond.tensile_strength=1.2e8")
    assert u.returncode == 0, u.stderr
    figures = json.loads(u.stdout)
    for key in ("ucs_pa", "young_pa", "young_secant_pa", "poisson", "strain_at_peak",
                "particles", "bonds", "breaks_tension", "breaks_shear", "steps", "wall_s"):
        assert key in figures
    ds = read_run(out)
    assert float(ds["ucs_pa"]) == pytest.approx(figures["ucs_pa"])
    assert run_parameters(ds)["bond.tensile_strength"] == 1.2e8
    assert ds.attrs["seed"] == 3
    assert ds["curve_axial_stress"].attrs["units"] == "Pa"
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_help_names_every_parameter_with_its_unit():
    result = bpmpipe("ucs", "--help")
    assert result.returncode == 0
    assert "bond.tensile_strength [Pa]" in result.stdout
    assert "bond.friction_angle [deg]" in result.stdout


@pytest.mark.parametrize(("options", "names"), [
    (["--vtk-steps", "100,-5", "--vtk", "v"], ["--vtk-steps", "100,-5", ">= 0"]),
    (["--vtk-steps", "ten", "--vtk", "v"], ["--vtk-steps", "ten", "step numbers"]),
    (["--vtk-steps", "100"], ["--vtk-steps", "100", "--vtk DIR"]),
    (["--vtk", "v", "--vtk-every", "-1"], ["--vtk-every", "-1", ">= 0"]),
])
def test_bad_picture_options_exit_2_before_anything_runs(tmp_path, options, names):
    result = bpmpipe("ucs", *options, "--out", "run.nc", cwd=tmp_path)
    assert result.returncode == 2
    message = result.stderr.strip().splitlines()[-1]
    for name in names:
        assert name in message, message
    assert list(tmp_path.iterdir()) == []
