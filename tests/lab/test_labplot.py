"""``bpmpipe lab plot`` and ``bpmpipe lab example``: the three commands of
docs/lab-data.md, from the synthetic record to a data set and its plots, and the same
plots of a virtual test's run file."""

import numpy as np
import pytest
from lab_cli import run_cli

from bpmpipe.data.runfile import write_run
from bpmpipe.lab.synthetic import RecordSpec, specimen_strain


def fake_ucs_run(path):
    """A run file of a UCS test whose curve is the synthetic specimen's pre-peak curve."""
    spec = RecordSpec()
    s = np.linspace(0.0, 1.0, 200)
    eps = specimen_strain(spec, s)
    curves = {"step": np.arange(200), "time": np.arange(200.0), "axial_strain": eps,
              "lateral_strain": -0.25 * eps, "axial_stress": s * spec.peak,
              "breaks_tension": np.zeros(200, int), "breaks_shear": np.zeros(200, int)}
    breaks = {"step": np.zeros(0, int), "mode": np.zeros(0, int), "gid_a": np.zeros(0, int),
              "gid_b": np.zeros(0, int), "position": np.zeros((0, 3))}
    write_run(path, curves=curves, responses={"ucs_pa": spec.peak}, params={"a": 1},
              provenance={"seed": 1}, breaks=breaks, test="ucs")
    return path


def test_three_commands_from_the_synthetic_record_to_plots(tmp_path, monkeypatch, capsys):
    raw = tmp_path / "raw.csv"
    assert run_cli(monkeypatch, ["lab", "example", "--out", raw]) == 0
    command = capsys.readouterr().out.split()
    assert command[:3] == ["bpmpipe", "lab", "import"]
    monkeypatch.chdir(tmp_path)
    assert run_cli(monkeypatch, command[1:]) == 0
    assert (tmp_path / "rock.yaml").exists() and (tmp_path / "S1.csv").exists()
    run = fake_ucs_run(tmp_path / "model.nc")
    assert run_cli(monkeypatch, ["lab", "plot", "rock.yaml", run, "--out", "plots"]) == 0
    names = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert names == ["curve_S1.png", "curve_model_virtual_ucs_.png", "overlay.png",
                     "tangent_profiles.png"]
    for name in names:
        assert (tmp_path / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_lab_plot_of_a_file_without_compression_curves_exits_2(tmp_path, monkeypatch, capsys):
    (tmp_path / "r.yaml").write_text(
        "format: bpmpipe-lab/1\nrock: r\nunits: {stress: MPa, modulus: GPa, length: mm}\n"
        "specimens:\n  - {id: B, test: bts, results: {bts: 9}}\n")
    assert run_cli(monkeypatch, ["lab", "plot", tmp_path / "r.yaml", "--out",
                                 tmp_path / "p"]) == 2
    assert "no UCS or triaxial curve" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize("seed", [2])
def test_lab_example_is_reproducible(tmp_path, monkeypatch, seed):
    for name in ("a.csv", "b.csv"):
        assert run_cli(monkeypatch, ["lab", "example", "--out", tmp_path / name,
                                     "--seed", seed]) == 0
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
