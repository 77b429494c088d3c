"""Known answers of the machine-record conditioning (:mod:`bpmpipe.lab.record`,
:mod:`bpmpipe.lab.labimport`) on synthetic records (:mod:`bpmpipe.lab.synthetic`):
offset, seating point, noise, clock step and gap, retraction, compliance against
stiffness, the chain extensometer, and numbers typed with their units."""

import math
from dataclasses import replace

import numpy as np
import pytest

from bpmpipe.errors import InputError
from bpmpipe.lab.labimport import import_machine_curve
from bpmpipe.lab.noise import noise_level
from bpmpipe.lab.quantity import parse_quantity
from bpmpipe.lab.record import clock_events, detect_seating, find_tail
from bpmpipe.lab.synthetic import RecordSpec, machine_record, write_machine_record

SPEC = RecordSpec()
COLUMNS = {"time": {"column": "time_s", "unit": "s"},
           "load": {"column": "load_kN", "unit": "kN"},
           "displacement": {"column": "stroke_mm", "unit": "mm"}}


def imported(tmp_path, spec=SPEC, **options):
    record = machine_record(spec)
    write_machine_record(tmp_path / "raw.csv", record)
    options = {"machine_compliance": spec.compliance, "rate": spec.rate, **options}
    specimen = import_machine_curve(tmp_path / "raw.csv", specimen_id="S", test="ucs",
                                    diameter=spec.diameter, length=spec.height,
                                    **COLUMNS, **options)
    return specimen, record


def test_the_offset_is_found_within_half_a_percent_of_the_peak(tmp_path):
    specimen, record = imported(tmp_path)
    found = specimen.curve.info["seating"]["offset_n"]
    peak_load = SPEC.peak * SPEC.area
    assert abs(found - record.truth["offset_n"]) < 0.005 * peak_load
    stress = specimen.curve.used["axial_stress"]
    assert stress.max() == pytest.approx(SPEC.peak, rel=0.005)


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_the_seating_point_is_found_within_two_samples(seed):
    """At 0.1 % load noise; at 0.3 % see the next test."""
    record = machine_record(replace(SPEC, seed=seed, stress_noise=0.001))
    found = detect_seating(record.columns["load_kN"] * 1e3).row
    assert abs(found - record.truth["seating_row"]) <= 2


def test_the_seating_point_at_three_tenths_of_a_percent_noise():
    """At 0.3 % load noise the load rises by a tenth of its noise sd per row at contact
    (a toe in series with the machine): over eight records the seating point is within
    2 samples on most and within 3 on all (measured; docs/lab-data.md)."""
    errors = []
    for seed in range(8):
        record = machine_record(replace(SPEC, seed=seed))
        errors.append(detect_seating(record.columns["load_kN"] * 1e3).row
                      - record.truth["seating_row"])
    errors = np.abs(errors)
    assert errors.max() <= 3 and np.count_nonzero(errors <= 2) >= 6, errors


def test_the_noise_is_estimated_within_20_percent(tmp_path):
    specimen, record = imported(tmp_path, replace(SPEC, clock_step_row=None, gap_row=None))
    c = specimen.curve.used
    pre = slice(0, int(np.argmax(c["axial_stress"])) + 1)
    assert noise_level(c["axial_stress"][pre]) == pytest.approx(
        record.truth["stress_noise_pa"], rel=0.2)
    assert noise_level(c["axial_strain"][pre]) == pytest.approx(record.truth["strain_noise"],
                                                                rel=0.2)


def test_noise_of_white_noise_on_a_smooth_curve():
    rng = np.random.default_rng(5)
    x = np.linspace(0.0, 1.0, 3000)
    signal = 1e8 * x**2 + rng.normal(0.0, 3e5, len(x))
    assert noise_level(signal) == pytest.approx(3e5, rel=0.05)
    assert noise_level(1e8 * x**2) < 1e-6 * 3e5


def test_the_clock_step_and_the_gap_are_found():
    record = machine_record(SPEC)
    events = clock_events(record.columns["time_s"])
    assert [(e.row, e.kind) for e in events] == [(SPEC.clock_step_row, "step back"),
                                                 (SPEC.gap_row, "gap")]
    assert events[0].step_s == pytest.approx(-SPEC.clock_step_s)
    assert events[1].step_s == pytest.approx(SPEC.gap_s)


def test_the_retraction_is_cut_within_two_samples(tmp_path):
    specimen, record = imported(tmp_path)
    tail = specimen.curve.info["tail"]
    assert tail["reason"] == "reversal"
    assert abs(tail["last_row"] - record.truth["retraction_row"]) <= 2


def test_a_tail_below_the_load_fraction_is_cut_there():
    load = np.concatenate([np.linspace(0.0, 100.0, 50), np.linspace(90.0, 1.0, 20)])
    stroke = np.arange(len(load), dtype=float)
    tail = find_tail(load, stroke, 0, 0.0, 0.05)
    assert tail.reason == "load" and load[tail.last] < 5.0 <= load[tail.last - 1]


def test_compliance_and_stiffness_give_the_same_curve(tmp_path):
    by_compliance, _ = imported(tmp_path, machine_compliance=SPEC.compliance)
    by_stiffness, _ = imported(tmp_path, machine_compliance=None,
                               machine_stiffness=1.0 / SPEC.compliance)
    for role, values in by_compliance.curve.columns.items():
        np.testing.assert_allclose(by_stiffness.curve.columns[role], values, rtol=1e-12,
                                   atol=1e-15)
    assert parse_quantity("-", "0.0023mm/kN", "compliance") == pytest.approx(
        1.0 / parse_quantity("-", f"{1 / 0.0023!r}kN/mm", "stiffness"), rel=1e-12)


def test_the_chain_circumference_gives_the_lateral_strain(tmp_path):
    quiet = replace(SPEC, clock_step_row=None, gap_row=None, lateral_noise=0.0,
                    stress_noise=0.0, strain_noise=0.0)
    specimen, _ = imported(tmp_path, quiet, circumference={"column": "chain_mm", "unit": "mm"})
    c = specimen.curve.used
    from bpmpipe.lab.synthetic import lateral_strain

    pre = slice(0, int(np.argmax(c["axial_stress"])) + 1)
    s = np.clip(c["axial_stress"][pre] / quiet.peak, 0.0, 1.0)
    # the record is written to six decimals of a millimetre (1e-6 mm / (pi 50 mm))
    np.testing.assert_allclose(c["lateral_strain"][pre], lateral_strain(quiet, s),
                               atol=2e-8)


@pytest.mark.parametrize(("text", "kind", "si"), [
    ("435kN/mm", "stiffness", 4.35e8), ("0.0023mm/kN", "compliance", 2.3e-9),
    ("1Hz", "rate", 1.0), ("2kN", "force", 2e3), ("2.5e-3 mm/kN", "compliance", 2.5e-9)])
def test_numbers_with_their_units(text, kind, si):
    assert parse_quantity("--x", text, kind) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(("text", "kind", "says"), [
    ("435", "stiffness", "with its unit"), ("0.0023mm/kN", "stiffness", "--machine-compliance"),
    ("435kN/mm", "compliance", "--machine-stiffness"), ("1kHzz", "rate", "a rate"),
    ("-1kN/mm", "stiffness", "> 0")])
def test_numbers_without_the_right_unit_are_refused(text, kind, says):
    with pytest.raises(InputError) as caught:
        parse_quantity("--machine-x", text, kind)
    assert says in str(caught.value) and "--machine-x" in str(caught.value)


def test_implausible_curves_name_the_column_and_the_cause(tmp_path):
    record = machine_record(replace(SPEC, clock_step_row=None, gap_row=None))
    write_machine_record(tmp_path / "raw.csv", record)
    base = {"specimen_id": "S", "test": "ucs", "diameter": SPEC.diameter, **COLUMNS}
    cases = [({"length": SPEC.height, "machine_compliance": 10 * SPEC.compliance},
              "compliance too large"),
             ({"length": SPEC.height * 1e-3, "machine_compliance": SPEC.compliance},
              "length unit")]
    for options, cause in cases:
        with pytest.raises(InputError) as caught:
            import_machine_curve(tmp_path / "raw.csv", **base, **options)
        assert "'stroke_mm'" in str(caught.value) and cause in str(caught.value)
    forced = import_machine_curve(tmp_path / "raw.csv", **base, **cases[0][0], force=True)
    assert forced.curve.info["forced"]
    assert math.isfinite(forced.curve.used["axial_strain"][-1])


def test_clock_events_name_the_lines_of_the_file_and_the_import_is_recorded(tmp_path):
    record = machine_record(SPEC)
    write_machine_record(tmp_path / "raw.csv", record, ["a comment", "another"])
    specimen = import_machine_curve(tmp_path / "raw.csv", specimen_id="S", test="ucs",
                                    diameter=SPEC.diameter, length=SPEC.height,
                                    machine_compliance=SPEC.compliance, rate=SPEC.rate,
                                    **COLUMNS)
    info = specimen.curve.info
    # two comment lines and the header come before data row 0
    assert [e["line"] for e in info["clock"]] == [SPEC.clock_step_row + 4, SPEC.gap_row + 4]
    assert info["settings"]["rate_hz"] == SPEC.rate and info["bpmpipe_version"]
