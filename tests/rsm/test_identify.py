"""More targets, every factor identified or declared free; the pick scaled by lab sd;
conflicts reported target by target (synthetic linear surfaces with known answers)."""

import numpy as np
import pytest

from bpmpipe.errors import InputError
from bpmpipe.rsm import ResponseSurface, calibrate
from bpmpipe.rsm.identify import NOT_IDENTIFIED_SPAN

STARTS = 8

#: the five factors of the seed method, coded; natural ranges only for the report's sake
FIVE = ("tensile", "cohesion", "modulus", "friction", "stiffness")
RANGES = {name: (0.0, 1.0) for name in FIVE}


def surface(response, coefficients):
    terms = tuple(coefficients)
    return ResponseSurface(response=response, factors=FIVE, terms=terms,
                           coefficients=np.array(list(coefficients.values()), dtype=float),
                           covariance=1e-4 * np.eye(len(terms)), residual_variance=1e-2,
                           residual_df=20, factor_ranges=RANGES)


#: UCS from strength and cohesion, E from the modulus, nu from the stiffness ratio,
#: BTS from strength, the friction angle of the envelope from the bond friction angle
#: and cohesion, sigma_ci/UCS from the friction angle
MODELS = {
    "ucs": surface("ucs", {(): 200.0, (0,): 40.0, (1,): 40.0}),
    "young": surface("young", {(): 69.0, (2,): 10.0}),
    "poisson": surface("poisson", {(): 0.25, (4,): -0.05}),
    "bts": surface("bts", {(): 10.0, (0,): 3.0}),
    "friction_angle": surface("friction_angle", {(): 50.0, (3,): 8.0, (1,): 2.0}),
    "ci_ratio": surface("ci_ratio", {(): 0.45, (3,): 0.05}),
}


def test_two_targets_leave_three_factors_free_and_say_so():
    result = calibrate(MODELS, {"ucs": 200.0, "young": 74.0}, n_starts=STARTS)
    feasible = result.feasible
    assert result.exact and result.reachable and result.conflict == []
    # E = 69 + 10 x2 = 74 pins the modulus at x2 = 0.5, to within the hit tolerance
    # (1e-3 x 74) / 10 of the prediction at the pick (itself within it of 0.5)
    half = 1e-3 * 74.0 / 10.0
    pick = result.coded["modulus"]
    assert feasible.loc["modulus", "coded_low"] == pytest.approx(pick - half, abs=1e-5)
    assert feasible.loc["modulus", "coded_high"] == pytest.approx(pick + half, abs=1e-5)
    assert pick == pytest.approx(0.5, abs=half)
    assert feasible.loc["modulus", "identified"]
    # friction and stiffness enter no target: their range is the whole box
    for name in ("friction", "stiffness"):
        assert feasible.loc[name, "coded_low"] == pytest.approx(-1.0, abs=1e-6)
        assert feasible.loc[name, "coded_high"] == pytest.approx(1.0, abs=1e-6)
        assert not feasible.loc[name, "identified"]
    # strength and cohesion trade off along x0 + x1 = 0: each alone is free
    assert not feasible.loc["tensile", "identified"]
    # the extremes vary a free factor from end to end and still hit both targets
    low, high = result.extremes
    varied = low["varied"]
    assert high["coded"][varied] - low["coded"][varied] >= NOT_IDENTIFIED_SPAN * 2.0
    for member in (low, high):
        assert member["predicted"]["ucs"] == pytest.approx(200.0, rel=2e-3)
        assert member["predicted"]["young"] == pytest.approx(74.0, rel=2e-3)


def test_more_targets_identify_every_factor():
    targets = {"ucs": 200.0, "young": 74.0, "poisson": 0.24, "bts": 11.5,
               "friction_angle": 52.0, "ci_ratio": 0.47}
    sds = {"ucs": 20.0, "young": 5.0, "poisson": 0.02, "bts": 1.0, "friction_angle": 2.0,
           "ci_ratio": 0.02}
    result = calibrate(MODELS, targets, target_sd=sds, n_starts=STARTS)
    # the unique solution: x0 = 0.5 (BTS), x1 = -0.5 (UCS), x2 = 0.5, x4 = 0.2,
    # x3 = 0.4 (ci ratio; the friction angle 50 + 3.2 - 1 = 52.2 is 0.1 sd off)
    expected = {"tensile": 0.5, "cohesion": -0.5, "modulus": 0.5, "stiffness": 0.2}
    for name, value in expected.items():
        assert result.coded[name] == pytest.approx(value, abs=0.02)
    assert result.reachable and result.conflict == []
    assert result.feasible["identified"].all()


def test_pick_minimises_residuals_scaled_by_lab_sd():
    # four targets, three of them on the strength and cohesion, that cannot all hit:
    # the pick is the weighted least-squares solution in sd units, found here by lstsq
    targets = {"bts": 11.5, "ucs": 240.0, "friction_angle": 50.0, "ci_ratio": 0.45}
    sds = {"bts": 0.3, "ucs": 4.0, "friction_angle": 0.1, "ci_ratio": 0.001}
    result = calibrate(MODELS, targets, target_sd=sds, n_starts=STARTS)
    rows, rhs = [], []
    for name, target in targets.items():
        slope = np.zeros(5)
        for term, value in zip(MODELS[name].terms, MODELS[name].coefficients, strict=True):
            if len(term) == 1:
                slope[term[0]] = value
        intercept = MODELS[name].coefficients[0]
        rows.append(slope / sds[name])
        rhs.append((target - intercept) / sds[name])
    solution = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    for i in (0, 1, 3):   # the factors these targets involve (modulus, stiffness free)
        assert result.coded[FIVE[i]] == pytest.approx(solution[i], abs=2e-3)
    assert not result.exact


def test_a_conflict_names_every_target_and_its_residual():
    # BTS 11.5 needs x0 = 0.5; UCS 280 needs x0 + x1 = 2 -> x0 = x1 = 1; with tight sds
    # neither can give way: a conflict, and the report sees both residuals
    targets = {"bts": 11.5, "ucs": 280.0}
    sds = {"bts": 0.1, "ucs": 1.0}
    result = calibrate(MODELS, targets, target_sd=sds, n_starts=STARTS)
    assert not result.reachable
    by_name = {row["response"]: row for row in result.conflict}
    assert set(by_name) == {"bts", "ucs"}
    assert any(row["conflicting"] for row in result.conflict)
    for name, row in by_name.items():
        assert row["residual"] == pytest.approx(row["predicted"] - targets[name])
        assert row["in_sd"] == pytest.approx(row["residual"] / sds[name])


def test_target_sd_must_name_a_target_and_be_positive():
    with pytest.raises(InputError, match="target_sd"):
        calibrate(MODELS, {"ucs": 200.0}, target_sd={"young": 1.0}, n_starts=2)
    with pytest.raises(InputError, match="target_sd"):
        calibrate(MODELS, {"ucs": 200.0}, target_sd={"ucs": 0.0}, n_starts=2)
