"""Golden regression: small UCS, Brazilian and triaxial tests pinned to the values the code
gives (first pinned at 9762d71; re-pinned on 2026-12-15 for the new engine: objective
bonds, the time step from the packing's stability limit and the loading rate as a strain
per P-wave transit, which change every figure by design; re-pinned on 2026-12-15 again
for the hyperelastic bond (issue 10) and for the stability limit re-checked as contacts
close, which lowered the small UCS test's and the triaxial test's steps by 0.38 % and
0.004 %; and once more for the cheaper quaternion arithmetic of f7096c2, whose last
bits move these small brittle specimens' peaks by up to 0.5 %).

The DEM is deterministic (bit-identical from run to run), so a refactor that changes no
physics reproduces every integer exactly and every stress and modulus to rounding.  A
failure here means the physics changed: if that is intended, re-measure and re-pin the
values in the same commit and say why in its message.

Floats are compared to 1e-12 relative, integers exactly.  The whole file runs in about
10 s with a warm numba cache.

The values are pinned per SIMD class of the machine (:data:`PLATFORM`): the AVX2 ones
measured on 2026-12-22, the AVX-512 ones those pinned before on the earlier sessions'
machines (taken to be that class; the code is the same).  numpy evaluates float64
``np.cos``/``np.sin`` with Intel's SVML on AVX-512 machines and with the C library
elsewhere, and OpenBLAS (under ARPACK's stability-limit solve) picks its kernels by
CPU.  Last bits grow, in a
DEM, into another packing (346 instead of 348 balls): forcing other OpenBLAS kernels and
numpy's baseline SIMD on one machine moved the time step by 4e-11 relative and this UCS
by 0.26 %.  On one machine every run is bit-identical.  docs/design.md §10 says what
makes a run machine-dependent.
"""

import math

import pytest

from bpmpipe import params
from bpmpipe.data.provenance import simd_class
from bpmpipe.lab.bts import run_bts
from bpmpipe.lab.triaxial import run_triaxial
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.genesis import make_specimen

RTOL = 1e-12

#: the machine class whose pins apply (AVX-512: numpy's SVML loops, OpenBLAS's SkylakeX
#: kernels; AVX2: the C library's and Haswell's)
PLATFORM = simd_class().rsplit("-", 1)[1]

#: a cylinder of 348 (AVX-512) or 346 balls and a disc of 201 balls
CYLINDER = [("specimen.resolution", 6), ("specimen.seed", 11), ("test.progress_every", 0)]
DISC = [("specimen.shape", "disc"), ("specimen.resolution", 8), ("specimen.seed", 11),
        ("test.progress_every", 0)]

UCS = {
    "avx512": {
        "ucs_pa": 69273326.3436463,
        "young_pa": 28995941301.91903,
        "young_secant_pa": 28583060013.716198,
        "poisson": 0.20927722992357867,
        "strain_at_peak": 0.002698233210837553,
        "breaks_tension": 61,
        "breaks_shear": 8,
        "particles": 348,
        "bonds": 749,
        "steps": 5240,
        "timestep_s": 3.4538656452740377e-07,
    },
    "avx2": {
        "ucs_pa": 75132398.0294327,
        "young_pa": 27721987262.401073,
        "young_secant_pa": 27092548475.95292,
        "poisson": 0.21417285911410325,
        "strain_at_peak": 0.0036153558103893596,
        "breaks_tension": 71,
        "breaks_shear": 5,
        "particles": 346,
        "bonds": 729,
        "steps": 6040,
        "timestep_s": 3.411157040943419e-07,
    },
}.get(PLATFORM)

BTS = {
    "avx512": {
        "bts_pa": 31062984.362337206,
        "peak_load_n": 60992.02716955825,
        "diametral_strain_at_peak": 0.0030474491122262073,
        "jaw_balls": 17,
        "breaks_tension": 28,
        "breaks_shear": 3,
        "particles": 201,
        "bonds": 399,
        "steps": 4080,
        "timestep_s": 2.651655608919627e-07,
    },
    "avx2": {
        "bts_pa": 32085144.227212884,
        "peak_load_n": 62999.0333709881,
        "diametral_strain_at_peak": 0.0032236950397704035,
        "jaw_balls": 14,
        "breaks_tension": 32,
        "breaks_shear": 4,
        "particles": 201,
        "bonds": 392,
        "steps": 4000,
        "timestep_s": 2.8050112467376103e-07,
    },
}.get(PLATFORM)

TRIAXIAL_10MPA = {
    "avx512": {
        "sigma1_peak_pa": 149125200.44279698,
        "deviator_peak_pa": 139125200.44279698,
        "young_pa": 30953106538.315002,
        "poisson": 0.24324810156662607,
        "strain_at_peak": 0.004744790176218132,
        "confining_max_error": 0.011470879724037042,
        "breaks_tension": 124,
        "breaks_shear": 14,
        "consolidation_steps": 880,
        "particles": 348,
        "bonds": 749,
        "steps": 8400,
        "timestep_s": 2.9959089468740367e-07,
    },
    "avx2": {
        "sigma1_peak_pa": 139054300.56221908,
        "deviator_peak_pa": 129054300.56221908,
        "young_pa": 29160165037.297375,
        "poisson": 0.24129288318478131,
        "strain_at_peak": 0.004881156397962178,
        "confining_max_error": 0.01020105110842695,
        "breaks_tension": 169,
        "breaks_shear": 15,
        "consolidation_steps": 760,
        "particles": 346,
        "bonds": 729,
        "steps": 8800,
        "timestep_s": 2.9625169398746177e-07,
    },
}.get(PLATFORM)


def assert_pinned(pinned, measured):
    """Every pinned response equal (ints) or within RTOL (floats); the message lists all
    the differences, pinned against measured."""
    assert pinned is not None, f"no golden values pinned for machine class {simd_class()}"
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
