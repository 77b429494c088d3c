"""Re-picking within the calibration's solution family: does another member of the
family, with no new effect, close the gap?

With fewer targets than factors the settings that hit every target form a family
(:mod:`bpmpipe.rsm.identify`); the campaign keeps one member, the pick.  Before any
unmodelled effect is named, the diagnosis asks whether another member would do: the
family's members agree on the targets by construction and differ in everything else,
so a gap in the diagnostic features may be the pick's, not the model's.

The campaign's response surfaces predict UCS, E and Poisson's ratio only
(:data:`bpmpipe.campaign.layout.RESPONSES`): of the diagnostic features they give
Poisson's ratio at most, so the residual over the family cannot be read from them.
The family's two extremes (the members at the ends of its freest factor, recorded in
``optimum.json`` and validated on UCS by the campaign) are run instead, on the lab's
tests, on the same fresh packings as the pick (paired, so the difference to the pick is
what the free factors change, not packing scatter; the specimens are shared), and
their discrepancy is computed exactly as the pick's (:func:`bpmpipe.gap.where.
discrepancy`).  The extremes bound what moving along the freest factor can do; a
member between them is not tried.

A member *closes* the gap when

* its targets (mean UCS and E over the packings) stay within the campaign's tolerance
  of the pick's on the same packings (still a solution, not a new calibration);
* no diagnostic feature departs significantly from the lab after Holm's correction;
* and, where the attribution's gap test can run on its residual, that test is not
  significant either (``attribute``'s ``tests.gap_p`` >= alpha): a gap spread thinly
  over many features is still a gap.

The re-pick is tried only when the pick shows a gap (a Holm-significant feature or a
significant gap test); its cost is 2 x packings x tests runs (the UCS runs come first,
for the targets, and are reused for the features).
"""

import numpy as np

from bpmpipe.campaign.optimize import read_optimum
from bpmpipe.effects import retune
from bpmpipe.effects.runs import measure_setting
from bpmpipe.gap.attribute import attribute
from bpmpipe.gap.thresholds import ALPHA
from bpmpipe.gap.where import discrepancy
from bpmpipe.params import resolve


def family_extremes(layout):
    """The solution family's extreme members recorded by the campaign.

    Returns
    -------
    members : list of dict
        ``end`` (low, high), ``varied`` (the freest factor), ``natural`` (factor values).
    reason : str or None
        Why there is none, when there is none.
    """
    record = read_optimum(layout.optimum)
    if not record.get("reachable"):
        return [], "the calibration's targets were not reachable: no solution family"
    members = [{"end": m["end"], "varied": m.get("varied"), "natural": dict(m["natural"])}
               for m in record.get("extremes") or [] if m.get("natural")]
    if not members:
        return [], ("the campaign records no solution family (no extremes in "
                    "optimum.json: the targets identify the factors, or the campaign "
                    "predates the family)")
    return members, None


def chi2_over(gap_map, names):
    """Sum of z^2 over those of ``names`` that ``gap_map`` concluded."""
    z = {r["feature"]: r["z"] for r in gap_map.rows}
    return float(sum(z[n] ** 2 for n in names if n in z))


def pick_has_gap(before, attribution):
    """True when the pick shows a gap worth re-picking for: a Holm-significant feature,
    or a significant gap test of the attribution."""
    if before.significant():
        return True
    return attribution is not None and attribution.tests.get("gap_p", 1.0) < ALPHA


def try_repick(model, store, tests, seeds, base, before, lab, diagnostic, index,
               artefacts, physical, attribution_features, seed=0):
    """Run the family's extremes on ``tests`` at the pick's ``seeds`` and say whether
    one closes the gap (module docstring).

    Parameters
    ----------
    model : bpmpipe.effects.measure.CalibratedModel
    store : bpmpipe.effects.runs.RunStore
        The diagnosis' run store (the extremes' runs are cached beside the pick's).
    tests : list of VirtualTest
    seeds : list of int
        The pick's fresh packings.
    base : bpmpipe.effects.runs.SettingResult
        The pick's runs on ``seeds`` (its targets are the reference).
    before : bpmpipe.gap.where.GapMap
        The pick's discrepancy.
    lab, diagnostic, index, artefacts
        As the pick's discrepancy was made (lab table, diagnostic feature names, their
        columns in the runs' features, the numerical artefacts' signatures).
    physical : list of Signature
        The physical effects' signatures, for the gap test (none: the test is skipped).
    attribution_features : list of str or None
        The features the pick's attribution used (the gap test runs on these).
    seed : int
        Seed of the gap test's bootstrap.

    Returns
    -------
    dict
        ``tried`` (per member: ``end``, ``varied``, ``natural``, ``target_errors``,
        ``targets_hold``, ``chi2``, ``significant``, ``gap_p``, ``closes``),
        ``pick_chi2``, ``features`` (those the chi-squares sum over), ``closes``,
        ``closing_member``, ``runs`` (the runs the re-pick needs) and ``simulated``
        (those not found in the cache).
    """
    members, reason = family_extremes(model.layout)
    if not members:
        return {"tried": [], "closes": False, "reason": reason, "runs": 0, "simulated": 0}
    common = [r["feature"] for r in before.rows]
    simulated = len(store.simulated)
    tried = []
    for member in members:
        params = resolve(member["natural"].items(), base=model.params)
        runs = measure_setting(store, params, (), seeds, tests)
        gap = discrepancy(lab, diagnostic, runs.values[:, index], artefacts)
        errors = retune.target_errors(runs.targets, base.targets)
        holds = retune.within(errors, model.tolerances)
        gap_p = _gap_p(gap, physical, attribution_features, seed)
        names = [n for n in common if n in {r["feature"] for r in gap.rows}]
        closes = bool(holds and not gap.significant() and (gap_p is None or gap_p >= ALPHA))
        tried.append({**member, "target_errors": errors, "targets_hold": holds,
                      "chi2": chi2_over(gap, names), "pick_chi2": chi2_over(before, names),
                      "features": names, "significant": gap.significant(),
                      "gap_p": gap_p, "closes": closes, "where": gap.to_json()})
    closing = [m for m in tried if m["closes"]]
    best = min(closing, key=lambda m: m["chi2"]) if closing else None
    return {"tried": tried, "pick_chi2": chi2_over(before, common), "features": common,
            "closes": best is not None, "closing_member": best["end"] if best else None,
            "runs": len(members) * len(seeds) * len(tests),
            "simulated": len(store.simulated) - simulated,
            "criterion": "targets within the campaign's tolerance of the pick's, no "
                         "Holm-significant feature, and the attribution's gap test not "
                         f"significant (alpha {ALPHA:g})"}


def _gap_p(gap, physical, names, seed):
    """The attribution's gap-test p on a member's residual over ``names`` (None when it
    cannot run: no physical signature, or the residual lacks those features)."""
    if not physical or not names or gap.residual is None:
        return None
    if not all(n in gap.residual.names for n in names):
        return None
    residual = gap.residual.select(names)
    if not np.all(residual.sd > 0):
        return None
    return float(attribute(residual, physical, seed=seed).tests["gap_p"])
