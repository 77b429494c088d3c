"""The virtual Brazilian test: the strength formula against a hand computation, the
strength of a run against its own curve, a diametral split, the stop rule, and the
``bpmpipe bts`` command with its run file, crack picture and VTK output."""

import contextlib
import io
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from lab_cli import run_cli

from bpmpipe import params
from bpmpipe.data.runfile import read_run
from bpmpipe.errors import InputError
from bpmpipe.lab.bts import (
    brazilian_strength,
    run_bts,
    split_measures,
    uniform_band_fraction,
)
from bpmpipe.lab.stopping import PeakWatch
from bpmpipe.specimen.genesis import Specimen, make_specimen
from bpmpipe.specimen.io import save_specimen
from bpmpipe.viz.vtk import read_vtu

DISC = [("specimen.shape", "disc"), ("specimen.resolution", 12), ("specimen.seed", 11),
        ("test.progress_every", 0)]


def test_brazilian_strength_matches_a_hand_computation():
    # F = 10 kN, D = 50 mm, t = 25 mm: 2 * 10000 / (pi * 0.05 * 0.025)
    # = 20000 / 0.0039269908 = 5 092 958 Pa
    assert brazilian_strength(10e3, 0.05, 0.025) == pytest.approx(5.092958e6, rel=1e-6)


def test_uniform_band_fraction_is_the_area_share_of_a_band_of_the_disc():
    rng = np.random.default_rng(0)
    r = np.sqrt(rng.uniform(0, 1, 200_000))
    theta = rng.uniform(0, 2 * math.pi, 200_000)
    share = np.mean(np.abs(r * np.sin(theta)) < 0.25)
    assert uniform_band_fraction() == pytest.approx(share, abs=0.005)
    assert uniform_band_fraction() == pytest.approx(0.315, abs=0.001)


def test_split_measures_tell_a_split_from_a_crushed_rim():
    x = np.linspace(-0.95, 0.95, 40)
    split = np.stack([x, 0.05 * np.sin(7 * x), np.zeros_like(x)], axis=1)
    near, coverage = split_measures(split, (0.0, 0.0), 1.0)
    assert near == 1.0 and coverage == 1.0
    # breaks crowded within 0.4 R of the jaws, as flat platens give (measured: 0.4-0.5)
    crushed = split[np.abs(x) > 0.6]
    assert split_measures(crushed, (0.0, 0.0), 1.0) == (1.0, 0.4)


def test_peak_watch_ignores_seating_and_stops_after_the_peak():
    watch = PeakWatch(stop_fraction=0.7, max_strain=0.05, post_peak_strain=0.25)
    # a seating bounce before any bond broke does not stop the test
    assert not watch.update(1.0, 1e-5, 0)
    assert not watch.update(0.1, 2e-5, 0)
    assert not watch.update(10.0, 1e-3, 3)
    assert watch.update(6.9, 1.01e-3, 5)
    # a ductile post-peak stops 25 % of the peak strain after the peak
    ductile = PeakWatch(stop_fraction=0.7, max_strain=0.05, post_peak_strain=0.25)
    ductile.update(10.0, 1e-3, 1)
    assert not ductile.update(9.5, 1.2e-3, 9)
    assert ductile.update(9.5, 1.26e-3, 9)
    assert PeakWatch(0.7, 1e-3, 0.25).update(1.0, 1e-3, 0)


def test_a_cylinder_is_refused():
    cylinder = Specimen(np.zeros((2, 3)), np.ones(2), np.zeros(0, int), np.zeros(0, int),
                        {"shape": "cylinder", "diameter": 1.0, "height": 2.0})
    with pytest.raises(InputError, match="specimen.shape"):
        run_bts(cylinder, params.resolve(DISC))


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """One small Brazilian test through ``bpmpipe bts`` with every output."""
    folder = tmp_path_factory.mktemp("bts")
    p = params.resolve(DISC)
    specimen = make_specimen(p)
    save_specimen(specimen, folder / "disc.nc")
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        code = run_cli(mp, ["bts", "--specimen", folder / "disc.nc", "--out",
                            folder / "run.nc", "--cracks", folder / "cracks.png", "--plot",
                            folder / "curve.png", "--vtk", folder / "vtk", "--vtk-every",
                            2000, "--json", "--quiet"])
    assert code == 0
    return folder, specimen, json.loads(out.getvalue())


def test_bts_of_a_run_is_two_f_over_pi_d_t_of_its_peak_load(cli_run):
    folder, specimen, figures = cli_run
    ds = read_run(folder / "run.nc")
    load = ds["curve_load"].values
    d, t = specimen.attrs["diameter"], specimen.attrs["height"]
    assert figures["bts_pa"] == pytest.approx(2.0 * load.max() / (math.pi * d * t), rel=1e-12)
    assert figures["peak_load_n"] == pytest.approx(load.max())
    assert float(ds["curve_tensile_stress"].max()) == pytest.approx(figures["bts_pa"])
    assert ds.attrs["test"] == "bts"
    assert ds["curve_load"].attrs["units"] == "N"


def test_the_disc_fails_by_a_diametral_split(cli_run):
    """Tensile breaks crowd the loaded diameter (at least twice the share a uniform
    spread would give) and run along most of it, from jaw to jaw."""
    _, _, figures = cli_run
    assert figures["breaks_tension"] > figures["breaks_shear"]
    assert figures["tension_near_diameter"] >= 2 * uniform_band_fraction()
    assert figures["split_coverage"] >= 0.8


def test_bts_writes_crack_picture_curve_plot_and_vtk_series(cli_run):
    folder, specimen, figures = cli_run
    for name in ("cracks.png", "curve.png"):
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    series = ET.parse(folder / "vtk" / "bts.pvd").getroot()
    files = [d.get("file") for d in series.iter("DataSet")]
    assert len(files) >= 3  # first sample, every 2000 steps, final state
    last = read_vtu(folder / "vtk" / files[-1])
    assert len(last["radius"]) == specimen.count
    broken = int(np.isin(last["break_mode"], (1, 2)).sum())
    assert broken == figures["breaks_tension"] + figures["breaks_shear"]


def test_bad_vtk_interval_is_bad_input(tmp_path, monkeypatch, capsys):
    code = run_cli(monkeypatch, ["bts", "--vtk", tmp_path / "v", "--vtk-every", "-1",
                                 "--set", "specimen.resolution=6"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--vtk-every" in err[0]
    assert not (tmp_path / "v").exists()
