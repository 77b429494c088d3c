"""Which effect of the library best explains the residual: ranking, tests and verdict.

Each physical effect's signature is fitted to the residual (:mod:`bpmpipe.gap.fit`);
its criterion is the likelihood-ratio statistic D = deviance(no effect) - deviance(fit).
Eta >= 0 puts the null on the boundary of the parameter space, so chi-square tables do
not hold for D (Self & Liang 1987); every null distribution below is a parametric
bootstrap that draws new lab replicates and new model seeds and estimates the
covariance again (:meth:`bpmpipe.gap.residual.Residual.simulate`), seeded.

1. *Gap*: no effect (r ~ N(0, C)).  Two statistics, the generalized chi-square
   r^T C^-1 r (any gap) and max_e D_e (a gap shaped like some effect), each with its
   bootstrap p; the gap is significant when the smaller p, calibrated on the same
   draws (min-P, Westfall & Young 1993), is below alpha.  Otherwise ``none``.
2. *Goodness of fit* of the best single effect e1: its remaining chi-square against
   its bootstrap under the fitted e1.
3. *A second effect*, always (nested test): the largest drop in deviance from e1 to a
   pair {e1, e2} (the sum of their signatures, plus their interaction where a ``+``
   signature measured it: :mod:`bpmpipe.gap.fit`) against the same drop over the
   bootstrap under the fitted e1.  Significant at alpha: the best pair is the verdict
   when its own fit is not rejected, ``unexplained`` otherwise.  Not significant and
   e1's fit rejected: ``unexplained``, a significant gap that no effect or pair of the
   library fits.  So a clean single effect is named a pair at most at rate alpha.
4. Otherwise e1 best explains the gap, unless a competitor e2 is
   *indistinguishable*: its own fit is not rejected and under it (bootstrap at its
   fitted level) a lead of e1 over e2 as large as observed is not rare (p >= alpha,
   the parametric-bootstrap test of non-nested models, Cox 1962, Williams 1970).  The
   set is reported with the feature where the two fitted signatures differ most in
   units of their own uncertainty, and the test that gives it.

Signature-based fault isolation (Gertler 1998, ch. 7): an effect is a direction in the
feature space; it is isolable only where the directions differ.  The wording is that an
effect *best explains* a gap, never that it causes it.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from bpmpipe.data.jsonable import plain
from bpmpipe.effects.registry import PHYSICAL
from bpmpipe.effects.signature import Signature
from bpmpipe.errors import InputError
from bpmpipe.gap.fit import (
    excess_many,
    excess_pairs,
    fit_many,
    fit_pair,
    fit_pairs,
    fit_single,
    interval_pair,
    interval_single,
    null_deviances,
)
from bpmpipe.gap.residual import normal_draws
from bpmpipe.gap.thresholds import ALPHA, BOOTSTRAP_DRAWS, INTERVAL_LEVEL, PROFILE_CUTOFF
from bpmpipe.gap.where import split_name, test_of
from bpmpipe.lab.comparable import BY_NAME

CRITERION = ("likelihood-ratio statistic D = deviance(no effect) - deviance(effect at its "
             "fitted eta), deviance = generalized chi-square + log det of the covariance")
#: rows of means simulated at once by gap_power (times its trials data sets: a block of
#: 10 x 200 over 30 features holds about 15 MB per covariance batch)
POWER_BLOCK = 10
PAIR_TEST = ("nested test of the best single e1 against the pairs containing it: the largest "
             "drop in deviance from e1 to a pair, against its parametric bootstrap under e1 at "
             "its fitted eta")


def _p(observed, draws):
    """Bootstrap p-value (1 + #{draws >= observed}) / (B + 1) (Davison & Hinkley 1997,
    eq. 4.11)."""
    return float((1 + np.sum(np.asarray(draws) >= observed)) / (len(draws) + 1))


def _min_p(*statistics):
    """The p-value of the smallest of several p-values, calibrated on the same draws
    (Westfall & Young 1993, min-P): each statistic's last entry is the observed one,
    the others its bootstrap draws under the null; every one of the B + 1 values gets
    its p within its statistic, and the observed min-p is ranked among all B + 1."""
    ranks = [np.array([np.mean(t >= value) for value in t]) for t in map(np.asarray,
                                                                           statistics)]
    smallest = np.min(ranks, axis=0)
    return float(np.mean(smallest <= smallest[-1]))


def _signatures(residual, signatures):
    """The physical signatures over the features they share with the residual, the
    measured interactions of pairs of them (``+`` signatures, by the pair's sorted
    names) and what was left out (numerical artefacts, missing features, interactions
    that cannot be used)."""
    cannot = []
    names = [s.effect for s in signatures]
    if len(set(names)) != len(names):
        raise InputError("signatures", names, "one signature per effect")
    physical, joint = [], []
    for sig in signatures:
        if sig.kind != PHYSICAL:
            cannot.append({"what": sig.effect, "reason": "a numerical artefact: part of "
                           "the model-form term, never offered as an explanation"})
        elif "+" in sig.effect:
            joint.append(sig)
        else:
            physical.append(sig)
    if not physical:
        raise InputError("signatures", names, "at least one physical effect's signature")
    shared = [n for n in residual.names if all(n in s.features for s in physical)]
    for name in residual.names:
        if name not in shared:
            lacking = [s.effect for s in physical if name not in s.features]
            cannot.append({"what": name, "reason": "not in the signature of "
                           + ", ".join(lacking) + ": left out of the attribution"})
    if not shared:
        raise InputError("signatures", names, "must share features with the residual "
                         f"({', '.join(residual.names)})")
    singles = {s.effect for s in physical}
    interactions = {}
    for sig in joint:
        pair = tuple(sorted(sig.effect.split("+")))
        lacking = [n for n in shared if not sig.determines(n)]
        if len(pair) != 2 or not set(pair) <= singles:
            why = "its effects are not two physical effects of the library"
        elif len(sig.levels) != 1:
            why = f"measured at {len(sig.levels)} level products, one expected"
        elif lacking:
            why = "it does not determine " + ", ".join(lacking)
        else:
            interactions[pair] = sig
            continue
        cannot.append({"what": sig.effect, "reason": "measured interaction not used ("
                       + why + "): the pair is fitted as the sum of its singles"})
    return shared, physical, cannot, interactions


def _standardized(residual, signatures):
    """Residual and signatures in units of the residual's sd (every criterion is
    invariant to the features' units; the inverses are then well conditioned)."""
    unit = residual.sd
    scaled = [Signature(s.effect, s.kind, s.features, s.levels, s.change / unit,
                        s.change_cov / np.outer(unit, unit), s.base / unit, s.seeds,
                        s.attrs) for s in signatures]
    return residual.scaled(unit), scaled


def _calibrate(residual, signature, fit, rng, draws):
    """Parametric bootstrap under the fitted effect: the draws, their refits, the
    goodness-of-fit p and the profile cut-off (the INTERVAL_LEVEL quantile of the
    profile statistic at the fitted level, which replaces chi2_1 tables: it carries
    the bounds and the scatter of the estimated covariance)."""
    values, covariances = _draws(rng, residual, draws, fit)
    refit = fit_many(values, covariances, signature)
    excess = excess_many(values, refit, signature, fit.eta[0])
    cutoff = float(np.quantile(excess, INTERVAL_LEVEL))
    fit = replace(fit, interval=(interval_single(residual.value, fit, signature, cutoff),))
    return fit, _p(fit.chi2, refit.chi2), cutoff, (values, covariances), refit


def fit_effect(residual, signature, draws=BOOTSTRAP_DRAWS, seed=0):
    """Fit one effect's signature to a residual, with its interval.

    Parameters
    ----------
    residual : Residual
    signature : Signature
        Holding every feature of ``residual``.
    draws : int
        Bootstrap draws calibrating the profile cut-off (0: the chi-square(1) quantile).
    seed : int

    Returns
    -------
    fit : bpmpipe.gap.fit.Fit
        Levels and intervals in the signature's units of eta; ``mean``, ``noise`` and
        the chi-squares in units of the residual's sd.
    cutoff : float
        The profile cut-off used.
    """
    missing = [n for n in residual.names if n not in signature.features]
    if missing:
        raise InputError(f"signature of {signature.effect}", missing,
                         "must hold every feature of the residual")
    scaled, (sig,) = _standardized(residual, [signature.select(residual.names)])
    fit = fit_single(scaled.value, scaled.covariance, sig)
    if draws == 0:
        return fit, PROFILE_CUTOFF
    fit, _, cutoff, _, _ = _calibrate(scaled, sig, fit, np.random.default_rng(seed), draws)
    return fit, cutoff


def _criteria(values, covariances, signatures):
    """Null chi2 (B,) and the criterion D (B, E) of each signature over a batch."""
    chi2_0, dev_0 = null_deviances(values, covariances)
    crit = np.column_stack([dev_0 - fit_many(values, covariances, s).deviance
                            for s in signatures])
    return chi2_0, crit


def _draws(rng, residual, draws, fit=None):
    """Residuals drawn under no effect (``fit`` None) or under a fitted effect: its
    signature plus draws of the signature's own error, plus draws of the model-form
    error, then new replicates and seeds (:meth:`Residual.simulate`).  The model-form
    term is an independent error of variance ``form_var`` in the residual's covariance
    (:mod:`bpmpipe.gap.where`), so the bootstrap draws it too; without it the draws
    scatter less than the covariance says and the tests against them are too liberal."""
    form = normal_draws(rng, np.diag(residual.form_var), draws)
    if fit is None:
        return residual.simulate(rng, form)
    return residual.simulate(rng, fit.mean + normal_draws(rng, fit.noise, draws) + form)


def gap_power(residual, signatures, means, seed=0, draws=BOOTSTRAP_DRAWS, trials=200,
              alpha=ALPHA):
    """The power of step 1's gap test: per row of ``means`` (M, F), the fraction of
    data sets drawn with that true residual whose gap the test finds significant.

    ``residual`` gives the noise (its ``value`` is not used) and the features;
    ``means`` is over the same features.  Each of ``trials`` data sets per row draws
    new lab replicates, model seeds and model-form error (:meth:`~bpmpipe.gap.residual.
    Residual.simulate`) and computes the two statistics of :func:`attribute`, the
    generalized chi-square and the largest criterion D over ``signatures``; both are
    judged by min-P against one bootstrap under no effect from this noise.  (The
    diagnosis draws its bootstrap from each data set's own estimated noise; one
    bootstrap from the given noise is the power at that noise, without the scatter of
    the estimate.)

    Returns
    -------
    ndarray (M,)
    """
    names, physical, _, _ = _signatures(residual, signatures)
    selected = residual.select(names)
    if not np.all(selected.sd > 0):
        raise InputError("residual", [n for n, sd in zip(names, selected.sd, strict=True)
                                      if not sd > 0],
                         "every feature needs an uncertainty > 0 (lab, seeds or model form)")
    index = [residual.names.index(n) for n in names]
    unit = selected.sd
    residual, sigs = _standardized(selected, [s.select(names) for s in physical])
    targets = np.atleast_2d(np.asarray(means, float))[:, index] / unit
    rng = np.random.default_rng(seed)
    null = _criteria(*_draws(rng, residual, draws), sigs)
    null = (null[0], null[1].max(axis=1))
    # each null draw's count of draws at least as large, itself included
    counts = [np.sum(t[None, :] >= t[:, None], axis=1) for t in null]
    form = np.diag(residual.form_var)
    power = np.empty(len(targets))
    for first in range(0, len(targets), POWER_BLOCK):
        block = targets[first:first + POWER_BLOCK]
        values, covariances = residual.simulate(
            rng, np.repeat(block, trials, axis=0) + normal_draws(rng, form, len(block) * trials))
        chi2, crit = _criteria(values, covariances, sigs)
        observed = (chi2, crit.max(axis=1))
        # min-P over the B + 1 values of each trial, as _min_p ranks them: the observed
        # value's p within its statistic, and each null draw's with the observed one
        # among the others
        trial_p = np.min([(1 + np.sum(t[None, :] >= o[:, None], axis=1)) / (draws + 1)
                          for t, o in zip(null, observed, strict=True)], axis=0)
        null_p = np.min([(c[None, :] + (o[:, None] >= t[None, :])) / (draws + 1)
                         for t, c, o in zip(null, counts, observed, strict=True)], axis=0)
        p_gap = (1 + np.sum(null_p <= trial_p[:, None], axis=1)) / (draws + 1)
        power[first:first + POWER_BLOCK] = (p_gap < alpha).reshape(len(block), trials
                                                                    ).mean(axis=1)
    return power


def _separating_feature(first, second, eta_first, eta_second, measured):
    """The feature where two fitted signatures differ most in units of their own sd,
    preferring one not measured yet; with the test that gives it."""
    common = [n for n in first.features if n in second.features]
    (m1, c1), (m2, c2) = first.at(eta_first), second.at(eta_second)
    i1 = [first.features.index(n) for n in common]
    i2 = [second.features.index(n) for n in common]
    sd = np.sqrt(np.diag(c1)[i1] + np.diag(c2)[i2])
    diff = np.abs(m1[i1] - m2[i2])
    score = np.divide(diff, sd, out=np.zeros_like(diff), where=sd > 0)
    unmeasured = [k for k, n in enumerate(common) if n not in measured]
    pool = unmeasured if unmeasured and score[unmeasured].max() > 0 else range(len(common))
    k = max(pool, key=lambda j: score[j])
    name = common[k]
    needs = BY_NAME[split_name(name)[1]].needs
    return {"feature": name, "test": test_of(name), "signals": list(needs),
            "standardized_difference": float(score[k]), "measured": name in measured}


@dataclass
class Attribution:
    """The answer of :func:`attribute` (see :meth:`to_json`)."""

    verdict: str
    kind: str
    statement: str
    ranking: list
    pairs: list
    indistinguishable: list
    cannot_conclude: list
    tests: dict
    settings: dict = field(default_factory=dict)

    @property
    def effects(self):
        """The effects named by the verdict (one, a pair, a set; none otherwise)."""
        if self.kind in ("none", "unexplained"):
            return []
        return self.verdict.replace("+", "|").split("|")

    def to_json(self):
        """``verdict``, ``kind``, ``statement``, ``ranking`` (``effect``, ``criterion``,
        ``criterion_p``, ``eta``, ``interval``, ``goodness_of_fit_p``,
        ``indistinguishable``), ``pairs``, ``indistinguishable``, ``cannot_conclude``,
        ``tests``, ``settings``."""
        return plain({"verdict": self.verdict, "kind": self.kind,
                      "statement": self.statement, "ranking": self.ranking,
                      "pairs": self.pairs, "indistinguishable": self.indistinguishable,
                      "cannot_conclude": self.cannot_conclude, "tests": self.tests,
                      "settings": self.settings})


def attribute(residual, signatures, seed=0, draws=BOOTSTRAP_DRAWS, alpha=ALPHA):
    """Rank the library's physical effects as explanations of ``residual``.

    Parameters
    ----------
    residual : bpmpipe.gap.residual.Residual
        Lab - model over a non-redundant feature set
        (:attr:`bpmpipe.gap.where.GapMap.residual`).
    signatures : sequence of Signature
        The library's signatures; numerical artefacts are listed, never offered.
    seed : int
        Seed of every bootstrap (same seed, same result).
    draws : int
        Bootstrap draws per null distribution.
    alpha : float
        Level of every test.

    Returns
    -------
    Attribution
    """
    if not 0.0 < alpha < 1.0:
        raise InputError("alpha", alpha, "must be in (0, 1)")
    if 1.0 / (draws + 1) >= alpha:
        # the least bootstrap p-value is 1 / (draws + 1)
        raise InputError("draws", draws, f"more than {1.0 / alpha - 1:g} bootstrap draws, "
                         f"or no test can reach alpha = {alpha:g}")
    if residual is None:
        raise InputError("residual", None, "no feature could be compared on both sides "
                         "(the gap map's cannot_conclude says why)")
    if not np.all(residual.sd > 0):
        raise InputError("residual", [n for n, sd in zip(residual.names, residual.sd,
                                                          strict=True) if not sd > 0],
                         "every feature needs an uncertainty > 0 (lab, seeds or model form)")
    names, physical, cannot, measured = _signatures(residual, signatures)
    residual, scaled = _standardized(residual.select(names), [
        s.select(names) for s in [*physical, *measured.values()]])
    sigs = scaled[:len(physical)]
    interactions = dict(zip(measured, scaled[len(physical):], strict=True))
    effects = [s.effect for s in sigs]
    rng = np.random.default_rng(seed)
    r, cov = residual.value, residual.covariance
    chi2_0, crit = (v[0] for v in _criteria(r[None], cov[None], sigs))
    fits = [fit_single(r, cov, s) for s in sigs]

    null_chi2, null_crit = _criteria(*_draws(rng, residual, draws), sigs)
    p_chi2 = _p(chi2_0, null_chi2)
    p_effect = [_p(crit[k], null_crit[:, k]) for k in range(len(sigs))]
    p_max = _p(crit.max(), null_crit.max(axis=1))
    p_gap = _min_p(np.append(null_chi2, chi2_0), np.append(null_crit.max(axis=1), crit.max()))
    tests = {"gap_p": p_gap, "chi2": chi2_0, "chi2_p": p_chi2, "dof": len(names),
             "max_criterion_p": p_max}
    order = list(np.argsort(-crit, kind="stable"))
    ranking = [{"effect": effects[k], "criterion": float(crit[k]),
                "criterion_p": p_effect[k], "eta": fits[k].eta[0],
                "interval": list(fits[k].interval[0]), "max_level": sigs[k].max_level,
                "chi2": fits[k].chi2, "goodness_of_fit_p": None, "indistinguishable": []}
               for k in order]
    settings = {"seed": seed, "draws": draws, "alpha": alpha,
                "interval_level": INTERVAL_LEVEL, "profile_cutoff": PROFILE_CUTOFF,
                "criterion": CRITERION, "pair_test": PAIR_TEST, "features": names}
    result = Attribution("none", "none", "", ranking, [], [], cannot, tests, settings)
    if p_gap >= alpha:
        result.statement = (f"no significant gap (p = {p_gap:.3f} >= {alpha:g}): the lab "
                            "data are within what the noise and the model form allow")
        return result

    best = order[0]
    gof, lead = {}, {}
    for k in order:
        fits[k], gof[k], cutoff, under, refit = _calibrate(residual, sigs[k], fits[k], rng,
                                                           draws)
        if k == best:
            under_best, refit_best = under, refit
        row = ranking[order.index(k)]
        row.update({"interval": list(fits[k].interval[0]), "profile_cutoff": cutoff,
                    "goodness_of_fit_p": gof[k]})
        if k != best and gof[best] >= alpha:
            # D_best - D_k = deviance(k) - deviance(best): the null deviance cancels
            other = fit_many(*under, sigs[best])
            lead[k] = _p(crit[best] - crit[k], refit.deviance - other.deviance)
        row["lead_p"] = lead.get(k)
    _note_bounds(ranking, cannot)

    status, why = _pairs(result, residual, sigs, interactions, crit, best, under_best,
                         refit_best, rng, draws, alpha)
    if status == "pair":
        return result
    if status == "misfit":
        return _unexplained(result, why)
    if gof[best] < alpha:
        return _unexplained(result, f"the best single, {effects[best]}, leaves a "
                            f"significant residual (goodness of fit p = {gof[best]:.3f}) "
                            f"and {why}")
    tied = [k for k in order[1:] if lead.get(k, 0.0) >= alpha and gof[k] >= alpha]
    if not tied:
        e = ranking[0]
        result.verdict, result.kind = effects[best], "effect"
        result.statement = (f"{effects[best]} best explains the gap: eta = "
                            f"{e['eta']:.3g}, {INTERVAL_LEVEL:.0%} interval "
                            f"{e['interval'][0]:.3g} to {e['interval'][1]:.3g}")
        return result
    members = [best, *tied]
    full = {s.effect: s for s in physical}
    separate = [{"effects": [effects[best], effects[k]],
                 **_separating_feature(full[effects[best]], full[effects[k]],
                                       fits[best].eta[0], fits[k].eta[0], names)}
                for k in tied]
    ranking[0]["indistinguishable"] = [effects[k] for k in tied]
    for row, k in zip(ranking, order, strict=True):
        if k in tied:
            row["indistinguishable"] = [effects[best]]
    result.verdict = "|".join(effects[k] for k in members)
    result.kind = "indistinguishable"
    result.indistinguishable = [{"effects": [effects[k] for k in members],
                                 "separated_by": separate}]
    result.statement = (", ".join(effects[k] for k in members) + " explain the gap "
                        "equally well with these tests; "
                        + "; ".join(f"{s['feature']} ({s['test']}) would separate "
                                    f"{s['effects'][0]} from {s['effects'][1]}"
                                    for s in separate))
    return result


def _note_bounds(ranking, cannot):
    """Say when a fitted level sits at the largest measured level."""
    for row in ranking:
        if row["goodness_of_fit_p"] is not None and row["eta"] >= row["max_level"] * (1
                                                                                    - 1e-9):
            cannot.append({"what": row["effect"], "reason": "fitted at the largest "
                           f"measured level {row['max_level']:g}: the signature is never "
                           "extrapolated, a larger level needs measuring"})


def _pairs(result, residual, sigs, interactions, crit, best, under, refit, rng, draws,
           alpha):
    """Step 3, the nested test of a second effect: does any pair that contains the best
    single e1 explain the residual significantly better than e1 alone?

    The statistic is the largest drop in deviance from e1 to a pair {e1, e2}; its null
    distribution is the parametric bootstrap under e1 at its fitted level (``under``,
    the draws of its goodness of fit, and ``refit``, e1 refitted to them), each draw
    refitted by e1 and by every pair containing it, as the observed one is.  The
    second level sits on its boundary eta2 = 0 under the null, so chi-square tables do
    not hold (Self & Liang 1987); the bootstrap does.  A significant pair must also fit
    (its remaining chi-square against the bootstrap under the fitted pair).  A pair's
    signature includes the interaction of ``interactions`` (by sorted names) where it
    was measured.

    Returns
    -------
    status : str
        ``"pair"`` (the verdict is set), ``"misfit"`` (a significant gain by a pair that
        does not fit either) or ``"no gain"``.
    why : str
        In words, for an ``unexplained`` verdict.
    """
    r, cov = residual.value, residual.covariance
    partners = [k for k in range(len(sigs)) if k != best]
    if not partners:
        return "no gain", "there is no pair to try (one effect in the library)"
    dev_0 = null_deviances(r[None], cov[None])[1][0]
    pairs = [tuple(sorted((best, k))) for k in partners]
    joint = [interactions.get(tuple(sorted((sigs[a].effect, sigs[b].effect))))
             for a, b in pairs]
    pair_fits = [fit_pair(r, cov, sigs[a], sigs[b], interval=False, interaction=j)
                 for (a, b), j in zip(pairs, joint, strict=True)]
    pair_crit = np.array([dev_0 - f.deviance for f in pair_fits])
    top = int(np.argmax(pair_crit))
    gain = pair_crit[top] - crit[best]
    null_gain = refit.deviance - np.min([fit_pairs(*under, sigs[a], sigs[b], j).deviance
                                         for (a, b), j in zip(pairs, joint, strict=True)],
                                        axis=0)
    p_gain = _p(gain, null_gain)
    a, b = pairs[top]
    name = f"{sigs[a].effect}+{sigs[b].effect}"
    ranked = np.argsort(-pair_crit, kind="stable")
    result.pairs = [{"effect": f"{sigs[pairs[k][0]].effect}+{sigs[pairs[k][1]].effect}",
                     "criterion": float(pair_crit[k]), "eta": list(pair_fits[k].eta),
                     "chi2": pair_fits[k].chi2, "interaction": _interaction_record(joint[k])}
                    for k in ranked]
    result.pairs[0].update({"improvement": float(gain), "improvement_p": p_gain})
    if p_gain >= alpha:
        return "no gain", (f"no pair containing it improves on it significantly (best "
                           f"{name}, improvement p = {p_gain:.3f})")
    under = _draws(rng, residual, draws, pair_fits[top])
    refit = fit_pairs(*under, sigs[a], sigs[b], joint[top])
    p_gof = _p(pair_fits[top].chi2, refit.chi2)
    excess = excess_pairs(under[0], refit, sigs[a], sigs[b], pair_fits[top].eta, joint[top])
    cutoffs = tuple(float(q) for q in np.quantile(excess, INTERVAL_LEVEL, axis=0))
    fit = replace(pair_fits[top], interval=interval_pair(r, pair_fits[top], sigs[a],
                                                         sigs[b], cutoffs, joint[top]))
    result.pairs[0].update({"interval": [list(i) for i in fit.interval],
                            "goodness_of_fit_p": p_gof, "profile_cutoff": list(cutoffs)})
    if joint[top] is None:
        result.cannot_conclude.append({"what": "pairs", "reason": f"{name} fitted as the "
                                       "sum of the singles' signatures (additivity assumed: "
                                       "its interaction was not measured)"})
    if p_gof < alpha:
        return "misfit", (f"the best pair, {name}, improves on the best single, "
                          f"{sigs[best].effect} (improvement p = {p_gain:.3f}), but does "
                          f"not fit either (goodness of fit p = {p_gof:.3f})")
    result.verdict, result.kind = name, "pair"
    result.statement = (f"{sigs[a].effect} and {sigs[b].effect} together best explain "
                        f"the gap: eta = {fit.eta[0]:.3g} "
                        f"({fit.interval[0][0]:.3g} to {fit.interval[0][1]:.3g}) and "
                        f"{fit.eta[1]:.3g} ({fit.interval[1][0]:.3g} to "
                        f"{fit.interval[1][1]:.3g}), {INTERVAL_LEVEL:.0%} intervals; the "
                        f"second effect adds significant explanation to {sigs[best].effect} "
                        f"alone (improvement p = {p_gain:.3f})")
    return "pair", ""


def _interaction_record(signature):
    """How a pair's interaction entered its fit: the measured level pair, or None."""
    if signature is None:
        return None
    return {"levels": signature.attrs.get("interaction_levels"),
            "seeds": signature.seeds}


def _unexplained(result, why):
    result.verdict, result.kind = "unexplained", "unexplained"
    result.statement = "a significant gap that no effect or pair of the library fits: " + why
    result.cannot_conclude.append({"what": "attribution", "reason": why})
    return result
