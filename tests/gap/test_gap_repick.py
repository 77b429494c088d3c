"""The re-pick's inputs and trigger without a run: the family's extremes read from
optimum.json (or why there are none), and when the pick has a gap worth re-picking for.
The runs themselves are tested end to end in test_gap_cli.py."""

import json
from types import SimpleNamespace

import pytest

from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.gap.repick import chi2_over, family_extremes, pick_has_gap
from bpmpipe.gap.where import GapMap


def _layout(tmp_path, record):
    (tmp_path / "optimum.json").write_text(json.dumps(record))
    return CampaignLayout(tmp_path)


def test_the_extremes_come_from_the_optimum(tmp_path):
    members = [{"end": "low", "varied": "bond.cohesion", "natural": {"bond.cohesion": 1e8},
                "coded": {"bond.cohesion": -1.0}},
               {"end": "high", "varied": "bond.cohesion", "natural": {"bond.cohesion": 3e8},
                "coded": {"bond.cohesion": 1.0}}]
    found, reason = family_extremes(_layout(tmp_path, {"reachable": True, "pick": {},
                                                       "extremes": members}))
    assert reason is None
    assert [(m["end"], m["natural"]) for m in found] == [("low", {"bond.cohesion": 1e8}),
                                                         ("high", {"bond.cohesion": 3e8})]


@pytest.mark.parametrize("record, words", [
    ({"reachable": False, "pick": {}}, "not reachable"),
    ({"reachable": True, "pick": {}}, "no solution family"),
    ({"reachable": True, "pick": {}, "extremes": [{"end": "low", "natural": None}]},
     "no solution family"),
])
def test_no_family_is_said(tmp_path, record, words):
    found, reason = family_extremes(_layout(tmp_path, record))
    assert found == [] and words in reason


def _gap(*z_significant):
    rows = [{"feature": f"ucs:f{k}", "z": z, "significant": s}
            for k, (z, s) in enumerate(z_significant)]
    return GapMap(rows, [], None)


def test_a_gap_worth_re_picking_for():
    quiet, loud = _gap((1.0, False), (0.5, False)), _gap((5.0, True), (0.5, False))
    assert pick_has_gap(loud, None)
    assert not pick_has_gap(quiet, None)
    # no single feature significant, but the attribution's gap test is
    assert pick_has_gap(quiet, SimpleNamespace(tests={"gap_p": 0.01}))
    assert not pick_has_gap(quiet, SimpleNamespace(tests={"gap_p": 0.3}))


def test_chi2_over_the_features_both_concluded():
    gap = _gap((2.0, False), (3.0, True))
    assert chi2_over(gap, ["ucs:f0", "ucs:f1"]) == 13.0
    assert chi2_over(gap, ["ucs:f1", "ucs:absent"]) == 9.0
