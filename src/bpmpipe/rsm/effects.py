"""Sensitivity of a response surface: standardized effects and effect-plot data.

Standardized effect of a term: its coefficient t statistic t_j = b_j / se(b_j)
(Montgomery, Peck & Vining, *Introduction to Linear Regression Analysis*, 5th ed.,
2012, section 3.3.2).  A Pareto chart ranks the terms by |t_j| and draws the
two-sided critical value t(1 - a/2, n - p) of that test as its reference line.

Main-effect and interaction curves are model predictions along one factor with all
other factors at the design centre (x = 0), as in the "one factor" and "interaction"
plots of RSM software; they are predictions, not marginal means of the runs.
"""

import math

import numpy as np
import pandas as pd
from scipy import stats

from bpmpipe.errors import InputError
from bpmpipe.rsm.terms import INTERCEPT

#: default significance level of the Pareto reference line
DEFAULT_SIGNIFICANCE = 0.05

#: default number of points along a factor in effect curves and contour grids
DEFAULT_POINTS = 41

#: default levels (coded) of the second factor in an interaction plot
INTERACTION_LEVELS = (-1.0, 1.0)


def standardized_effects(fit):
    """|t| per term for a Pareto chart, largest first.

    Parameters
    ----------
    fit : SurfaceFit

    Returns
    -------
    pandas.DataFrame
        Index ``term`` (intercept excluded); columns ``t`` and ``abs_t``.
    """
    table = fit.coefficients.drop(index=INTERCEPT)[["t"]].copy()
    table["abs_t"] = table["t"].abs()
    return table.sort_values("abs_t", ascending=False, kind="stable")


def critical_t(fit, significance=DEFAULT_SIGNIFICANCE):
    """Two-sided critical value t(1 - significance/2, df) of the Pareto chart.

    df is that of the coefficients' t-tests: the residual df of an OLS fit, the
    within-seed df of a fit with the packing as a random effect (whose model's
    ``residual_df`` is the fresh-seed df of its prediction intervals instead).
    """
    df = fit.statistics.get("within_seed_df")
    if df is None or not math.isfinite(df):
        df = fit.model.residual_df
    return float(stats.t.ppf(1.0 - 0.5 * significance, df))


def factor_importance(fit):
    """Importance of each factor: the largest |t| among the terms containing it.

    Returns
    -------
    pandas.Series
        Indexed by factor name, in factor order; 0 for a factor with no term left.
    """
    model = fit.model
    abs_t = np.abs(fit.coefficients["t"].to_numpy())
    importance = [
        max((abs_t[j] for j, term in enumerate(model.terms) if i in term), default=0.0)
        for i in range(len(model.factors))
    ]
    return pd.Series(importance, index=pd.Index(model.factors, name="factor"), name="abs_t")


def strongest_factors(fit, count=2):
    """Names of the ``count`` most important factors (:func:`factor_importance`)."""
    n_factors = len(fit.model.factors)
    if not (isinstance(count, int) and 1 <= count <= n_factors):
        raise InputError("count", count, f"a whole number in [1, {n_factors}]")
    ranked = factor_importance(fit).sort_values(ascending=False, kind="stable")
    return list(ranked.index[:count])


def main_effect_data(model, *, span=1.0, n_points=DEFAULT_POINTS):
    """Predicted response along each factor, the others at the centre.

    Parameters
    ----------
    model : ResponseSurface
    span : float
        Coded half-width of the curves (1 for the factorial cube, alpha for the axial
        extremes).
    n_points : int

    Returns
    -------
    pandas.DataFrame
        Columns ``factor``, ``coded``, ``mean`` (natural response scale).
    """
    levels = np.linspace(-span, span, n_points)
    frames = []
    for i, name in enumerate(model.factors):
        settings = np.zeros((n_points, len(model.factors)))
        settings[:, i] = levels
        frames.append(pd.DataFrame({"factor": name, "coded": levels,
                                    "mean": model.mean(settings)}))
    return pd.concat(frames, ignore_index=True)


def interaction_data(model, factor, other, *, span=1.0, n_points=DEFAULT_POINTS,
                     other_levels=INTERACTION_LEVELS):
    """Predicted response along ``factor`` at fixed levels of ``other``, rest at centre.

    Returns
    -------
    pandas.DataFrame
        Columns ``coded`` (of ``factor``), ``other_level`` (coded), ``mean``.
    """
    i, j = _factor_index(model, factor), _factor_index(model, other)
    if i == j:
        raise InputError("other", other, f"a factor other than {factor}")
    levels = np.linspace(-span, span, n_points)
    frames = []
    for level in other_levels:
        settings = np.zeros((n_points, len(model.factors)))
        settings[:, i] = levels
        settings[:, j] = level
        frames.append(pd.DataFrame({"coded": levels, "other_level": float(level),
                                    "mean": model.mean(settings)}))
    return pd.concat(frames, ignore_index=True)


def contour_data(model, x_factor, y_factor, *, span=1.0, n_points=DEFAULT_POINTS):
    """Predicted response on a grid of two factors, the others at the centre.

    Returns
    -------
    x_levels, y_levels : numpy.ndarray, shape (n_points,)
        Coded grid levels.
    mean : numpy.ndarray, shape (n_points, n_points)
        ``mean[r, c]`` is the prediction at (x_levels[c], y_levels[r]).
    """
    i, j = _factor_index(model, x_factor), _factor_index(model, y_factor)
    if i == j:
        raise InputError("y_factor", y_factor, f"a factor other than {x_factor}")
    levels = np.linspace(-span, span, n_points)
    grid_x, grid_y = np.meshgrid(levels, levels)
    settings = np.zeros((grid_x.size, len(model.factors)))
    settings[:, i] = grid_x.ravel()
    settings[:, j] = grid_y.ravel()
    return levels, levels.copy(), model.mean(settings).reshape(grid_x.shape)


def _factor_index(model, name):
    """Position of factor ``name`` in the model, or :class:`InputError`."""
    if name not in model.factors:
        raise InputError("factor", name, "one of " + ", ".join(model.factors))
    return model.factors.index(name)
