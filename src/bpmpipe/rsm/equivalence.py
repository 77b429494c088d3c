"""Equivalence of a validated mean to its target: TOST, its power, and the seeds it needs.

Validation asks whether the model's mean response at the pick, over fresh packings,
lies within ``margin`` of the lab target: H0 |mu - T| >= margin against H1 |mu - T| <
margin, tested by two one-sided t-tests (TOST; Schuirmann 1987, J. Pharmacokin.
Biopharm. 15:657), each at level alpha:

    t_low  = (mean - T + margin) / (s / sqrt(n)) > t(1 - alpha, df),
    t_high = (mean - T - margin) / (s / sqrt(n)) < -t(1 - alpha, df),

equivalently the (1 - 2 alpha) t-interval of the mean lies inside (T - margin,
T + margin).  s is the pooled seed standard deviation: the campaign's fresh-seed
variance s_0**2 (seed-to-seed plus within-seed, on df_0 degrees of freedom, from
:mod:`bpmpipe.rsm.packing`) pooled with the n validation values,

    s**2 = (df_0 s_0**2 + (n - 1) s_v**2) / (df_0 + n - 1),   df = df_0 + n - 1.

Power (the probability of declaring equivalence when mu - T = delta), exactly: the mean
is independent of the pooled s, s**2 = sigma**2 W / df with W ~ chi-square(df), and the
test rejects H0 iff mean - T lies in (-margin + t_c s / sqrt(n), margin - t_c s /
sqrt(n)), so

    power = E_W[ max(0, Phi((margin - c(W) - delta) / se) - Phi((-margin + c(W) - delta) / se)) ],

c(W) = t_c sigma sqrt(W / df) / sqrt(n), se = sigma / sqrt(n), t_c = t(1 - alpha, df), a
one-dimensional integral (Owen 1965, Biometrika 52:437, gives it as a difference of
his Q functions); the non-central t shortcut drops the joint failure of both one-sided
tests, 0.08 too low at 2 seeds here.  ``tests/rsm/test_equivalence.py`` checks the power
and the test's size against simulation.
"""

import math

import numpy as np
from scipy import integrate, stats

from bpmpipe.errors import InputError

#: default level of each one-sided test (the TOST then has size alpha)
DEFAULT_ALPHA = 0.05

#: default power a validation is sized for
DEFAULT_POWER = 0.8

#: most validation seeds :func:`replicates_for_power` considers
MAX_REPLICATES = 100


def pooled_variance(values, prior_variance=None, prior_df=0.0):
    """Pooled seed variance of validation values with a prior estimate, and its df."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    own_ss = float(np.sum((values - values.mean()) ** 2)) if n > 1 else 0.0
    prior_df = float(prior_df) if prior_variance is not None else 0.0
    prior_ss = prior_df * float(prior_variance) if prior_variance is not None else 0.0
    df = prior_df + max(n - 1, 0)
    if df <= 0:
        raise InputError("values", f"{n} values and no prior variance",
                         "two or more values, or a prior variance with df > 0")
    return (own_ss + prior_ss) / df, df


def tost(values, target, margin, *, prior_variance=None, prior_df=0.0, alpha=DEFAULT_ALPHA):
    """Two one-sided tests of |mean - target| < margin (see the module docstring).

    Parameters
    ----------
    values : array_like
        The validation values (>= 1; >= 2 without a prior variance).
    target, margin : float
        Lab target and the equivalence margin (> 0), same unit as the values.
    prior_variance, prior_df : float, optional
        The campaign's fresh-seed variance and its degrees of freedom.
    alpha : float
        Level of each one-sided test, in (0, 0.5).

    Returns
    -------
    dict
        ``n``, ``mean``, ``sd`` (pooled), ``df``, ``t_lower``, ``t_upper``, ``p`` (the
        larger one-sided p-value), ``interval`` (the 1 - 2 alpha t-interval of the mean),
        ``margin``, ``alpha``, ``equivalent`` (p < alpha).
    """
    _check(margin=margin, alpha=alpha)
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or len(values) < 1 or not np.all(np.isfinite(values)):
        raise InputError("values", values.tolist(), "one or more finite values")
    variance, df = pooled_variance(values, prior_variance, prior_df)
    n = len(values)
    mean = float(values.mean())
    se = math.sqrt(variance / n)
    t_lower = (mean - target + margin) / se
    t_upper = (mean - target - margin) / se
    p = max(float(stats.t.sf(t_lower, df)), float(stats.t.cdf(t_upper, df)))
    half = float(stats.t.ppf(1.0 - alpha, df)) * se
    return {"n": n, "mean": mean, "sd": math.sqrt(variance), "df": df,
            "t_lower": t_lower, "t_upper": t_upper, "p": p,
            "interval": [mean - half, mean + half], "margin": float(margin),
            "alpha": float(alpha), "equivalent": bool(p < alpha)}


def tost_power(n, margin, sd, *, prior_df=0.0, difference=0.0, alpha=DEFAULT_ALPHA):
    """Power of :func:`tost` with n values, seed sd ``sd`` and true mean - target.

    The pooled df is prior_df + n - 1 (see the module docstring).
    """
    _check(margin=margin, alpha=alpha)
    df = float(prior_df) + n - 1
    if df <= 0:
        return 0.0
    se = sd / math.sqrt(n)
    critical = stats.t.ppf(1.0 - alpha, df)

    def accepted(w):
        shrink = critical * se * math.sqrt(w / df)
        inside = (stats.norm.cdf((margin - shrink - difference) / se)
                  - stats.norm.cdf((-margin + shrink - difference) / se))
        return max(0.0, inside) * stats.chi2.pdf(w, df)

    # the window closes where shrink = margin: no acceptance beyond that W
    w_closed = df * (margin / (critical * se)) ** 2
    power, _error = integrate.quad(accepted, 0.0, w_closed, limit=200)
    return float(min(1.0, max(0.0, power)))


def replicates_for_power(margin, sd, *, prior_df=0.0, power=DEFAULT_POWER,
                         alpha=DEFAULT_ALPHA, difference=0.0):
    """Fewest validation seeds whose TOST has at least ``power`` (None above the limit).

    Parameters
    ----------
    margin, sd : float
        Equivalence margin and fresh-seed sd (same unit, > 0).
    prior_df : float
        Degrees of freedom of the campaign's estimate of sd, pooled in.
    power : float
        Wanted power, in (0, 1).
    alpha : float
    difference : float
        True mean - target the power is computed at (0: the pick is on target).
    """
    if not (0.0 < power < 1.0):
        raise InputError("power", power, "a number in (0, 1)")
    if not (sd > 0 and math.isfinite(sd)):
        raise InputError("sd", sd, "a finite number > 0")
    for n in range(1, MAX_REPLICATES + 1):
        if tost_power(n, margin, sd, prior_df=prior_df, difference=difference,
                      alpha=alpha) >= power:
            return n
    return None


def _check(*, margin, alpha):
    if not (isinstance(margin, float | int) and math.isfinite(margin) and margin > 0):
        raise InputError("margin", margin, "a finite number > 0")
    if not (isinstance(alpha, float | int) and 0.0 < alpha < 0.5):
        raise InputError("alpha", alpha, "a number in (0, 0.5)")
