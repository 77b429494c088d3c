"""The sim-to-real gap of a calibrated campaign on a rock's lab data, end to end
(``bpmpipe gap``): where the model departs from the lab, which effect of the library
best explains it, and how far the gap shrinks once that effect is added.

1. *Where*: the campaign's calibrated model runs every test the lab data hold (UCS, BTS,
   triaxial at the lab's confining stresses) on fresh packings; the discrepancy of every
   diagnostic feature (:func:`bpmpipe.gap.where.discrepancy`), with the numerical
   artefacts' signatures and the solution family's spread as the model-form term (the
   family's extremes and probes run on the same tests and packings:
   :func:`bpmpipe.gap.repick.family_spread`).  The campaign's targets (UCS peak and
   E of the UCS test) are matched by construction and are not evidence.
2. *Which effect*: the residual attributed to the physical effects' signatures
   (:func:`bpmpipe.gap.attribute.attribute`).
3. *A re-pick first*: when the pick shows a gap, the solution family's members are
   judged on the same tests and packings (:mod:`bpmpipe.gap.repick`); when one closes the gap
   the verdict is ``repick`` (no new effect), whatever the attribution said.
4. *How far it shrinks*: the named effect at its estimated level, the base factors
   re-tuned to the targets, re-run on other fresh packings; the discrepancy before and
   after.  When the data hold more than one test type, the level is fitted on the UCS
   features alone and the shrink is measured on the other tests' features (held out).

Everything that could not be concluded is listed with its reason
(``cannot_conclude``), never dropped.  Besides ``gap.json`` and ``gap_map.png`` it
writes the lab-vs-model overlays (``overlay_<test>.png``, :mod:`bpmpipe.gap.overlay`)
and the page for people, ``gap.html`` (:mod:`bpmpipe.gap.report`).
"""

import json
import math
from pathlib import Path

from bpmpipe.data.atomic import write_text_atomic
from bpmpipe.data.jsonable import plain
from bpmpipe.data.yamlio import load_yaml
from bpmpipe.effects.registry import NUMERICAL
from bpmpipe.effects.runs import VirtualTest, feature_names, measure_setting
from bpmpipe.effects.signature import on_target_signatures, read_signature
from bpmpipe.errors import InputError
from bpmpipe.gap.attribute import attribute, fit_effect
from bpmpipe.gap.labtable import lab_table, tests_of
from bpmpipe.gap.overlay import lab_curves, model_curves, write_overlays
from bpmpipe.gap.repick import family_spread, pick_has_gap, try_repick
from bpmpipe.gap.report import member_words, write_gap_report
from bpmpipe.gap.where import discrepancy
from bpmpipe.lab.labdata import read_labdata

#: the campaign's calibration targets, matched by construction: not diagnostic evidence
#: (the seed method's, which the signatures are re-tuned to; a campaign's other targets
#: are added by :func:`target_features`)
TARGET_FEATURES = ("ucs:peak_pa", "ucs:young_pa")

#: the diagnosis' feature of each campaign target but ``sigma1`` (whose test label holds
#: the campaign's confining stress); ``ci_ratio`` is sigma_ci over the UCS, both fitted
CAMPAIGN_TARGET_FEATURES = {"ucs": "ucs:peak_pa", "young": "ucs:young_pa",
                            "poisson": "ucs:poisson", "bts": "bts:bts_pa",
                            "ci_ratio": "ucs:sigma_ci_pa"}
#: fresh packing seeds of the diagnosis start this far above the campaign's largest
SEED_OFFSET = 500


def target_features(model):
    """The diagnosis' features the campaign of ``model`` fits: its record's ``targets``
    (the split), :data:`TARGET_FEATURES` always.  Matched by construction, so not
    evidence of a gap."""
    record = load_yaml(Path(model.layout.record), role="campaign record") or {}
    features = list(TARGET_FEATURES)
    for name in record.get("targets") or {}:
        if name == "sigma1":
            label = VirtualTest("triaxial", float(model.params["test.confining_stress"])).label
            feature = f"{label}:peak_pa"
        else:
            feature = CAMPAIGN_TARGET_FEATURES.get(name)
        if feature is not None and feature not in features:
            features.append(feature)
    return tuple(features)


def read_signatures(folder):
    """Every signature file (``*.nc``) of ``folder``, by name order."""
    paths = sorted(Path(folder).glob("*.nc"))
    return [read_signature(p) for p in paths]


def _shrink(before, after, names):
    """Overall shrink 1 - sum z_after^2 / sum z_before^2 over ``names`` (both sides
    concluded), and per feature the |z| before and after."""
    b = {r["feature"]: r for r in before.rows}
    a = {r["feature"]: r for r in after.rows}
    common = [n for n in names if n in b and n in a]
    if not common:
        return None
    chi_b = sum(b[n]["z"] ** 2 for n in common)
    chi_a = sum(a[n]["z"] ** 2 for n in common)
    return {"features": common,
            "chi2_before": chi_b, "chi2_after": chi_a,
            "shrink": 1.0 - chi_a / chi_b if chi_b > 0 else math.nan,
            "per_feature": [{"feature": n, "z_before": b[n]["z"], "z_after": a[n]["z"],
                             "difference_before": b[n]["difference"],
                             "difference_after": a[n]["difference"]} for n in common]}


def _determined_by_all(residual, signatures, cannot):
    """``residual`` over the features every signature determined (a finite change and
    variance at every level); the others go to ``cannot`` with the reason."""
    keep = []
    for name in residual.names:
        bad = [s.effect for s in signatures if not s.determines(name)]
        if bad:
            cannot.append({"feature": name, "reason": "left out of the attribution: the "
                           "signature runs of " + ", ".join(bad) + " did not determine it "
                           "on 2 seeds at every level"})
        else:
            keep.append(name)
    return residual.select(keep) if keep else None


def diagnose(lab_path, model, signatures, out, *, seeds=5, seed=0, runs=None,
             progress=None, workers=1):
    """Diagnose the gap of ``model`` (a :class:`~bpmpipe.effects.measure.CalibratedModel`)
    on the lab data at ``lab_path`` with the library's ``signatures``; write
    ``out/gap.json``, ``out/gap_map.png``, the overlays and ``out/gap.html`` and return
    the JSON-able result (gap.json's content).  The runs are cached in ``runs``
    (default ``out/runs``): diagnoses of one campaign sharing a folder share the
    calibrated model's runs on the same fresh seeds, and the solution family's extremes'
    runs of the re-pick too.  ``workers`` processes simulate the runs of each batch at
    once (:meth:`bpmpipe.effects.runs.RunStore.prefetch`)."""
    out = Path(out)
    data = read_labdata(lab_path)
    tests = tests_of(data)
    targeted = target_features(model)
    lab = {k: v for k, v in lab_table(data).items() if k not in targeted}
    if seeds < 2:
        raise InputError("--seeds", seeds, "at least 2 fresh packings (a model scatter)")
    signatures, cannot = on_target_signatures(signatures)
    known = {name for s in signatures for name in s.features}
    for name in lab:
        if name not in known:
            cannot.append({"feature": name, "reason": "no signature of the library holds "
                           "this feature (its test or confining stress was not among the "
                           "signatures' tests): it is compared, not attributed"})
    from bpmpipe.campaign.convergence import campaign_seeds

    first = max(campaign_seeds(model.layout), default=0) + SEED_OFFSET
    fresh = list(range(first, first + seeds))
    store = model.store(Path(runs) if runs else out / "runs", progress, workers)
    base = measure_setting(store, model.params, (), fresh, tests)
    names = feature_names(tests)
    diagnostic = [n for n in names if n not in targeted]
    index = [names.index(n) for n in diagnostic]
    artefacts = [s for s in signatures if s.kind == NUMERICAL]
    # a measured pair's interaction enters the pair fits, not the singles' features
    interactions = [s for s in signatures if s.kind != NUMERICAL and "+" in s.effect]
    physical = [s for s in signatures if s.kind != NUMERICAL and "+" not in s.effect]
    family, family_record = family_spread(model, store, tests, fresh, base, diagnostic,
                                          index)
    before = discrepancy(lab, diagnostic, base.values[:, index], artefacts, family=family)
    result = {"lab": str(lab_path), "campaign": str(model.layout.root),
              "lab_tests": [t.label for t in tests], "seeds": fresh,
              "target_features": list(targeted), "family_spread": family_record,
              "where": before.to_json(), "cannot_conclude": cannot + before.cannot_conclude,
              "verdict": "cannot conclude", "kind": "cannot conclude"}
    attribution, attributed = None, None
    if before.residual is None:
        result["cannot_conclude"].append({"what": "attribution", "reason": "no diagnostic "
                                          "feature could be compared on both sides"})
    elif not physical:
        result["cannot_conclude"].append({"what": "attribution", "reason": "no physical "
                                          "effect's signature was given, or none held its "
                                          "targets at its first level"})
    else:
        # features no signature holds were listed above: compared, not attributed
        held = [n for n in before.residual.names if all(n in s.features for s in physical)]
        usable = physical
        residual = before.residual.select(held) if held else None
        if residual is not None:
            residual = _determined_by_all(residual, usable, result["cannot_conclude"])
        if residual is None:
            result["cannot_conclude"].append({"what": "attribution", "reason": "no feature "
                                              "that the signatures determine is left"})
        else:
            if len(residual.names) < len(usable):
                result["cannot_conclude"].append({
                    "what": "attribution", "reason": f"{len(residual.names)} diagnostic "
                    f"feature(s) with an uncertainty cannot separate {len(usable)} effects: "
                    "any verdict naming one effect among them is weak; curves (toe, "
                    "tangent profile, thresholds) or another test type would separate "
                    "them"})
            attribution = attribute(residual, usable + interactions, seed=seed)
            attributed = list(residual.names)
            found = attribution.to_json()
            result["cannot_conclude"] += found.pop("cannot_conclude")
            result.update(found)
        result["where"] = before.to_json()
    result["repick"] = _repick(result, model, store, tests, fresh, base, before, lab,
                               diagnostic, index, artefacts, physical, attribution,
                               attributed, seed, family)
    result["shrink"] = result["runner_up_shrink"] = None
    if result["repick"]["closes"]:
        result["cannot_conclude"].append({"what": "shrink", "reason": "a re-pick within "
                                          "the solution family closes the gap: no effect "
                                          "to add"})
    elif attribution is not None and attribution.kind in ("effect", "pair"):
        result["shrink"], result["runner_up_shrink"] = named_and_runner_up_shrinks(
            attribution, attributed, usable, seed, model=model, store=store, tests=tests,
            base=base, before=before, lab=lab, diagnostic=diagnostic, index=index,
            artefacts=artefacts, family=family, first_seed=first + seeds, seeds=seeds)
    elif attribution is not None:
        result["cannot_conclude"].append({"what": "shrink", "reason":
                                          f"the verdict is {attribution.verdict!r}: no "
                                          "effect to add"})
    out.mkdir(parents=True, exist_ok=True)
    from bpmpipe.gap.plots import plot_gap_map

    plot_gap_map(before, out / "gap_map.png")
    result["overlays"] = write_overlays(lab_curves(data, lab_path), model_curves(
        store, model.params, tests, fresh), out)
    result = plain(result)
    write_text_atomic(out / "gap.json", json.dumps(result, indent=2) + "\n")
    write_gap_report(result, out)
    return result


def _repick(result, model, store, tests, seeds, base, before, lab, diagnostic, index,
            artefacts, physical, attribution, attributed, seed, family):
    """The re-pick within the solution family (:mod:`bpmpipe.gap.repick`), tried when
    the pick shows a gap; when a member closes it, the verdict says so."""
    if not pick_has_gap(before, attribution):
        return {"tried": [], "closes": False, "runs": 0, "simulated": 0,
                "reason": "no significant gap at the pick: nothing for a re-pick to close"}
    repick = try_repick(model, store, tests, seeds, base, before, lab, diagnostic, index,
                        artefacts, physical, attributed, seed=seed, family=family)
    if repick.get("reason"):
        result["cannot_conclude"].append({"what": "repick", "reason": repick["reason"]})
    if repick["closes"]:
        member = next(m for m in repick["tried"] if m["end"] == repick["closing_member"])
        repick["attribution_at_pick"] = {k: result.get(k)
                                         for k in ("verdict", "kind", "statement")}
        result["verdict"], result["kind"] = "repick", "repick"
        result["statement"] = (
            f"re-picking within the calibration's solution family best explains the gap: "
            f"at {member_words(member)} no feature "
            f"departs significantly from the lab and the targets still hold "
            f"(chi-square {member['chi2']:.3g} against the pick's "
            f"{member['pick_chi2']:.3g}); no unmodelled effect is needed")
    return repick


def named_and_runner_up_shrinks(attribution, attributed, signatures, seed, **shrink_of):
    """The shrink of the verdict's effect (or pair) and of the runner-up
    (:func:`_runner_up`, None when there is none), each added at its level, re-tuned and
    re-run on the same fresh packings (``shrink_of``: :func:`_measure_shrink`'s
    arguments but ``plan``)."""
    by_name = {s.effect: s for s in signatures}
    before = shrink_of["before"]
    named = _measure_shrink(**shrink_of, plan=_added(attribution, attribution.verdict,
                                                      before, attributed, by_name, seed))
    runner_up = _runner_up(attribution)
    if runner_up is None:
        return named, None
    return named, {"effect": runner_up, **_measure_shrink(
        **shrink_of, plan=_added(attribution, runner_up, before, attributed, by_name,
                                 seed))}


def _runner_up(attribution):
    """The single effect the verdict is compared with: the ranking's second for an
    effect verdict, its first (the single effect the pair improved on) for a pair;
    None when the ranking holds no such effect."""
    named = attribution.verdict.split("+")
    singles = [r["effect"] for r in attribution.ranking]
    if attribution.kind == "pair":
        return singles[0] if singles else None
    others = [e for e in singles if e not in named]
    return others[0] if others else None


def _added(attribution, effect, before, attributed, by_name, seed):
    """What adding ``effect`` (a single effect of the ranking, or the verdict's pair)
    means: its setting, the features its shrink is measured on and those its level was
    fitted on.  Held out: the level fitted on the UCS features the attribution used
    (``attributed``), only when other tests are there to measure the shrink on; a
    pair's levels are the pair fit's, over every feature."""
    names = before.residual.names
    ucs = [n for n in names if n.startswith("ucs:")]
    held_out = [n for n in names if not n.startswith("ucs:")]
    if "+" in effect:
        pair = next(p for p in attribution.pairs if p["effect"] == effect)
        setting = tuple((e, float(v)) for e, v in zip(effect.split("+"), pair["eta"],
                                                      strict=True) if v > 0)
        return {"setting": setting, "held_out": list(names),
                "fitted_on": "every diagnostic feature (no other test to hold out)"}
    if held_out and any(n in attributed for n in ucs):
        # over the features the attribution used: the others are not determined by
        # every signature (a NaN change would void the fit)
        fitting = [n for n in ucs if n in attributed]
        fit, _ = fit_effect(before.residual.select(fitting), by_name[effect], seed=seed)
        eta = float(fit.eta[0])
        return {"setting": ((effect, eta),) if eta > 0 else (), "held_out": held_out,
                "fitted_on": "the UCS features (the other tests held out)"}
    top = next(r for r in attribution.ranking if r["effect"] == effect)
    return {"setting": ((effect, float(top["eta"])),) if top["eta"] > 0 else (),
            "held_out": list(names),
            "fitted_on": "every diagnostic feature (no other test to hold out)"}


def _measure_shrink(model, store, tests, base, before, lab, diagnostic, index, artefacts,
                    first_seed, seeds, plan, family=None):
    """The gap before and after the effect(s) of ``plan`` (:func:`_added`) at their
    levels, re-tuned to the targets, on fresh packings.

    Besides the shrink on the features it is measured on, ``held_out_gap`` says whether
    those showed a gap beyond noise before (chi2 above its noise floor, one per
    feature: otherwise the held-out shrink is a ratio of noise), and ``overall`` is the
    shrink over every diagnostic feature (in sample where the level was fitted)."""
    setting, held_out = plan["setting"], plan["held_out"]
    if not setting:
        return {"reason": "the fitted level is 0 on the fitting features"}
    fresh = list(range(first_seed, first_seed + seeds))
    wanted = measure_setting(store, model.params, (), fresh, tests[:1]).targets \
        if tests[0].kind == "ucs" else base.targets
    after_runs = measure_setting(store, model.params, setting, fresh, tests, wanted=wanted,
                                 tolerances=model.tolerances)
    after = discrepancy(lab, diagnostic, after_runs.values[:, index], artefacts,
                        family=family)
    measured = _shrink(before, after, held_out)
    overall = _shrink(before, after, list(before.residual.names))
    # with no gap left, each z^2 is about 1: the chi2 the shrink cannot go below
    floor = float(len(measured["features"])) if measured else None
    return {"setting": [{"effect": e, "eta": v} for e, v in setting],
            "fitted_on": plan["fitted_on"], "seeds": fresh,
            "retune": {"strength_factor": after_runs.strength_factor,
                       "modulus_factor": after_runs.modulus_factor,
                       "target_errors": after_runs.target_errors},
            "measured_on": held_out, **(measured or {}),
            "noise_floor_chi2": floor,
            "held_out_gap": bool(measured and measured["chi2_before"] > floor),
            "overall": {k: overall[k] for k in ("features", "chi2_before", "chi2_after",
                                                "shrink")} if overall else None,
            "after": after.to_json()}
