"""Pairs whose signatures do not add: the measured interaction in the pair fit.

Known answers: a residual made exactly of two signatures and their bilinear interaction
is fitted back to its levels with chi-square 0; the fit's chi-square is the minimum of
a brute-force grid over both levels; a zero interaction gives the additive fit; on
synthetic cases with a strong interaction the pair is named with its levels inside
their intervals; an interaction that cannot be used is said so.
"""

import numpy as np
import pytest

from bpmpipe.effects.registry import PHYSICAL
from bpmpipe.effects.signature import Signature
from bpmpipe.gap import synthetic
from bpmpipe.gap.attribute import attribute
from bpmpipe.gap.fit import excess_pairs, fit_pair, fit_pairs
from bpmpipe.gap.residual import normal_draws
from bpmpipe.gap.where import discrepancy

F = 6
NAMES = tuple(f"f{k}" for k in range(F))


def _signature(name, levels, change, cov=None):
    levels = np.asarray(levels, float)
    cov = np.zeros((len(levels), F, F)) if cov is None else cov
    return Signature(name, PHYSICAL, NAMES, levels, np.asarray(change, float), cov,
                     np.ones(F), 5)


def _interaction(a, b, slope, cov=None):
    """The "a+b" signature measured at (a, b) = (0.5, 0.25) of a bilinear interaction
    ``slope`` eta1 eta2."""
    product = 0.5 * 0.25
    cov = np.zeros((1, F, F)) if cov is None else cov[None] * product**2
    return _signature(f"{a}+{b}", [product], (product * slope)[None], cov)


def _world(seed):
    """Two exact single signatures, non-linear between their nodes, and a slope."""
    rng = np.random.default_rng(seed)
    first = _signature("a", [0.25, 0.5, 1.0], np.cumsum(rng.normal(size=(3, F)), axis=0))
    second = _signature("b", [0.25, 0.5], np.cumsum(rng.normal(size=(2, F)), axis=0))
    return rng, first, second, 4.0 * rng.normal(size=F)


def _truth(first, second, slope, eta1, eta2):
    return first.at(eta1)[0] + second.at(eta2)[0] + eta1 * eta2 * slope


def test_a_residual_made_of_a_pair_and_its_interaction_is_fitted_back_exactly():
    """Noise-free residual s1(0.7) + s2(0.3) + 0.21 c, identity covariance: the levels
    come back to 1e-6 and chi-square to 1e-9; the additive fit leaves a misfit."""
    _, first, second, slope = _world(3)
    r = _truth(first, second, slope, 0.7, 0.3)
    cov = np.eye(F)
    fit = fit_pair(r, cov, first, second, interval=False,
                   interaction=_interaction("a", "b", slope))
    assert fit.eta == pytest.approx((0.7, 0.3), abs=1e-6)
    assert fit.chi2 < 1e-9
    assert fit.mean == pytest.approx(r, abs=1e-6)
    additive = fit_pair(r, cov, first, second, interval=False)
    assert additive.chi2 > 0.1


@pytest.mark.parametrize("seed", range(6))
def test_the_pair_fit_is_the_minimum_of_a_brute_force_grid(seed):
    """With exact signatures (no signature noise, so the weight is fixed) the fit's
    chi-square is the minimum over a 201 x 201 grid of both levels, to the grid's
    resolution (it is never above the grid's minimum by more than 1e-9)."""
    rng, first, second, slope = _world(10 + seed)
    r = _truth(first, second, slope, rng.uniform(0, 1.0), rng.uniform(0, 0.5)) \
        + 0.3 * rng.normal(size=F)
    cov = np.diag(rng.uniform(0.5, 2.0, F))
    weight = np.linalg.inv(cov)
    fit = fit_pair(r, cov, first, second, interval=False,
                   interaction=_interaction("a", "b", slope))
    x, y = np.linspace(0, 1.0, 201), np.linspace(0, 0.5, 201)
    s1 = np.array([first.at(v)[0] for v in x])
    s2 = np.array([second.at(v)[0] for v in y])
    d = r - (s1[:, None] + s2[None] + x[:, None, None] * y[None, :, None] * slope)
    assert fit.chi2 <= np.einsum("xyf,fg,xyg->xy", d, weight, d).min() + 1e-9


def test_a_zero_interaction_gives_the_additive_fit():
    rng, first, second, _ = _world(5)
    r = _truth(first, second, np.zeros(F), 0.4, 0.2) + 0.2 * rng.normal(size=F)
    cov = np.eye(F)
    zero = fit_pair(r, cov, first, second, interval=False,
                    interaction=_interaction("a", "b", np.zeros(F)))
    additive = fit_pair(r, cov, first, second, interval=False)
    assert zero.eta == pytest.approx(additive.eta, abs=1e-12)
    assert zero.chi2 == pytest.approx(additive.chi2, rel=1e-12)


def test_the_interaction_uncertainty_enters_the_fit_covariance():
    """At the fitted levels the signatures' covariance holds (eta1 eta2)^2 C_c."""
    _, first, second, slope = _world(7)
    cov_c = 0.3 * np.eye(F)
    joint = _interaction("a", "b", slope, cov=cov_c)
    r = _truth(first, second, slope, 0.6, 0.4)
    fits = fit_pairs(r[None], np.eye(F)[None], first, second, joint)
    eta1, eta2 = fits.eta[0]
    assert fits.noise[0] == pytest.approx((eta1 * eta2) ** 2 * cov_c, rel=1e-9)


def test_the_profile_statistic_is_zero_at_the_fit_with_an_interaction():
    _, first, second, slope = _world(8)
    joint = _interaction("a", "b", slope)
    r = _truth(first, second, slope, 0.55, 0.35)
    fits = fit_pairs(r[None], np.eye(F)[None], first, second, joint)
    excess = excess_pairs(r[None], fits, first, second, fits.eta[0], joint)
    assert excess == pytest.approx(np.zeros((1, 2)), abs=1e-9)


def _interacting_case(lib, a, b, seed, strength=1.2):
    """A case with effects a and b at 0.8 of their largest levels and a bilinear
    interaction of norm ``strength`` x the full effect norm at both largest levels, with
    the "a+b" signature measured at half both largest levels on paired seeds."""
    rng = np.random.default_rng(seed)
    ma, mb = lib.max_level[a], lib.max_level[b]
    direction = strength * synthetic.FULL_NORM * lib.noise_sd() * rng.normal(size=len(
        lib.features)) / np.sqrt(len(lib.features))
    truth = {a: 0.8 * ma, b: 0.8 * mb}
    extra = direction * (0.8 * 0.8)
    lab, model = synthetic.case(lib, rng, truth, out_of_library=extra)
    product = (0.5 * ma) * (0.5 * mb)
    scatter = synthetic.PAIRED_SCATTER**2 * lib.seed_cov
    diffs = direction * 0.25 + normal_draws(rng, scatter, lib.seeds)
    joint = Signature(f"{a}+{b}", PHYSICAL, lib.features, [product],
                      diffs.mean(axis=0)[None], (np.cov(diffs, rowvar=False)
                                                  / lib.seeds)[None], lib.scale, lib.seeds,
                      {"interaction_levels": [0.5 * ma, 0.5 * mb]})
    return lab, model, joint, truth


def test_an_interacting_pair_is_named_with_its_levels_in_their_intervals():
    """Three cases of a strongly interacting pair: with the measured interaction the
    pair is named every time, the interaction is recorded in the pair's row, and at
    least 4 of the 6 levels lie inside their 90 % intervals (5.4 expected)."""
    lib = synthetic.library(11, replicates=5)
    inside = 0
    for k, (a, b) in enumerate((("effect_0", "effect_2"), ("effect_1", "effect_3"),
                                ("effect_2", "effect_4"))):
        lab, model, joint, truth = _interacting_case(lib, a, b, 70 + k)
        gap = discrepancy(lab, lib.features, model, [lib.artefact])
        result = attribute(gap.residual, [*lib.signatures, joint], seed=k, draws=79)
        assert result.kind == "pair" and set(result.verdict.split("+")) == set(truth)
        top = result.pairs[0]
        assert top["interaction"]["levels"] == joint.attrs["interaction_levels"]
        assert not any(c["what"] == "pairs" for c in result.cannot_conclude)
        for effect, interval in zip(top["effect"].split("+"), top["interval"], strict=True):
            inside += interval[0] <= truth[effect] <= interval[1]
    assert inside >= 4


def test_an_interaction_that_cannot_be_used_is_said_so():
    """The same strongly interacting pair without a usable interaction (one of an effect
    the library lacks, one missing a feature): both are left out with their reasons, the
    pair is fitted as a sum with additivity said to be assumed, and the joint change,
    which no sum fits, comes out ``unexplained``, where the measured interaction names
    the pair."""
    lib = synthetic.library(11, replicates=5)
    lab, model, joint, truth = _interacting_case(lib, "effect_0", "effect_2", 80)
    gap = discrepancy(lab, lib.features, model, [lib.artefact])
    named = attribute(gap.residual, [*lib.signatures, joint], seed=0, draws=79)
    assert named.kind == "pair" and set(named.verdict.split("+")) == set(truth)
    stranger = Signature("effect_0+effect_9", PHYSICAL, joint.features, joint.levels,
                         joint.change, joint.change_cov, joint.base, joint.seeds)
    partial = joint.select(lib.features[:-1])
    partial.effect = "effect_0+effect_2"
    result = attribute(gap.residual, [*lib.signatures, stranger, partial], seed=0, draws=79)
    reasons = {c["what"]: c["reason"] for c in result.cannot_conclude}
    assert "not two physical effects of the library" in reasons["effect_0+effect_9"]
    assert f"does not determine {lib.features[-1]}" in reasons["effect_0+effect_2"]
    assert "additivity assumed" in reasons["pairs"]
    assert result.kind == "unexplained"
