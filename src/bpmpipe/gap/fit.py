"""The fit of one effect's signature (or the sum of two) to a residual.

Model (Kennedy & O'Hagan 2001, with the discrepancy replaced by a named effect): the
residual r = lab - model is the effect's signature at an unknown level plus noise,

    r = s(eta) + e,   e ~ N(0, C + C_s(eta)),

with C the residual's covariance (:class:`bpmpipe.gap.residual.Residual`) and C_s(eta)
the signature's own uncertainty, s and C_s interpolated linearly between the measured
levels (:meth:`bpmpipe.effects.signature.Signature.at`), eta in [0, largest level].

The fit is iterated generalized least squares: with W = (C + C_s(eta_k))^-1 fixed, the
generalized chi-square chi2(eta) = (r - s(eta))^T W (r - s(eta)) is a quadratic on each
segment between measured levels, minimized exactly there; C_s is then evaluated at the
new level and the fit repeated (Carroll & Ruppert 1988, ch. 2).  The deviance
chi2 + log det(C + C_s) is -2 log-likelihood up to a constant; the criterion of an
effect is the drop in deviance from no effect (eta = 0) to the fit, the likelihood-ratio
statistic.  The 90 % interval is the profile-likelihood set
{eta : chi2(eta) - chi2(eta_hat) <= chi2_1(0.90)} at the fitted W, cut at 0 and the
largest measured level (Wilks 1938).  With a covariance estimated from few seeds that
cut-off is too small; :mod:`bpmpipe.gap.attribute` replaces it by a bootstrap-calibrated
one (the ``cutoff`` arguments here).

A pair's signature is the sum of its singles' plus, when it was measured, their
interaction, bilinear in the two levels (the lowest-order term that vanishes when
either effect is absent: the A x B term of a two-factor response surface, Box & Draper
2007):

    s(eta1, eta2) = s1(eta1) + s2(eta2) + eta1 eta2 c,   C_s = C1 + C2 + (eta1 eta2)^2 C_c,

with c the measured interaction (joint change minus the singles' changes, on paired
seeds) at one level pair (a, b) divided by a b, so that the model passes through the
measured joint change there (:func:`bpmpipe.effects.measure.measure_interaction`).  The
interaction's error is taken as independent of the singles' (it shares their seeds, so
this is an approximation).  With one level fixed, s is still piecewise linear in the
other (the interaction adds eta2 c to each node's slope), so the levels are fitted by
coordinate descent, each step an exact 1-D fit; the intervals profile the other level
out on a grid.

Every fit runs on a batch of residuals at once (B, F), as the bootstraps need; the
one-residual functions wrap the batch ones.  The interpolation is that of
:meth:`~bpmpipe.effects.signature.Signature.at`, vectorized over the batch (a test
checks the two agree).
"""

from dataclasses import dataclass, replace

import numpy as np

from bpmpipe.gap.thresholds import (
    FIT_ITERATIONS,
    FIT_TOLERANCE,
    PAIR_PROFILE_POINTS,
    PAIR_SWEEPS,
    PROFILE_CUTOFF,
)


@dataclass(frozen=True)
class Fit:
    """A fitted effect (or pair): levels, intervals, chi-square and deviance.

    Attributes
    ----------
    eta : tuple of float
        The fitted level of each effect.
    interval : tuple of (float, float)
        Its profile-likelihood interval.
    chi2 : float
        Generalized chi-square of the remaining residual, (r - s)^T W (r - s).
    deviance : float
        chi2 + log det(C + C_s(eta)).
    mean : ndarray (F,)
        The fitted signature s(eta).
    noise : ndarray (F, F)
        C_s(eta), the signatures' own covariance at the fit.
    weight : ndarray (F, F)
        W = (C + C_s(eta))^-1, fixed for the profile.
    """

    eta: tuple
    interval: tuple
    chi2: float
    deviance: float
    mean: np.ndarray
    noise: np.ndarray
    weight: np.ndarray


@dataclass(frozen=True)
class Fits:
    """Fits of a batch of B residuals: ``eta`` (B, L) for L levels, ``chi2``,
    ``deviance`` (B,), ``mean`` (B, F), ``noise`` and ``weight`` (B, F, F)."""

    eta: np.ndarray
    chi2: np.ndarray
    deviance: np.ndarray
    mean: np.ndarray
    noise: np.ndarray
    weight: np.ndarray

    def one(self, interval):
        """The first fit of the batch as a :class:`Fit` with ``interval``."""
        return Fit(tuple(float(e) for e in self.eta[0]), interval, float(self.chi2[0]),
                   float(self.deviance[0]), self.mean[0], self.noise[0], self.weight[0])


class _Nodes:
    """A signature's levels with the exact node (0, 0) first, its changes and their
    covariances, interpolated over a batch of levels."""

    def __init__(self, signature):
        f = len(signature.features)
        self.levels = np.concatenate([[0.0], signature.levels])
        self.change = np.concatenate([np.zeros((1, f)), signature.change])
        self.cov = np.concatenate([np.zeros((1, f, f)), signature.change_cov])
        self.max_level = signature.max_level

    def at(self, eta):
        """Mean change (B, F) and covariance (B, F, F) at levels ``eta`` (B,)."""
        upper = np.clip(np.searchsorted(self.levels, eta, side="left"), 1,
                        len(self.levels) - 1)
        lower = upper - 1
        t = (eta - self.levels[lower]) / (self.levels[upper] - self.levels[lower])
        mean = (1.0 - t)[:, None] * self.change[lower] + t[:, None] * self.change[upper]
        cov = ((1.0 - t) ** 2)[:, None, None] * self.cov[lower] \
            + (t**2)[:, None, None] * self.cov[upper]
        return mean, cov

    def segments(self, target, weight, slope=None):
        """(a, b, c) (B, K) of chi2 = a t^2 - 2 b t + c on each segment, t in [0, 1];
        with ``slope`` (B, F) the change at each node is ``change + level * slope`` (a
        pair's interaction with the other level fixed)."""
        if slope is None:
            d = target[:, None, :] - self.change[None, :-1, :]
            v = np.diff(self.change, axis=0)
            wv = np.einsum("bfg,kg->bkf", weight, v)
            wd = np.einsum("bfg,bkg->bkf", weight, d)
            return (np.einsum("bkf,kf->bk", wv, v), np.einsum("bkf,bkf->bk", wv, d),
                    np.einsum("bkf,bkf->bk", wd, d))
        d = (target[:, None, :] - self.change[None, :-1, :]
             - self.levels[None, :-1, None] * slope[:, None, :])
        v = (np.diff(self.change, axis=0)[None]
             + np.diff(self.levels)[None, :, None] * slope[:, None, :])
        wv = np.einsum("bfg,bkg->bkf", weight, v)
        wd = np.einsum("bfg,bkg->bkf", weight, d)
        return (np.einsum("bkf,bkf->bk", wv, v), np.einsum("bkf,bkf->bk", wv, d),
                np.einsum("bkf,bkf->bk", wd, d))

    def solve(self, target, weight, slope=None):
        """The levels (B,) minimizing chi2 with ``weight`` fixed, and the minima
        (``slope``: see :meth:`segments`)."""
        a, b, c = self.segments(target, weight, slope)
        t = np.clip(np.divide(b, a, out=np.zeros_like(b), where=a > 0), 0.0, 1.0)
        value = a * t**2 - 2.0 * b * t + c
        k = np.argmin(value, axis=1)
        rows = np.arange(len(k))
        eta = self.levels[k] + t[rows, k] * (self.levels[k + 1] - self.levels[k])
        return eta, value[rows, k]


class _Interaction:
    """A pair's measured interaction eta1 eta2 c with covariance (eta1 eta2)^2 C_c (module
    docstring), or none (``signature`` None): the pair's signatures add."""

    def __init__(self, signature):
        self.measured = signature is not None
        if self.measured:
            self.slope = signature.change[0] / signature.levels[0]
            self.cov = signature.change_cov[0] / signature.levels[0] ** 2

    def slope_at(self, other):
        """The slope (B, F) the interaction adds to one level's nodes with the other
        level at ``other`` (B,); None without an interaction."""
        return other[:, None] * self.slope if self.measured else None

    def at(self, eta):
        """Mean (B, F) and covariance (B, F, F) at the level pairs ``eta`` (B, 2); zeros
        without an interaction."""
        if not self.measured:
            return 0.0, 0.0
        product = eta[:, 0] * eta[:, 1]
        return product[:, None] * self.slope, (product**2)[:, None, None] * self.cov


def _deviance(residual, total):
    """chi2 = r^T total^-1 r, log det total and total^-1, over a batch."""
    weight = np.linalg.inv(total)
    _, logdet = np.linalg.slogdet(total)
    return np.einsum("bf,bfg,bg->b", residual, weight, residual), logdet, weight


def null_deviances(residuals, covariances):
    """(chi2, deviance) of no effect over a batch: r^T C^-1 r and that + log det C."""
    chi2, logdet, _ = _deviance(residuals, covariances)
    return chi2, chi2 + logdet


def fit_many(residuals, covariances, signature):
    """Fit one signature's level to each of a batch of residuals (module docstring).

    Parameters
    ----------
    residuals : array (B, F)
    covariances : array (B, F, F)
        Their covariances C (positive definite).
    signature : Signature
        Over the same features, in the same order.

    Returns
    -------
    Fits
    """
    nodes = _Nodes(signature)
    tolerance = FIT_TOLERANCE * signature.max_level
    weight = np.linalg.inv(covariances)
    eta = None
    for _ in range(FIT_ITERATIONS):
        new, _ = nodes.solve(residuals, weight)
        mean, noise = nodes.at(new)
        done = eta is not None and np.max(np.abs(new - eta)) <= tolerance
        eta = new
        if done:
            break
        weight = np.linalg.inv(covariances + noise)
    chi2, logdet, weight = _deviance(residuals - mean, covariances + noise)
    return Fits(eta[:, None], chi2, chi2 + logdet, mean, noise, weight)


def fit_single(residual, covariance, signature, interval=True, cutoff=PROFILE_CUTOFF):
    """Fit one signature's level to one residual (F,) with covariance (F, F), with its
    profile interval at ``cutoff`` (the chi-square(1) quantile, or a calibrated one)."""
    fit = fit_many(residual[None], covariance[None], signature).one(((np.nan, np.nan),))
    if interval:
        fit = replace(fit, interval=(interval_single(residual, fit, signature, cutoff),))
    return fit


def interval_single(residual, fit, signature, cutoff=PROFILE_CUTOFF):
    """The hull of {eta : chi2_W(eta) - chi2 at the fit <= cutoff}, W fixed at the fit."""
    nodes = _Nodes(signature)
    a, b, c = (x[0] for x in nodes.segments(residual[None], fit.weight[None]))
    bound = fit.chi2 + cutoff
    pieces = []
    for ak, bk, ck, lo, hi in zip(a, b, c, nodes.levels[:-1], nodes.levels[1:],
                                  strict=True):
        if ak > 0:
            disc = bk**2 - ak * (ck - bound)
            if disc < 0:
                continue
            t0, t1 = (bk - np.sqrt(disc)) / ak, (bk + np.sqrt(disc)) / ak
        elif ck <= bound:
            t0, t1 = 0.0, 1.0
        else:
            continue
        t0, t1 = max(t0, 0.0), min(t1, 1.0)
        if t0 <= t1:
            pieces.append((lo + t0 * (hi - lo), lo + t1 * (hi - lo)))
    if not pieces:
        return (fit.eta[0], fit.eta[0])
    return (float(min(p[0] for p in pieces)), float(max(p[1] for p in pieces)))


def excess_many(residuals, fits, signature, eta):
    """The profile statistic chi2_W(eta) - chi2 at each fit of a batch (W its own)."""
    d = residuals - _Nodes(signature).at(np.array([eta]))[0]
    return np.einsum("bf,bfg,bg->b", d, fits.weight, d) - fits.chi2


def fit_pairs(residuals, covariances, first, second, interaction=None):
    """Fit a pair's signature (module docstring: the sum of the singles' plus the
    measured ``interaction``, a ``+`` signature, when given) to a batch of residuals."""
    nodes = (_Nodes(first), _Nodes(second))
    joint = _Interaction(interaction)
    scale = np.array([first.max_level, second.max_level])
    weight = np.linalg.inv(covariances)
    eta = np.zeros((len(residuals), 2))
    for _ in range(FIT_ITERATIONS):
        new = eta.copy()
        for _ in range(PAIR_SWEEPS):
            before = new.copy()
            new[:, 0] = nodes[0].solve(residuals - nodes[1].at(new[:, 1])[0], weight,
                                       joint.slope_at(new[:, 1]))[0]
            new[:, 1] = nodes[1].solve(residuals - nodes[0].at(new[:, 0])[0], weight,
                                       joint.slope_at(new[:, 0]))[0]
            if np.max(np.abs(new - before) / scale) <= FIT_TOLERANCE:
                break
        (ma, ca), (mb, cb) = nodes[0].at(new[:, 0]), nodes[1].at(new[:, 1])
        mj, cj = joint.at(new)
        done = np.max(np.abs(new - eta) / scale) <= FIT_TOLERANCE
        eta = new
        if done:
            break
        weight = np.linalg.inv(covariances + ca + cb + cj)
    mean, noise = ma + mb + mj, ca + cb + cj
    chi2, logdet, weight = _deviance(residuals - mean, covariances + noise)
    return Fits(eta, chi2, chi2 + logdet, mean, noise, weight)


def _profile(residuals, weights, fixed, free, eta, joint):
    """min over the free level of chi2_W, the fixed one at ``eta`` (one per row), with
    the pair's interaction ``joint``."""
    return free.solve(residuals - fixed.at(eta)[0], weights, joint.slope_at(eta))[1]


def fit_pair(residual, covariance, first, second, interval=True,
             cutoffs=(PROFILE_CUTOFF, PROFILE_CUTOFF), interaction=None):
    """Fit a pair to one residual, with each level's profile interval (the other level
    profiled out) on a grid of :data:`PAIR_PROFILE_POINTS` levels, widened by one grid
    step each side."""
    fit = fit_pairs(residual[None], covariance[None], first, second, interaction).one(
        ((np.nan, np.nan), (np.nan, np.nan)))
    if interval:
        fit = replace(fit, interval=interval_pair(residual, fit, first, second, cutoffs,
                                                  interaction))
    return fit


def interval_pair(residual, fit, first, second, cutoffs=(PROFILE_CUTOFF, PROFILE_CUTOFF),
                  interaction=None):
    """Each level's profile interval of a pair fit (see :func:`fit_pair`)."""
    joint = _Interaction(interaction)
    out = []
    for fixed, free, cutoff in ((first, second, cutoffs[0]), (second, first, cutoffs[1])):
        grid = np.linspace(0.0, fixed.max_level, PAIR_PROFILE_POINTS)
        values = _profile(np.repeat(residual[None], len(grid), axis=0),
                          np.repeat(fit.weight[None], len(grid), axis=0),
                          _Nodes(fixed), _Nodes(free), grid, joint)
        inside = grid[values <= fit.chi2 + cutoff]
        step = grid[1] - grid[0]
        if len(inside) == 0:
            out.append((float("nan"), float("nan")))
        else:
            out.append((float(max(inside.min() - step, 0.0)),
                        float(min(inside.max() + step, fixed.max_level))))
    return tuple(out)


def excess_pairs(residuals, fits, first, second, eta, interaction=None):
    """Each level's profile statistic at the pair ``eta`` over a batch of fits (B, 2)."""
    a, b = _Nodes(first), _Nodes(second)
    joint = _Interaction(interaction)
    n = len(residuals)
    return np.column_stack([
        _profile(residuals, fits.weight, a, b, np.full(n, eta[0]), joint) - fits.chi2,
        _profile(residuals, fits.weight, b, a, np.full(n, eta[1]), joint) - fits.chi2])
