"""Scoring of verdicts against known answers, and the synthetic benchmark's plumbing."""

import pytest

from bpmpipe.errors import InputError
from bpmpipe.gap import synthetic
from bpmpipe.gap.score import score, wilson


def test_wilson_reference():
    # 8 of 10 at 95 %: (0.4902, 0.9433) (Brown, Cai & DasGupta 2001, eq. 4)
    lo, hi = wilson(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12)


def _result(verdict, kind, ranking=(), pairs=()):
    return {"verdict": verdict, "kind": kind, "ranking": list(ranking), "pairs": list(pairs)}


def test_score_hand_cases():
    rank = [{"effect": "flaws", "interval": [0.1, 0.3]},
            {"effect": "heterogeneity", "interval": [0.0, 0.2]}]
    cases = [
        {"truth": {"effects": {"flaws": 0.2}}, "result": _result("flaws", "effect", rank)},
        {"truth": {"effects": {"flaws": 0.5}}, "result": _result("flaws", "effect", rank)},
        {"truth": {"effects": {"heterogeneity": 0.1}},
         "result": _result("flaws|heterogeneity", "indistinguishable", rank)},
        {"truth": {"effects": {"flaws": 0.2, "heterogeneity": 0.1}},
         "result": _result("heterogeneity+flaws", "pair", rank,
                           [{"effect": "heterogeneity+flaws",
                             "interval": [[0.0, 0.3], [0.1, 0.4]]}])},
        {"truth": {"effects": {}}, "result": _result("none", "none")},
        {"truth": {"effects": {}}, "result": _result("flaws", "effect", rank)},
        {"truth": {"effects": {}, "in_library": False},
         "result": _result("unexplained", "unexplained")},
    ]
    s = score(cases)
    # top-1: flaws, flaws, the set's top is flaws (truth heterogeneity: wrong), the pair
    assert s["effect_cases"] == 4 and s["top1_accuracy"] == 0.75
    assert s["false_alarm_rate"] == 0.5 and s["control_verdicts"] == {"none": 1, "flaws": 1}
    assert s["unexplained_rate"] == 1.0
    # coverage over named truths: 0.2 in [0.1, 0.3]; 0.5 not; 0.1 in [0.0, 0.2] (set
    # contains the truth); the pair's 0.2 in [0.1, 0.4] (flaws second) and 0.1 in [0, 0.3]
    assert s["eta_coverage_n"] == 5 and s["eta_coverage"] == pytest.approx(4 / 5)
    assert s["sets"] == {"count": 1, "contain_truth": 1, "mean_size": 2.0}
    assert s["confusion"]["flaws+heterogeneity"] == {"flaws+heterogeneity": 1}
    assert s["confusion"]["heterogeneity"] == {"{flaws|heterogeneity}": 1}
    assert sum(sum(row.values()) for row in s["confusion"].values()) == len(cases)
    with pytest.raises(InputError, match="cases"):
        score([])


def test_a_repick_is_no_alarm_on_a_control_and_a_miss_on_an_effect():
    repick = _result("repick", "repick")
    del repick["ranking"]  # a verdict reached without a ranking
    cases = [{"truth": {"effects": {}}, "result": repick},
             {"truth": {"effects": {"flaws": 0.2}}, "result": repick}]
    s = score(cases)
    assert s["false_alarm_rate"] == 0.0 and s["control_verdicts"] == {"repick": 1}
    assert s["top1_accuracy"] == 0.0 and s["confusion"]["flaws"] == {"repick": 1}


def test_benchmark_runs_and_counts_every_case():
    s = synthetic.benchmark(5, singles=2, pairs=1, controls=1, outside=1, draws=39)
    assert s["cases"] == 5 and s["effect_cases"] == 3
    assert sum(sum(row.values()) for row in s["confusion"].values()) == 5
    assert set(s["confusion"]) <= {"none", "out-of-library", *(
        f"effect_{k}" for k in range(5))} | {k for k in s["confusion"] if "+" in k}
