"""Each effect of the library on a small UCS test (resolution 7, seed 11, the default
factors): at level 0 the base model bit for bit, and above it the effect's intended
signature.

Figures on this specimen (docs/effects.md has the resolution-8 table on the calibrated
Lac du Bonnet model):

* flaws at eta = 0, 0.15, 0.3, 0.45: toe fraction 0.006, 0.053, 0.141, 0.227 (grows),
  initial over tangent 0.97, 0.80, 0.60, 0.38 (falls);
* heterogeneity at eta = 0.6: the first-break stress / peak 0.77 -> 0.35, UCS 110 -> 70
  MPa, more pre-peak breaks;
* platen friction 0.5: UCS 110 -> 129 MPa; the pre-peak breaks in the top quarter 0.67
  -> 0.08 (failure no longer at one end), the middle half's share 0.22 -> 0.90.
"""

import numpy as np
import pytest

from bpmpipe import params
from bpmpipe.effects.registry import EFFECTS, effect
from bpmpipe.lab.features import break_onset
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.specimen.check import end_quarter_break_fractions

#: dense sampling, so that the tangent at 10 % of a soft (flawed) curve's peak is
#: determinable; it does not change the physics
SAMPLING = [("test.sample_every", 4), ("test.progress_every", 0)]
#: a short run for the bit-identity checks: fast loading, stopped at 0.15 % strain
SHORT = [("test.strain_per_step", 4e-7), ("test.sample_every", 10),
         ("test.relax_steps", 500), ("test.max_strain", 1.5e-3), ("test.progress_every", 0)]
#: the settings of each bond effect other than its level, moved off their defaults so
#: that "present at level 0" means present
OTHER_SETTINGS = {
    "flaws": [("effect.flaws.gap", 0.02), ("effect.flaws.gap_spread", 1.0)],
    "heterogeneity": [("effect.heterogeneity.distribution", "weibull")],
}


@pytest.fixture(scope="module")
def base(small_params):
    return params.resolve(SAMPLING, base=small_params)


@pytest.fixture(scope="module")
def at_level(small_specimen, base):
    """UCS results by (effect, eta), run once each."""
    done = {}

    def run(name, eta):
        if (name, eta) not in done:
            done[name, eta] = run_ucs(small_specimen, effect(name).at(base, eta))
        return done[name, eta]
    return run


def assert_same_run(a, b):
    assert a.curves.keys() == b.curves.keys()
    for name in a.curves:
        np.testing.assert_array_equal(b.curves[name], a.curves[name], err_msg=name)
    breaks_a, breaks_b = a.model.gathered_breaks(), b.model.gathered_breaks()
    for name in breaks_a:
        np.testing.assert_array_equal(breaks_b[name], breaks_a[name], err_msg=name)
    for name, value in a.responses.items():
        if name != "wall_s":
            np.testing.assert_array_equal(b.responses[name], value, err_msg=name)


@pytest.fixture(scope="module")
def short_plain(small_specimen, small_params):
    return run_ucs(small_specimen, params.resolve(SHORT, base=small_params))


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_level_zero_is_the_base_model_bit_for_bit(name, small_specimen, small_params,
                                                  short_plain):
    short = params.resolve(SHORT + OTHER_SETTINGS.get(name, []), base=small_params)
    e = effect(name)
    present = params.resolve(e.settings(short, 0.0).items(), base=short)
    assert set(e.settings(short, 0.0)) <= set(params.SPECS)
    assert_same_run(short_plain, run_ucs(small_specimen, present))
    # and a level above 0 changes the run (the check above is not vacuous)
    assert e.at(short, 0.1 * e.max_level) != short


def test_flaws_toe_grows_and_initial_tangent_falls_with_eta(at_level):
    levels = (0.0, 0.15, 0.3, 0.45)
    toe = [at_level("flaws", eta).responses["toe_fraction"] for eta in levels]
    initial = [at_level("flaws", eta).responses["initial_over_tangent"] for eta in levels]
    assert np.all(np.diff(toe) > 0.02), toe
    assert np.all(np.diff(initial) < -0.05), initial
    # at the top of the range, a toe and an initial tangent like rock's (issue 14:
    # toe 0.10-0.40 of the strain at peak, initial tangent 0.1-0.5 of E_50)
    assert 0.10 <= toe[-1] <= 0.40 and 0.1 <= initial[-1] <= 0.5


def first_break_over_peak(result):
    c = result.curves
    peak = int(np.argmax(c["axial_stress"]))
    breaks = c["breaks_tension"] + c["breaks_shear"]
    return break_onset(c["axial_stress"], breaks, peak) / c["axial_stress"][peak]


def test_heterogeneity_lowers_crack_initiation_relative_to_the_peak(at_level):
    """Crack initiation as the first-break stress / peak: sigma_ci by the lateral strain
    response is not reliably determinable at resolution 7-8 (on 2 of 5 resolution-8
    packings it picks the platens' start-up at 3 % of the peak; docs/effects.md)."""
    plain, scattered = at_level("heterogeneity", 0.0), at_level("heterogeneity", 0.6)
    assert first_break_over_peak(scattered) < first_break_over_peak(plain) - 0.2
    assert scattered.responses["ucs_pa"] < 0.8 * plain.responses["ucs_pa"]
    # more of the bonds break before the peak: the pre-peak non-linearity
    assert scattered.responses["breaks_tension"] + scattered.responses["breaks_shear"] > \
        plain.responses["breaks_tension"] + plain.responses["breaks_shear"]


def end_fractions(result, specimen):
    c = result.curves
    peak_step = int(c["step"][int(np.argmax(c["axial_stress"]))])
    breaks = result.model.gathered_breaks()
    bottom, top, count = end_quarter_break_fractions(breaks["position"][:, 2], breaks["step"],
                                                     peak_step, specimen.attrs["height"])
    assert count >= 20, "too few pre-peak breaks to say where failure starts"
    return bottom, top


def test_platen_friction_raises_ucs_and_moves_failure_off_the_ends(at_level, small_specimen):
    free, rough = at_level("platen_friction", 0.0), at_level("platen_friction", 0.5)
    assert rough.responses["ucs_pa"] > 1.1 * free.responses["ucs_pa"]
    free_ends, rough_ends = end_fractions(free, small_specimen), end_fractions(rough,
                                                                              small_specimen)
    # frictionless: most pre-peak breaks in one end quarter; rough: neither end dominates
    # and the middle half holds most of them.  The rough end quarter's share is a count of
    # a few dozen breaks (binomial sd ~0.07): 0.29 measured on the AVX2 class's packing,
    # below 0.25 on the AVX-512 class's (tests/test_golden.py), against > 0.5 frictionless
    assert max(free_ends) > 0.5, free_ends
    assert max(rough_ends) < 0.35 and 1.0 - sum(rough_ends) > 0.6, rough_ends
