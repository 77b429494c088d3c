"""The friction points of issue #12, each reproduced on a synthetic machine record
(:mod:`bpmpipe.lab.synthetic`: a load offset of -1.8 MPa, seating travel, a toe, 1 Hz
noise, a clock step back and a gap, a retracting ram) through the command line, as a
new user met them.  Each failed before the fix (committed first, failing)."""

import json
from dataclasses import replace

import numpy as np
import pytest
import yaml
from lab_cli import run_cli

from bpmpipe.lab.labdata import LabData, read_labdata, write_labdata
from bpmpipe.lab.labimport import import_machine_curve
from bpmpipe.lab.labsummary import summarize
from bpmpipe.lab.synthetic import RecordSpec, machine_record, write_machine_record

QUIET_CLOCK = {"clock_step_row": None, "gap_row": None}
COLUMNS = ["--test", "ucs", "--time", "time_s:s", "--load", "load_kN:kN",
           "--displacement", "stroke_mm:mm", "--diameter", "50", "--length", "100"]


def record_file(tmp_path, name="raw.csv", **changes):
    spec = replace(RecordSpec(), **changes)
    record = machine_record(spec)
    write_machine_record(tmp_path / name, record)
    return tmp_path / name, record


def import_into(tmp_path, monkeypatch, raw, *extra, specimen="S1", dataset="rock.yaml"):
    argv = ["lab", "import", raw, "--out", tmp_path / f"{specimen}.csv", "--id", specimen,
            "--dataset", tmp_path / dataset, "--rock", "synthetic", *COLUMNS,
            "--machine-compliance", "0.0023mm/kN", *extra]
    return run_cli(monkeypatch, argv)


def show(tmp_path, monkeypatch, capsys, *extra, dataset="rock.yaml"):
    capsys.readouterr()
    assert run_cli(monkeypatch, ["lab", "show", tmp_path / dataset, "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture
def imported(tmp_path):
    """The record through the importer's Python API (as it was before the fix, so
    that these tests failed on the features, not on new options), written and read
    back as a data set and summarised."""
    raw, record = record_file(tmp_path, **QUIET_CLOCK)
    specimen = import_machine_curve(
        raw, specimen_id="S1", test="ucs", time={"column": "time_s", "unit": "s"},
        load={"column": "load_kN", "unit": "kN"},
        displacement={"column": "stroke_mm", "unit": "mm"}, diameter=0.05, length=0.1,
        machine_stiffness=1.0 / RecordSpec().compliance)
    write_labdata(LabData(rock="synthetic", specimens=[specimen]), tmp_path / "set.yaml")
    return summarize(read_labdata(tmp_path / "set.yaml"))["specimens"][0], record.truth


def test_the_load_offset_is_removed_so_the_ucs_is_not_low(imported):
    """Was: stress from -1.8 MPa, UCS 1.8 MPa low."""
    row, truth = imported
    assert row["values"]["ucs"][0] == pytest.approx(truth["peak_pa"], rel=0.005)


def test_the_seating_travel_is_cut_so_the_initial_tangent_is_positive(imported):
    """Was: the ram's seating travel counted as strain; initial tangent negative."""
    row, truth = imported
    assert row["curve"]["young_initial_pa"] > 0
    assert row["curve"]["strain_at_peak"] == pytest.approx(truth["strain_at_peak"], rel=0.03)


def test_the_retraction_is_cut_so_the_post_peak_modulus_is_the_specimens(imported):
    """Was: the post-peak modulus polluted by the retracting ram."""
    row, truth = imported
    assert row["curve"]["post_peak_modulus_pa"] == pytest.approx(truth["post_peak_modulus_pa"],
                                                              rel=0.1)


def test_a_seating_row_can_be_given(tmp_path, monkeypatch):
    raw, record = record_file(tmp_path, **QUIET_CLOCK)
    row = record.truth["seating_row"]
    assert import_into(tmp_path, monkeypatch, raw, "--from-row", row) == 0
    entry = yaml.safe_load((tmp_path / "rock.yaml").read_text())["specimens"][0]
    assert entry["curve"]["rows"]["first"] == row


def test_the_documented_signed_column_parses(tmp_path, monkeypatch):
    """Was: ``--lateral -eps_l:microstrain`` failed with "expected one argument"."""
    raw, record = record_file(tmp_path, **QUIET_CLOCK)
    text = raw.read_text().splitlines()
    eps_l = record.columns["chain_mm"] / (np.pi * 50.0) * 1e6  # expansion positive
    text = [text[0] + ",eps_l"] + [f"{line},{v:.3f}" for line, v in zip(text[1:], eps_l,
                                                                         strict=True)]
    raw.write_text("\n".join(text) + "\n")
    assert import_into(tmp_path, monkeypatch, raw, "--lateral", "-eps_l:microstrain") == 0


def test_a_compliance_typed_as_a_stiffness_is_refused(tmp_path, monkeypatch, capsys):
    """Was: --machine-stiffness 0.0023 (a compliance in mm/kN) accepted: strain -72,
    E -0.0003 GPa, which lab show then reported."""
    raw, _ = record_file(tmp_path, **QUIET_CLOCK)
    argv = ["lab", "import", raw, "--out", tmp_path / "S1.csv", "--id", "S1", *COLUMNS]
    assert run_cli(monkeypatch, argv + ["--machine-stiffness", "0.0023"]) == 2
    assert "unit" in capsys.readouterr().err
    assert run_cli(monkeypatch, argv + ["--machine-stiffness", "0.0023mm/kN"]) == 2
    assert "--machine-compliance" in capsys.readouterr().err
    assert run_cli(monkeypatch, argv + ["--machine-stiffness", "0.0023kN/mm"]) == 2
    err = capsys.readouterr().err
    assert "stroke_mm" in err and "compliance" in err and "GPa" in err
    assert not (tmp_path / "S1.csv").exists()


def test_an_implausible_curve_is_an_error_naming_the_column(tmp_path, monkeypatch, capsys):
    """Was: no plausibility check anywhere."""
    raw, _ = record_file(tmp_path, **QUIET_CLOCK)
    argv = ["lab", "import", raw, "--out", tmp_path / "S1.csv", "--id", "S1", *COLUMNS]
    wrong = [str(a).replace("stroke_mm:mm", "-stroke_mm:mm") for a in argv]
    assert run_cli(monkeypatch, wrong) == 2
    err = capsys.readouterr().err
    assert "'-stroke_mm'" in err and "recorded the other way" in err
    assert not (tmp_path / "S1.csv").exists()
    assert run_cli(monkeypatch, wrong + ["--force"]) == 0
    assert "implausible" in capsys.readouterr().err


def test_a_clock_that_steps_back_can_be_imported_by_rate(tmp_path, monkeypatch, capsys):
    """Was: a clock stepping back 12.9 s refused the whole record, no way on."""
    raw, record = record_file(tmp_path, gap_row=None)
    assert import_into(tmp_path, monkeypatch, raw) == 2
    err = capsys.readouterr().err
    assert f"line {record.truth['clock_step_row'] + 2}" in err and "--rate" in err
    assert import_into(tmp_path, monkeypatch, raw, "--rate", "1Hz") == 0
    assert "step back of -12.9 s" in capsys.readouterr().err


def test_a_logging_gap_is_reported(tmp_path, monkeypatch, capsys):
    """Was: a 103 s logging gap passed silently."""
    raw, record = record_file(tmp_path, clock_step_row=None)
    assert import_into(tmp_path, monkeypatch, raw) == 0
    assert f"gap of 103 s before line {record.truth['gap_row'] + 2}" in capsys.readouterr().err
    assert import_into(tmp_path, monkeypatch, raw, "--refuse-gaps", specimen="S2") == 2
    assert "logging gap of 103 s" in capsys.readouterr().err


def test_feature_windows_are_in_stress_units_and_settable(tmp_path, monkeypatch, capsys):
    """Was: the sigma_cc window counted in samples, not settable; sigma_cc n/a on some
    curves and moving from 0.78 to 0.47 of the peak as the window widened."""
    raw, _ = record_file(tmp_path, **QUIET_CLOCK)
    assert import_into(tmp_path, monkeypatch, raw) == 0
    narrow = show(tmp_path, monkeypatch, capsys)["specimens"][0]
    assert "sigma_cc_pa" in narrow["not_determinable"]  # 1 Hz noise hides a 2 % criterion
    one = show(tmp_path, monkeypatch, capsys, "--tangent-window", "0.1")["specimens"][0]
    two = show(tmp_path, monkeypatch, capsys, "--tangent-window", "0.2")["specimens"][0]
    for name in ("toe_fraction", "initial_over_tangent", "rounding", "stress_at_max_tangent"):
        assert two["curve"][name] == pytest.approx(one["curve"][name], rel=0.05), name
    tree = yaml.safe_load((tmp_path / "rock.yaml").read_text())
    tree["features"] = {"tangent_window": 0.2}
    (tmp_path / "rock.yaml").write_text(yaml.safe_dump(tree))
    assert show(tmp_path, monkeypatch, capsys)["windows"]["window"] == 0.2


def test_thresholds_from_a_noisy_lateral_signal_are_not_determinable(tmp_path, monkeypatch,
                                                                     capsys):
    """Was: sigma_ci and sigma_cd artefacts of a noisy lateral signal filled in as the
    specimens' results and pooled ("sigma_ci 32 ± 38 MPa")."""
    raw, record = record_file(tmp_path, lateral_noise=3e-4, **QUIET_CLOCK)
    assert import_into(tmp_path, monkeypatch, raw, "--circumference", "chain_mm:mm") == 0
    shown = show(tmp_path, monkeypatch, capsys)
    row = shown["specimens"][0]
    assert "sigma_ci" not in row["values"]
    assert "noise" in row["not_determinable"]["sigma_ci"]
    assert not [g for g in shown["groups"] if g["quantity"] == "sigma_ci"]
    # the volumetric reversal averages 2000 samples: a number only if it is right
    if "sigma_cd" in row["values"]:
        assert row["values"]["sigma_cd"][0] == pytest.approx(record.truth["sigma_cd_pa"],
                                                             rel=0.05)
    else:
        assert row["not_determinable"]["sigma_cd"]


def test_entries_pool_per_rock_group(tmp_path, monkeypatch, capsys):
    """Was: all UCS entries of a file pooled into one group."""
    for k, (group, peak) in enumerate([("grey", 150e6), ("grey", 160e6), ("red", 90e6)]):
        raw, _ = record_file(tmp_path, f"raw{k}.csv", peak=peak, seed=k, **QUIET_CLOCK)
        assert import_into(tmp_path, monkeypatch, raw, "--group", group,
                           specimen=f"S{k}") == 0
    groups = {(g["group"], g["quantity"]): g for g in show(tmp_path, monkeypatch,
                                                           capsys)["groups"]}
    assert groups[("grey", "ucs")]["n"] == 2 and groups[("red", "ucs")]["n"] == 1
    assert groups[("grey", "ucs")]["mean"] == pytest.approx(155e6, rel=0.01)


def test_the_printed_entry_carries_its_units(tmp_path, monkeypatch, capsys):
    """Was: the printed entry in SI without saying so, accepted silently in a set
    declared in mm."""
    raw, record = record_file(tmp_path, **QUIET_CLOCK)
    argv = ["lab", "import", raw, "--out", tmp_path / "S1.csv", "--id", "S1", *COLUMNS,
            "--machine-compliance", "0.0023mm/kN"]
    assert run_cli(monkeypatch, argv) == 0
    entry = yaml.safe_load(capsys.readouterr().out)
    tree = {"format": "bpmpipe-lab/1", "rock": "r", "specimens": entry,
            "units": {"stress": "MPa", "modulus": "GPa", "length": "mm"}}
    (tmp_path / "mm.yaml").write_text(yaml.safe_dump(tree))
    row = show(tmp_path, monkeypatch, capsys, dataset="mm.yaml")["specimens"][0]
    assert row["values"]["ucs"][0] == pytest.approx(record.truth["peak_pa"], rel=0.005)


def test_the_shape_of_the_curve_is_measured(imported):
    """Was: no feature captured the toe, the secant / tangent ratio, or where the
    tangent is largest."""
    row, truth = imported
    curve = row["curve"]
    assert curve["toe_fraction"] == pytest.approx(truth["toe_fraction"], abs=0.03)
    assert curve["secant_over_tangent"] == pytest.approx(truth["secant_over_tangent"], abs=0.03)
    assert curve["stress_at_max_tangent"] == pytest.approx(truth["stress_at_max_tangent"],
                                                           abs=0.05)
