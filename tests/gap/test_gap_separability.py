"""Telling effects apart from their signatures (:mod:`bpmpipe.gap.separability`) and
``bpmpipe effect separability``: exact answers on linear hand-made signatures, and bad
input."""

import json
import zlib

import numpy as np
import pytest

from bpmpipe.cli.main import main
from bpmpipe.effects.signature import Signature, estimate, write_signature
from bpmpipe.gap import separability as sep
from bpmpipe.gap.thresholds import DETECTION_NORM

FEATURES = ("ucs:poisson", "ucs:toe_fraction", "bts:bts_pa", "triaxial_10MPa:peak_pa")
NOISE = {"ucs:poisson": 0.01, "ucs:toe_fraction": 0.02, "bts:bts_pa": 1e6,
         "triaxial_10MPa:peak_pa": 5e6}
SD = np.array([NOISE[n] for n in FEATURES])


def linear(effect, per_unit, levels=(0.5, 1.0)):
    """A signature whose change is eta * per_unit (in noise units), with no uncertainty
    of its own, so that a mimic's miss has a closed form."""
    levels = np.asarray(levels, float)
    change = levels[:, None] * np.asarray(per_unit, float) * SD
    cov = np.zeros((len(levels), len(FEATURES), len(FEATURES)))
    return Signature(effect, "physical", FEATURES, levels, change, cov,
                     np.zeros(len(FEATURES)), 5)


def closed_form(target, imitator, names):
    """min over eta in [0, largest] of || (w - eta g) / sigma ||: the least-squares eta
    clipped to the range (the miss is a convex parabola in eta)."""
    k = [FEATURES.index(n) for n in names]
    w = target.change[-1, k] / SD[k]
    g = imitator.change[-1, k] / SD[k] / imitator.max_level
    eta = float(np.clip(w @ g / (g @ g), 0.0, imitator.max_level))
    return eta, float(np.linalg.norm(w - eta * g))


def test_a_mimic_reaches_the_least_squares_level_and_miss():
    a = linear("a", [3.0, 1.0, 5.0, 0.0])
    b = linear("b", [2.0, 2.0, 0.0, 1.0])
    names = list(FEATURES)
    eta, miss = closed_form(a, b, names)
    found = sep.mimic(a, 1.0, b, NOISE, names)
    # the grid step is 1/200 of the largest level; the miss is flat at its minimum
    assert found["eta"] == pytest.approx(eta, abs=0.5 / sep.MIMIC_GRID)
    assert found["miss"] == pytest.approx(miss, rel=1e-4)


def test_a_proportional_effect_mimics_exactly_and_an_orthogonal_one_not_at_all():
    a = linear("a", [2.0, 1.0, 0.0, 0.0])
    double = linear("b", [4.0, 2.0, 0.0, 0.0])
    assert sep.mimic(a, 1.0, double, NOISE, FEATURES) == {"eta": 0.5, "miss": 0.0}
    orthogonal = linear("c", [0.0, 0.0, 6.0, 0.0])
    # the best it can do is nothing: eta 0, the miss the target's own norm
    assert sep.mimic(a, 1.0, orthogonal, NOISE, FEATURES) == {
        "eta": 0.0, "miss": pytest.approx(np.sqrt(5.0))}


def test_the_test_sets_hold_ucs_fewest_first():
    assert sep.test_sets(FEATURES) == [
        ("ucs",), ("ucs", "bts"), ("ucs", "triaxial_10MPa"),
        ("ucs", "bts", "triaxial_10MPa")]


def test_a_pair_alike_in_the_ucs_test_is_told_apart_by_the_test_where_it_differs():
    a = linear("a", [5.0, 5.0, 6.0, 0.0])
    b = linear("b", [5.0, 5.0, -6.0, 0.0])
    (pair,) = sep.separability([b, a], NOISE)
    assert pair["effects"] == ["a", "b"]
    rows = {tuple(r["tests"]): r for r in pair["by_tests"]}
    assert rows[("ucs",)]["miss_first"] == pytest.approx(0.0, abs=1e-12)
    assert not rows[("ucs",)]["told_apart"]
    assert not rows[("ucs", "triaxial_10MPa")]["told_apart"]
    # with the BTS, b's best mimic of a leaves a miss the closed form gives
    eta, miss = closed_form(a, b, ["ucs:poisson", "ucs:toe_fraction", "bts:bts_pa"])
    assert rows[("ucs", "bts")]["miss_first"] == pytest.approx(miss, rel=1e-4)
    assert miss >= DETECTION_NORM
    assert pair["told_apart_by"] == ["ucs", "bts"]
    # more tests never lower a miss
    for small, big in ((("ucs",), ("ucs", "bts")),
                       (("ucs", "bts"), ("ucs", "bts", "triaxial_10MPa"))):
        assert rows[big]["miss_first"] >= rows[small]["miss_first"] - 1e-12
        assert rows[big]["miss_second"] >= rows[small]["miss_second"] - 1e-12


def test_a_pair_only_one_way_distinct_is_not_told_apart():
    # b can mimic nothing of a's BTS change, but a at a small level mimics b: a lab
    # showing b could be read as a, so the pair is not told apart
    a = linear("a", [4.0, 0.0, 8.0, 0.0])
    b = linear("b", [4.0, 0.0, 0.0, 0.0])
    (pair,) = sep.separability([a, b], NOISE)
    full = pair["by_tests"][-1]
    assert full["miss_first"] >= DETECTION_NORM > full["miss_second"]
    assert pair["told_apart_by"] is None


def _signature_file(path, effect, per_unit, kind="physical"):
    rng = np.random.default_rng(zlib.crc32(effect.encode()))
    base = rng.normal(0.0, 1.0, (5, len(FEATURES))) * SD
    levels = [0.5, 1.0]
    values = np.stack([base] + [base + eta * np.asarray(per_unit) * SD
                                + rng.normal(0.0, 0.05, base.shape) * SD for eta in levels])
    write_signature(estimate(effect, kind, FEATURES, levels, values, [1, 2, 3, 4, 5]),
                    path, {})


def _cli(capsys, *args):
    code = main(["effect", "separability", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_the_command_reads_a_folder_and_prints_every_pair(tmp_path, capsys):
    _signature_file(tmp_path / "flaws.nc", "flaws", [5.0, 5.0, 6.0, 0.0])
    _signature_file(tmp_path / "interlocking.nc", "interlocking", [5.0, 5.0, -6.0, 0.0])
    _signature_file(tmp_path / "platen_friction.nc", "platen_friction", [0.0, 0.0, 0.0, 9.0])
    # a measured interaction in the folder is a term of its pair's fit, not an effect
    _signature_file(tmp_path / "flaws+interlocking.nc", "flaws+interlocking",
                    [1.0, 0.0, 0.0, 0.0])
    code, text, err = _cli(capsys, tmp_path, "--json")
    assert code == 0, err
    out = json.loads(text)
    assert out["replicates"] == 3 and out["detection_norm"] == DETECTION_NORM
    assert all("flaws+interlocking" not in p["effects"] for p in out["pairs"])
    assert len(out["pairs"]) == 3
    by = {tuple(p["effects"]): p["told_apart_by"] for p in out["pairs"]}
    assert by[("flaws", "interlocking")] == ["ucs", "bts"]
    assert by[("flaws", "platen_friction")] == ["ucs", "triaxial_10MPa"]
    assert "triaxial_10MPa:peak_pa" not in out["unmoved"]
    code, table, _ = _cli(capsys, tmp_path, "--markdown", "--plot", tmp_path / "map.png")
    assert code == 0 and "| flaws 1, interlocking 1 |" in table
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, words", [
    (["{tmp}/none"], "DIR = "),
    (["{tmp}", "--replicates", "0"], "--replicates = 0"),
    (["{tmp}"], "at least 2 physical effects (it has 1)"),
    (["{tmp}", "--plot", "{tmp}/map.pdf"], "--plot = "),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, words):
    _signature_file(tmp_path / "flaws.nc", "flaws", [5.0, 5.0, 6.0, 0.0])
    code, out, err = _cli(capsys, *[a.format(tmp=tmp_path) for a in args])
    assert code == 2 and out == ""
    assert words in err and len(err.strip().splitlines()) == 1
