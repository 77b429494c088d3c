"""Where: per-feature standardized discrepancies, the model-form rule, Holm, and every
feature either tested or listed with a reason."""

import json

import numpy as np
import pytest
from scipy.stats import t as student_t
from statsmodels.stats.multitest import multipletests

from bpmpipe.effects.signature import Signature
from bpmpipe.errors import InputError
from bpmpipe.gap.plots import plot_gap_map
from bpmpipe.gap.where import (
    discrepancy,
    family_variance,
    holm,
    independent_names,
    model_form_variance,
)


def test_holm_hand_example():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 -> running
    # maximum 0.02, 0.03, 0.06, 0.06
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])
    p = np.random.default_rng(2).uniform(0, 0.2, 12)
    np.testing.assert_allclose(holm(p), multipletests(p, method="holm")[1])


def test_z_by_hand():
    lab = {"peak_pa": {"mean": 10.0, "sd": 2.0, "n": 4}}
    gap = discrepancy(lab, ["peak_pa"], [[7.0], [9.0]])
    (row,) = gap.rows
    # v_lab / n = 4 / 4 = 1, v_model / seeds = 2 / 2 = 1: z = 2 / sqrt(2);
    # Welch-Satterthwaite df = 2^2 / (1^2 / 3 + 1^2 / 1) = 3
    assert row["z"] == pytest.approx(2 / np.sqrt(2))
    assert row["df"] == pytest.approx(3.0)
    assert row["p"] == pytest.approx(2 * student_t.sf(2 / np.sqrt(2), 3))
    assert row["stage"] == "peak" and row["test"] == "ucs|triaxial"


def _artefact(name, levels, change, kind="numerical"):
    change = np.atleast_2d(np.asarray(change, float)).T
    k, f = change.shape
    return Signature(name, kind, ("peak_pa",)[:f], levels, change, np.zeros((k, f, f)),
                     np.ones(f), 5)


def test_model_form_rule():
    resolution = _artefact("resolution", [0.5, 1.0], [1.0, 3.0])
    rate = _artefact("loading_rate", [1.0, 3.0], [-0.5, 0.2])
    # resolution at plausible 0.75: nodes 1.0 (at 0.5) and 2.0 (at 0.75) -> 2; the
    # loading rate over its whole range: the largest is |-0.5| -> v = 2^2 + 0.5^2
    var, covered = model_form_variance(["peak_pa", "bts_pa"], [resolution, rate],
                                       {"resolution": 0.75})
    np.testing.assert_allclose(var, [4.25, 0.0])
    assert covered == [["resolution", "loading_rate"], []]
    with pytest.raises(InputError, match="numerical"):
        model_form_variance(["peak_pa"], [_artefact("flaws", [1.0], [1.0], "physical")])


def test_an_artefact_that_did_not_determine_a_feature_adds_nothing_to_it():
    rate = _artefact("loading_rate", [1.0, 3.0], [float("nan"), float("nan")])
    resolution = _artefact("resolution", [1.0], [2.0])
    var, covered = model_form_variance(["peak_pa"], [rate, resolution])
    np.testing.assert_allclose(var, [4.0])
    assert covered == [["resolution"]]


def test_family_variance_by_hand():
    # member a: changes 1, 3 on two packings -> mean 2, variance of the mean 2 / 2 = 1:
    #   4 - 1 = 3; member b: 0.5, -0.5 -> 0 - 0.25 < 0 -> 0; member c: one packing only
    #   (NaN on the other) determines nothing.  v = (3 + 0) / 2 on feature 0; feature 1
    #   no member determined -> 0
    nan = float("nan")
    var = family_variance([[[1.0, nan], [3.0, nan]], [[0.5, nan], [-0.5, nan]],
                           [[nan, 1.0], [7.0, nan]]])
    np.testing.assert_allclose(var, [1.5, 0.0])
    assert family_variance([]).shape == (0,)


def test_the_family_term_enters_z_beside_the_artefacts():
    lab = {"peak_pa": {"mean": 10.0, "sd": 2.0, "n": 4}}
    gap = discrepancy(lab, ["peak_pa"], [[7.0], [9.0]],
                      artefacts=[_artefact("resolution", [1.0], [1.0])],
                      family={"peak_pa": 2.0})
    (row,) = gap.rows
    # 1 (lab) + 1 (seeds) + 1 (artefact) + 2 (family): z = 2 / sqrt(5)
    assert (row["var_artefacts"], row["var_family"], row["var_form"]) == (1.0, 2.0, 3.0)
    assert row["z"] == pytest.approx(2 / np.sqrt(5))
    assert row["form_from"] == ["resolution", "solution family"]
    assert gap.residual.form_var.tolist() == [3.0]
    for bad in ({"peak_pa": -1.0}, {"peak_pa": float("nan")}, {"peak_pa": None},
                {"peak_pa": 1.0, "peak": 1.0}, np.array([1.0])):
        with pytest.raises(InputError, match="family"):
            discrepancy(lab, ["peak_pa"], [[7.0], [9.0]], family=bad)


def test_model_form_enters_z():
    lab = {"peak_pa": {"mean": 10.0, "sd": 2.0, "n": 4}}
    gap = discrepancy(lab, ["peak_pa"], [[7.0], [9.0]],
                      artefacts=[_artefact("resolution", [1.0], [1.0])])
    assert gap.rows[0]["var_form"] == 1.0
    assert gap.rows[0]["z"] == pytest.approx(2 / np.sqrt(3))


def test_every_feature_tested_or_listed_with_reason():
    lab = {"peak_pa": {"mean": 1.0, "sd": 0.1, "n": 3},
           "young_pa": {"mean": 2.0, "sd": None, "n": 1},
           "poisson": {"mean": 0.2, "sd": 0.01, "n": 1},
           "bts_pa": {"mean": 3.0, "sd": 0.1, "n": 3},
           "ucs": {"mean": 1.0, "sd": 0.1, "n": 3},
           "rounding": {"mean": 0.5, "sd": 0.0, "n": 3},
           "toe_fraction": {"mean": None, "sd": None, "n": 3},
           "sigma_ci_pa": {"mean": 5.0, "sd": 0.1, "n": 3}}
    names = ["peak_pa", "young_pa", "poisson", "rounding", "toe_fraction", "sigma_ci_pa"]
    seeds = np.array([[1.1, 2.0, 0.21, 0.5, 0.1, np.nan],
                      [1.2, 2.1, 0.22, 0.5, 0.1, 5.0],
                      [1.0, 2.2, 0.20, 0.5, 0.1, np.nan]])
    gap = discrepancy(lab, names, seeds)
    reasons = {c["feature"]: c["reason"] for c in gap.cannot_conclude}
    tested = {r["feature"] for r in gap.rows}
    assert tested == {"peak_pa", "poisson"}
    assert "single replicate with no stated sd" in reasons["young_pa"]
    assert "absent from the model" in reasons["bts_pa"]
    assert "not a comparable feature" in reasons["ucs"]
    assert "no uncertainty" in reasons["rounding"]
    assert "absent from the lab" in reasons["toe_fraction"]
    assert "at least 2" in reasons["sigma_ci_pa"]
    assert tested | set(reasons) == set(lab) | set(names)
    # a stated sd of a single value is known: infinite df on the lab side
    poisson = next(r for r in gap.rows if r["feature"] == "poisson")
    assert poisson["var_lab"] == pytest.approx(1e-4)
    json.dumps(gap.to_json())


def test_functions_of_others_are_left_out_of_the_residual():
    names = ["toe_fraction", "strain_at_peak", "peak_pa", "young_pa", "secant_over_tangent",
             "triaxial_10MPa:secant_over_tangent", "triaxial_10MPa:poisson"]
    assert independent_names(names) == names[:4] + ["triaxial_10MPa:secant_over_tangent",
                                                    "triaxial_10MPa:poisson"]
    rng = np.random.default_rng(3)
    lab = {n: {"mean": 1.0, "sd": 0.1, "n": 3} for n in names}
    gap = discrepancy(lab, names, 1.0 + 0.1 * rng.normal(size=(5, len(names))))
    assert "secant_over_tangent" not in gap.residual.names
    assert [r["function_of_others"] for r in gap.rows].count(True) == 1
    assert gap.rows[-1]["test"] == "triaxial_10MPa"


def test_family_wise_error_of_holm_on_null_data():
    """No gap, 10 features, 3 replicates, 5 seeds: the family-wise false alarms of the
    Holm-corrected t tests stay at or below alpha = 0.05 (400 replications: the
    binomial 99.9 % bound at 0.05 is 0.083)."""
    rng = np.random.default_rng(7)
    names = ["peak_pa", "strain_at_peak", "young_pa", "poisson", "toe_fraction",
             "tangent_profile_10", "tangent_profile_90", "rounding", "sigma_ci_pa", "bts_pa"]
    alarms = 0
    for _ in range(400):
        lab_draws = rng.normal(size=(3, 10))
        lab = {n: {"mean": lab_draws[:, i].mean(), "sd": lab_draws[:, i].std(ddof=1), "n": 3}
               for i, n in enumerate(names)}
        alarms += bool(discrepancy(lab, names, rng.normal(size=(5, 10))).significant())
    assert alarms / 400 <= 0.083


def test_gap_map_plot(tmp_path):
    lab = {"peak_pa": {"mean": 10.0, "sd": 0.2, "n": 4},
           "young_pa": {"mean": 5.0, "sd": None, "n": 1}}
    gap = discrepancy(lab, ["peak_pa", "young_pa"], [[7.0, 5.0], [7.2, 5.1], [7.1, 4.9]])
    path = plot_gap_map(gap, tmp_path / "gap_map.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert gap.significant() == ["peak_pa"]


def test_bad_model_seeds_shape():
    with pytest.raises(InputError, match="model_seeds"):
        discrepancy({}, ["peak_pa", "young_pa"], np.ones((3, 1)))
