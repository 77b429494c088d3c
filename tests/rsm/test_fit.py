"""Second-order fits: recovery of a known quadratic, elimination, PRESS, lack of fit."""

import itertools

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf
from rsm_truth import FACTORS, NOISE_SD, TRUE_QUADRATIC, evaluate
from scipy import special, stats
from statsmodels.stats.anova import anova_lm

from bpmpipe.doe import central_composite, coded_factors
from bpmpipe.errors import InputError
from bpmpipe.rsm import fit_response_surface
from bpmpipe.rsm.terms import contains, quadratic_terms, term_label

#: a coefficient is "recovered" within this many of its standard errors
RECOVERY_SE = 4.0


def columns_of(x, terms):
    """Test-local model matrix: product of each term's columns (ones for the intercept)."""
    return np.column_stack([np.prod(x[:, list(term)], axis=1) for term in terms])


def test_full_model_recovers_coefficients(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y, eliminate=False)
    assert fit.eliminated == ()
    table = fit.coefficients
    for term in quadratic_terms(5):
        truth = TRUE_QUADRATIC.get(term, 0.0)
        row = table.loc[term_label(term, FACTORS)]
        assert abs(row["estimate"] - truth) < RECOVERY_SE * row["std_error"], term
    # standard errors of the rotatable CCD: main effects sigma / sqrt(32 + 2 alpha^2)
    alpha = 32**0.25
    assert table.loc["x1", "std_error"] == pytest.approx(
        fit.statistics["residual_sd"] / np.sqrt(32 + 2 * alpha**2), rel=1e-9
    )
    assert fit.statistics["residual_sd"] == pytest.approx(NOISE_SD, rel=0.35)


def test_elimination_keeps_true_terms_and_drops_most_null_terms(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y)
    kept = set(fit.coefficients.index)
    true_labels = {term_label(t, FACTORS) for t in TRUE_QUADRATIC}
    assert true_labels <= kept
    assert (fit.coefficients.loc[sorted(true_labels - {"Intercept"}), "p"] < 1e-6).all()
    null_labels = {term_label(t, FACTORS) for t in quadratic_terms(5)} - true_labels
    assert len(null_labels) == 13
    assert len(null_labels - kept) >= 11  # at most two null terms survive at p = 0.05
    assert set(fit.eliminated) == {term_label(t, FACTORS) for t in quadratic_terms(5)} - kept
    # every term left is significant unless a higher-order term keeps it (hierarchy)
    model = fit.model
    for j, term in enumerate(model.terms):
        held = any(contains(other, term) for other in model.terms)
        assert term == () or held or fit.coefficients["p"].iloc[j] <= 0.05


def test_hierarchy_keeps_a_null_main_effect_under_its_interaction(ccd):
    x = ccd.to_numpy()
    rng = np.random.default_rng(11)
    y = 50.0 + 5.0 * x[:, 1] + 6.0 * x[:, 0] * x[:, 1] + rng.normal(0.0, 1.0, len(x))
    fit = fit_response_surface(ccd, y)
    labels = list(fit.coefficients.index)
    assert "x1*x2" in labels
    assert "x1" in labels and fit.coefficients.loc["x1", "p"] > 0.05  # kept by hierarchy
    for term in fit.model.terms:
        for i in term:  # every factor of a kept term has its main effect kept
            assert (i,) in fit.model.terms


def test_elimination_threshold_is_a_parameter(quadratic_data):
    coded, y = quadratic_data
    strict = fit_response_surface(coded, y, p_to_remove=1e-6)
    loose = fit_response_surface(coded, y, p_to_remove=0.5)
    assert len(strict.model.terms) <= len(loose.model.terms)
    assert set(strict.coefficients.index) <= set(loose.coefficients.index)


def test_press_and_predicted_r2_match_leave_one_out(quadratic_data):
    coded, y = quadratic_data
    x = coded.to_numpy()
    for eliminate in (False, True):
        fit = fit_response_surface(coded, y, eliminate=eliminate)
        matrix = columns_of(x, fit.model.terms)
        errors = []
        for i in range(len(y)):
            keep = np.arange(len(y)) != i
            b, *_ = np.linalg.lstsq(matrix[keep], y[keep], rcond=None)
            errors.append(y[i] - matrix[i] @ b)
        press = float(np.sum(np.square(errors)))
        sst = float(np.sum((y - y.mean()) ** 2))
        assert fit.statistics["press"] == pytest.approx(press, rel=1e-9)
        assert fit.statistics["pred_r_squared"] == pytest.approx(1 - press / sst, rel=1e-9)


def test_r2_and_adjusted_r2(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y)
    n, p = len(y), len(fit.model.terms)
    sse = float(np.sum(fit.diagnostics["residual"] ** 2))
    sst = float(np.sum((y - y.mean()) ** 2))
    assert fit.statistics["r_squared"] == pytest.approx(1 - sse / sst, rel=1e-12)
    assert fit.statistics["adj_r_squared"] == pytest.approx(
        1 - (sse / (n - p)) / (sst / (n - 1)), rel=1e-12
    )


def test_lack_of_fit_detects_cubic_truth_not_quadratic(ccd):
    x = ccd.to_numpy()
    quadratic_p, cubic_p = [], []
    for seed in range(20):
        noise = np.random.default_rng(seed).normal(0.0, NOISE_SD, len(x))
        y = evaluate(TRUE_QUADRATIC, x) + noise
        quadratic_p.append(fit_response_surface(ccd, y, eliminate=False).statistics[
            "lack_of_fit_p"])
        cubic = y + 4.0 * x[:, 0] * x[:, 1] * x[:, 2]  # invisible to a quadratic model
        cubic_p.append(fit_response_surface(ccd, cubic, eliminate=False).statistics[
            "lack_of_fit_p"])
    assert max(cubic_p) < 0.05
    # under a true quadratic the p-value is uniform: P(5 or more of 20 below 0.05) = 0.3%
    assert sum(p < 0.05 for p in quadratic_p) <= 4


def test_anova_table_is_consistent(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y)
    table = fit.anova
    assert list(table.columns) == ["sum_sq", "df", "mean_sq", "F", "p"]
    terms = [label for label in fit.coefficients.index if label != "Intercept"]
    assert list(table.index) == ["Model"] + terms + ["Residual", "Lack of fit", "Pure error",
                                                     "Total"]
    assert table.loc["Model", "df"] + table.loc["Residual", "df"] == table.loc["Total", "df"]
    assert table.loc["Model", "sum_sq"] + table.loc["Residual", "sum_sq"] == pytest.approx(
        table.loc["Total", "sum_sq"])
    assert table.loc["Lack of fit", "df"] + table.loc["Pure error", "df"] == table.loc[
        "Residual", "df"]
    assert table.loc["Lack of fit", "sum_sq"] + table.loc["Pure error", "sum_sq"] == (
        pytest.approx(table.loc["Residual", "sum_sq"]))
    assert table.loc["Pure error", "df"] == 5  # six centre replicates
    # F of a one-df term is t squared, with the same p-value
    np.testing.assert_allclose(table.loc[terms, "F"], fit.coefficients.loc[terms, "t"] ** 2)
    np.testing.assert_allclose(table.loc[terms, "p"], fit.coefficients.loc[terms, "p"])


def test_partial_sums_of_squares_match_statsmodels_type_3(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y, eliminate=False)
    data = coded.assign(y=y)
    pairs = [f"{a}:{b}" for a, b in itertools.combinations(FACTORS, 2)]
    squares = [f"I({a}**2)" for a in FACTORS]
    formula = "y ~ " + " + ".join(list(FACTORS) + pairs + squares)
    reference = anova_lm(smf.ols(formula, data).fit(), typ=3)
    for name in FACTORS:
        assert fit.anova.loc[name, "sum_sq"] == pytest.approx(reference.loc[name, "sum_sq"])
        assert fit.anova.loc[f"{name}^2", "sum_sq"] == pytest.approx(
            reference.loc[f"I({name} ** 2)", "sum_sq"])
    for a, b in itertools.combinations(FACTORS, 2):
        assert fit.anova.loc[f"{a}*{b}", "sum_sq"] == pytest.approx(
            reference.loc[f"{a}:{b}", "sum_sq"])


def test_prediction_interval_matches_statsmodels(quadratic_data):
    coded, y = quadratic_data
    x = coded.to_numpy()
    new = np.array([[0.3, -0.7, 0.1, 0.9, -0.2], [1.5, 0.0, -1.0, 0.4, 0.4]])
    for eliminate in (False, True):
        fit = fit_response_surface(coded, y, eliminate=eliminate)
        reference = sm.OLS(y, columns_of(x, fit.model.terms)).fit()
        frame = reference.get_prediction(columns_of(new, fit.model.terms)).summary_frame(
            alpha=0.05)
        mine = fit.model.predict(pd.DataFrame(new, columns=FACTORS))
        np.testing.assert_allclose(mine["mean"], frame["mean"], rtol=1e-12)
        np.testing.assert_allclose(mine["pi_lower"], frame["obs_ci_lower"], rtol=1e-10)
        np.testing.assert_allclose(mine["pi_upper"], frame["obs_ci_upper"], rtol=1e-10)
        # a wider level gives a wider interval, with the t quantile of the residual df
        wide = fit.model.predict(new, level=0.99)
        ratio = (wide["pi_upper"] - wide["mean"]) / (mine["pi_upper"] - mine["mean"])
        df = fit.model.residual_df
        np.testing.assert_allclose(ratio, stats.t.ppf(0.995, df) / stats.t.ppf(0.975, df))


def test_log_transform_fits_log_response_and_back_transforms(ccd):
    x = ccd.to_numpy()
    rng = np.random.default_rng(5)
    log_y = 3.0 + 0.4 * x[:, 0] - 0.2 * x[:, 2] + 0.1 * x[:, 0] ** 2 + rng.normal(0, 0.05, len(x))
    fit = fit_response_surface(ccd, np.exp(log_y), transform="log", eliminate=False)
    on_log = fit_response_surface(ccd, log_y, eliminate=False)
    np.testing.assert_allclose(fit.model.coefficients, on_log.model.coefficients, rtol=1e-10)
    point = np.array([[0.5, 0.0, -0.5, 0.0, 0.0]])
    mine, reference = fit.model.predict(point), on_log.model.predict(point)
    for column in ("mean", "pi_lower", "pi_upper"):
        np.testing.assert_allclose(mine[column], np.exp(reference[column]), rtol=1e-12)
    assert fit.model.to_dict()["transform"] == {"name": "log", "lambda": None}


def test_boxcox_lambda_is_estimated_from_the_model(ccd):
    x = ccd.to_numpy()
    rng = np.random.default_rng(8)
    z = 40.0 + 6.0 * x[:, 0] + 4.0 * x[:, 1] - 1.5 * x[:, 0] ** 2 + rng.normal(0, 0.3, len(x))
    y = special.inv_boxcox(z, 0.5)  # the true lambda is 0.5
    fit = fit_response_surface(ccd, y, transform="boxcox")
    lam = fit.model.transform.lam
    assert lam == pytest.approx(0.5, abs=0.2)
    # lambda maximises the profile log-likelihood of the full quadratic model
    matrix = columns_of(x, quadratic_terms(5))

    def log_likelihood(value):
        zz = stats.boxcox(y, lmbda=value)
        b, *_ = np.linalg.lstsq(matrix, zz, rcond=None)
        sse = np.sum((zz - matrix @ b) ** 2)
        return -0.5 * len(y) * np.log(sse / len(y)) + (value - 1) * np.sum(np.log(y))

    grid = np.linspace(-2, 2, 401)
    assert log_likelihood(lam) >= max(map(log_likelihood, grid)) - 1e-9
    # fitted values on the natural scale are close to the data
    np.testing.assert_allclose(fit.diagnostics["fitted"], y, rtol=0.05)


def test_diagnostics_columns_and_statistics_keys(quadratic_data):
    coded, y = quadratic_data
    fit = fit_response_surface(coded, y)
    assert list(fit.diagnostics.columns) == ["observed", "fitted", "residual", "leverage",
                                             "studentized_residual", "cooks_distance"]
    influence = sm.OLS(y, columns_of(coded.to_numpy(), fit.model.terms)).fit().get_influence()
    np.testing.assert_allclose(fit.diagnostics["cooks_distance"], influence.cooks_distance[0])
    assert fit.statistics["max_cooks_distance"] == fit.diagnostics["cooks_distance"].max()
    assert 0.0 <= fit.statistics["normality_p"] <= 1.0
    assert set(fit.statistics) == {
        "n_runs", "n_terms", "residual_df", "residual_sd", "r_squared", "adj_r_squared",
        "press", "pred_r_squared", "lack_of_fit_f", "lack_of_fit_p", "lack_of_fit_df",
        "pure_error_df", "pure_error_sd", "normality_p", "max_abs_studentized_residual",
        "max_cooks_distance", "seed_sd", "within_seed_sd", "fresh_seed_sd", "fresh_seed_df",
        "within_seed_df", "lack_of_fit_supported",
    }
    centre = (coded.to_numpy() == 0.0).all(axis=1)
    assert fit.statistics["pure_error_sd"] == pytest.approx(np.std(y[centre], ddof=1),
                                                            rel=1e-12)


def test_no_replicates_means_no_lack_of_fit_test():
    design = central_composite({name: (0.0, 1.0) for name in FACTORS}, center_points=1)
    coded = coded_factors(design)
    y = evaluate(TRUE_QUADRATIC, coded.to_numpy()) + np.random.default_rng(1).normal(
        size=len(coded))
    fit = fit_response_surface(coded, y)
    assert np.isnan(fit.statistics["lack_of_fit_p"])
    assert fit.statistics["pure_error_df"] == 0
    assert np.isnan(fit.statistics["pure_error_sd"])
    assert fit.model.to_dict()["statistics"]["lack_of_fit_p"] is None


@pytest.mark.parametrize(
    ("change", "parameter"),
    [
        ({"response": "negative"}, "response"),
        ({"response": "short"}, "response"),
        ({"response": "nan"}, "response"),
        ({"transform": "sqrt"}, "transform"),
        ({"p_to_remove": 0.0}, "p_to_remove"),
        ({"coded": "cube_only"}, "coded"),
        ({"coded": "few_runs"}, "coded"),
        ({"coded": "array"}, "coded"),
    ],
)
def test_bad_input(quadratic_data, change, parameter):
    coded, y = quadratic_data
    kwargs = {"transform": "log"} if change.get("response") == "negative" else {}
    kwargs |= {k: v for k, v in change.items() if k in ("transform", "p_to_remove")}
    y = {"negative": y - 200.0, "short": y[:-1], "nan": np.where(np.arange(len(y)) == 3,
                                                                   np.nan, y)}.get(
        change.get("response"), y)
    coded = {"cube_only": coded.iloc[:32], "few_runs": coded.iloc[:20],
             "array": coded.to_numpy()}.get(change.get("coded"), coded)
    if change.get("coded") in ("cube_only", "few_runs"):
        y = y[: len(coded)]
    with pytest.raises(InputError) as info:
        fit_response_surface(coded, y, **kwargs)
    assert info.value.parameter == parameter


def test_factor_ranges_must_cover_the_factors_in_order(quadratic_data):
    coded, y = quadratic_data
    ranges = {name: (0.0, 1.0) for name in reversed(FACTORS)}
    with pytest.raises(InputError, match="factor_ranges"):
        fit_response_surface(coded, y, factor_ranges=ranges)
    with pytest.raises(InputError, match=r"factors\['x1'\]"):
        fit_response_surface(coded, y, factor_ranges=dict.fromkeys(FACTORS, (1.0, 0.0)))
