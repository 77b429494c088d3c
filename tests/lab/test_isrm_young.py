"""The ISRM modulus of a noisy record: free of the strain noise's attenuation.

Known answers: on a straight line E eps with white strain noise (and, as in a machine
record corrected for its compliance with the noisy load, stress noise entering the
strain too) the least-squares slope of stress on strain falls short by the classical
attenuation var(noise) / (var(noise) + var(strain)) (Fuller 1987, section 1.1), and the
instrumental slope of :func:`bpmpipe.lab.features.isrm_young` has no such bias; a curve
without noise keeps the virtual test's own least-squares value bit for bit.
"""

import numpy as np
import pytest

from bpmpipe.lab.features import YOUNG_ATTENUATION, curve_assessment, isrm_young
from bpmpipe.lab.measure import ucs_responses

E = 50e9
#: a straight pre-peak branch to a peak of 200 MPa over 600 samples
STRAIN = np.linspace(0.0, 4e-3, 601)
STRESS = E * STRAIN
STRAIN_NOISE = 3e-5
STRESS_NOISE = 0.6e6
#: compliance per unit stress, as strain (c_m A / h of a CI machine record)
COUPLING = 2.3e-9 * np.pi * 0.05**2 / 4 / 0.1


def _window_spread():
    """var(strain) over the 40-60 % window of the noise-free line."""
    stress = STRESS
    window = (stress >= 0.4 * stress.max()) & (stress <= 0.6 * stress.max())
    return float(np.var(STRAIN[window]))


def _noisy(rng):
    load_noise = rng.normal(0.0, STRESS_NOISE, STRAIN.size)
    stress = STRESS + load_noise
    strain = STRAIN + rng.normal(0.0, STRAIN_NOISE, STRAIN.size) - COUPLING * load_noise
    return strain, stress


def test_the_instrumental_slope_is_free_of_the_attenuation_of_least_squares():
    """200 records: least squares is short by the errors-in-variables bias, (1 +
    cov(noises) / (E var(strain))) / (1 + var(strain noise) / var(strain)) - 1, about
    -3.6 % here (within 1 %: choosing the window by the noisy stress adds to it); the
    instrumental slope is within 0.5 % of E on average (its sd is about 2 %, so the
    mean's se is 0.15 %)."""
    rng = np.random.default_rng(4)
    ols, iv = [], []
    for _ in range(200):
        strain, stress = _noisy(rng)
        least = ucs_responses(strain, np.zeros_like(strain), stress)["young_pa"]
        young, instrumental = isrm_young(strain, stress, least)
        assert instrumental
        ols.append(least / E - 1.0)
        iv.append(young / E - 1.0)
    spread = _window_spread()
    noise = STRAIN_NOISE**2 + (COUPLING * STRESS_NOISE) ** 2
    shared = -COUPLING * STRESS_NOISE**2
    bias = (1.0 + shared / (E * spread)) / (1.0 + noise / spread) - 1.0
    assert np.mean(ols) == pytest.approx(bias, abs=0.01)
    assert abs(np.mean(iv)) < 0.005


def test_a_curve_without_noise_keeps_the_virtual_tests_value_bit_for_bit():
    """A smooth curved branch (no noise): the attenuation test keeps least squares, so
    the features of a simulated curve equal the virtual test's modulus exactly."""
    strain = np.linspace(0.0, 4e-3, 401)
    stress = E * strain * (1.0 - 60.0 * strain)
    least = ucs_responses(strain, -0.25 * strain, stress)["young_pa"]
    assert isrm_young(strain, stress, least) == (least, False)
    features = curve_assessment(strain, stress, -0.25 * strain)
    assert features["young_pa"].value == least
    assert "instrument" not in features["young_pa"].method


def test_the_threshold_is_the_attenuation_that_matters():
    """Strain noise of 5e-6 on this window attenuates by about 0.1 %: at or below
    YOUNG_ATTENUATION least squares is kept; ten times more noise switches."""
    rng = np.random.default_rng(5)
    quiet = np.sqrt(0.5 * YOUNG_ATTENUATION * _window_spread())
    for sd, switched in ((quiet, False), (10 * quiet, True)):
        strain = STRAIN + rng.normal(0.0, sd, STRAIN.size)
        least = ucs_responses(strain, np.zeros_like(strain), STRESS)["young_pa"]
        assert isrm_young(strain, STRESS, least)[1] is switched
