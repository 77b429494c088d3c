"""A response surface with the packing as a random effect: variance components and GLS.

Model (one response, n runs on q packings):

    y = X b + Z u + e,   u ~ N(0, s_b**2 I_q),   e ~ N(0, s_w**2 I_n),

X the second-order model matrix in coded factors, Z the run-by-packing indicator, s_b
the seed-to-seed and s_w the within-seed standard deviation.  A fresh packing at coded
settings x0 gives y0 = x0' b + u0 + e0, so its prediction interval is

    x0' b_hat  +/-  t(1 - (1 - level)/2, nu) * sqrt(s_b**2 + s_w**2 + x0' C x0),

C the covariance of the GLS estimate b_hat (Searle, Casella & McCulloch, *Variance
Components*, 1992, section 7.4 for GLS with estimated components; section 5.3 for the
estimators below).

Estimators, in closed form so that a coverage simulation can fit thousands of data sets
at once (one column of ``y`` each):

* s_w**2 = SSE(X, Z) / (n - rank[X Z]): the residual of the fit with one fixed offset
  per packing, i.e. the within-packing scatter;
* s_b**2 by Henderson's method III: with R = SSE(X) - SSE(X, Z) on
  df_b = rank[X Z] - rank X degrees of freedom, E[R] = df_b s_w**2 + tr(Z' M Z) s_b**2,
  M = I - X (X'X)^-1 X'; so s_b**2 = (R - df_b s_w**2) / tr(Z' M Z), truncated at 0;
* b_hat = (X' V^-1 X)^-1 X' V^-1 y with V = s_w**2 I + s_b**2 Z Z', inverted by the
  Woodbury identity V^-1 = (I - Z D Z') / s_w**2, D_j = r / (1 + r n_j), r = s_b**2 /
  s_w**2, n_j the runs on packing j;
* nu: Satterthwaite's degrees of freedom of s_t**2 = s_b**2 + s_w**2 = R / tr(Z'MZ) +
  c s_w**2, c = 1 - df_b / tr(Z'MZ): nu = 2 s_t**4 / Var(s_t**2) (Satterthwaite 1946,
  Biometrics Bull. 2:110), with Var(R) = 2 sum_i (s_w**2 + lambda_i s_b**2)**2 over the
  non-zero eigenvalues lambda_i of Z'MZ (R is such a sum of scaled chi-square(1)
  variables in an unbalanced design, not one scaled chi-square(df_b)) and
  Var(s_w**2) = 2 s_w**4 / df_w.

Why not statsmodels ``MixedLM``: its REML fit takes ~50 ms per data set, and the test of
the intervals' coverage needs thousands; on a campaign's data the two agree (the test
compares them).  ``tests/rsm/test_packing.py`` measures the coverage.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from bpmpipe.errors import InputError

#: relative singular-value cut-off of the ranks of X and [X Z] (the model matrices are
#: of order 30 x 30 with entries of order 1, far from this)
RANK_TOLERANCE = 1e-10


@dataclass(frozen=True, eq=False)
class PackingFit:
    """GLS fit with the packing as a random effect, for one or many responses.

    Every array has a trailing axis of length m, one per column of the ``y`` given to
    :func:`fit_with_packings` (m = 1 for one response).

    Attributes
    ----------
    coefficients : numpy.ndarray, shape (p, m)
    covariance : numpy.ndarray, shape (m, p, p)
        Covariance of the GLS coefficients.
    seed_variance, within_variance : numpy.ndarray, shape (m,)
        s_b**2 and s_w**2.
    fresh_df : numpy.ndarray, shape (m,)
        Satterthwaite's nu of s_b**2 + s_w**2.
    within_df, seed_df : int
        Degrees of freedom of MS_w and of MS_b.
    """

    coefficients: np.ndarray
    covariance: np.ndarray
    seed_variance: np.ndarray
    within_variance: np.ndarray
    fresh_df: np.ndarray
    within_df: int
    seed_df: int

    @property
    def fresh_variance(self):
        """Variance of one new run on a fresh packing about its mean, s_b**2 + s_w**2."""
        return self.seed_variance + self.within_variance

    def interval(self, rows, level):
        """Fresh-seed prediction at model-matrix rows: mean and half-width.

        Parameters
        ----------
        rows : numpy.ndarray, shape (k, p)
        level : float

        Returns
        -------
        mean, half_width : numpy.ndarray, shape (k, m)
        """
        mean = rows @ self.coefficients
        fit_variance = np.einsum("kp,mpq,kq->km", rows, self.covariance, rows)
        t = stats.t.ppf(0.5 + 0.5 * level, self.fresh_df)
        return mean, t * np.sqrt(self.fresh_variance + fit_variance)


def fresh_seed_scatter(surface):
    """The fresh-seed sd of a surface and its degrees of freedom, or (None, 0).

    From the packing model (seed-to-seed plus within-seed) when the surface has one,
    else the pure error of the centre runs, each on its own
    packing.  None for a transformed surface (its scatter is not in response units).
    """
    if surface is None or surface.transform.name != "none":
        return None, 0.0
    for sd_key, df_key in (("fresh_seed_sd", "fresh_seed_df"),
                           ("pure_error_sd", "pure_error_df")):
        sd, df = surface.statistics.get(sd_key), surface.statistics.get(df_key)
        if sd is not None and df is not None and math.isfinite(sd) and math.isfinite(df) \
                and df >= 1:
            return float(sd), float(df)
    return None, 0.0


def packing_matrix(seeds):
    """Run-by-packing indicator Z (n, q) of the seeds, packings in increasing seed order."""
    seeds = np.asarray(seeds)
    _unique, index = np.unique(seeds, return_inverse=True)
    z = np.zeros((len(seeds), int(index.max()) + 1))
    z[np.arange(len(seeds)), index] = 1.0
    return z


def fit_with_packings(x, y, seeds):
    """Fit y = X b + Z u + e (see the module docstring) to one or many responses.

    Parameters
    ----------
    x : numpy.ndarray, shape (n, p)
        Model matrix, full column rank.
    y : numpy.ndarray, shape (n,) or (n, m)
        Responses; each column is fitted separately with the same X and packings.
    seeds : array_like, shape (n,)
        Packing seed of each run.

    Returns
    -------
    PackingFit

    Raises
    ------
    InputError
        If the runs cannot separate the two variances: no packing carries two runs
        (no within-seed degree of freedom) or the packings are confounded with the
        model terms (no seed-to-seed degree of freedom).
    """
    y = np.asarray(y, dtype=float)
    y2 = y[:, None] if y.ndim == 1 else y
    n, p = x.shape
    z = packing_matrix(seeds)
    xz = np.hstack([x, z])
    rank_x = np.linalg.matrix_rank(x, tol=RANK_TOLERANCE * np.linalg.norm(x, 2))
    rank_xz = np.linalg.matrix_rank(xz, tol=RANK_TOLERANCE * np.linalg.norm(xz, 2))
    within_df = n - rank_xz
    seed_df = rank_xz - rank_x
    if within_df < 1 or seed_df < 1:
        raise InputError("seeds", f"{z.shape[1]} packings over {n} runs",
                         "packings that separate within-seed from seed-to-seed scatter: some "
                         "packing with more runs than the model needs and some runs on "
                         f"different packings at the same settings (within df {within_df}, "
                         f"seed df {seed_df})")
    sse_x = _residual_ss(x, y2)
    sse_xz = _residual_ss(xz, y2)
    within = sse_xz / within_df
    reduction = sse_x - sse_xz
    hat_x = x @ np.linalg.pinv(x)
    trace = float(np.trace(z.T @ (np.eye(n) - hat_x) @ z))
    seed = np.maximum(0.0, (reduction - seed_df * within) / trace)

    # Var(R) = 2 sum_i (s_w**2 + lambda_i s_b**2)**2 over the non-zero eigenvalues
    # lambda_i of Z'MZ, so Var(s_b**2 + s_w**2) follows with c = 1 - df_b / tr(Z'MZ)
    eigenvalues = np.linalg.eigvalsh(z.T @ (np.eye(n) - hat_x) @ z)[-seed_df:]
    weight = 1.0 - seed_df / trace
    fresh = seed + within
    truncated = seed == 0.0
    variance_of_fresh = np.where(
        truncated, 2.0 * within**2 / within_df,
        2.0 * np.sum((within[:, None] + eigenvalues[None, :] * seed[:, None]) ** 2, axis=1)
        / trace**2 + weight**2 * 2.0 * within**2 / within_df)
    with np.errstate(divide="ignore", invalid="ignore"):
        fresh_df = np.where(variance_of_fresh > 0, 2.0 * fresh**2 / variance_of_fresh,
                            within_df)
    fresh_df = np.clip(np.nan_to_num(fresh_df, nan=within_df), 1.0, None)

    coefficients, covariance = _gls(x, z, y2, seed, within)
    return PackingFit(coefficients=coefficients, covariance=covariance, seed_variance=seed,
                      within_variance=within, fresh_df=fresh_df, within_df=int(within_df),
                      seed_df=int(seed_df))


def _residual_ss(matrix, y):
    """Residual sum of squares of the least-squares fit of every column of y."""
    projected = matrix @ (np.linalg.pinv(matrix) @ y)
    return np.sum((y - projected) ** 2, axis=0)


def _gls(x, z, y, seed, within):
    """GLS coefficients and their covariance for every column, by the Woodbury identity."""
    counts = z.sum(axis=0)
    ratio = seed / np.where(within > 0, within, np.inf)
    shrink = ratio[:, None] / (1.0 + ratio[:, None] * counts[None, :])     # (m, q)
    xz = x.T @ z                                                            # (p, q)
    outer = np.einsum("pq,rq->qpr", xz, xz)                                  # (q, p, p)
    information = (x.T @ x)[None] - np.einsum("mq,qpr->mpr", shrink, outer)  # (m, p, p)
    zy = z.T @ y                                                             # (q, m)
    score = (x.T @ y).T - np.einsum("pq,mq->mp", xz, shrink * zy.T)          # (m, p)
    inverse = np.linalg.inv(information)
    coefficients = np.einsum("mpr,mr->pm", inverse, score)
    covariance = within[:, None, None] * inverse
    return coefficients, covariance
