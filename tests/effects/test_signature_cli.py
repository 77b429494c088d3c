"""``bpmpipe effect``: the listing, a signature and an additivity check end to end on
the tiny campaign, and bad input refused in one line with exit 2 and nothing written."""

import json

import pytest

from bpmpipe.cli.main import main
from bpmpipe.effects.registry import EFFECTS
from bpmpipe.effects.signature import read_signature
from tiny_campaign import write_campaign


@pytest.fixture(scope="module")
def tiny_campaign(tmp_path_factory):
    """The files of a tiny calibrated campaign (:mod:`signature_campaign`)."""
    return write_campaign(tmp_path_factory.mktemp("campaign") / "tiny")


def test_effect_list_names_every_effect(capsys):
    assert main(["effect", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["effects"]
    assert [r["name"] for r in rows] == list(EFFECTS)
    assert {r["kind"] for r in rows} <= {"physical", "numerical"}
    assert main(["effect", "list"]) == 0
    assert "platen_friction" in capsys.readouterr().out


@pytest.mark.parametrize("argv, parameter", [
    (["--effect", "nope", "--levels", "0.5"], "effect = 'nope'"),
    (["--effect", "platen_friction", "--levels", "0,0.5"], "--levels = '0'"),
    (["--effect", "platen_friction", "--levels", "0.25,0.9"], "effect.platen_friction = 0.9"),
    (["--effect", "platen_friction", "--levels", "x"], "--levels = 'x'"),
    (["--effect", "platen_friction", "--levels", "0.5", "--tests", "ucs,foo"],
     "--tests = 'foo'"),
    (["--effect", "platen_friction", "--levels", "0.5", "--tests", "triaxial"],
     "--tests = 'triaxial'"),
    (["--effect", "platen_friction", "--levels", "0.5", "--seeds", "1"], "--seeds = 1"),
])
def test_bad_signature_input_is_one_line_exit_2_nothing_written(
        tiny_campaign, tmp_path, capsys, argv, parameter):
    out = tmp_path / "out" / "s.nc"
    code = main(["effect", "signature", *argv, "--campaign", str(tiny_campaign),
                 "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and parameter in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_missing_campaign_and_a_bad_pair_are_refused(tmp_path, tiny_campaign, capsys):
    out = tmp_path / "s.nc"
    assert main(["effect", "signature", "--effect", "loading_rate", "--levels", "1",
                 "--campaign", str(tmp_path / "none"), "--out", str(out)]) == 2
    assert "--campaign" in capsys.readouterr().err
    assert main(["effect", "additivity", "--effects", "loading_rate", "--levels", "1",
                 "--campaign", str(tiny_campaign), "--out", str(tmp_path / "a.json")]) == 2
    assert "--effects" in capsys.readouterr().err
    assert main(["effect", "additivity", "--effects", "loading_rate,platen_friction",
                 "--levels", "1", "--campaign", str(tiny_campaign),
                 "--out", str(tmp_path / "a.json")]) == 2
    assert "one level per effect" in capsys.readouterr().err
    assert main(["effect", "signature", "--effect", "loading_rate", "--levels", "1",
                 "--campaign", str(tiny_campaign), "--out", str(tmp_path / "s.json")]) == 2
    assert ".nc" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_signature_from_the_command_line(tiny_campaign, tmp_path, capsys):
    out = tmp_path / "signatures" / "loading_rate.nc"
    assert main(["effect", "signature", "--effect", "loading_rate", "--levels", "1",
                 "--seeds", "2", "--campaign", str(tiny_campaign), "--out", str(out),
                 "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["seeds"] == [1, 2] and summary["simulated"] == 6
    assert "re-tuning round 1" in captured.err
    signature = read_signature(out)
    assert signature.effect == "loading_rate" and signature.kind == "numerical"
    assert signature.attrs["file"]["campaign"] == str(tiny_campaign)
    assert signature.attrs["file"]["seed_list"] == "1,2"
    assert (tmp_path / "signatures" / "runs" / "ucs").is_dir()
    # the same command again reads every run from the cache
    assert main(["effect", "signature", "--effect", "loading_rate", "--levels", "1",
                 "--seeds", "2", "--campaign", str(tiny_campaign), "--out", str(out),
                 "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["simulated"] == 0


@pytest.mark.slow
def test_additivity_from_the_command_line(tiny_campaign, tmp_path, capsys):
    out = tmp_path / "additivity.json"
    assert main(["effect", "additivity", "--effects", "platen_friction,loading_rate",
                 "--levels", "0.5,1", "--seeds", "2", "--campaign", str(tiny_campaign),
                 "--out", str(out), "--quiet"]) == 0
    result = json.loads(out.read_text())
    assert result["effects"] == ["platen_friction", "loading_rate"]
    assert result["df"] > 0 and result["additive"] in (True, False)
    assert set(result["retune"]) == {"first", "second", "joint"}


def test_effect_show_prints_the_change_with_its_interval(tmp_path, capsys):
    import numpy as np

    from bpmpipe.effects.signature import estimate, write_signature

    rng = np.random.default_rng(0)
    values = rng.normal(0.0, 1.0, (2, 4, 2)) + [[[0.0, 0.0]], [[2.0, 0.0]]]
    signature = estimate("loading_rate", "numerical", ["ucs:peak_pa", "ucs:young_pa"],
                         [1.0], values, [1, 2, 3, 4],
                         {"retune": {"strength_factor": [0.97], "modulus_factor": [1.01]}})
    path = tmp_path / "s.nc"
    write_signature(signature, path, {})
    assert main(["effect", "show", str(path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    peak = rows[0]
    assert peak["feature"] == "ucs:peak_pa" and peak["determined"] == 4
    assert peak["change"] == pytest.approx(signature.change[0, 0])
    half = 3.182446305284263 * np.sqrt(signature.change_cov[0, 0, 0])  # t(0.975, 3 df)
    assert peak["high"] - peak["change"] == pytest.approx(half, rel=1e-9)
    assert main(["effect", "show", str(path), "--markdown"]) == 0
    text = capsys.readouterr().out
    assert "strengths x 0.9700" in text and "| ucs:peak_pa | 1 |" in text


def test_the_base_runs_are_shared_by_the_signatures(tiny_campaign, tmp_path, capsys):
    base = tmp_path / "signatures" / "base.json"
    assert main(["effect", "base", "--seeds", "2", "--campaign", str(tiny_campaign),
                 "--out", str(base), "--quiet"]) == 0
    summary = json.loads(base.read_text())
    assert summary["seeds"] == [1, 2] and summary["simulated"] == 2
    assert summary["targets"]["ucs"] > 0 and summary["provenance"]["git_commit"]
    assert main(["effect", "signature", "--effect", "platen_friction", "--levels", "0.5",
                 "--seeds", "2", "--campaign", str(tiny_campaign), "--quiet", "--json",
                 "--out", str(tmp_path / "signatures" / "platen_friction.nc")]) == 0
    assert json.loads(capsys.readouterr().out)["simulated"] == 4  # the base runs were read


def test_effect_show_wide_puts_every_level_in_one_table(tmp_path, capsys):
    import numpy as np

    from bpmpipe.effects.signature import estimate, write_signature

    rng = np.random.default_rng(1)
    values = rng.normal(0.0, 1e6, (3, 4, 1)) + np.array([0.0, 5e7, 0.0])[:, None, None]
    values[:, :, 0] += 2e8
    path = tmp_path / "s.nc"
    write_signature(estimate("platen_friction", "physical", ["ucs:peak_pa"], [0.25, 0.5],
                             values, [1, 2, 3, 4]), path, {})
    assert main(["effect", "show", "--wide", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "| feature (unit) | base | platen_friction 0.25 | platen_friction 0.5 |"
    cells = lines[2].split(" | ")
    assert cells[0] == "| ucs:peak_pa (MPa)" and cells[2].startswith("**+5")  # +50 MPa
    assert not cells[3].startswith("**")  # level 2 equals the base up to noise


@pytest.fixture
def null_pair(monkeypatch):
    """Two physical effects that change nothing: every run of theirs is a base run, so
    the interaction v_AB - v_A - v_B + v_0 is exactly zero only if its signs are right."""
    from bpmpipe.effects import registry

    for name in ("null_a", "null_b"):
        monkeypatch.setitem(registry.EFFECTS, name, registry.Effect(
            name, registry.PHYSICAL, "nothing (1)", 1.0, "test", lambda params, eta: {}))


def test_an_interaction_from_the_command_line(tiny_campaign, tmp_path, capsys, null_pair):
    import numpy as np

    out = tmp_path / "signatures" / "null_a+null_b.nc"
    argv = ["effect", "interaction", "--effects", "null_b,null_a", "--levels", "0.5,0.25",
            "--seeds", "2", "--campaign", str(tiny_campaign), "--out", str(out), "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    # the base runs; every other run is one of them, read from the cache
    assert summary["simulated"] == 2 and summary["levels"] == [0.25, 0.5]
    signature = read_signature(out)
    assert signature.effect == "null_a+null_b" and signature.kind == "physical"
    assert signature.levels.tolist() == [0.125]
    assert signature.attrs["interaction_levels"] == [0.25, 0.5]
    determined = np.isfinite(signature.change)
    assert determined[0, signature.features.index("ucs:peak_pa")]
    assert (signature.change[determined] == 0.0).all()
    # resumes from the cache
    assert main([*argv, "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["simulated"] == 0


@pytest.mark.parametrize("effects, levels, out, parameter", [
    ("flaws", "0.25", "i.nc", "two effect names"),
    ("flaws,heterogeneity", "0.25", "i.nc", "one level per effect"),
    ("flaws,heterogeneity", "0.25,2", "i.nc", "effect.heterogeneity = 2"),
    ("flaws,resolution", "0.25,0.1", "i.nc", "two physical effects"),
    ("flaws,heterogeneity", "0.25,0.5", "i.json", "a .nc file name"),
])
def test_bad_interaction_input_is_one_line_exit_2_nothing_written(
        tiny_campaign, tmp_path, capsys, effects, levels, out, parameter):
    target = tmp_path / "out" / out
    code = main(["effect", "interaction", "--effects", effects, "--levels", levels,
                 "--campaign", str(tiny_campaign), "--out", str(target)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and parameter in err[0], err
    assert not (tmp_path / "out").exists()
