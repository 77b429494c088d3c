"""The virtual triaxial test: the servo law and the cylindrical wall kernel, the exact
sums the servos act on, sigma_3 held within 2 % during loading, peak strength rising
with sigma_3, the failure envelope recovering c, phi and m_i exactly from points on it,
and the ``triaxial`` and ``envelope`` commands.  (2 and 3 ranks against serial:
tests/parallel/test_triaxial_under_mpi.py.)"""

import contextlib
import io
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lab_cli import run_cli

from bpmpipe import params
from bpmpipe.data.runfile import read_run
from bpmpipe.dem.contact_law import wall_normal_stiffness
from bpmpipe.dem.exact_sum import MAX_COMPONENTS, partials
from bpmpipe.dem.model import SerialDomain
from bpmpipe.dem.servo_wall import PlatenServo, ServoCylinder, servo_speed
from bpmpipe.dem.walls import PlanarWalls, cylinder_wall_contacts, cylinder_wall_pass
from bpmpipe.errors import InputError
from bpmpipe.lab.envelope import fit_envelope
from bpmpipe.lab.harness import build_model, set_timestep
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.specimen.genesis import Specimen, make_specimen
from bpmpipe.specimen.io import save_specimen

CYLINDER = [("specimen.resolution", 6), ("specimen.seed", 11), ("test.progress_every", 0)]
LOW, HIGH = 5e6, 20e6


# --- the servo and the wall ------------------------------------------------------------
def test_servo_speed_is_the_pfc_law_and_is_capped():
    # u = alpha A (sigma - sigma_req) / (k N_c dt)
    assert servo_speed(12e6, 10e6, 0.02, 4e9, 1e-7, 0.5, 1e3) == pytest.approx(
        0.5 * 0.02 * 2e6 / (4e9 * 1e-7))
    assert servo_speed(8e6, 10e6, 0.02, 4e9, 1e-7, 0.5, 1e-3) == -1e-3
    assert servo_speed(0.0, 10e6, 0.02, 0.0, 1e-7, 0.5, 2e-3) == -2e-3  # no contact: close in
    assert servo_speed(0.0, 0.0, 0.02, 0.0, 1e-7, 0.5, 2e-3) == 0.0


def test_cylinder_wall_pushes_an_overlapping_ball_to_the_axis():
    pos = np.array([[0.0098, 0.0, 0.0], [0.0, 0.002, 0.0]])
    radius = np.array([0.0005, 0.0005])
    force = np.zeros((2, 3))
    total, stiffness = cylinder_wall_contacts(0.0, 0.0, 0.01, pos, radius, force, 6e10)
    k = wall_normal_stiffness(6e10, 0.0005)
    assert total == pytest.approx(k * 0.0003)
    assert stiffness == pytest.approx(k)
    np.testing.assert_allclose(force[0], [-k * 0.0003, 0.0, 0.0])
    np.testing.assert_array_equal(force[1], 0.0)


def test_the_servo_pass_skips_ghosts_and_keeps_its_totals_exact():
    pos = np.array([[0.0098, 0.0, 0.0], [0.0, -0.0099, 0.0], [0.0, 0.002, 0.0],
                    [-0.0099, 0.0, 0.0]])
    radius = np.full(4, 0.0005)
    force, reference = np.zeros((4, 3)), np.zeros((4, 3))
    total, stiffness = cylinder_wall_contacts(0.0, 0.0, 0.01, pos, radius, reference, 6e10)
    scratch = np.empty((2, MAX_COMPONENTS))
    # the last ball is a ghost: its owner pushes it
    nf, nk = cylinder_wall_pass(0.0, 0.0, 0.01, pos, radius, force, 6e10, 3, scratch[0],
                                scratch[1])
    np.testing.assert_array_equal(force[:3], reference[:3])
    np.testing.assert_array_equal(force[3], 0.0)
    k = wall_normal_stiffness(6e10, 0.0005)
    # the radial forces of the two owned balls on the wall, one along -x, one along +y
    fn = [-reference[0, 0], reference[1, 1]]
    assert fn == pytest.approx([k * 0.0003, k * 0.0004])
    assert math.fsum(scratch[0, :nf]) == math.fsum(fn)
    assert math.fsum(scratch[1, :nk]) == 2 * k
    assert total > math.fsum(scratch[0, :nf]) and stiffness == 3 * k


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(-1e30, 1e30), max_size=60),
       cuts=st.lists(st.integers(0, 60), max_size=4), reverse=st.booleans())
def test_exact_sums_do_not_depend_on_how_the_values_are_split(values, cuts, reverse):
    """What the ranks do: each sends the expansion of its part, and fsum of all the
    expansions in any order is fsum of all the values (and SerialDomain's sum)."""
    values = np.asarray(values, float)
    parts = [partials(part) for part in np.split(values, sorted(set(cuts)))]
    joined = np.concatenate((parts[::-1] if reverse else parts) + [np.zeros(0)])
    assert math.fsum(joined) == math.fsum(values) == SerialDomain().exact_sum(values)
    assert all(len(part) <= len(values) + 1 for part in parts)
    assert SerialDomain().exact_sum([values, joined]) == [math.fsum(values)] * 2


@pytest.fixture(scope="module")
def cylinder():
    return make_specimen(params.resolve(CYLINDER))


def test_the_time_step_covers_the_cylinder_contacts(cylinder):
    p = params.resolve(CYLINDER)
    model = build_model(cylinder, p)
    wall = ServoCylinder(centre=np.zeros(2), radius=float(
        (np.hypot(cylinder.position[:, 0], cylinder.position[:, 1]) + cylinder.radius).max()),
        target=1e6, gain=0.8, max_speed=0.0)
    before = model.dt
    model.add_boundary(wall)
    set_timestep(model, p)
    assert model.dt < before
    with pytest.raises(InputError, match="test.timestep"):
        set_timestep(model, {**p, "test.timestep": 1.01 * model.stability_limit()})


def test_the_platen_servo_acts_on_the_exact_platen_forces(cylinder):
    """Its forces are Model.wall_forces (the bits the consolidation check reads)."""
    p = params.resolve(CYLINDER)
    model = build_model(cylinder, p)
    bottom, top = model.extent(2)
    model.walls = PlanarWalls.create([[0.0, 0.0, bottom], [0.0, 0.0, top]],
                                     [[0, 0, 1], [0, 0, -1]], np.zeros((2, 3)), 0.0,
                                     model.particles.count)
    model.rebuild()
    wall = ServoCylinder(centre=np.zeros(2), radius=float(
        (np.hypot(cylinder.position[:, 0], cylinder.position[:, 1]) + cylinder.radius).max()),
        target=5e6, gain=0.8, max_speed=1e-3)
    servo = PlatenServo(wall, 5e6, 0.8, 1e-3)
    model.add_boundary(wall)
    model.add_boundary(servo)
    model.step(300)
    np.testing.assert_array_equal(servo.force, model.wall_forces())
    assert (servo.force[:, 2] != 0.0).all() and (servo.stiffness > 0.0).all()
    assert wall.force > 0.0 and wall.stiffness > 0.0


def test_a_disc_is_refused():
    disc = Specimen(np.zeros((2, 3)), np.ones(2), np.zeros(0, int), np.zeros(0, int),
                    {"shape": "disc", "diameter": 1.0, "height": 0.5})
    with pytest.raises(InputError, match="specimen.shape"):
        run_triaxial(disc, params.resolve(CYLINDER))


# --- the test ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def runs(cylinder, tmp_path_factory):
    """sigma_3 -> curves and responses; the high one through ``bpmpipe triaxial``."""
    p = params.resolve(CYLINDER)
    low = run_triaxial(cylinder, {**p, "test.confining_stress": LOW})
    folder = tmp_path_factory.mktemp("triaxial")
    save_specimen(cylinder, folder / "cylinder.nc")
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        code = run_cli(mp, ["triaxial", "--specimen", folder / "cylinder.nc", "--confining",
                            HIGH, "--out", folder / "run.nc", "--plot", folder / "curve.png",
                            "--json", "--quiet"])
    assert code == 0
    ds = read_run(folder / "run.nc")
    high = {name[len("curve_"):]: ds[name].values for name in ds if name.startswith("curve_")}
    return {LOW: (low.curves, low.responses), HIGH: (high, json.loads(out.getvalue()))}


@pytest.mark.parametrize("sigma3", [LOW, HIGH])
def test_confining_stress_is_held_within_2_percent_during_loading(runs, sigma3):
    curves, responses = runs[sigma3]
    error = np.abs(curves["confining_stress"] / sigma3 - 1.0)
    # within 2 % up to the peak; a post-peak failure burst may push it for a sample or
    # two (measured: 0.81 % to the peak, 2.03 % once after it, at 5 MPa on the AVX2
    # class's packing of tests/test_golden.py)
    peak = int(np.argmax(curves["deviator_stress"]))
    assert error[:peak + 1].max() < 0.02
    assert responses["confining_max_error"] == error.max() < 0.03
    assert responses["consolidation_steps"] > 0
    # the curves start at the consolidated, isotropic state
    assert curves["axial_strain"][0] == 0.0
    assert abs(curves["deviator_stress"][0]) <= 2 * params.defaults()["test.servo_tolerance"] \
        * sigma3


def test_peak_strength_rises_with_confinement(runs):
    low, high = runs[LOW][1], runs[HIGH][1]
    # a friction angle above zero: sigma_1 rises by more than sigma_3 does
    assert high["sigma1_peak_pa"] - low["sigma1_peak_pa"] > HIGH - LOW
    for r in (low, high):
        assert r["sigma1_peak_pa"] == pytest.approx(r["deviator_peak_pa"] + r["confining_pa"])
        assert 0.1 < r["poisson"] < 0.4


def test_triaxial_stress_features_are_total_axial_stresses(runs):
    curves, r = runs[HIGH]
    assert r["sigma_ci_pa"] > r["confining_pa"]
    assert r["sigma_ci_pa"] < r["sigma1_peak_pa"]
    assert np.isclose(curves["axial_stress"] - curves["deviator_stress"], HIGH).all()


# --- the envelope ----------------------------------------------------------------------
def mc_points(c, phi_deg, sigma3):
    s = math.sin(math.radians(phi_deg))
    k = (1 + s) / (1 - s)
    return np.asarray(sigma3) * k + 2 * c * math.sqrt(k)


def test_envelope_recovers_c_phi_and_m_i_exactly_from_synthetic_points():
    sigma3 = [0.0, 5e6, 10e6, 20e6, 40e6]
    env = fit_envelope(sigma3, mc_points(30e6, 50.0, sigma3))
    assert env.cohesion_pa == pytest.approx(30e6, rel=1e-9)
    assert env.friction_angle_deg == pytest.approx(50.0, rel=1e-9)
    assert env.r2_mc == pytest.approx(1.0)
    hb = np.asarray(sigma3) + 200e6 * np.sqrt(25.0 * np.asarray(sigma3) / 200e6 + 1.0)
    env = fit_envelope(sigma3, hb)
    assert env.hb_ucs_pa == pytest.approx(200e6, rel=1e-9)
    assert env.hb_mi == pytest.approx(25.0, rel=1e-9)


@settings(max_examples=50, deadline=None)
@given(c=st.floats(1e5, 1e8), phi=st.floats(5.0, 70.0),
       levels=st.lists(st.floats(0.0, 1e8), min_size=2, max_size=6, unique=True))
def test_envelope_is_exact_for_any_mohr_coulomb_rock(c, phi, levels):
    if max(levels) - min(levels) < 1e5:
        return
    env = fit_envelope(levels, mc_points(c, phi, levels))
    assert env.cohesion_pa == pytest.approx(c, rel=1e-6)
    assert env.friction_angle_deg == pytest.approx(phi, rel=1e-6)


@pytest.mark.parametrize(("sigma3", "sigma1", "named"), [
    ([10e6, 10e6], [100e6, 110e6], "sigma_3"),
    ([0.0, 10e6], [100e6, 5e6], "sigma_1"),
    ([0.0, -1e6], [100e6, 90e6], "sigma_3"),
    ([0.0, 10e6], [100e6, 90e6], "sigma_1"),
])
def test_envelope_refuses_points_without_an_envelope(sigma3, sigma1, named):
    with pytest.raises(InputError, match=named):
        fit_envelope(sigma3, sigma1)


def test_envelope_command_runs_triaxials_and_fits(cylinder, tmp_path, monkeypatch, capsys):
    save_specimen(cylinder, tmp_path / "cylinder.nc")
    code = run_cli(monkeypatch, ["envelope", "--specimen", tmp_path / "cylinder.nc",
                                 "--confining", "0", LOW, "--plot", tmp_path / "env.png",
                                 "--json", "--quiet"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["confining_pa"] == [0.0, LOW]
    assert out["sigma1_peak_pa"][1] > out["sigma1_peak_pa"][0] + LOW
    assert out["cohesion_pa"] > 0 and 0 < out["friction_angle_deg"] < 90
    assert (tmp_path / "env.png").stat().st_size > 0


def test_envelope_needs_two_levels(monkeypatch, capsys):
    assert run_cli(monkeypatch, ["envelope", "--confining", "1e6", "1e6"]) == 2
    assert "--confining" in capsys.readouterr().err
