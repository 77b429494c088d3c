"""Golden regression: small UCS, Brazilian and triaxial tests pinned to the values the code
gave when this file was written (2026-12-15, commit 9762d71).

The DEM is deterministic (bit-identical from run to run), so a refactor that changes no
physics reproduces every integer exactly and every stress and modulus to rounding.  A
failure here means the physics changed: if that is intended, re-measure and re-pin the
values in the same commit and say why in its message.

Floats are compared to 1e-12 relative, integers exactly.  The whole file runs in about
10 s with a warm numba cache.
"""

import math

import pytest

from bpmpipe import params
from bpmpipe.lab.bts import run_bts
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

RTOL = 1e-12

#: a cylinder of 348 balls and a disc of 201 balls
CYLINDER = [("specimen.resolution", 6), ("specimen.seed", 11), ("test.progress_every", 0)]
DISC = [("specimen.shape", "disc"), ("specimen.resolution", 8), ("specimen.seed", 11),
        ("test.progress_every", 0)]

UCS = {
    "ucs_pa": 68559311.04969303,
    "young_pa": 29030737832.97383,
    "young_secant_pa": 28575741469.60141,
    "poisson": 0.21134316291705402,
    "strain_at_peak": 0.0026720000009510816,
    "breaks_tension": 52,
    "breaks_shear": 4,
    "particles": 348,
    "bonds": 749,
    "steps": 35680,
    "timestep_s": 1.351085545731883e-07,
}

BTS = {
    "bts_pa": 30852797.510623187,
    "peak_load_n": 60579.32625129204,
    "diametral_strain_at_peak": 0.0029800000000009077,
    "jaw_balls": 17,
    "breaks_tension": 23,
    "breaks_shear": 2,
    "particles": 201,
    "bonds": 399,
    "steps": 34440,
    "timestep_s": 1.1226666636727997e-07,
}

TRIAXIAL_10MPA = {
    "sigma1_peak_pa": 147847948.49657968,
    "deviator_peak_pa": 137847948.49657968,
    "young_pa": 31013410363.614613,
    "poisson": 0.24167249927991458,
    "strain_at_peak": 0.004720000002634355,
    "confining_max_error": 0.004421557850570634,
    "breaks_tension": 101,
    "breaks_shear": 12,
    "consolidation_steps": 1200,
    "particles": 348,
    "bonds": 749,
    "steps": 52240,
    "timestep_s": 1.2699000303503247e-07,
}


def assert_pinned(pinned, measured):
    """Every pinned response equal (ints) or within RTOL (floats); the message lists all
    the differences, pinned against measured."""
    wrong = []
    for key, want in pinned.items():
        got = measured[key]
        if isinstance(want, int):
            same = got == want
        else:
            same = math.isclose(got, want, rel_tol=RTOL, abs_tol=0.0)
        if not same:
            rel = (f"  (rel. diff {(got - want) / want:+.3e})"
                   if isinstance(want, float) and want else "")
            wrong.append(f"  {key}: pinned {want!r}, measured {got!r}{rel}")
    assert not wrong, "golden values changed:\n" + "\n".join(wrong)


@pytest.fixture(scope="module")
def cylinder():
    return make_specimen(params.resolve(CYLINDER))


def test_golden_ucs(cylinder):
    result = run_ucs(cylinder, params.resolve(CYLINDER))
    assert_pinned(UCS, result.responses)


def test_golden_bts():
    p = params.resolve(DISC)
    result = run_bts(make_specimen(p), p)
    assert_pinned(BTS, result.responses)


def test_golden_triaxial_10mpa(cylinder):
    p = params.resolve(CYLINDER + [("test.confining_stress", 1.0e7)])
    result = run_triaxial(cylinder, p)
    assert_pinned(TRIAXIAL_10MPA, result.responses)


def test_assert_pinned_reports_pinned_and_measured():
    with pytest.raises(AssertionError, match=r"steps: pinned 10, measured 11"):
        assert_pinned({"steps": 10, "ucs_pa": 1.0}, {"steps": 11, "ucs_pa": 1.0})
    with pytest.raises(AssertionError, match=r"ucs_pa: pinned 1\.0, measured 1\.1"):
        assert_pinned({"ucs_pa": 1.0}, {"ucs_pa": 1.1})
