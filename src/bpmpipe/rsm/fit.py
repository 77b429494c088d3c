"""Fit a second-order response surface by OLS, with hierarchical backward elimination.

:func:`fit_response_surface` fits the full quadratic model in coded factors
(:func:`bpmpipe.rsm.terms.quadratic_terms`) to one response with statsmodels OLS,
optionally on a log or Box-Cox transformed response, then removes terms one at a time
(backward elimination): the removable term with the largest p-value leaves while that
p-value exceeds ``p_to_remove``.  A term is removable only while no higher-order term
containing it remains (hierarchy), so a main effect stays while any interaction or
square of that factor stays.  The p-values are those of the coefficient t-tests, equal
to the type III partial F-tests of the ANOVA table (:mod:`bpmpipe.rsm.anova`).

Quality figures (all on the transformed scale when a transform is used):

* R**2 = 1 - SSE/SST, adjusted R**2 = 1 - (SSE/(n-p)) / (SST/(n-1));
* PRESS = sum_i (e_i / (1 - h_ii))**2 with h_ii the hat-matrix diagonal, and predicted
  R**2 = 1 - PRESS/SST (Montgomery, Peck & Vining, *Introduction to Linear
  Regression Analysis*, 5th ed., 2012, section 4.3);
* externally studentized residuals and Cook's distance (same book, sections 4.2.2
  and 6.3), and the Shapiro-Wilk test of normality of the studentized residuals
  (Shapiro & Wilk 1965, Biometrika 52:591);
* the lack-of-fit F-test against pure error from replicated settings (section 4.5).
"""

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy import stats

from bpmpipe.doe.coding import validate_factors
from bpmpipe.errors import InputError
from bpmpipe.rsm.anova import anova_table, lack_of_fit
from bpmpipe.rsm.model import ResponseSurface
from bpmpipe.rsm.packing import fit_with_packings
from bpmpipe.rsm.terms import model_matrix, quadratic_terms, removable, term_label
from bpmpipe.rsm.transform import check_positive, estimate_boxcox_lambda, make_transform

#: default p-value above which backward elimination removes a term
DEFAULT_P_TO_REMOVE = 0.05

#: fewest runs the Shapiro-Wilk test accepts
MIN_RUNS_SHAPIRO = 3


@dataclass(frozen=True, eq=False)
class SurfaceFit:
    """Result of :func:`fit_response_surface`.

    Attributes
    ----------
    model : ResponseSurface
        The (reduced) model: the predictor and the content of the model file.
    anova : pandas.DataFrame
        :func:`bpmpipe.rsm.anova.anova_table` of the final model.
    coefficients : pandas.DataFrame
        Index ``term`` (labels); columns ``estimate``, ``std_error``, ``t``, ``p``
        (transformed scale).
    statistics : dict[str, float]
        ``n_runs``, ``n_terms``, ``residual_df``, ``residual_sd``, ``r_squared``,
        ``adj_r_squared``, ``press``, ``pred_r_squared``, ``lack_of_fit_f``,
        ``lack_of_fit_p``, ``lack_of_fit_df``, ``pure_error_df``, ``pure_error_sd``,
        ``normality_p``,
        ``max_abs_studentized_residual``, ``max_cooks_distance``.
    diagnostics : pandas.DataFrame
        One row per run: ``observed`` (natural scale), ``fitted`` (natural scale),
        ``residual``, ``leverage``, ``studentized_residual``, ``cooks_distance``
        (transformed scale); the index of the ``coded`` input.
    eliminated : tuple[str, ...]
        Labels of the removed terms, in the order they were removed.
    coded : pandas.DataFrame
        The coded settings the model was fitted to (columns = factors).
    """

    model: ResponseSurface
    anova: pd.DataFrame
    coefficients: pd.DataFrame
    statistics: dict
    diagnostics: pd.DataFrame
    eliminated: tuple
    coded: pd.DataFrame


def fit_response_surface(
    coded,
    response,
    *,
    name="response",
    factor_ranges=None,
    transform="none",
    eliminate=True,
    p_to_remove=DEFAULT_P_TO_REMOVE,
    seeds=None,
):
    """Fit a second-order response surface to one response.

    Parameters
    ----------
    coded : pandas.DataFrame
        Coded factor settings, one column per factor (named by the factor), one row
        per run; e.g. :func:`bpmpipe.doe.coded_factors` of the design table.
    response : array_like, shape (n,)
        Observed response per run, in the row order of ``coded``.
    name : str
        Response name stored in the model.
    factor_ranges : Mapping[str, tuple[float, float]], optional
        Natural values at coded -1/+1 per factor (:func:`bpmpipe.doe.unit_levels`),
        stored in the model file so that optima can be reported in natural units.
    transform : {"none", "log", "boxcox"}
        Response transform.  For ``"boxcox"`` lambda maximises the profile likelihood
        of the full second-order model (:mod:`bpmpipe.rsm.transform`) and is kept
        fixed during elimination.
    eliminate : bool
        Run hierarchical backward elimination (default) or keep the full model.
    p_to_remove : float
        Elimination threshold in (0, 1).
    seeds : array_like of int, optional
        Packing seed of each run.  Given (and with more than one packing), the surface is
        fitted by GLS with the packing as a random effect (:mod:`bpmpipe.rsm.packing`):
        the coefficients, their covariance and the elimination's t-tests (on the
        within-seed degrees of freedom) are those of that model, and the model's
        ``residual_variance`` / ``residual_df`` are the fresh-seed variance
        s_b**2 + s_w**2 and its Satterthwaite degrees of freedom (rounded down), so
        :meth:`ResponseSurface.predict` gives the interval of one run on a fresh
        packing.  The ANOVA table, R**2 and PRESS stay those of OLS.

    Returns
    -------
    SurfaceFit

    Raises
    ------
    InputError
        For non-finite or mismatched data, too few runs for the full model, a design
        that cannot estimate every quadratic term, non-positive responses with a log or
        Box-Cox transform, or a threshold outside (0, 1).
    """
    x, y = _checked_data(coded, response)
    factors = tuple(coded.columns)
    terms = quadratic_terms(len(factors))
    full_matrix = model_matrix(x, terms)
    if len(y) <= len(terms):
        raise InputError("coded", f"{len(y)} runs",
                         f"more than {len(terms)} runs for the full second-order model")
    if np.linalg.matrix_rank(full_matrix) < len(terms):
        raise InputError("coded", f"{len(y)} runs",
                         "a design that estimates every term of the second-order model "
                         "(e.g. a CCD); the model matrix is rank deficient")
    if not (isinstance(p_to_remove, float | int) and 0.0 < p_to_remove < 1.0):
        raise InputError("p_to_remove", p_to_remove, "a number in (0, 1)")
    if factor_ranges is not None:
        factor_ranges = validate_factors(factor_ranges)
        if list(factor_ranges) != list(factors):
            raise InputError("factor_ranges", list(factor_ranges),
                             "one (low, high) pair per factor, in the order " + ", ".join(factors))
    check_positive(y, transform)
    lam = estimate_boxcox_lambda(y, full_matrix) if transform == "boxcox" else None
    transformation = make_transform(transform, lam)
    z = transformation.forward(y)

    packings = _packings(seeds, len(y))
    eliminated = []
    result, packed = _fit(z, model_matrix(x, terms), packings)
    while eliminate:
        candidates = [j for j, term in enumerate(terms) if removable(term, terms)]
        if not candidates:
            break
        pvalues = result.pvalues if packed is None else _packing_pvalues(packed)
        worst = max(candidates, key=pvalues.__getitem__)
        if pvalues[worst] <= p_to_remove:
            break
        eliminated.append(term_label(terms[worst], factors))
        terms = terms[:worst] + terms[worst + 1:]
        result, packed = _fit(z, model_matrix(x, terms), packings)

    labels = [term_label(term, factors) for term in terms]
    lof = lack_of_fit(result.ssr, len(terms), x, z)
    influence = result.get_influence()
    statistics = _statistics(result, influence, z, lof) | _packing_statistics(packed)
    coefficients = _coefficient_table(result, labels)
    estimates, covariance = np.asarray(result.params), np.asarray(result.cov_params())
    variance, df = float(result.scale), int(result.df_resid)
    if packed is not None:
        estimates, covariance = packed.coefficients[:, 0], packed.covariance[0]
        variance = float(packed.fresh_variance[0])
        df = max(1, int(math.floor(packed.fresh_df[0])))
        coefficients = _packing_coefficient_table(packed, labels)
    model = ResponseSurface(
        response=name,
        factors=factors,
        terms=tuple(terms),
        coefficients=estimates,
        covariance=covariance,
        residual_variance=variance,
        residual_df=df,
        transform=transformation,
        factor_ranges=factor_ranges,
        statistics=statistics,
    )
    unscaled = np.asarray(result.normalized_cov_params)
    return SurfaceFit(
        model=model,
        anova=anova_table(labels, model.coefficients, unscaled, z, result.ssr, lof),
        coefficients=coefficients,
        statistics=statistics,
        diagnostics=_diagnostics(result, influence, y, transformation, coded.index),
        eliminated=tuple(eliminated),
        coded=coded.copy(),
    )


def _packings(seeds, n_runs):
    """The seeds as an int array, or None when they do not make a packing model."""
    if seeds is None:
        return None
    seeds = np.asarray(seeds)
    if seeds.shape != (n_runs,) or not np.issubdtype(seeds.dtype, np.integer):
        raise InputError("seeds", f"shape {seeds.shape}, dtype {seeds.dtype}",
                         f"{n_runs} whole numbers, one packing seed per run")
    return seeds if len(np.unique(seeds)) > 1 else None


def _fit(z, matrix, packings):
    """The OLS result and, with packings, the packing model's fit."""
    result = sm.OLS(z, matrix).fit()
    return result, (None if packings is None else fit_with_packings(matrix, z, packings))


def _packing_pvalues(packed):
    """Two-sided p-values of the GLS coefficients, t on the within-seed df."""
    se = np.sqrt(np.diagonal(packed.covariance[0]))
    t = packed.coefficients[:, 0] / se
    return 2.0 * stats.t.sf(np.abs(t), packed.within_df)


def _packing_coefficient_table(packed, labels):
    """Estimates, standard errors, t and p of the GLS coefficients."""
    se = np.sqrt(np.diagonal(packed.covariance[0]))
    estimate = packed.coefficients[:, 0]
    return pd.DataFrame({"estimate": estimate, "std_error": se, "t": estimate / se,
                         "p": _packing_pvalues(packed)},
                        index=pd.Index(labels, name="term"))


def _packing_statistics(packed):
    """Variance components of the packing model (NaN without one).

    ``lack_of_fit_supported`` is false with packings: the lack-of-fit numerator is then
    within-seed scatter and its pure-error denominator seed-to-seed scatter, so the test
    compares two different variances and cannot detect a misfit (issue #13 simulated a
    null median p of 0.87 on the default design).
    """
    if packed is None:
        return {"seed_sd": math.nan, "within_seed_sd": math.nan, "fresh_seed_sd": math.nan,
                "fresh_seed_df": math.nan, "within_seed_df": math.nan,
                "lack_of_fit_supported": True}
    return {"seed_sd": float(np.sqrt(packed.seed_variance[0])),
            "within_seed_sd": float(np.sqrt(packed.within_variance[0])),
            "fresh_seed_sd": float(np.sqrt(packed.fresh_variance[0])),
            "fresh_seed_df": float(packed.fresh_df[0]),
            "within_seed_df": int(packed.within_df),
            "lack_of_fit_supported": False}


def _checked_data(coded, response):
    """Coded settings and responses as float arrays, or :class:`InputError`."""
    if not isinstance(coded, pd.DataFrame) or coded.shape[1] < 1:
        raise InputError("coded", type(coded).__name__,
                         "a pandas DataFrame with one column per factor")
    if not all(isinstance(column, str) for column in coded.columns):
        raise InputError("coded", list(coded.columns), "factor names (strings) as column names")
    x = coded.to_numpy(dtype=float)
    y = np.asarray(response, dtype=float)
    if y.shape != (len(x),):
        raise InputError("response", f"shape {y.shape}", f"{len(x)} values, one per run")
    if not np.all(np.isfinite(x)):
        raise InputError("coded", "non-finite values", "finite coded settings")
    if not np.all(np.isfinite(y)):
        raise InputError("response", "non-finite values", "finite responses for every run")
    return x, y


def _statistics(result, influence, z, lof):
    """Fit-quality figures of an OLS result (see the module docstring)."""
    leverage = influence.hat_matrix_diag
    sst = float(np.sum((z - z.mean()) ** 2))
    # PRESS = sum (e_i / (1 - h_ii))^2 (Montgomery, Peck & Vining 2012, section 4.3)
    with np.errstate(divide="ignore", invalid="ignore"):
        press = float(np.sum((result.resid / (1.0 - leverage)) ** 2))
    studentized = influence.resid_studentized_external
    normality_p = np.nan
    if len(z) >= MIN_RUNS_SHAPIRO and np.ptp(studentized) > 0:
        normality_p = float(stats.shapiro(studentized).pvalue)
    return {
        "n_runs": len(z),
        "n_terms": len(result.params),
        "residual_df": int(result.df_resid),
        "residual_sd": float(np.sqrt(result.scale)),
        "r_squared": float(result.rsquared),
        "adj_r_squared": float(result.rsquared_adj),
        "press": press,
        # predicted R^2 = 1 - PRESS / SST (same reference)
        "pred_r_squared": 1.0 - press / sst,
        "lack_of_fit_f": float(lof["F"]),
        "lack_of_fit_p": float(lof["p"]),
        "lack_of_fit_df": int(lof["df_lof"]),
        "pure_error_df": int(lof["df_pe"]),
        # sd of replicates about their own means (NaN without replicates): in a
        # campaign, the packing-to-packing scatter of the centre runs
        "pure_error_sd": (float(np.sqrt(lof["ss_pe"] / lof["df_pe"])) if lof["df_pe"] > 0
                          else np.nan),
        "normality_p": normality_p,
        "max_abs_studentized_residual": float(np.max(np.abs(studentized))),
        "max_cooks_distance": float(np.max(influence.cooks_distance[0])),
    }


def _coefficient_table(result, labels):
    """Estimates, standard errors, t and p per term."""
    return pd.DataFrame(
        {
            "estimate": np.asarray(result.params),
            "std_error": np.asarray(result.bse),
            "t": np.asarray(result.tvalues),
            "p": np.asarray(result.pvalues),
        },
        index=pd.Index(labels, name="term"),
    )


def _diagnostics(result, influence, y, transformation, index):
    """Per-run residual diagnostics."""
    return pd.DataFrame(
        {
            "observed": y,
            "fitted": transformation.inverse(np.asarray(result.fittedvalues)),
            "residual": np.asarray(result.resid),
            "leverage": influence.hat_matrix_diag,
            "studentized_residual": influence.resid_studentized_external,
            "cooks_distance": influence.cooks_distance[0],
        },
        index=index,
    )
