"""Which effect: the attribution on synthetic signature vectors with a known answer."""

import json

import numpy as np
import pytest

from bpmpipe.effects.signature import Signature
from bpmpipe.errors import InputError
from bpmpipe.gap import synthetic
from bpmpipe.gap.attribute import attribute
from bpmpipe.gap.where import discrepancy

#: bootstrap draws in these tests (the gap test's smallest p is 2 / 80 < alpha)
DRAWS = 79


@pytest.fixture(scope="module")
def lib():
    return synthetic.library(11, replicates=5)


def _diagnose(lib, seed, effects=None, outside=None, signatures=None):
    rng = np.random.default_rng(seed)
    lab, model = synthetic.case(lib, rng, effects, outside)
    gap = discrepancy(lab, lib.features, model, [lib.artefact])
    return attribute(gap.residual, signatures or lib.signatures, seed=seed, draws=DRAWS)


def test_single_effect_is_found_with_its_level(lib):
    for seed, name in ((13, "effect_0"), (2, "effect_3")):
        eta = 0.7 * lib.max_level[name]
        result = _diagnose(lib, seed, {name: eta})
        assert result.verdict == name and result.kind == "effect"
        top = result.ranking[0]
        assert top["effect"] == name
        assert top["interval"][0] <= eta <= top["interval"][1]
        assert "best explains" in result.statement and "cause" not in result.statement


def test_pair_is_found(lib):
    effects = {"effect_1": 0.9 * lib.max_level["effect_1"],
               "effect_4": 0.9 * lib.max_level["effect_4"]}
    result = _diagnose(lib, 3, effects)
    assert result.kind == "pair"
    assert set(result.verdict.split("+")) == set(effects)
    assert result.pairs[0]["improvement_p"] < 0.05
    assert "together best explain" in result.statement


def test_control_is_none(lib):
    result = _diagnose(lib, 4)
    assert result.verdict == "none" and result.effects == []
    assert result.tests["gap_p"] >= 0.05


def test_out_of_library_is_unexplained(lib):
    rng = np.random.default_rng(5)
    change = synthetic.out_of_library_change(lib, rng, synthetic.FULL_NORM)
    result = _diagnose(lib, 5, outside=change)
    assert result.verdict == "unexplained"
    assert any(c["what"] == "attribution" for c in result.cannot_conclude)


def _twin(lib):
    """effect_0 and a near-copy on the lab's features (cosine 0.995) that differs
    strongly on a feature the lab data do not hold (sigma_cc_pa)."""
    features = (*lib.features, "sigma_cc_pa")
    first = lib.signatures[0]
    rng = np.random.default_rng(9)
    twins = []
    for name, sign in (("effect_0", 1.0), ("twin", -1.0)):
        bend = 1.0 + (0.1 * rng.normal(size=len(lib.features)) if sign < 0 else 0.0)
        change = np.column_stack([first.change * bend, sign * 3.0 * first.levels])
        cov = np.zeros((2, 16, 16))
        cov[:, :15, :15] = first.change_cov
        cov[:, 15, 15] = 0.01
        twins.append(Signature(name, "physical", features, first.levels, change, cov,
                               np.append(first.base, 1.0), first.seeds))
    return twins


def test_near_collinear_effects_are_indistinguishable_with_the_separating_test(lib):
    twins = _twin(lib)
    cos = np.dot(*[t.change[-1, :15] / lib.noise_sd() for t in twins]) / np.prod(
        [np.linalg.norm(t.change[-1, :15] / lib.noise_sd()) for t in twins])
    assert cos > 0.99
    result = _diagnose(lib, 16, {"effect_0": 0.7 * lib.max_level["effect_0"]},
                       signatures=twins)
    assert result.kind == "indistinguishable"
    assert set(result.effects) == {"effect_0", "twin"}
    (tie,) = result.indistinguishable
    (separation,) = tie["separated_by"]
    assert separation["feature"] == "sigma_cc_pa" and not separation["measured"]
    assert separation["test"] == "ucs|triaxial"
    assert "would separate" in result.statement


def test_same_seed_same_result_and_json(lib):
    effects = {"effect_2": 0.6 * lib.max_level["effect_2"]}
    first, again = _diagnose(lib, 7, effects), _diagnose(lib, 7, effects)
    assert json.dumps(first.to_json()) == json.dumps(again.to_json())
    text = json.loads(json.dumps(first.to_json()))
    assert {"verdict", "ranking", "indistinguishable", "cannot_conclude"} <= set(text)
    assert {"effect", "criterion", "eta", "interval", "indistinguishable"} <= set(
        text["ranking"][0])


def test_numerical_artefacts_are_never_offered(lib):
    result = _diagnose(lib, 8, {"effect_0": 0.8 * lib.max_level["effect_0"]},
                       signatures=[*lib.signatures, lib.artefact])
    assert "resolution" not in [r["effect"] for r in result.ranking]
    assert any(c["what"] == "resolution" and "numerical" in c["reason"]
               for c in result.cannot_conclude)


def test_feature_sets_that_do_not_match(lib):
    rng = np.random.default_rng(10)
    lab, model = synthetic.case(lib, rng)
    residual = discrepancy(lab, lib.features, model).residual
    short = [s.select(lib.features[:-2]) for s in lib.signatures]
    result = attribute(residual, short, draws=DRAWS)
    left_out = {c["what"] for c in result.cannot_conclude}
    assert set(lib.features[-2:]) <= left_out
    assert result.settings["features"] == list(lib.features[:-2])
    other = [Signature("x", "physical", ("sigma_cc_pa",), [1.0], [[1.0]], [[[0.1]]], [1.0], 5)]
    with pytest.raises(InputError, match="must share features"):
        attribute(residual, other, draws=DRAWS)
    with pytest.raises(InputError, match="physical"):
        attribute(residual, [lib.artefact], draws=DRAWS)
    with pytest.raises(InputError, match="no feature could be compared"):
        attribute(None, lib.signatures, draws=DRAWS)
    with pytest.raises(InputError, match="bootstrap draws"):
        attribute(residual, lib.signatures, draws=19)
    with pytest.raises(InputError, match="one signature per effect"):
        attribute(residual, [lib.signatures[0]] * 2, draws=DRAWS)


def test_single_replicate_without_sd_cannot_conclude(lib):
    rng = np.random.default_rng(12)
    lab, model = synthetic.case(lib, rng)
    lab["peak_pa"] = {"mean": lab["peak_pa"]["mean"], "sd": None, "n": 1}
    lab["young_pa"] = {"mean": lab["young_pa"]["mean"], "sd": lab["young_pa"]["sd"], "n": 1}
    gap = discrepancy(lab, lib.features, model)
    assert "peak_pa" not in gap.residual.names
    assert {"feature": "peak_pa", "reason": "a single replicate with no stated sd"} in (
        gap.cannot_conclude)
    # a stated sd of a single value is kept as known in the bootstrap
    young = gap.residual.names.index("young_pa")
    assert not gap.residual.lab_replicated[young] and gap.residual.lab_n[young] == 1
    first, again = (attribute(gap.residual, lib.signatures, draws=DRAWS).to_json()
                    for _ in range(2))
    assert first == again


def test_batched_interpolation_matches_signature_at(lib):
    from bpmpipe.gap.fit import _Nodes

    sig = lib.signatures[2]
    eta = np.array([0.0, 0.3, 0.5, 0.77, 1.0]) * sig.max_level
    mean, cov = _Nodes(sig).at(eta)
    for k, level in enumerate(eta):
        expected_mean, expected_cov = sig.at(level)
        np.testing.assert_allclose(mean[k], expected_mean, rtol=1e-13)
        np.testing.assert_allclose(cov[k], expected_cov, rtol=1e-13)


def test_min_p_by_hand():
    from bpmpipe.gap.attribute import _min_p

    # four null draws and the observed (last): per-statistic p of each value is the
    # share of values >= it: first (0.2, 0.4, 0.6, 1.0, 0.8), second (1.0, 0.8, 0.6,
    # 0.4, 0.2); min (0.2, 0.4, 0.6, 0.4, 0.2): two of five are <= the observed 0.2
    first = np.array([5.0, 4.0, 3.0, 1.0, 2.0])
    second = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert _min_p(first, second) == pytest.approx(2 / 5)


def test_the_runner_up_is_the_next_single_effect_or_the_single_a_pair_beat():
    from types import SimpleNamespace

    from bpmpipe.gap.diagnose import _runner_up

    ranking = [{"effect": "flaws"}, {"effect": "heterogeneity"}, {"effect": "interlocking"}]
    assert _runner_up(SimpleNamespace(verdict="flaws", kind="effect", ranking=ranking)) \
        == "heterogeneity"
    assert _runner_up(SimpleNamespace(verdict="flaws+interlocking", kind="pair",
                                      ranking=ranking)) == "flaws"
    assert _runner_up(SimpleNamespace(verdict="flaws", kind="effect",
                                      ranking=ranking[:1])) is None
