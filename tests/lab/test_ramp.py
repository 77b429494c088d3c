"""The platens brought up to their loading speed from rest (:mod:`bpmpipe.lab.ramp`):
the half-cosine speed against its closed form, the platens' travel against its integral,
a curve that starts from rest instead of with an impact, restarts in the middle of the
ramp, and bad input."""

import math

import numpy as np
import pytest

from bpmpipe import params
from bpmpipe.errors import InputError
from bpmpipe.lab.driver import load_restart
from bpmpipe.lab.harness import platen_speed
from bpmpipe.lab.ramp import ramp_fraction, transit_time
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

FAST = [("test.strain_per_step", 4e-7), ("test.sample_every", 10),
        ("test.progress_every", 0), ("test.relax_steps", 1000),
        ("specimen.resolution", 6), ("specimen.seed", 3)]
#: about 60 steps per P-wave transit on this specimen: a ramp of about 1,200 steps
TRANSITS = 20.0


def test_the_speed_is_a_half_cosine_from_rest_to_full():
    assert ramp_fraction(0.0, 2.0) == 0.0
    assert ramp_fraction(1.0, 2.0) == pytest.approx(0.5, abs=1e-15)
    assert ramp_fraction(0.5, 2.0) == pytest.approx((1 - math.cos(math.pi / 4)) / 2, rel=1e-15)
    assert ramp_fraction(2.0, 2.0) == 1.0
    assert ramp_fraction(7.0, 2.0) == 1.0
    assert ramp_fraction(0.3, 0.0) == 1.0
    steps = [ramp_fraction(t, 1.0) for t in np.linspace(0.0, 1.0, 101)]
    assert np.all(np.diff(steps) > 0.0)


@pytest.fixture(scope="module")
def ucs_pair():
    # the CI campaign's loading rate, where the impact is 3 % of the peak
    p = params.resolve(FAST + [("test.strain_per_step", None),
                               ("test.strain_per_transit", 1.32e-4)])
    specimen = make_specimen(p)
    at_once = run_ucs(specimen, p)
    ramped = run_ucs(specimen, {**p, "test.ramp_transits": TRANSITS})
    return p, specimen, at_once, ramped


def test_the_platens_travel_the_integral_of_the_ramp(ucs_pair):
    p, _, at_once, ramped = ucs_pair
    dt = at_once.model.dt
    height = at_once.model.walls.point[1, 2] - at_once.model.walls.point[0, 2]
    height0 = height / (1.0 - at_once.curves["axial_strain"][-1])
    # the loading speed (the time step it was set with is the first, before the
    # stability limit was re-checked as contacts closed)
    speed = float(at_once.model.walls.velocity[0, 2])
    assert speed == pytest.approx(platen_speed(p, height0, dt), rel=0.01)
    rate = 2.0 * speed / height0
    # at full speed from the start: strain = rate (t - t0), which gives t0
    t = np.asarray(at_once.curves["time"])
    t0 = float(np.mean(t - np.asarray(at_once.curves["axial_strain"]) / rate))
    duration = TRANSITS * transit_time(p, height0)
    tr = np.asarray(ramped.curves["time"])
    after = tr >= t0 + duration
    assert after.sum() > 100
    # after the ramp: strain = rate (t - t0 - T / 2), the half-cosine's integral; the
    # step sum differs from it by about half a step at full speed
    expected = rate * (tr[after] - t0 - 0.5 * duration)
    found = np.asarray(ramped.curves["axial_strain"])[after]
    np.testing.assert_allclose(found, expected, rtol=0, atol=2.0 * rate * dt)
    # and the platens end at the loading speed exactly
    np.testing.assert_array_equal(ramped.model.walls.velocity,
                                  [[0.0, 0.0, speed], [0.0, 0.0, -speed]])


def test_a_ramped_curve_starts_from_rest_without_an_impact(ucs_pair):
    _, _, at_once, ramped = ucs_pair
    # at full speed the first sample already carries the impact stress: a secant
    # several times the curve's modulus (measured 5.1); ramped, the first samples lie
    # below it (0.37: the specimen seats as the platens speed up)
    for run, low, high in ((at_once, 2.0, np.inf), (ramped, 0.0, 1.0)):
        c = run.curves
        secant = c["axial_stress"][0] / c["axial_strain"][0]
        assert low < secant / run.responses["young_pa"] < high
    assert ramped.responses["ucs_pa"] == pytest.approx(at_once.responses["ucs_pa"], rel=0.1)
    assert ramped.responses["young_pa"] == pytest.approx(at_once.responses["young_pa"],
                                                         rel=0.02)


@pytest.mark.parametrize("test", ["ucs", "triaxial"])
def test_a_run_resumed_in_the_middle_of_the_ramp_equals_the_uninterrupted_run(test,
                                                                              tmp_path):
    run = run_ucs if test == "ucs" else run_triaxial
    p = params.resolve(FAST + [("test.ramp_transits", TRANSITS)]
                       + ([("test.confining_stress", 5e6)] if test == "triaxial" else []))
    specimen = make_specimen(p)
    uninterrupted = run(specimen, p)
    path = tmp_path / "restart.nc"
    # stopped 900 steps in, its restart written at 500: both inside the ramp
    run(specimen, {**p, "test.max_strain": float(uninterrupted.curves["axial_strain"][89]),
                   "test.restart_every": 500}, restart=path)
    resume = load_restart(path, p, test)
    assert resume.loading_state["ramp_start"] > 0.0
    resumed = run(resume.specimen, resume.params, resume=resume)
    for name in uninterrupted.curves:
        np.testing.assert_array_equal(resumed.curves[name], uninterrupted.curves[name],
                                      err_msg=name)


@pytest.mark.parametrize("value", [-1.0, 101.0, math.nan])
def test_a_ramp_out_of_range_is_refused_with_its_name(value):
    with pytest.raises(InputError, match=r"test\.ramp_transits"):
        params.resolve([("test.ramp_transits", value)])
