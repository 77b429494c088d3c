"""The blind benchmark of the gap diagnosis: the case draws (fixed by the seed, levels
between the detection threshold and the largest level, never a measured level, half
raw), the gap test's power and the detection threshold it sets, the key guard, and a
reduced benchmark end to end through the command line on a tiny campaign."""

import json

import numpy as np
import pytest

from bpmpipe.cli.main import main
from bpmpipe.data.provenance import provenance
from bpmpipe.effects.signature import write_signature
from bpmpipe.errors import InputError
from bpmpipe.gap import benchmark
from bpmpipe.gap.attribute import gap_power
from bpmpipe.gap.benchmark import (
    KeyGuard,
    detection_thresholds,
    diagnostic_residual,
    draw_cases,
)
from bpmpipe.gap.synth import OUT_OF_LIBRARY
from bpmpipe.gap.thresholds import DETECTION_POWER
from bpmpipe.params import resolve
from tiny_campaign import hand_signature, write_campaign

SIGNATURES = {name: hand_signature(name, "physical", scale) for name, scale in
              (("flaws", 0.2), ("heterogeneity", -0.3), ("interlocking", 0.1))}
THRESHOLDS = {"flaws": 0.2, "heterogeneity": 0.3, "interlocking": None}
SIZES = {"effect_cases": 12, "pairs": 4, "controls": 5, "out_of_library": 3}


def test_cases_are_fixed_by_the_seed_alone():
    one = draw_cases(7, THRESHOLDS, SIGNATURES, 4, **SIZES)
    assert one == draw_cases(7, THRESHOLDS, SIGNATURES, 4, **SIZES)
    assert one != draw_cases(8, THRESHOLDS, SIGNATURES, 4, **SIZES)
    assert [c.ident for c in one] == [f"c{n:03d}" for n in range(20)]


def test_the_draws_follow_the_rules():
    cases = draw_cases(3, THRESHOLDS, SIGNATURES, 4, **SIZES)
    effects = [c for c in cases if c.in_library and c.mechanisms]
    assert len(effects) == 12 and sum(len(c.mechanisms) == 2 for c in effects) == 4
    assert sum(not c.mechanisms for c in cases) == 5
    outside = [c for c in cases if not c.in_library]
    # the mechanisms only synth-lab has, in turn
    assert len(outside) == 3
    assert sorted(c.mechanisms[0][0] for c in outside) == ["cement_width", "cement_width",
                                                           "grain_mix"]
    assert sum(c.raw for c in cases) == 10  # half brought in as raw records
    assert {c.member for c in cases} <= {-1, 0, 1, 2, 3}
    for case in effects:
        for name, eta in case.mechanisms:
            assert name != "interlocking"  # not detectable: never drawn
            sig = SIGNATURES[name]
            assert THRESHOLDS[name] <= eta <= sig.max_level
            assert min(abs(eta - sig.levels)) > benchmark.LEVEL_CLEARANCE * sig.max_level


def test_no_detectable_effect_is_refused():
    with pytest.raises(InputError, match="detectable"):
        draw_cases(1, {"flaws": None}, SIGNATURES, 0, **SIZES)


def noise_of_hand_signatures(scale, seeds=5, replicates=3):
    """The diagnosis' noise (:func:`diagnostic_residual`) of base runs whose features
    scatter by ``scale`` of the hand signatures' typical sizes, independently."""
    sig = SIGNATURES["flaws"]
    size = np.abs(sig.change[-1]) / 0.4  # the typical size (hand_signature: 2 x 0.2)
    rng = np.random.default_rng(11)
    base = scale * size * rng.standard_normal((seeds, len(size)))
    return diagnostic_residual(base, list(sig.features), replicates)


def test_a_feature_without_noise_is_left_out_of_the_thresholds_noise():
    # equal on every seed and no model-form term: no sd to judge it by (the diagnosis
    # leaves it out too); a NaN on one seed: undetermined
    sig = SIGNATURES["flaws"]
    base = np.random.default_rng(2).standard_normal((5, len(sig.features)))
    base[:, 0] = 1.0
    base[2, 1] = np.nan
    noise, undetermined = diagnostic_residual(base, list(sig.features), 3)
    assert undetermined == list(sig.features[:2])
    assert noise.names == tuple(sig.features[2:]) and np.all(noise.sd > 0)


def test_the_thresholds_noise_holds_the_familys_term_as_the_diagnosis_does():
    # a feature equal on every seed is kept once the family moves it; the others get
    # the family's variance on top of nothing else (no artefacts here)
    sig = SIGNATURES["flaws"]
    names = list(sig.features)
    base = np.random.default_rng(2).standard_normal((5, len(names)))
    base[:, 0] = 1.0
    noise, undetermined = diagnostic_residual(base, names, 3, family={names[0]: 0.5,
                                                                      names[1]: 0.25})
    assert undetermined == [] and noise.names == tuple(names)
    np.testing.assert_allclose(noise.form_var, [0.5, 0.25] + [0.0] * (len(names) - 2))


def test_the_gap_test_holds_its_level_and_gains_power_with_the_change():
    noise, undetermined = noise_of_hand_signatures(0.1)
    assert undetermined == []
    sig = SIGNATURES["flaws"]
    sigs = list(SIGNATURES.values())
    levels = [0.0, 0.1, 0.3, 1.0]
    power = gap_power(noise, sigs, np.array([sig.at(e)[0] for e in levels]), seed=3,
                      trials=400)
    # no change: rejected at about alpha (binomial 99.9 % bounds of 400 trials at 5 %)
    assert 0.02 <= power[0] <= 0.09, power
    assert np.all(np.diff(power) >= -0.03) and power[-1] == 1.0, power


def test_the_detection_threshold_is_where_the_gap_test_finds_the_effect():
    noise, _ = noise_of_hand_signatures(0.1)
    sigs = list(SIGNATURES.values())
    found = detection_thresholds(sigs, noise, seed=5, grid=10)
    sig = sigs[0]
    eta = found[sig.effect]
    step = sig.max_level / 10
    assert eta is not None and step <= eta <= sig.max_level
    below, at = gap_power(noise, sigs, np.array([sig.at(eta - step)[0], sig.at(eta)[0]]),
                          seed=5, trials=400)
    # 400 trials: each power to within 0.02 sd, the search's within 0.028
    assert below < DETECTION_POWER + 0.07 and at > DETECTION_POWER - 0.07, (below, at)
    # a hundred times the noise: not found by the largest level
    noisy = detection_thresholds(sigs, noise_of_hand_signatures(10.0)[0], seed=5, grid=4,
                                 trials=50)
    assert noisy == dict.fromkeys(SIGNATURES)


def test_the_key_guard_refuses_the_key_folder_only(tmp_path):
    key, other = tmp_path / "key", tmp_path / "data"
    key.mkdir()
    other.mkdir()
    (key / "answer.json").write_text("{}")
    (other / "lab.yaml").write_text("rock: x\n")
    with KeyGuard(key):
        assert (other / "lab.yaml").read_text() == "rock: x\n"
        with pytest.raises(PermissionError, match="answer key"):
            (key / "answer.json").read_text()
        with pytest.raises(PermissionError):
            list(key.iterdir())
    assert (key / "answer.json").read_text() == "{}"


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    campaign = write_campaign(root / "campaign")
    # signatures large against the base scatter of two fresh seeds of the tiny campaign,
    # so that both effects are drawn whatever the packing (the scales of SIGNATURES left
    # flaws and heterogeneity undetectable on the AVX2 class's packings; with two seeds
    # and two replicates the gap test found neither at 1x with a power of 0.8, and finds
    # both at 3x); flaws' levels within its range (at most 0.5)
    for name, scale, levels in (("flaws", 3.0, (0.25, 0.5)),
                                ("heterogeneity", -3.0, (0.5, 1.0))):
        write_signature(hand_signature(name, "physical", scale, levels=levels),
                        campaign / "signatures" / f"{name}.nc", provenance(resolve(), seed=1))
    out = root / "bench"
    argv = ["gap-benchmark", "--campaign", str(campaign), "--seed", "5", "--out", str(out),
            "--effect-cases", "1", "--pairs", "0", "--controls", "1",
            "--out-of-library", "1", "--replicates", "2", "--seeds", "2", "--quiet"]
    return root, out, argv


def test_a_reduced_benchmark_through_the_command_line(reduced, capsys):
    root, out, argv = reduced
    assert main([*argv, "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert scores["cases"] == 3 and scores["missing"] == []
    assert sum(sum(row.values()) for row in scores["confusion"].values()) == 3
    assert set(scores["confusion"]) == {"none", "out-of-library",
                                        *[k for k in scores["confusion"]
                                          if k in ("flaws", "heterogeneity")]}
    for name in ("top1_accuracy", "false_alarm_rate", "unexplained_rate", "eta_coverage",
                 "median_shrink", "median_runner_up_shrink", "above_runner_up", "wall_s",
                 "serial_wall_s"):
        assert name in scores
    assert scores["raw_cases"] == 1
    assert (out / "confusion.png").stat().st_size > 0
    assert json.loads((out / "benchmark.json").read_text())["confusion"] == \
        scores["confusion"]
    # outside the key folder no case is tied to a mechanism: the plan lists the case ids
    # and the library's thresholds only; the data name nothing
    key = json.loads((out / "key" / "cases.json").read_text())
    names = {m[0] for c in key["cases"] for m in c["mechanisms"]}
    public = json.loads((out / "plan.json").read_text())
    assert public["cases"] == [c["ident"] for c in key["cases"]]
    assert not any(name in json.dumps(public) for name in OUT_OF_LIBRARY)
    assert not any(f"{m[1]:.6g}" in json.dumps(public) for c in key["cases"]
                   for m in c["mechanisms"])
    for path in (out / "data").rglob("*"):
        if path.is_file():
            assert not any(n in path.read_text(errors="replace") for n in names), path


def test_a_finished_benchmark_resumes_without_a_run(reduced, capsys):
    root, out, argv = reduced
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*.nc")}
    assert main([*argv, "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.nc")} == before
    assert again["confusion"] == json.loads((out / "benchmark.json").read_text())["confusion"]


def test_a_plan_made_again_keeps_the_benchmark_start(reduced):
    """Snakemake re-plans a finished benchmark when a rule's code or parameters change:
    the same cases keep the first plan's start, so ``wall_s`` still spans every case."""
    from bpmpipe.gap.diagnose import read_signatures

    root, out, argv = reduced
    assert main(argv) == 0  # finished (or resumed, when this test runs alone)
    first = json.loads((out / "plan.json").read_text())
    wall = benchmark.score_benchmark(out)["wall_s"]
    again = benchmark.plan(benchmark_model(root), read_signatures(root / "campaign" /
                                                                  "signatures"),
                           out, seed=5, replicates=2, seeds=2, effect_cases=1, pairs=0,
                           controls=1, out_of_library=1)
    assert again["cases"] == first["cases"]
    assert again["started_utc"] == first["started_utc"]
    assert benchmark.score_benchmark(out)["wall_s"] == wall > 0


def test_the_diagnosis_cannot_read_the_key(reduced, monkeypatch):
    root, out, argv = reduced
    import bpmpipe.gap.diagnose as diagnose_module

    def peeking(lab, *args, **kwargs):
        return json.loads((out / "key" / "cases.json").read_text())

    monkeypatch.setattr(diagnose_module, "diagnose", peeking)
    ident = json.loads((out / "plan.json").read_text())["cases"][0]
    (out / "diagnosis" / ident / "gap.json").rename(out / "moved.json")
    try:
        with pytest.raises(PermissionError, match="answer key"):
            benchmark.run_case(benchmark_model(root), [], out, ident)
    finally:
        (out / "moved.json").rename(out / "diagnosis" / ident / "gap.json")


def benchmark_model(root):
    from bpmpipe.effects.measure import CalibratedModel

    return CalibratedModel.from_campaign(root / "campaign")


@pytest.mark.parametrize("argv, option", [
    (["--seed", "-1"], "--seed"),
    (["--seed", "1", "--replicates", "0"], "--replicates"),
    (["--seed", "1", "--seeds", "1"], "--seeds"),
    (["--seed", "1", "--controls", "-2"], "--controls"),
])
def test_bad_benchmark_input_is_one_line_and_nothing_written(reduced, tmp_path, capsys,
                                                            argv, option):
    root = reduced[0]
    code = main(["gap-benchmark", "--campaign", str(root / "campaign"), *argv,
                 "--out", str(tmp_path / "b")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and option in err[0], err
    assert not (tmp_path / "b").exists()


def test_the_threshold_counts_only_features_the_attribution_can_use():
    flaws, other = SIGNATURES["flaws"], hand_signature("heterogeneity", "physical", -0.3)
    lost = other.features.index("ucs:poisson")
    other.change[:, lost] = np.nan  # its runs did not determine the Poisson ratio
    kept = benchmark.attributable([flaws, other], list(flaws.features))
    assert "ucs:poisson" not in kept and "ucs:peak_pa" in kept
    # ratios of moduli that are functions of other features are not counted twice
    assert "ucs:secant_over_tangent" not in kept and "ucs:initial_over_tangent" not in kept


def test_the_named_effect_is_scored_against_the_runner_up_where_both_were_measured():
    held = {"fitted_on": "the UCS features (the other tests held out)",
            "held_out_gap": True, "shrink": 0.6, "overall": {"shrink": 0.7}}
    assert benchmark._shrinks(held) == (0.6, 0.7)
    # no gap on the held-out tests before: only the overall shrink counts
    assert benchmark._shrinks({**held, "held_out_gap": False}) == (None, 0.7)
    assert benchmark._shrinks({"reason": "the fitted level is 0"}) == (None, None)
    assert benchmark._shrinks(None) == (None, None)
    assert benchmark._beats([(0.6, 0.2), (0.1, 0.3), (None, 0.5), (0.4, None)]) == \
        {"fraction": 0.5, "n": 2}
    assert benchmark._beats([]) == {"fraction": None, "n": 0}
