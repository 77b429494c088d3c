"""Re-picking within the calibration's solution family: does another member of the
family, with no new effect, close the gap?

With fewer targets than factors the settings that hit every target form a family
(:mod:`bpmpipe.rsm.identify`); the campaign keeps one member, the pick.  Before any
unmodelled effect is named, the diagnosis asks whether another member would do: the
family's members agree on the targets by construction and differ in everything else,
so a gap in the diagnostic features may be the pick's, not the model's.

The campaign's response surfaces predict its fitted responses only (UCS, E and
Poisson's ratio, and BTS, the triaxial peak or sigma_ci / UCS when its design runs those
tests or targets it: :func:`bpmpipe.campaign.layout.campaign_responses`): of the
diagnostic features they give a few at most, so the residual over the family cannot be
read from them.
Members are run instead, on the lab's tests, on the same fresh packings as the pick
(paired, so the difference to the pick is what the free factors change, not packing
scatter; the specimens are shared), and their discrepancy is computed exactly as the
pick's (:func:`bpmpipe.gap.where.discrepancy`).  Two kinds of member are tried:

* the family's two **extremes** (the members at the ends of its freest factor, recorded
  in ``optimum.json`` and validated on UCS by the campaign);
* the **best predicted member** of ``family.csv``.  The family's members spread over a
  manifold of (factors - targets) dimensions, and the extremes move along one direction
  only.  The members at both ends of each of the family's principal axes (at most
  :data:`FAMILY_AXES`, of a spread at least :data:`AXIS_SHARE` of the widest; principal
  components of the members' coded factors) are run as *probes*; with the extremes they
  give a linear response of every diagnostic feature to the coded factors (least
  squares, minimum norm: Delta f = J (x - x_pick)).  It predicts every member's
  discrepancy, z_j = (lab - model - J (x_j - x_pick)) / sd over the pick's features;
  the member of least predicted sum of z^2 is run and judged like an extreme, when that
  sum is below the pick's.  The probes only inform the prediction: judging every member
  run would try many members against the same data and let one close a real gap by
  chance.

A member *closes* the gap when

* its targets (mean UCS and E over the packings) stay within the campaign's tolerance
  of the pick's on the same packings (still a solution, not a new calibration);
* no diagnostic feature departs significantly from the lab after Holm's correction;
* and, where the attribution's gap test can run on its residual, that test is not
  significant either (``attribute``'s ``tests.gap_p`` >= alpha): a gap spread thinly
  over many features is still a gap.

The extremes and the probes are run for every diagnosis, re-pick or not: their changes
from the pick are the solution family's term of the discrepancy's uncertainty
(:func:`family_spread`, :func:`bpmpipe.gap.where.family_variance`), so the pick's gap,
and each member's, is a gap beyond what the family spans; a data set that one member
made shows no gap unless it departs beyond the family's spread.  Their cost, (2 +
probes) x packings x tests runs, is paid by every diagnosis, and shared by every
diagnosis of one campaign on the same fresh packings.

The re-pick is tried only when the pick shows a gap (a Holm-significant feature or a
significant gap test); beyond the family term's runs it costs the best predicted
member's, packings x tests runs (the UCS runs come first, for the targets, and are
reused for the features).  Its record's ``runs`` counts every run it reads, the family
term's included.
"""

import warnings
from pathlib import Path

import numpy as np

from bpmpipe.campaign.optimize import read_optimum
from bpmpipe.effects import retune
from bpmpipe.effects.runs import measure_setting
from bpmpipe.errors import FileInputError
from bpmpipe.gap.attribute import attribute
from bpmpipe.gap.thresholds import ALPHA
from bpmpipe.gap.where import discrepancy, family_variance
from bpmpipe.params import resolve

#: most principal axes of the solution family whose two ends are probed
FAMILY_AXES = 3
#: an axis is probed when the members' spread along it (singular value) is at least
#: this share of the widest axis's: along a flatter one there is nothing to learn
AXIS_SHARE = 0.05
#: fewest members of family.csv for the family-wide prediction (two ends of one axis
#: and two more to say the response is not a line)
FAMILY_MIN_MEMBERS = 4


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


def read_family(layout):
    """The members of ``family.csv``: ``(factors, coded (M, k), natural list of dict)``,
    empty when the campaign wrote no family."""
    import pandas as pd

    path = Path(layout.family)
    if not path.exists():
        return [], np.empty((0, 0)), []
    frame = pd.read_csv(path)
    factors = [c[len("coded."):] for c in frame.columns if c.startswith("coded.")]
    if not factors or any(f not in frame.columns for f in factors):
        raise FileInputError("family.csv", path, "columns coded.<factor> and <factor> "
                             "for every factor")
    coded = frame[[f"coded.{f}" for f in factors]].to_numpy(float)
    natural = [{f: float(row[f]) for f in factors} for _, row in frame.iterrows()]
    return factors, coded, natural


def probe_rows(coded):
    """Rows of ``coded`` (M, k) at both ends of each principal axis of the members
    (:data:`FAMILY_AXES` at most, spread >= :data:`AXIS_SHARE` of the widest), in axis
    order, the low end first, without repeats."""
    centred = coded - coded.mean(axis=0)
    _, spread, axes = np.linalg.svd(centred, full_matrices=False)
    rows = []
    for k in range(min(FAMILY_AXES, len(spread))):
        if spread[k] < AXIS_SHARE * spread[0] or spread[0] == 0.0:
            break
        # an axis's sign is arbitrary (LAPACK's): fix it, largest component positive,
        # so that the probes come in the same order on every machine
        axis = axes[k] * np.sign(axes[k][np.argmax(np.abs(axes[k]))])
        along = centred @ axis
        for r in (int(np.argmin(along)), int(np.argmax(along))):
            if r not in rows:
                rows.append(r)
    return rows


def linear_response(offsets, changes):
    """The least-squares, minimum-norm J of changes (P, F) = offsets (P, k) J^T, one
    feature at a time over the points where it is finite; a feature finite on fewer
    than 2 points gets NaN.  Returns J (F, k)."""
    offsets, changes = np.asarray(offsets, float), np.asarray(changes, float)
    response = np.full((changes.shape[1], offsets.shape[1]), np.nan)
    for f in range(changes.shape[1]):
        ok = np.isfinite(changes[:, f])
        if ok.sum() >= 2:
            response[f] = np.linalg.lstsq(offsets[ok], changes[ok, f], rcond=None)[0]
    return response


def predicted_chi2(before, names, response, offsets):
    """Per member (``offsets`` (M, k) from the pick) the predicted sum of z^2 over
    ``names`` of the pick's discrepancy ``before`` once the member's linear change
    (``response`` (F, k) over ``names``) is made: the lab-minus-model difference less
    the change, over the pick's uncertainty.  Features without a prediction are left
    out of every member's sum alike."""
    rows = {r["feature"]: r for r in before.rows}
    keep = [k for k, n in enumerate(names) if n in rows and np.all(np.isfinite(response[k]))]
    difference = np.array([rows[names[k]]["difference"] for k in keep])
    sd = np.array([np.sqrt(rows[names[k]]["var_lab"] + rows[names[k]]["var_model"]
                           + rows[names[k]]["var_form"]) for k in keep])
    change = np.asarray(offsets, float) @ response[keep].T
    return np.sum(((difference - change) / sd) ** 2, axis=1), [names[k] for k in keep]


def chi2_over(gap_map, names):
    """Sum of z^2 over those of ``names`` that ``gap_map`` concluded."""
    z = {r["feature"]: r["z"] for r in gap_map.rows}
    return float(sum(z[n] ** 2 for n in names if n in z))


def family_spread(model, store, tests, seeds, base, diagnostic, index):
    """The solution family's term of the discrepancy
    (:func:`bpmpipe.gap.where.family_variance`): the family's extremes and probes (the
    members the re-pick runs) on the pick's packings, each paired with the pick's runs
    ``base``.

    Returns
    -------
    variance : dict
        Diagnostic feature -> v_fam (empty when the campaign records no family).
    record : dict
        ``members`` (the members run: ``extreme <end>`` or ``member <row>``) and
        ``reason`` when there are none.
    """
    members, reason = family_extremes(model.layout)
    if not members:
        return {}, {"members": [], "reason": reason}
    settings = {f"extreme {m['end']}": m["natural"] for m in members}
    coded, reason = (), None
    try:
        _, coded, natural = read_family(model.layout)
    except FileInputError as error:
        reason = str(error)
    if len(coded) >= FAMILY_MIN_MEMBERS:
        for r in probe_rows(coded):
            # a probe at an extreme's factors (the ends of a one-axis family) is the
            # same member: counted once
            if not any(_same_member(natural[r], other) for other in settings.values()):
                settings[f"member {r}"] = natural[r]
    own = base.values[:, index]
    changes = [measure_setting(store, resolve(values.items(), base=model.params), (),
                               seeds, tests).values[:, index] - own
               for values in settings.values()]
    variance = family_variance(changes)
    record = {"members": list(settings), "features": list(diagnostic),
              "variance": variance.tolist()}
    if reason:
        record["reason"] = f"the extremes only: {reason}"
    return dict(zip(diagnostic, variance.tolist(), strict=True)), record


def _same_member(a, b):
    """True when the factor values ``a`` and ``b`` (dicts) are the same member (to the
    precision of family.csv's and optimum.json's numbers)."""
    return a.keys() == b.keys() and all(np.isclose(a[k], b[k], rtol=1e-9, atol=0.0)
                                        for k in a)


def pick_has_gap(before, attribution):
    """True when the pick shows a gap worth re-picking for: a Holm-significant feature,
    or a significant gap test of the attribution."""
    if before.significant():
        return True
    return attribution is not None and attribution.tests.get("gap_p", 1.0) < ALPHA


def try_repick(model, store, tests, seeds, base, before, lab, diagnostic, index,
               artefacts, physical, attribution_features, seed=0, family=None):
    """Run the family's extremes and its best predicted member on ``tests`` at the
    pick's ``seeds`` and say whether one closes the gap (module docstring).

    Parameters
    ----------
    model : bpmpipe.effects.measure.CalibratedModel
    store : bpmpipe.effects.runs.RunStore
        The diagnosis' run store (the members' runs are cached beside the pick's).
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
    family : dict, optional
        The solution family's variance per feature (:func:`family_spread`), in every
        member's discrepancy as in the pick's.

    Returns
    -------
    dict
        ``tried`` (per member: ``end`` (low, high, or ``member <row>``), ``varied``,
        ``row`` (family.csv row or None), ``natural``, ``target_errors``,
        ``targets_hold``, ``chi2``, ``significant``, ``gap_p``, ``closes``),
        ``pick_chi2``, ``features`` (those the chi-squares sum over), ``closes``,
        ``closing_member``, ``family`` (the family-wide prediction: ``probes``,
        ``predicted_row``, ``predicted_chi2``, ``features``, or ``reason``), ``runs``
        (the runs the re-pick needs) and ``simulated`` (those not found in the cache).
    """
    members, reason = family_extremes(model.layout)
    if not members:
        return {"tried": [], "closes": False, "reason": reason, "runs": 0, "simulated": 0}
    common = [r["feature"] for r in before.rows]
    simulated = len(store.simulated)

    def runs_of(natural):
        return measure_setting(store, resolve(natural.items(), base=model.params), (),
                               seeds, tests)

    def judged(member, runs):
        gap = discrepancy(lab, diagnostic, runs.values[:, index], artefacts,
                          family=family)
        errors = retune.target_errors(runs.targets, base.targets)
        holds = retune.within(errors, model.tolerances)
        gap_p = _gap_p(gap, physical, attribution_features, seed)
        names = [n for n in common if n in {r["feature"] for r in gap.rows}]
        closes = bool(holds and not gap.significant() and (gap_p is None or gap_p >= ALPHA))
        return {"row": None, **member, "target_errors": errors, "targets_hold": holds,
                "chi2": chi2_over(gap, names), "pick_chi2": chi2_over(before, names),
                "features": names, "significant": gap.significant(),
                "gap_p": gap_p, "closes": closes, "where": gap.to_json()}

    extreme_runs = [runs_of(m["natural"]) for m in members]
    tried = [judged(m, r) for m, r in zip(members, extreme_runs, strict=True)]
    # not ``family``: judged() reads that name (the variance) when it is called
    prediction, best = _family_prediction(model, before, diagnostic, index, base, members,
                                          extreme_runs, runs_of)
    runs = len(members) + len(prediction.get("probes", []))
    if best is not None:
        row, natural, runs_at_best = best
        tried.append(judged({"end": f"member {row}", "varied": None, "row": row,
                             "natural": natural}, runs_at_best))
        runs += row not in prediction["probes"]
    closing = [m for m in tried if m["closes"]]
    chosen = min(closing, key=lambda m: m["chi2"]) if closing else None
    return {"tried": tried, "pick_chi2": chi2_over(before, common), "features": common,
            "closes": chosen is not None,
            "closing_member": chosen["end"] if chosen else None, "family": prediction,
            "runs": runs * len(seeds) * len(tests),
            "simulated": len(store.simulated) - simulated,
            "criterion": "targets within the campaign's tolerance of the pick's, no "
                         "Holm-significant feature, and the attribution's gap test not "
                         f"significant (alpha {ALPHA:g})"}


def _family_prediction(model, before, diagnostic, index, base, extremes, extreme_runs,
                       runs_of):
    """The family-wide prediction of the module docstring: ``(record, best)``, best
    ``(row, natural, runs)`` of the member to judge, or None (with the reason in the
    record)."""
    try:
        factors, coded, natural = read_family(model.layout)
    except FileInputError as error:
        return {"reason": str(error)}, None
    if len(coded) < FAMILY_MIN_MEMBERS:
        return {"reason": f"family.csv holds {len(coded)} member(s): at least "
                          f"{FAMILY_MIN_MEMBERS} are needed to predict across it"}, None
    coded_pick = read_optimum(model.layout.optimum)["pick"]["coded"]
    if any(f not in coded_pick for f in factors):
        return {"reason": "optimum.json gives the pick's coded factors "
                          f"{sorted(coded_pick)}, family.csv {factors}"}, None
    pick = np.array([coded_pick[f] for f in factors])
    probes = probe_rows(coded)
    probe_runs = [runs_of(natural[r]) for r in probes]
    # the extremes are points of the response too, where their coded factors are known
    known = [(m, r) for m, r in zip(extremes, extreme_runs, strict=True)
             if all(f in (m.get("coded") or {}) for f in factors)]
    offsets = np.array([[m["coded"][f] for f in factors] for m, _ in known]
                       + [coded[r] for r in probes]) - pick
    own = base.values[:, index]
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a feature NaN on every seed
        changes = np.array([np.nanmean(r.values[:, index] - own, axis=0)
                            for r in [r for _, r in known] + probe_runs])
    response = linear_response(offsets, changes)
    chi2, names = predicted_chi2(before, diagnostic, response, coded - pick)
    record = {"probes": probes, "axes_factors": factors, "features": names}
    if not names:
        return {**record, "reason": "no diagnostic feature has a linear response"}, None
    row = int(np.argmin(chi2))
    pick_chi2 = chi2_over(before, names)
    record.update({"predicted_row": row, "predicted_chi2": float(chi2[row]),
                   "pick_chi2": pick_chi2})
    if chi2[row] >= pick_chi2:
        return {**record, "reason": "no member is predicted to do better than the pick"}, None
    runs = probe_runs[probes.index(row)] if row in probes else runs_of(natural[row])
    return record, (row, natural[row], runs)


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
