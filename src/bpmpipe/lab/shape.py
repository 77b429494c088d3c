"""The shape of a compression curve before its peak: its tangent modulus as a function
of stress, and the features read off that profile.

The tangent modulus at stress level s (a fraction of the peak) is the inverse slope of
the straight line of strain against stress fitted to the pre-peak samples whose stress
lies within ``window / 2`` of s times the peak: a window in stress units, so that it
means the same on a curve of 300 samples and of 30 000.  The line is a Deming
(errors-in-both-variables) regression with the ratio of the strain and stress noise
variances estimated from the curve (Deming 1943, *Statistical adjustment of data*;
Fuller 1987, *Measurement error models*, §1.3): an ordinary fit of stress on strain
would be biased low by the strain noise of a 1 Hz record, one of strain on stress by
the stress noise.  For a noise-free curve it is the ordinary least-squares line.

Known bias of the window: for a curve whose compliance has curvature, a window of
half-width h shifts the compliance by eps'''(s) h^2 / 10 (the least-squares slope of a
cubic over a symmetric window); at the default window (0.1 of the peak) that is 0.5 %
on the strongly curved synthetic record of :mod:`bpmpipe.lab.synthetic`.
"""

from dataclasses import dataclass

import numpy as np

from bpmpipe.lab.noise import noise_level

#: full width of the tangent window, as a fraction of the peak stress: wide enough that
#: a 1 Hz record with 0.3 % stress and 3e-5 strain noise gives tangents within a few %,
#: narrow enough that the curvature bias stays below 1 % (docs/lab-data.md)
TANGENT_WINDOW = 0.1
#: the tangent profile's fixed levels (stress / peak): shared by lab and model curves
PROFILE_LEVELS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
#: the reference tangent of the ratios and of the toe: the ISRM tangent window, 40-60 %
#: of the peak (Bieniawski & Bernede 1979), centred on 50 %; fixed by that standard, so
#: the toe and secant ratios do not depend on the tangent window
REFERENCE_LEVEL = 0.5
REFERENCE_WINDOW = 0.2
#: the level at which pre-peak rounding is read
ROUNDING_LEVEL = 0.95
#: the largest tangent is sought on levels this far apart ...
FINE_STEP = 0.01
#: ... from this level up to ROUNDING_LEVEL (below it the window would reach zero stress)
FINE_START = 0.05
#: the maximum is the vertex of a parabola through the fine levels this close (stress /
#: peak) to the level of the largest value: wide enough to average the noise of a 1 Hz
#: record, narrow enough for a parabola to follow the profile (docs/lab-data.md)
MAX_TANGENT_BAND = 0.15
#: a profile that varies less than this over PROFILE_LEVELS has no distinct maximum
FLAT_PROFILE = 0.05
#: a window with fewer samples gives no tangent
MIN_WINDOW_SAMPLES = 5
#: a tangent whose relative standard error exceeds this is not determinable (the window
#: holds too few samples for the record's noise, e.g. across a logging gap); the
#: synthetic 1 Hz record of 2000 pre-peak rows gives 1-3 % at the default window
MAX_TANGENT_SE = 0.05


def deming_slope(x, y, ratio):
    """Slope of the Deming regression of ``y`` on ``x`` with noise variance ratio
    ``ratio`` = var(noise of y) / var(noise of x) (Deming 1943; Fuller 1987 eq. 1.3.7):

        b = (s_yy - r s_xx + sqrt((s_yy - r s_xx)^2 + 4 r s_xy^2)) / (2 s_xy).

    ``ratio = inf`` (x without noise) gives the ordinary least-squares slope
    s_xy / s_xx.  Returns the slope and its intercept.
    """
    mx, my = float(np.mean(x)), float(np.mean(y))
    dx, dy = x - mx, y - my
    sxx, syy, sxy = float(dx @ dx), float(dy @ dy), float(dx @ dy)
    if sxy == 0.0 or sxx == 0.0:
        return np.nan, np.nan
    if np.isinf(ratio):
        slope = sxy / sxx
    else:
        d = syy - ratio * sxx
        root = np.sqrt(d * d + 4.0 * ratio * sxy * sxy)
        # the same number either way; the second form avoids cancellation when d < 0
        slope = (d + root) / (2.0 * sxy) if d >= 0.0 else 2.0 * ratio * sxy / (root - d)
    return slope, my - slope * mx


@dataclass(frozen=True)
class Profile:
    """Tangent moduli (Pa) at stress levels (fractions of ``peak``) of a pre-peak curve,
    with the strain intercept of each level's fitted line."""

    levels: np.ndarray
    tangent: np.ndarray
    intercept: np.ndarray
    rel_se: np.ndarray
    peak: float
    window: float

    def at(self, level):
        """Tangent and strain intercept at one of the levels (NaN if not there)."""
        k = np.flatnonzero(np.isclose(self.levels, level))
        return (float(self.tangent[k[0]]), float(self.intercept[k[0]])) if len(k) else \
            (np.nan, np.nan)


def noise_ratio(strain, stress):
    """var(strain noise) / var(stress noise) of a curve (``inf`` if the stress has no
    noise: a simulated curve), from :func:`bpmpipe.lab.noise.noise_level`."""
    s_noise = noise_level(stress)
    if s_noise == 0.0:
        return np.inf
    return (noise_level(strain) / s_noise) ** 2


def tangent_profile(strain, stress, levels, window=TANGENT_WINDOW):
    """The tangent modulus at each of ``levels`` (module docstring).

    Parameters
    ----------
    strain, stress : array_like
        The pre-peak curve (up to and including the peak), compression positive.
    levels : sequence of float
        Stress levels as fractions of the peak.
    window : float
        Full width of the stress window, a fraction of the peak.
    """
    eps = np.asarray(strain, float)
    sig = np.asarray(stress, float)
    peak = float(sig.max())
    ratio = noise_ratio(eps, sig)
    levels = np.asarray(levels, float)
    tangent = np.full(len(levels), np.nan)
    intercept = np.full(len(levels), np.nan)
    rel_se = np.full(len(levels), np.inf)
    for j, level in enumerate(levels):
        # narrowed, symmetric, where it would reach below zero or above the peak
        half = min(0.5 * window, level, 1.0 - level)
        inside = np.abs(sig - level * peak) <= half * peak
        if np.count_nonzero(inside) < MIN_WINDOW_SAMPLES:
            continue
        # strain on stress: the compliance, whose inverse is the tangent
        slope, a = deming_slope(sig[inside], eps[inside], ratio)
        if slope > 0.0:
            tangent[j], intercept[j] = 1.0 / slope, a
            x = sig[inside]
            residual = eps[inside] - a - slope * x
            sxx = float(((x - x.mean()) ** 2).sum())
            # standard error of a least-squares slope, relative to the slope
            rel_se[j] = np.sqrt(residual @ residual / (len(x) - 2) / sxx) / slope
    return Profile(levels, tangent, intercept, rel_se, peak, window)


def largest_tangent(profile):
    """The stress level (fraction of the peak) and value of the largest tangent: the
    vertex of the least-squares parabola of tangent on level through the levels within
    :data:`MAX_TANGENT_BAND` of the level of the largest value (a smooth estimate,
    not the largest noisy value).  Returns (level, tangent, reason); reason is None
    when determined; a vertex outside the band gives the band's largest value."""
    t = profile.tangent
    ok = np.isfinite(t)
    if ok.sum() < 3:
        return np.nan, np.nan, "fewer than three tangent levels"
    k = int(np.nanargmax(t))
    near = ok & (np.abs(profile.levels - profile.levels[k]) <= MAX_TANGENT_BAND + 1e-9)
    x, y = profile.levels[near], t[near]
    if len(x) >= 3:
        c2, c1, c0 = np.polyfit(x, y, 2)
        if c2 < 0.0 and x[0] <= -c1 / (2.0 * c2) <= x[-1]:
            vertex = -c1 / (2.0 * c2)
            return float(vertex), float(c0 + c1 * vertex + c2 * vertex**2), None
    return float(profile.levels[k]), float(t[k]), None


def fine_levels():
    """The levels on which the largest tangent is sought."""
    count = int(round((ROUNDING_LEVEL - FINE_START) / FINE_STEP)) + 1
    return np.round(FINE_START + FINE_STEP * np.arange(count), 10)


def shape_features(strain, stress, window=TANGENT_WINDOW):
    """The curve-shape features of a pre-peak curve (definitions in
    :mod:`bpmpipe.lab.comparable`), each as (value, reason) with reason None when the
    curve supports it.

    Parameters
    ----------
    strain, stress : array_like
        Pre-peak axial strain (counted from the seating point) and stress, to the peak.
    window : float
        Tangent window, fraction of the peak (:data:`TANGENT_WINDOW`).
    """
    eps = np.asarray(strain, float)
    sig = np.asarray(stress, float)
    fine = tangent_profile(eps, sig, fine_levels(), window)
    e50, a50 = tangent_profile(eps, sig, [REFERENCE_LEVEL], REFERENCE_WINDOW).at(
        REFERENCE_LEVEL)
    peak_strain = float(eps[-1])
    out = {}
    why = None if np.isfinite(e50) else (
        f"fewer than {MIN_WINDOW_SAMPLES} samples within the window at 50 % of the peak")
    nan = (np.nan, why)
    out["tangent_at_50_pa"] = (e50, why) if why is None else nan
    if why is None and peak_strain > 0.0:
        out["toe_fraction"] = (a50 / peak_strain, None)
        out["secant_over_tangent"] = (1.0 / (1.0 + a50 * e50 / (REFERENCE_LEVEL * fine.peak)),
                                      None)
    else:
        out["toe_fraction"] = out["secant_over_tangent"] = nan
    for level in PROFILE_LEVELS:
        name = f"tangent_profile_{round(100 * level):02d}"
        t, reason = _tangent_at(fine, level)
        out[name] = (t / e50, None) if reason is None and why is None else (
            np.nan, why or reason)
    out["initial_over_tangent"] = out["tangent_profile_10"]
    level, top, reason = largest_tangent(fine)
    shown = fine.tangent[np.isin(np.round(fine.levels, 10), PROFILE_LEVELS)]
    if reason is None and np.all(np.isfinite(shown)) and \
            np.ptp(shown) < FLAT_PROFILE * np.max(shown):
        reason = (f"the tangent varies by less than {FLAT_PROFILE:.0%} from 10 % to 90 % "
                  "of the peak: no distinct maximum")
    out["stress_at_max_tangent"] = (level, None) if reason is None else (np.nan, reason)
    t95, why95 = _tangent_at(fine, ROUNDING_LEVEL)
    if why95 is None and np.isfinite(top):
        out["rounding"] = (t95 / top, None)
    else:
        out["rounding"] = (np.nan, why95 or "no largest tangent")
    return out, fine


def _tangent_at(profile, level):
    """The tangent at a level of the profile and the reason it is not determinable
    (None when it is)."""
    k = np.flatnonzero(np.isclose(profile.levels, level))
    t = profile.tangent[k[0]] if len(k) else np.nan
    if not np.isfinite(t):
        return np.nan, f"no tangent at {level:.0%} of the peak (too few samples)"
    se = profile.rel_se[k[0]]
    if se > MAX_TANGENT_SE:
        return np.nan, (f"the tangent at {level:.0%} of the peak is known to ±{se:.0%} only "
                        f"(more than {MAX_TANGENT_SE:.0%}: too few samples for the noise)")
    return float(t), None
