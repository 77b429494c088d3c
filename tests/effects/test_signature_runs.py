"""The signature runs on a tiny calibrated campaign (resolution 6, 2 seeds): the
machinery gives exactly zero change for an effect that changes nothing physical, the
re-tuning scaling holds on a small model, and an interrupted signature resumes without
redoing finished runs."""

import math

import numpy as np
import pytest

from bpmpipe.effects import registry
from bpmpipe.effects.measure import CalibratedModel, measure_signature
from bpmpipe.effects.retune import scaled
from bpmpipe.effects.runs import VirtualTest, parse_tests
from bpmpipe.lab.ucs import run_ucs
from bpmpipe.params import resolve
from bpmpipe.specimen.genesis import make_specimen
from tiny_campaign import write_campaign

SEEDS = [1, 2]
UCS = [VirtualTest("ucs")]


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory):
    """The files of a tiny calibrated campaign (:mod:`signature_campaign`)."""
    return write_campaign(tmp_path_factory.mktemp("campaign") / "tiny")


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    """A run cache the tests share (their base runs and specimens are the same)."""
    return tmp_path_factory.mktemp("signature-runs")


@pytest.fixture
def null_effect(monkeypatch):
    """An effect whose level changes only how often progress is printed: a different
    run (its parameters hash differently, so it is simulated afresh) of the same model."""
    entry = registry.Effect("null", registry.PHYSICAL, "nothing (1)", 1.0, "test",
                            lambda params, eta: {"test.progress_every": 7})
    monkeypatch.setitem(registry.EFFECTS, "null", entry)
    return entry


def test_an_effect_that_changes_nothing_has_a_signature_of_exactly_zero(
        tiny_campaign, shared, null_effect):
    model = CalibratedModel.from_campaign(tiny_campaign)
    store = model.store(shared)
    signature = measure_signature(model, store, "null", [0.5], SEEDS, UCS)
    # the level's runs were simulated, not read from the base runs' files
    level = null_effect.at(model.params, 0.5)
    for seed in SEEDS:
        assert store.run_path(UCS[0], {**level, "specimen.seed": seed}) in store.simulated
    assert signature.attrs["retune"]["strength_factor"] == [1.0]
    assert signature.attrs["retune"]["modulus_factor"] == [1.0]
    determined = np.isfinite(signature.change)
    assert determined[0, signature.features.index("ucs:peak_pa")]
    assert (signature.change[determined] == 0.0).all()
    assert (signature.change_cov[np.isfinite(signature.change_cov)] == 0.0).all()
    assert signature.base[0] > 0.0


def test_ucs_scales_with_the_strengths_and_e_with_the_moduli(tiny_campaign):
    """Potyondy & Cundall (2004): UCS ~ strengths and E ~ moduli at fixed ratios.

    Measured here (resolution 6, seed 1): strengths x 1.3 -> UCS x 1.280, E x 1.005;
    moduli x 1.3 -> E x 1.296, UCS x 1.057.  The UCS moves with the moduli because the
    overlaps of genesis are fixed lengths, so their locked-in force grows with the
    modulus against fixed strengths; the re-tuning's measured second round takes it
    out.
    """
    model = CalibratedModel.from_campaign(tiny_campaign)
    params = {**model.params, "specimen.seed": 1}
    specimen = make_specimen(params)
    base = run_ucs(specimen, params).responses
    strong = run_ucs(specimen, scaled(params, 1.3, 1.0)).responses
    stiff = run_ucs(specimen, scaled(params, 1.0, 1.3)).responses
    assert strong["ucs_pa"] / base["ucs_pa"] == pytest.approx(1.3, rel=0.03)
    assert strong["young_pa"] / base["young_pa"] == pytest.approx(1.0, abs=0.01)
    assert stiff["young_pa"] / base["young_pa"] == pytest.approx(1.3, rel=0.01)
    assert 1.0 <= stiff["ucs_pa"] / base["ucs_pa"] <= 1.1


def test_scaling_by_one_changes_nothing(tiny_campaign):
    model = CalibratedModel.from_campaign(tiny_campaign)
    assert scaled(model.params, 1.0, 1.0) == model.params


def test_flat_joint_strengths_scale_only_when_flat_joints_are_installed(tiny_campaign):
    """A flat-jointed contact's strength is its elements' (docs/flat-joint.md): the
    re-tuning must scale them, or a fully flat-jointed model never reaches its target."""
    model = CalibratedModel.from_campaign(tiny_campaign)
    fj = ("bond.fj_tensile_strength", "bond.fj_cohesion")
    bonded = scaled(model.params, 2.0, 1.0)
    assert all(bonded[k] == model.params[k] for k in fj)
    assert bonded["bond.cohesion"] == 2.0 * model.params["bond.cohesion"]
    jointed = resolve([("bond.model", "flat_joint"), ("bond.fj_fraction", 0.5)],
                      base=model.params)
    both = scaled(jointed, 2.0, 1.0)
    assert all(both[k] == 2.0 * jointed[k] for k in fj)
    assert both["bond.tensile_strength"] == 2.0 * jointed["bond.tensile_strength"]
    none = resolve([("bond.model", "flat_joint"), ("bond.fj_fraction", 0.0)],
                   base=model.params)
    assert all(scaled(none, 2.0, 1.0)[k] == none[k] for k in fj)


def test_the_re_tuned_level_keeps_the_targets(tiny_campaign, shared):
    model = CalibratedModel.from_campaign(tiny_campaign)
    signature = measure_signature(model, model.store(shared), "platen_friction", [0.5],
                                  SEEDS, UCS)
    retuned = signature.attrs["retune"]
    assert retuned["strength_factor"][0] < 0.95  # platen friction raises the UCS
    assert abs(retuned["ucs_error"][0]) <= model.tolerances["ucs"]
    assert abs(retuned["young_error"][0]) <= model.tolerances["young"]
    peak = signature.features.index("ucs:peak_pa")
    assert abs(signature.change[0, peak]) <= model.tolerances["ucs"] * signature.base[peak]


def test_an_interrupted_signature_resumes_without_redoing_finished_runs(
        tiny_campaign, tmp_path):
    model = CalibratedModel.from_campaign(tiny_campaign)
    first = model.store(tmp_path)
    done = measure_signature(model, first, "loading_rate", [1.0], SEEDS, UCS)
    runs = sorted((tmp_path / "runs").rglob("*.nc"))
    assert len(runs) == len(first.simulated) == 6  # base, as is and re-tuned, 2 seeds
    again = model.store(tmp_path)
    resumed = measure_signature(model, again, "loading_rate", [1.0], SEEDS, UCS)
    assert again.simulated == []
    np.testing.assert_array_equal(resumed.change, done.change)
    # an interruption that lost the last run: only that one is redone
    first.simulated[-1].unlink()
    third = model.store(tmp_path)
    measure_signature(model, third, "loading_rate", [1.0], SEEDS, UCS)
    assert third.simulated == [first.simulated[-1]]


def test_tests_are_parsed_with_their_feature_prefixes():
    tests = parse_tests("ucs,bts,triaxial:1e7")
    assert [t.label for t in tests] == ["ucs", "bts", "triaxial_10MPa"]
    assert tests[1].features() == ["bts:bts_pa"]
    assert "triaxial_10MPa:peak_pa" in tests[2].features()


class TooWeakAsIs:
    """A stand-in run store: UCS = the tensile strength (unreadable, NaN, below
    ``floor``) and E = the bond modulus, so a re-tuning has closed-form answers."""

    def __init__(self, floor):
        self.floor = floor
        self.runs = []

    def say(self, text):
        pass

    def prefetch(self, jobs):
        pass  # every run is made on demand

    def run(self, test, params):
        strength = params["bond.tensile_strength"]
        self.runs.append(strength)
        return {"ucs_pa": strength if strength >= self.floor else float("nan"),
                "young_pa": params["bond.effective_modulus"]}


def test_a_setting_too_weak_to_read_as_is_is_probed_stronger_then_re_tuned(tiny_campaign):
    from bpmpipe.effects.runs import measure_setting
    from bpmpipe.errors import SimulationError

    model = CalibratedModel.from_campaign(tiny_campaign)
    base = model.params["bond.tensile_strength"]
    wanted = {"ucs": 3.0 * base, "young": model.params["bond.effective_modulus"]}
    store = TooWeakAsIs(floor=3.0 * base)  # readable from strengths x 4 on
    result = measure_setting(store, model.params, (("heterogeneity", 0.2),), [1, 2],
                             [VirtualTest("ucs")], wanted=wanted, tolerances=model.tolerances)
    # as is (x1), x2 unreadable; x4 reads 4 base, so the first round scales to x3 exactly
    assert store.runs[:6] == pytest.approx([base] * 2 + [2 * base] * 2 + [4 * base] * 2)
    assert result.strength_factor == pytest.approx(3.0) and result.rounds == 1
    assert result.target_errors["ucs"] == pytest.approx(0.0, abs=1e-12)
    # a re-tuning that scales back out of the readable range keeps the last readable
    # round: x4 reads 4 base, wanted 2 base -> x2, unreadable (floor 3 base)
    back = measure_setting(TooWeakAsIs(floor=3.0 * base), model.params,
                           (("heterogeneity", 0.2),), [1, 2], [VirtualTest("ucs")],
                           wanted={**wanted, "ucs": 2.0 * base}, tolerances=model.tolerances)
    assert back.strength_factor == 4.0 and back.rounds == 0
    assert back.target_errors["ucs"] == pytest.approx(1.0)
    hopeless = TooWeakAsIs(floor=100.0 * base)
    with pytest.raises(SimulationError, match="with strengths x 2, 4, 8, 16"):
        measure_setting(hopeless, model.params, (("heterogeneity", 0.2),), [1, 2],
                        [VirtualTest("ucs")], wanted=wanted, tolerances=model.tolerances)


class SeededStandIn:
    """A stand-in run store whose UCS is the tensile strength times a per-seed packing
    factor, weakened by ``1 - cv`` under heterogeneity; E is the bond modulus.  Paired
    ratios are then exact, means over different seeds are not.  Like a run store, it
    simulates a run once and lists it in ``runs``."""

    PACKING = {1: 1.0, 2: 1.1, 3: 0.7, 4: 1.3}

    def __init__(self, unreadable=(), ceiling=float("inf")):
        self.runs = []
        self.unreadable = set(unreadable)  # (seed, cv) whose UCS cannot be read
        self.ceiling = ceiling  # tensile strengths above it give no UCS

    def say(self, text):
        pass

    def prefetch(self, jobs):
        pass

    def run(self, test, params):
        seed, cv = params["specimen.seed"], params["effect.heterogeneity.cv"]
        strength = params["bond.tensile_strength"]
        if (seed, cv, strength) not in self.runs:
            self.runs.append((seed, cv, strength))
        unreadable = (seed, cv) in self.unreadable or strength > self.ceiling
        return {"ucs_pa": math.nan if unreadable else strength * self.PACKING[seed] * (1 - cv),
                "young_pa": params["bond.effective_modulus"]}


def test_the_as_is_round_runs_on_the_probe_seeds_against_the_base_on_the_same_seeds(
        tiny_campaign):
    from bpmpipe.effects.runs import measure_setting

    model = CalibratedModel.from_campaign(tiny_campaign)
    seeds, ucs = [1, 2, 3, 4], [VirtualTest("ucs")]
    store = SeededStandIn()
    base = measure_setting(store, model.params, (), seeds, ucs)
    assert [run[0] for run in store.runs] == seeds  # the base always runs on every seed
    result = measure_setting(store, model.params, (("heterogeneity", 0.2),), seeds, ucs,
                             wanted=base.targets, tolerances=model.tolerances,
                             probe_seeds=2)
    strength = model.params["bond.tensile_strength"]
    # as is on seeds 1-2 only (the base's runs on them are read from the store), then
    # round 1 on all 4
    assert [(s, cv) for s, cv, _ in store.runs[4:]] == [(1, 0.2), (2, 0.2), (1, 0.2),
                                                       (2, 0.2), (3, 0.2), (4, 0.2)]
    # the paired ratio restores the base exactly, although seeds 1-2 are stronger than
    # the mean of all four (1.05 against 1.025): a ratio of unpaired means would not
    assert result.strength_factor == pytest.approx(1 / 0.8) and result.rounds == 1
    assert result.target_errors["ucs"] == pytest.approx(0.0, abs=1e-12)
    assert store.runs[-1][2] == pytest.approx(strength / 0.8)
    assert result.values.shape == (4, len(ucs[0].features()))


def test_the_as_is_round_pairs_only_seeds_read_on_both_sides_and_falls_back_to_all(
        tiny_campaign):
    from bpmpipe.effects.runs import measure_setting

    model = CalibratedModel.from_campaign(tiny_campaign)
    seeds, ucs, cv = [1, 2, 3, 4], [VirtualTest("ucs")], (("heterogeneity", 0.2),)
    strength = model.params["bond.tensile_strength"]
    base = measure_setting(SeededStandIn(), model.params, (), seeds, ucs)

    def tuned(store):
        return measure_setting(store, model.params, cv, seeds, ucs, wanted=base.targets,
                               tolerances=model.tolerances, probe_seeds=2)

    # seed 2 unreadable with the effect: the ratio is seed 1's alone, still exact
    store = SeededStandIn(unreadable={(2, 0.2)})
    one = tuned(store)
    assert one.probe_seeds == 2 and one.strength_factor == pytest.approx(1 / 0.8)
    # neither probe seed reads with the effect: the as-is round runs on every seed,
    # against the base's mean over all of them
    store = SeededStandIn(unreadable={(1, 0.2), (2, 0.2)})
    every = tuned(store)
    assert every.probe_seeds == 4
    assert sorted(s for s, c, st in store.runs if c == 0.2 and st == strength) == seeds
    # seeds 3-4 read, seeds 1-2 (the stronger ones) do not: factor from the unpaired means
    assert every.strength_factor == pytest.approx(base.targets["ucs"] / (0.8 * strength))
    # round 1 unreadable (strengths above the ceiling): the as-is round is kept, and its
    # targets and errors are recorded over every seed, not the probe seeds' pair
    store = SeededStandIn(ceiling=strength)
    kept = tuned(store)
    assert kept.rounds == 0 and kept.strength_factor == 1.0
    assert kept.targets["ucs"] == pytest.approx(0.8 * base.targets["ucs"])
    assert kept.target_errors["ucs"] == pytest.approx(-0.2)
