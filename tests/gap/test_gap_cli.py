"""A tiny diagnosis end to end through the command line: pseudo-lab data from a tiny
campaign with a hidden effect (``bpmpipe synth-lab``), then ``bpmpipe gap`` on them;
the answer key out of the diagnosis' reach; bad input refused with one line; and a
re-pick within the solution family tried before any effect, on data made by one of the
family's extremes."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from bpmpipe.cli.main import main
from bpmpipe.data.provenance import provenance
from bpmpipe.effects.signature import write_signature
from bpmpipe.params import resolve
from tiny_campaign import PICK, hand_signature, write_campaign

VERDICT_KINDS = {"none", "effect", "pair", "indistinguishable", "unexplained", "repick"}
#: a hand-made solution family of the tiny campaign (it has no design to fit surfaces
#: to): its two extremes trade the bonds' stiffness ratio (Poisson's ratio) against the
#: effective modulus, which holds E roughly; at resolution 6 they hold UCS and E only to
#: about 10 %, so this campaign's tolerance is wider than a real one
LOW = {**PICK, "bond.stiffness_ratio": 1.0, "bond.effective_modulus": 6.5e10}
HIGH = {**PICK, "bond.stiffness_ratio": 4.0, "bond.effective_modulus": 1.05e11}
FAMILY_TOLERANCE = {"ucs": 0.15, "young": 0.15, "poisson": 0.5}
#: coded positions of the members of the hand-made family.csv along that trade-off
FAMILY_STEPS = (-1.0, -0.5, 0.0, 0.5, 1.0)


def _member(t):
    """The member at coded position t in [-1, 1] (LOW at -1, the pick at 0, HIGH at 1)."""
    end = LOW if t < 0 else HIGH
    return {k: PICK[k] + abs(t) * (end[k] - PICK[k]) for k in PICK}


def _coded(t):
    return {k: (t if k in ("bond.stiffness_ratio", "bond.effective_modulus") else 0.0)
            for k in PICK}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    root = tmp_path_factory.mktemp("gap")
    campaign = write_campaign(root / "campaign")
    folder = campaign / "signatures"
    for effect, kind, scale in (("heterogeneity", "physical", -0.3),
                                ("flaws", "physical", 0.2),
                                ("loading_rate", "numerical", 0.01)):
        write_signature(hand_signature(effect, kind, scale), folder / f"{effect}.nc",
                        provenance(resolve(), seed=1))
    data, key = root / "data" / "lab.yaml", root / "key" / "key.json"
    assert main(["synth-lab", "--campaign", str(campaign), "--effect", "heterogeneity",
                 "--level", "0.5", "--tests", "ucs,bts", "--replicates", "3", "--seed", "4",
                 "--out", str(data), "--key", str(key), "--quiet"]) == 0
    return root, campaign, data, key


@pytest.fixture(scope="module")
def family(made):
    """A campaign whose solution family's low extreme made the data (a control at the
    campaign's own resolution: no effect, only another member of the family)."""
    root, first, _, _ = made
    campaign = write_campaign(root / "family", tolerance=FAMILY_TOLERANCE)
    record = json.loads((campaign / "optimum.json").read_text())
    record["pick"]["coded"] = _coded(0.0)
    record["extremes"] = [{"end": end, "varied": "bond.stiffness_ratio", "natural": member,
                           "coded": _coded(t)}
                          for end, member, t in (("low", LOW, -1.0), ("high", HIGH, 1.0))]
    (campaign / "optimum.json").write_text(json.dumps(record))
    # family.csv: five members along the same trade-off, the two ends the extremes
    rows = [{**{f"coded.{k}": v for k, v in _coded(t).items()}, **_member(t)}
            for t in FAMILY_STEPS]
    pd.DataFrame(rows).to_csv(campaign / "family.csv", index=False)
    shutil.copytree(first / "signatures", campaign / "signatures")
    maker = write_campaign(root / "maker", tolerance=FAMILY_TOLERANCE)
    (maker / "optimum.json").write_text(json.dumps({"reachable": True,
                                                    "pick": {"natural": LOW, "coded": {}}}))
    data = root / "family-data" / "lab.yaml"
    assert main(["synth-lab", "--campaign", str(maker), "--tests", "ucs", "--replicates",
                 "3", "--seed", "6", "--resolution", "6", "--out", str(data), "--key",
                 str(root / "family-key.json"), "--quiet"]) == 0
    return root, campaign, data


def test_the_data_set_never_names_the_mechanism(made):
    root, _, data, key = made
    answer = json.loads(key.read_text())
    assert answer["verdict"] == "heterogeneity" and answer["seeds"][0] >= 1_000_000
    assert answer["resolution"] != 6.0  # another resolution than the campaign's
    for path in data.parent.rglob("*"):
        if path.is_file():
            text = path.read_text(errors="replace").lower()
            assert "heterogeneity" not in text and "effect" not in text, path
    assert not any(p.suffix == ".json" for p in data.parent.rglob("*"))


def test_a_diagnosis_through_the_command_line(made, capsys):
    root, campaign, data, key = made
    out = root / "gap"
    assert main(["gap", "--lab", str(data), "--campaign", str(campaign), "--out", str(out),
                 "--seeds", "3", "--quiet"]) == 0
    result = json.loads((out / "gap.json").read_text())
    assert result["lab_tests"] == ["ucs", "bts"]
    assert result["kind"] in VERDICT_KINDS
    assert "causes" not in result["statement"]
    assert (out / "gap_map.png").stat().st_size > 0
    # the targets are matched by construction: never evidence
    assert not {"ucs:peak_pa", "ucs:young_pa"} & {r["feature"] for r in result["where"]["rows"]}
    # BTS features are compared, but no signature holds them: said, not dropped
    reasons = {c.get("feature"): c["reason"] for c in result["cannot_conclude"]}
    assert "no signature of the library holds" in reasons["bts:bts_pa"]
    # the tiny campaign records no solution family: no re-pick, and the reason why
    assert result["repick"]["tried"] == [] and result["repick"]["reason"]
    # the page and the overlay beside gap.json (UCS has curves, BTS none)
    assert [o["test"] for o in result["overlays"]] == ["ucs"]
    assert (out / "overlay_ucs.png").stat().st_size > 0
    assert result["verdict"] in (out / "gap.html").read_text()
    # the answer key moved away changes nothing: the diagnosis never reads it (the runs
    # are a cache of the model's own runs, keyed by their parameters: copied, not redone)
    hidden = root / "elsewhere.json"
    shutil.move(key, hidden)
    again = root / "gap-again"
    shutil.copytree(out / "runs", again / "runs")
    assert main(["gap", "--lab", str(data), "--campaign", str(campaign), "--out",
                 str(again), "--seeds", "3", "--quiet"]) == 0
    shutil.move(hidden, key)
    second = json.loads((again / "gap.json").read_text())
    assert second["verdict"] == result["verdict"]
    assert second["where"]["rows"] == result["where"]["rows"]


def test_a_member_of_the_family_is_no_gap_beyond_the_familys_spread(family):
    """The family's low extreme made the data.  Against the pick alone they depart
    (before the family's term the pick showed a gap, a sum of z^2 of 112, which the low
    end's re-pick closed); with the family's spread in the model-form
    term they lie within what the family spans: no gap, nothing to re-pick, no effect to
    name."""
    root, campaign, data = family
    out = root / "gap-family"
    # the pick's specimens are those of the first diagnosis (same seeds and resolution)
    shutil.copytree(root / "gap" / "runs" / "specimens", out / "runs" / "specimens")
    assert main(["gap", "--lab", str(data), "--campaign", str(campaign), "--out", str(out),
                 "--seeds", "2", "--quiet"]) == 0
    result = json.loads((out / "gap.json").read_text())
    # the probes (the two ends of the family's one principal axis) are the extremes'
    # settings again: run and counted once
    assert result["family_spread"]["members"] == ["extreme low", "extreme high"]
    rows = result["where"]["rows"]
    assert all(r["var_form"] == pytest.approx(r["var_artefacts"] + r["var_family"])
               for r in rows)
    assert any(r["var_family"] > 0 and "solution family" in r["form_from"] for r in rows)
    # without the family's term the member's Poisson's ratio departs by z -9.3 and the
    # sum of z^2 is 8 times what it is with the term (on 2 packings a single z of -9.3
    # is not Holm-significant on its 1.3 Welch degrees of freedom) ...
    alone = {r["feature"]: r["difference"] / np.sqrt(r["var_lab"] + r["var_model"]
                                                     + r["var_artefacts"]) for r in rows}
    z = {r["feature"]: r["z"] for r in rows}
    assert alone["ucs:poisson"] < -5.0 and abs(z["ucs:poisson"]) < 2.0
    assert sum(v ** 2 for v in alone.values()) > 4.0 * sum(v ** 2 for v in z.values())
    # ... with it none is, and the verdict says there is no gap
    assert result["where"]["significant"] == []
    assert result["verdict"] == "none" and result["repick"]["tried"] == []
    assert result["shrink"] is None


@pytest.mark.parametrize("argv, option", [
    (["--effect", "heterogeneity", "--level", "0"], "--level"),
    (["--effect", "heterogeneity", "--level", "2"], "effect.heterogeneity"),
    (["--effect", "bedding", "--level", "0.5"], "--effect"),
    (["--effect", "flaws", "--level", "0.1", "--level", "0.2"], "--level"),
    (["--replicates", "0"], "--replicates"),
])
def test_bad_synth_lab_input_is_one_line_and_nothing_written(made, tmp_path, capsys, argv,
                                                             option):
    _, campaign, _, _ = made
    code = main(["synth-lab", "--campaign", str(campaign), *argv, "--seed", "1",
                 "--out", str(tmp_path / "d" / "lab.yaml"), "--key", str(tmp_path / "k.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and option in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_the_key_may_not_lie_with_the_data(made, tmp_path, capsys):
    _, campaign, _, _ = made
    code = main(["synth-lab", "--campaign", str(campaign), "--seed", "1",
                 "--out", str(tmp_path / "d" / "lab.yaml"),
                 "--key", str(tmp_path / "d" / "key.json")])
    assert code == 2 and "--key" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bad_gap_input(made, tmp_path, capsys):
    _, campaign, data, _ = made
    assert main(["gap", "--lab", str(data), "--campaign", str(campaign),
                 "--out", str(tmp_path / "g"), "--seeds", "1"]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert main(["gap", "--lab", str(tmp_path / "none.yaml"), "--campaign", str(campaign),
                 "--out", str(tmp_path / "g")]) == 2
    assert "--lab" in capsys.readouterr().err
    assert not (tmp_path / "g").exists()


def test_a_case_that_fails_part_way_leaves_no_raw_records(made, tmp_path, monkeypatch):
    from bpmpipe.errors import SimulationError
    from bpmpipe.gap import synth

    _, campaign, _, key = made
    real, calls = synth.import_machine_curve, []

    def second_fails(*args, **kwargs):
        calls.append(args[0])
        if len(calls) == 2:
            raise SimulationError("an import that fails on the second specimen")
        return real(*args, **kwargs)

    monkeypatch.setattr(synth, "import_machine_curve", second_fails)
    data = tmp_path / "case" / "lab.yaml"
    # the key's run cache is the made data's: its UCS runs are read, not simulated
    argv = ["synth-lab", "--campaign", str(campaign), "--effect", "heterogeneity",
            "--level", "0.5", "--tests", "ucs", "--replicates", "3", "--seed", "4",
            "--raw", "--out", str(data), "--key", str(tmp_path / "key.json"), "--quiet"]
    shutil.copytree(f"{key}.runs", tmp_path / "key.json.runs")
    assert main(argv) != 0 and len(calls) == 2
    assert list((tmp_path / "case").iterdir()) == []  # no raw/, no staging, no data
    monkeypatch.setattr(synth, "import_machine_curve", real)
    assert main(argv) == 0
    imported = yaml.safe_load(data.read_text())["specimens"]
    raws = [Path(s["curve"]["import"]["raw"]) for s in imported]
    assert len(raws) == 3 and all(p.parent == data.parent / "raw" and p.exists()
                                  for p in raws)
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == \
        sorted(["raw", "lab.yaml", *(s["curve"]["file"] for s in imported)])
    # a run again that fails after its records replaced raw/ puts the old ones back
    (data.parent / "raw" / "old-record-marker").write_text("the records before")
    before = {p.name: p.read_bytes() for p in (data.parent / "raw").iterdir()}
    written = data.read_bytes()

    def write_fails(*args, **kwargs):
        raise SimulationError("a data set that cannot be written")

    monkeypatch.setattr(synth, "write_labdata", write_fails)
    assert main(argv) != 0
    assert {p.name: p.read_bytes() for p in (data.parent / "raw").iterdir()} == before
    assert data.read_bytes() == written
    assert sorted(p.name for p in (tmp_path / "case").iterdir()) == \
        sorted(["raw", "lab.yaml", *(s["curve"]["file"] for s in imported)])
