"""Curve-shape features (:mod:`bpmpipe.lab.shape`) and the list of comparable features
(:mod:`bpmpipe.lab.comparable`): known answers on the synthetic curve whose tangent
modulus has a closed form, stability when the window doubles on a noisy 1 Hz record,
the Deming fit against its closed form, and the bookkeeping of the list."""

import math

import numpy as np
import pytest

from bpmpipe.lab.comparable import BY_NAME, FEATURES, LEFT_OUT, for_test, independent
from bpmpipe.lab.features import curve_assessment
from bpmpipe.lab.shape import deming_slope, shape_features
from bpmpipe.lab.synthetic import (
    RecordSpec,
    shape_truth,
    specimen_strain,
    tangent,
    windowed_line,
)

SPEC = RecordSpec()
TRUTH = shape_truth(SPEC)
SHAPE = ("toe_fraction", "secant_over_tangent", "initial_over_tangent", "rounding",
         "stress_at_max_tangent")


def exact_curve(n=2000, stress_noise=0.0, strain_noise=0.0, seed=1):
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    strain = specimen_strain(SPEC, s) + rng.normal(0.0, strain_noise, n)
    stress = s * SPEC.peak + rng.normal(0.0, stress_noise * SPEC.peak, n)
    peak = int(np.argmax(stress))
    return strain[: peak + 1], stress[: peak + 1]


@pytest.mark.parametrize("name", SHAPE)
def test_shape_features_of_the_exact_curve(name):
    """Noise-free: the estimator's closed form to 1e-4 (1e-3 on the 100 samples of a
    profile window), and each feature
    within 2.5 % of the exact one (the curvature bias of the windows)."""
    features, _ = shape_features(*exact_curve(), window=0.1)
    value, reason = features[name]
    assert reason is None
    windowed = shape_truth(SPEC, window=0.1)
    if name in ("toe_fraction", "secant_over_tangent"):
        assert value == pytest.approx(windowed[name], rel=1e-4)
    if name == "initial_over_tangent":  # 100 samples in its window: discrete moments
        assert value == pytest.approx(windowed[name], rel=1e-3)
    assert value == pytest.approx(TRUTH[name], rel=0.025)


def test_the_tangent_profile_of_the_exact_curve():
    features, _ = shape_features(*exact_curve(), window=0.1)
    e50 = windowed_line(SPEC, 0.5, 0.1)[0]
    for level in (0.1, 0.3, 0.6, 0.9):
        name = f"tangent_profile_{round(level * 100):02d}"
        expected = windowed_line(SPEC, level, 0.05)[0] / e50
        assert features[name][0] == pytest.approx(expected, rel=1e-3), name
        assert features[name][0] == pytest.approx(tangent(SPEC, level) / TRUTH[
            "tangent_at_50_pa"], rel=0.03), name


def test_toe_fraction_within_003_on_the_noisy_record():
    features, _ = shape_features(*exact_curve(stress_noise=0.003, strain_noise=3e-5))
    assert features["toe_fraction"][0] == pytest.approx(TRUTH["toe_fraction"], abs=0.03)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_features_stable_within_5_percent_when_the_window_doubles(seed):
    """1 Hz record of 2000 pre-peak rows, noise 0.3 % of the peak stress and 3e-5
    strain; window 0.1 against 0.2 of the peak."""
    curve = exact_curve(stress_noise=0.003, strain_noise=3e-5, seed=seed)
    one, _ = shape_features(*curve, window=0.1)
    two, _ = shape_features(*curve, window=0.2)
    for name in SHAPE:
        assert two[name][0] == pytest.approx(one[name][0], rel=0.05), name


def test_a_linear_curve_has_no_toe_and_no_distinct_largest_tangent():
    eps = np.linspace(0.0, 3e-3, 300)
    features, _ = shape_features(eps, 5e10 * eps)
    assert abs(features["toe_fraction"][0]) < 1e-9
    assert features["secant_over_tangent"][0] == pytest.approx(1.0)
    assert math.isnan(features["stress_at_max_tangent"][0])
    assert "no distinct maximum" in features["stress_at_max_tangent"][1]


def test_deming_removes_the_attenuation_of_least_squares():
    """y = 2 x with noise on both: least squares is biased by var(x) / (var(x) +
    sigma_x^2) (the attenuation of an error in the regressor; Fuller 1987, §1.1);
    Deming with the true noise ratio is not."""
    rng = np.random.default_rng(7)
    x = rng.uniform(0.0, 1.0, 20000)
    sx, sy = 0.1, 0.05
    xo, yo = x + rng.normal(0.0, sx, len(x)), 2.0 * x + rng.normal(0.0, sy, len(x))
    slope, _ = deming_slope(xo, yo, (sy / sx) ** 2)
    assert slope == pytest.approx(2.0, rel=0.01)
    ols, _ = deming_slope(xo, yo, math.inf)
    assert ols == pytest.approx(2.0 * (1 / 12) / (1 / 12 + sx**2), rel=0.01)


def test_a_tangent_hidden_by_noise_is_not_determinable():
    """Ten times the strain noise of a good 1 Hz record: the tangents over the
    profile's windows are known to about ±20 %, so they are not reported; the toe,
    read over the wider ISRM window, still is."""
    features, _ = shape_features(*exact_curve(stress_noise=0.003, strain_noise=3e-4))
    value, reason = features["tangent_profile_40"]
    assert math.isnan(value) and "known to" in reason
    assert features["toe_fraction"][1] is None


# --- the list of comparable features ---------------------------------------------------
def test_every_compression_feature_of_the_list_is_computed():
    strain, stress = exact_curve()
    lateral = -0.25 * strain
    computed = curve_assessment(strain, stress, lateral)
    for feature in for_test("ucs"):
        assert feature.name in computed, feature.name
    assert set(LEFT_OUT) <= set(computed)


def test_functions_of_others_are_named_in_the_list_and_hold():
    for feature in FEATURES:
        assert set(feature.functions_of) <= set(BY_NAME), feature.name
    strain, stress = exact_curve()
    d = {k: v.value for k, v in curve_assessment(strain, stress).items()}
    assert d["initial_over_tangent"] == d["tangent_profile_10"]
    a = d["toe_fraction"] * d["strain_at_peak"]
    expected = 1.0 / (1.0 + a * d["tangent_at_50_pa"] / (0.5 * d["peak_pa"]))
    assert d["secant_over_tangent"] == pytest.approx(expected, rel=1e-12)
    names = [f.name for f in for_test("ucs")]
    kept = independent(names)
    assert "secant_over_tangent" not in kept and "initial_over_tangent" not in kept
    assert "toe_fraction" in kept and "tangent_profile_10" in kept


def test_without_lateral_strain_the_list_leaves_out_what_needs_it():
    names = [f.name for f in for_test("ucs", lateral=False)]
    assert "poisson" not in names and "sigma_cd_pa" not in names
    assert [f.name for f in for_test("bts")] == ["bts_pa"]
