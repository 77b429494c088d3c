"""The shrink of the named effect and of the runner-up (:mod:`bpmpipe.gap.diagnose`):
both added at their levels fitted on the UCS features, re-run on the same fresh packings
and measured on the held-out BTS, with the model's runs replaced by exact linear
signatures (the DEM path is the benchmark's)."""

from types import SimpleNamespace

import numpy as np
import pytest

from bpmpipe.effects.runs import SettingResult, VirtualTest
from bpmpipe.effects.signature import Signature
from bpmpipe.gap import diagnose
from bpmpipe.gap.where import discrepancy

NAMES = ["ucs:poisson", "ucs:toe_fraction", "bts:bts_pa"]
MEAN = np.array([0.20, 0.01, 40e6])
SCATTER = np.array([0.003, 0.004, 0.3e6])
#: the change of each effect at eta = 1
PER_UNIT = {"flaws": np.array([0.05, 0.10, -8e6]),
            "heterogeneity": np.array([0.05, -0.02, 2e6])}
TRUE_ETA = 0.3


def _signature(effect):
    levels = np.array([0.5, 1.0])
    cov = np.stack([np.diag((0.01 * SCATTER) ** 2)] * 2)
    return Signature(effect, "physical", tuple(NAMES), levels,
                     levels[:, None] * PER_UNIT[effect], cov, MEAN, 5)


def _model_values(seeds, setting=()):
    values = np.array([MEAN + np.random.default_rng(s).normal(0.0, 1.0, 3) * SCATTER
                       for s in seeds])
    for effect, eta in setting:
        values = values + eta * PER_UNIT[effect]
    return values


def test_the_named_effect_and_the_runner_up_are_both_added_and_compared(monkeypatch):
    calls = []

    def measure(store, params, setting, seeds, tests, wanted=None, tolerances=None):
        calls.append((tuple(setting), list(seeds)))
        return SettingResult(_model_values(seeds, setting), {"ucs": 2e8, "young": 7e10})

    monkeypatch.setattr(diagnose, "measure_setting", measure)
    rng = np.random.default_rng(0)
    truth = MEAN + TRUE_ETA * PER_UNIT["flaws"]
    lab = {n: {"mean": float(truth[k] + rng.normal(0.0, 0.3) * SCATTER[k]),
               "sd": float(SCATTER[k]), "n": 3, "sd_stated": False}
           for k, n in enumerate(NAMES)}
    base_seeds = [501, 502, 503, 504, 505]
    base = SettingResult(_model_values(base_seeds), {"ucs": 2e8, "young": 7e10})
    before = discrepancy(lab, NAMES, base.values)
    attribution = SimpleNamespace(
        verdict="flaws", kind="effect", pairs=[],
        ranking=[{"effect": "flaws", "eta": 0.31}, {"effect": "heterogeneity", "eta": 0.2}])
    model = SimpleNamespace(params={}, tolerances={"ucs": 0.05, "young": 0.03})
    named, runner_up = diagnose.named_and_runner_up_shrinks(
        attribution, ["ucs:poisson", "ucs:toe_fraction"],
        [_signature("flaws"), _signature("heterogeneity")], 0, model=model, store=None,
        tests=[VirtualTest("ucs"), VirtualTest("bts")], base=base, before=before, lab=lab,
        diagnostic=NAMES, index=[0, 1, 2], artefacts=[], first_seed=506, seeds=5)
    assert named["setting"][0]["effect"] == "flaws"
    assert named["setting"][0]["eta"] == pytest.approx(TRUE_ETA, abs=0.03)
    assert runner_up["effect"] == "heterogeneity"
    assert runner_up["setting"][0]["effect"] == "heterogeneity"
    for shrink in (named, runner_up):
        assert shrink["fitted_on"] == "the UCS features (the other tests held out)"
        assert shrink["measured_on"] == ["bts:bts_pa"] and shrink["held_out_gap"]
        assert shrink["seeds"] == [506, 507, 508, 509, 510]
    # the true effect closes the held-out BTS gap; the runner-up, fitted to the same UCS
    # residual, moves the BTS the wrong way
    assert named["shrink"] > 0.8 and runner_up["shrink"] < 0.0
    assert {s for s, _ in calls} >= {(), (("flaws", named["setting"][0]["eta"]),),
                                     (("heterogeneity", runner_up["setting"][0]["eta"]),)}


def test_a_verdict_with_no_runner_up_measures_the_named_effect_alone(monkeypatch):
    monkeypatch.setattr(diagnose, "measure_setting",
                        lambda store, params, setting, seeds, tests, **_: SettingResult(
                            _model_values(seeds, setting), {"ucs": 2e8, "young": 7e10}))
    truth = MEAN + TRUE_ETA * PER_UNIT["flaws"]
    lab = {n: {"mean": float(truth[k]), "sd": float(SCATTER[k]), "n": 3,
               "sd_stated": False} for k, n in enumerate(NAMES)}
    base = SettingResult(_model_values([1, 2, 3]), {"ucs": 2e8, "young": 7e10})
    named, runner_up = diagnose.named_and_runner_up_shrinks(
        SimpleNamespace(verdict="flaws", kind="effect", pairs=[],
                        ranking=[{"effect": "flaws", "eta": 0.3}]),
        ["ucs:poisson"], [_signature("flaws")], 0,
        model=SimpleNamespace(params={}, tolerances={}), store=None,
        tests=[VirtualTest("ucs"), VirtualTest("bts")], base=base,
        before=discrepancy(lab, NAMES, base.values), lab=lab, diagnostic=NAMES,
        index=[0, 1, 2], artefacts=[], first_seed=4, seeds=3)
    assert runner_up is None and named["setting"][0]["effect"] == "flaws"
