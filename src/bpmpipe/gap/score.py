"""Scoring verdicts against known answers (the synthetic benchmark here, the blind
benchmark of the DEM later): top-1 accuracy with its Wilson interval, false alarms on
controls, ``unexplained`` on out-of-library cases, eta coverage, the confusion matrix.

A case is ``{"truth": {...}, "result": {...}}``: ``truth`` holds ``effects`` (name ->
true level; empty for a control) and ``in_library`` (False for a mechanism the library
lacks); ``result`` is :meth:`bpmpipe.gap.attribute.Attribution.to_json`.  Scoring reads
only those JSON objects, so it scores any diagnosis that writes them.
"""

from collections import Counter

import numpy as np
from scipy.stats import norm

from bpmpipe.errors import InputError

#: verdict kinds that name no new effect
NO_ALARM = ("none", "repick")
#: the confidence of the Wilson intervals
WILSON_LEVEL = 0.95


def wilson(successes, trials, level=WILSON_LEVEL):
    """Wilson score interval of a binomial proportion (Wilson 1927; Brown, Cai &
    DasGupta 2001, eq. 4): (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)."""
    if trials == 0:
        return (float("nan"), float("nan"))
    z = norm.ppf(0.5 + level / 2.0)
    p = successes / trials
    centre = (p + z**2 / (2 * trials)) / (1 + z**2 / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z**2 / (4 * trials**2)) / (1 + z**2 / trials)
    return (float(centre - half), float(centre + half))


def truth_label(truth):
    """``none``, ``out-of-library``, an effect, or a ``+``-joined pair (sorted)."""
    if not truth.get("in_library", True):
        return "out-of-library"
    return "+".join(sorted(truth["effects"])) or "none"


def verdict_label(result):
    """``none``, ``unexplained``, ``repick``, ``cannot conclude``, an effect, a sorted
    pair, or a set ``{a|b}``."""
    kind = result["kind"]
    if kind in ("none", "unexplained", "effect", "repick", "cannot conclude"):
        return result["verdict"]
    if kind == "pair":
        return "+".join(sorted(result["verdict"].split("+")))
    return "{" + "|".join(sorted(result["verdict"].split("|"))) + "}"


def _top(result):
    """The verdict's first choice: the pair, the effect, or the set's top-ranked."""
    if result["kind"] == "indistinguishable":
        return result["verdict"].split("|")[0]
    return verdict_label(result)


def _intervals(result):
    """Effect -> its reported interval, for the effects the verdict names."""
    if result["kind"] == "pair":
        pair = result["pairs"][0]
        return dict(zip(pair["effect"].split("+"), pair["interval"], strict=True))
    # a verdict reached without a ranking (cannot conclude, a re-pick) gives none
    return {row["effect"]: row["interval"] for row in result.get("ranking") or []}


def _rate(k, n):
    return k / n if n else float("nan")


def score(cases):
    """Score a list of cases (see the module docstring).

    Returns
    -------
    dict
        ``cases``; ``top1_accuracy`` and ``top1_wilson95`` over the in-library effect
        cases; ``false_alarm_rate`` (and Wilson interval; ``none`` and ``repick`` are
        not alarms) and ``control_verdicts`` over the controls; ``unexplained_rate``
        (and interval) over the out-of-library cases; ``eta_coverage`` over the true
        effects of correctly named cases, with ``eta_coverage_n``; ``sets`` (how many
        set verdicts, how many contain the truth, their mean size); ``confusion``
        (truth label -> verdict label -> count).
    """
    if not cases:
        raise InputError("cases", 0, "at least one case to score")
    effect_cases = [c for c in cases if c["truth"].get("in_library", True)
                    and c["truth"]["effects"]]
    controls = [c for c in cases if truth_label(c["truth"]) == "none"]
    outside = [c for c in cases if not c["truth"].get("in_library", True)]
    right = sum(_top(c["result"]) == truth_label(c["truth"]) for c in effect_cases)
    # a re-pick within the solution family names no new effect: on a control it is
    # not an alarm (the control's data may come from another member of the family)
    alarms = sum(c["result"]["kind"] not in NO_ALARM for c in controls)
    unexplained = sum(c["result"]["kind"] == "unexplained" for c in outside)
    covered = total = 0
    for c in effect_cases:
        intervals = _intervals(c["result"])
        named = set(c["result"]["verdict"].replace("+", "|").split("|"))
        if _top(c["result"]) != truth_label(c["truth"]) and not set(c["truth"]["effects"]) <= named:
            continue
        for effect, eta in c["truth"]["effects"].items():
            if effect in intervals and intervals[effect][0] is not None:
                total += 1
                covered += intervals[effect][0] <= eta <= intervals[effect][1]
    sets = [c for c in cases if c["result"]["kind"] == "indistinguishable"]
    confusion = {}
    for c in cases:
        row = confusion.setdefault(truth_label(c["truth"]), {})
        label = verdict_label(c["result"])
        row[label] = row.get(label, 0) + 1
    return {
        "cases": len(cases),
        "effect_cases": len(effect_cases),
        "top1_accuracy": _rate(right, len(effect_cases)),
        "top1_wilson95": wilson(right, len(effect_cases)),
        "controls": len(controls),
        "false_alarm_rate": _rate(alarms, len(controls)),
        "false_alarm_wilson95": wilson(alarms, len(controls)),
        "control_verdicts": dict(Counter(verdict_label(c["result"]) for c in controls)),
        "out_of_library": len(outside),
        "unexplained_rate": _rate(unexplained, len(outside)),
        "unexplained_wilson95": wilson(unexplained, len(outside)),
        "eta_coverage": _rate(covered, total),
        "eta_coverage_n": total,
        "sets": {"count": len(sets),
                 "contain_truth": sum(set(c["truth"]["effects"])
                                      <= set(c["result"]["verdict"].split("|"))
                                      for c in sets),
                 "mean_size": float(np.mean([len(c["result"]["verdict"].split("|"))
                                             for c in sets])) if sets else float("nan")},
        "confusion": confusion,
    }
