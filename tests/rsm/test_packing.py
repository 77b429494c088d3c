"""The packing random-effect fit: variance components against brute force, and the
coverage of its fresh-seed intervals by simulation (vectorised: ~1 s)."""

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf
from scipy import stats

from bpmpipe.doe import assign_seeds, central_composite
from bpmpipe.errors import InputError
from bpmpipe.rsm import critical_t, fit_response_surface
from bpmpipe.rsm.packing import fit_with_packings, packing_matrix
from bpmpipe.rsm.terms import model_matrix, quadratic_terms

FACTORS = {f"x{i}": (0.0, 1.0) for i in range(5)}
TERMS = quadratic_terms(5)

#: seed-to-seed and within-seed sd like the default campaign's (issue #13): UCS 4.0 and
#: 5.1 MPa (centre sd 6.5), E 1.0 and 0.38 GPa (validation sd 1.08)
SCATTER = {"ucs-like": (4.0, 5.1), "young-like": (1.0, 0.38)}

#: data sets per coverage case: the coverage estimate's sd is sqrt(.95 .05 / 4000) = 0.0034
N_DATASETS = 4000


def design(blocks):
    table = assign_seeds(central_composite(FACTORS, fraction="half", center_points=6,
                                           levels="axial"), base_seed=1, blocks=blocks)
    coded = table[[f"coded.{name}" for name in FACTORS]].to_numpy()
    return coded, table["seed"].to_numpy()


def simulate(coded, seeds, seed_sd, within_sd, rng, n_sets):
    beta = rng.normal(0.0, 3.0, len(TERMS))
    matrix = model_matrix(coded, TERMS)
    packings = np.searchsorted(np.unique(seeds), seeds)
    offsets = rng.normal(0.0, seed_sd, (packings.max() + 1, n_sets))
    y = (matrix @ beta)[:, None] + offsets[packings] + rng.normal(0.0, within_sd,
                                                                    (len(seeds), n_sets))
    return matrix, beta, y


@pytest.mark.parametrize("blocks", [1, 2])
@pytest.mark.parametrize("case", sorted(SCATTER))
def test_fresh_seed_intervals_cover_95_percent(case, blocks):
    seed_sd, within_sd = SCATTER[case]
    rng = np.random.default_rng(13)
    coded, seeds = design(blocks)
    matrix, beta, y = simulate(coded, seeds, seed_sd, within_sd, rng, N_DATASETS)
    fit = fit_with_packings(matrix, y, seeds)
    # one fresh packing and run per data set, at the centre and at a random point
    points = np.vstack([np.zeros(5), rng.uniform(-1.0, 1.0, 5)])
    rows = model_matrix(points, TERMS)
    fresh = ((rows @ beta)[:, None] + rng.normal(0.0, seed_sd, (2, N_DATASETS))
             + rng.normal(0.0, within_sd, (2, N_DATASETS)))
    mean, half = fit.interval(rows, 0.95)
    coverage = np.mean(np.abs(fresh - mean) <= half, axis=1)
    assert np.all((coverage >= 0.93) & (coverage <= 0.97)), coverage
    # on one packing the OLS interval of the old model (residual variance only) is too
    # narrow where the seed offsets dominate, as the issue found (0.72-0.86)
    if case == "young-like" and blocks == 1:
        n, p = matrix.shape
        ols_mean = rows @ (np.linalg.pinv(matrix) @ y)
        scale = np.sum((y - matrix @ (np.linalg.pinv(matrix) @ y)) ** 2, axis=0) / (n - p)
        leverage = np.einsum("kp,pq,kq->k", rows, np.linalg.inv(matrix.T @ matrix), rows)
        ols_half = stats.t.ppf(0.975, n - p) * np.sqrt(scale[None] * (1.0 + leverage[:, None]))
        assert np.all(np.mean(np.abs(fresh - ols_mean) <= ols_half, axis=1) < 0.9)
    # s_w**2 is unbiased; s_b**2 is Henderson's unbiased estimate truncated at 0, which
    # lifts its mean (by up to ~30 % here, where 5 seeds carry it)
    assert np.mean(fit.within_variance) == pytest.approx(within_sd**2, rel=0.03)
    assert seed_sd**2 <= np.mean(fit.seed_variance) <= 1.35 * seed_sd**2


def test_within_variance_is_the_residual_of_fixed_packing_offsets():
    rng = np.random.default_rng(3)
    coded, seeds = design(2)
    matrix, _beta, y = simulate(coded, seeds, 2.0, 1.0, rng, 1)
    fit = fit_with_packings(matrix, y[:, 0], seeds)
    dummies = packing_matrix(seeds)[:, 1:]
    brute = sm.OLS(y[:, 0], np.hstack([matrix, dummies])).fit()
    assert fit.within_variance[0] == pytest.approx(brute.scale, rel=1e-9)
    assert fit.within_df == brute.df_resid


def test_gls_coefficients_match_statsmodels_gls_at_the_same_variances():
    rng = np.random.default_rng(4)
    coded, seeds = design(1)
    matrix, _beta, y = simulate(coded, seeds, 2.0, 1.0, rng, 1)
    fit = fit_with_packings(matrix, y[:, 0], seeds)
    z = packing_matrix(seeds)
    v = fit.within_variance[0] * np.eye(len(seeds)) + fit.seed_variance[0] * z @ z.T
    gls = sm.GLS(y[:, 0], matrix, sigma=v).fit()
    np.testing.assert_allclose(fit.coefficients[:, 0], gls.params, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(fit.covariance[0], gls.normalized_cov_params, rtol=1e-7,
                               atol=1e-12)


def test_components_agree_with_statsmodels_mixedlm_reml():
    rng = np.random.default_rng(5)
    coded, seeds = design(2)
    matrix, _beta, y = simulate(coded, seeds, 3.0, 1.0, rng, 1)
    fit = fit_with_packings(matrix, y[:, 0], seeds)
    mixed = smf.mixedlm("y ~ 0 + " + " + ".join(f"m{j}" for j in range(matrix.shape[1])),
                        pd.DataFrame(matrix, columns=[f"m{j}" for j in range(matrix.shape[1])])
                        .assign(y=y[:, 0], seed=seeds), groups="seed").fit(reml=True)
    # moment and REML estimators differ in an unbalanced design; same scale
    assert fit.within_variance[0] == pytest.approx(mixed.scale, rel=0.3)
    assert np.sqrt(fit.seed_variance[0]) == pytest.approx(np.sqrt(float(mixed.cov_re.iloc[0, 0])),
                                                          rel=0.5)


def test_surface_fit_with_seeds_predicts_the_fresh_seed_interval():
    rng = np.random.default_rng(6)
    coded, seeds = design(1)
    matrix, _beta, y = simulate(coded, seeds, 2.0, 1.0, rng, 1)
    frame = pd.DataFrame(coded, columns=list(FACTORS))
    surface = fit_response_surface(frame, y[:, 0], eliminate=False, seeds=seeds)
    packed = fit_with_packings(matrix, y[:, 0], seeds)
    point = np.array([[0.3, -0.2, 0.5, 0.0, 0.1]])
    predicted = surface.model.predict(point)
    mean, _half = packed.interval(model_matrix(point, TERMS), 0.95)
    assert predicted["mean"].iloc[0] == pytest.approx(mean[0, 0], rel=1e-12)
    assert surface.model.residual_variance == pytest.approx(packed.fresh_variance[0])
    assert surface.model.residual_df == int(np.floor(packed.fresh_df[0]))
    assert surface.statistics["lack_of_fit_supported"] is False
    assert surface.statistics["seed_sd"] == pytest.approx(np.sqrt(packed.seed_variance[0]))


def test_packings_that_cannot_separate_the_variances_are_refused():
    coded, _seeds = design(1)
    matrix = model_matrix(coded, TERMS)
    every_run_its_own = np.arange(len(coded))
    with pytest.raises(InputError, match="seeds"):
        fit_with_packings(matrix, np.ones(len(coded)), every_run_its_own)


def test_pareto_critical_t_uses_the_df_of_the_coefficient_tests():
    rng = np.random.default_rng(7)
    coded, seeds = design(1)
    _matrix, _beta, y = simulate(coded, seeds, 2.0, 1.0, rng, 1)
    fit = fit_response_surface(pd.DataFrame(coded, columns=list(FACTORS)), y[:, 0],
                               eliminate=False, seeds=seeds)
    within = fit.statistics["within_seed_df"]
    assert within != fit.model.residual_df   # the fresh-seed df of the intervals
    assert critical_t(fit) == pytest.approx(stats.t.ppf(0.975, within))
