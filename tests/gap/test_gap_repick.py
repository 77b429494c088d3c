"""The re-pick's inputs and trigger without a run: the family's extremes read from
optimum.json (or why there are none), when the pick has a gap worth re-picking for, and
the family-wide prediction (probes, linear response, predicted sum of z^2) on exact
answers; the members judged with the family's term (runs stubbed).  The runs themselves
are tested end to end in test_gap_cli.py."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.effects.runs import SettingResult
from bpmpipe.errors import FileInputError
from bpmpipe.gap import repick
from bpmpipe.gap.repick import (
    chi2_over,
    family_extremes,
    linear_response,
    pick_has_gap,
    predicted_chi2,
    probe_rows,
    read_family,
)
from bpmpipe.gap.where import GapMap, discrepancy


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


def test_the_probes_are_both_ends_of_each_principal_axis():
    # members on a plane of the coded box, a cross: nine along (1, 1, 0, 0) / sqrt 2 and
    # four along the third factor (uncorrelated, so those are the principal axes)
    t = np.concatenate([np.linspace(-1.0, 1.0, 9), np.zeros(4)])
    u = np.concatenate([np.zeros(9), [-0.3, -0.15, 0.15, 0.3]])
    coded = np.column_stack([t, t, u, np.zeros(13)])
    assert probe_rows(coded) == [0, 8, 9, 12]
    # the same family with its members in another order: the same members
    order = np.random.default_rng(3).permutation(13)
    assert [int(order[r]) for r in probe_rows(coded[order])] == [0, 8, 9, 12]
    # a family on a line has one axis only; its sign does not change the order
    assert probe_rows(np.column_stack([t[:9], -2 * t[:9], np.zeros(9)])) == [8, 0]


def test_the_linear_response_is_exact_on_linear_changes():
    rng = np.random.default_rng(4)
    response = rng.normal(size=(3, 4))
    offsets = rng.normal(size=(8, 4))
    changes = offsets @ response.T
    changes[2, 1] = np.nan   # a feature one member did not give: fitted on the others
    changes[:, 2] = np.nan   # a feature no member gave
    changes[1:, 2] = np.nan
    found = linear_response(offsets, changes)
    assert found[0] == pytest.approx(response[0], rel=1e-10)
    assert found[1] == pytest.approx(response[1], rel=1e-10)
    assert np.all(np.isnan(found[2]))


def test_the_predicted_chi2_of_a_member_is_the_residual_left_by_its_change():
    rows = [{"feature": "ucs:a", "difference": 3.0, "var_lab": 0.5, "var_model": 0.3,
             "var_form": 0.2},
            {"feature": "ucs:b", "difference": -1.0, "var_lab": 4.0, "var_model": 0.0,
             "var_form": 0.0}]
    before = GapMap(rows, [], None)
    response = np.array([[1.0, 0.0], [0.0, 2.0], [np.nan, 1.0]])
    offsets = np.array([[0.0, 0.0], [3.0, 0.0], [1.0, -0.5]])
    chi2, names = predicted_chi2(before, ["ucs:a", "ucs:b", "ucs:c"], response, offsets)
    # ucs:c has no prediction and the pick no row for it: left out of every sum
    assert names == ["ucs:a", "ucs:b"]
    assert chi2 == pytest.approx([9.0 + 0.25, 0.0 + 0.25, 4.0 + 0.0])


def test_the_family_is_read_from_family_csv(tmp_path):
    layout = _layout(tmp_path, {"reachable": True, "pick": {}})
    assert read_family(layout)[1].shape == (0, 0)
    (tmp_path / "family.csv").write_text(
        "coded.bond.cohesion,coded.bond.friction_angle,bond.cohesion,bond.friction_angle,"
        "predicted.ucs\n-0.5,1.0,1.5e8,45.0,2e8\n0.5,-1.0,2.5e8,15.0,2e8\n")
    factors, coded, natural = read_family(layout)
    assert factors == ["bond.cohesion", "bond.friction_angle"]
    assert coded.tolist() == [[-0.5, 1.0], [0.5, -1.0]]
    assert natural[1] == {"bond.cohesion": 2.5e8, "bond.friction_angle": 15.0}
    (tmp_path / "family.csv").write_text("coded.bond.cohesion\n0.1\n")
    with pytest.raises(FileInputError, match="family.csv"):
        read_family(layout)


def test_every_member_judged_carries_the_familys_term(monkeypatch):
    """The extreme and the best predicted member are judged with the same family
    variance as the pick (a regression: the best member was once judged without it)."""
    names, family = ["ucs:poisson"], {"ucs:poisson": 4e-4}
    lab = {"ucs:poisson": {"mean": 0.30, "sd": 0.01, "n": 3}}
    targets = {"ucs": 1.0, "young": 1.0}

    def runs(value):
        return SettingResult(np.full((3, 1), value) + [[0.0], [0.01], [-0.01]], targets)

    base = runs(0.20)
    by_member = {0.0: runs(0.25), 7.0: runs(0.29)}
    monkeypatch.setattr(repick, "family_extremes", lambda layout: (
        [{"end": "low", "varied": "x", "natural": {"x": 0.0}}], None))
    monkeypatch.setattr(repick, "resolve", lambda items, base: dict(items))
    monkeypatch.setattr(repick, "measure_setting",
                        lambda store, params, setting, seeds, tests: by_member[params["x"]])
    monkeypatch.setattr(repick, "_family_prediction", lambda *args: (
        {"probes": [], "features": names}, (7, {"x": 7.0}, by_member[7.0])))
    model = SimpleNamespace(layout=None, params={}, tolerances={"ucs": 0.05, "young": 0.05})
    before = discrepancy(lab, names, base.values, family=family)
    found = repick.try_repick(model, SimpleNamespace(simulated=[]), [], [1, 2, 3], base,
                              before, lab, names, [0], [], [], None, family=family)
    assert [m["end"] for m in found["tried"]] == ["low", "member 7"]
    for member in found["tried"]:
        (row,) = member["where"]["rows"]
        assert row["var_family"] == 4e-4 and "solution family" in row["form_from"]
    # 0.30 - 0.29 over sqrt(0.01^2 / 3 + 0.01^2 / 3 + 4e-4): within the family's spread
    assert found["closes"] and found["closing_member"] == "member 7"
    assert found["family"] == {"probes": [], "features": names}
