"""A specimen's curve recorded through a machine (:func:`bpmpipe.lab.synthetic.record_of_curve`)
and brought back with ``lab import`` gives the curve again: its peak, its 40-60 %
modulus, its lateral strain, and a post-peak snap-back at constant stroke."""

import math
from dataclasses import replace

import numpy as np
import pytest

from bpmpipe.lab.labimport import import_machine_curve
from bpmpipe.lab.measure import ucs_responses
from bpmpipe.lab.synthetic import (
    MachineSpec,
    record_of_curve,
    write_machine_record,
)

DIAMETER, HEIGHT = 0.05, 0.1
COLUMNS = {"time": {"column": "time_s", "unit": "s"},
           "load": {"column": "load_kN", "unit": "kN"},
           "displacement": {"column": "stroke_mm", "unit": "mm"},
           "circumference": {"column": "chain_mm", "unit": "mm"}}


def model_curve(post_peak_modulus=-20e9):
    """A curve like a virtual test's: linear-elastic at 60 GPa with a rounded top at
    150 MPa, then a linear drop to 40 % of the peak; nu = 0.25."""
    young, peak = 60e9, 150e6
    eps_peak = 1.2 * peak / young
    eps = np.linspace(0.0, eps_peak, 400)
    s = young * eps - (young * eps_peak - peak) * (eps / eps_peak) ** 6
    drop = np.linspace(0.0, 0.6 * peak / -post_peak_modulus, 100)[1:]
    eps = np.concatenate([eps, eps_peak + drop])
    s = np.concatenate([s, peak + post_peak_modulus * drop])
    return eps, s, -0.25 * eps


def imported(tmp_path, machine, curve):
    eps, sig, lat = curve
    record = record_of_curve(eps, sig, lat, DIAMETER, HEIGHT, machine)
    write_machine_record(tmp_path / "raw.csv", record)
    specimen = import_machine_curve(tmp_path / "raw.csv", specimen_id="S", test="ucs",
                                    diameter=DIAMETER, length=HEIGHT,
                                    machine_compliance=machine.compliance,
                                    rate=machine.rate, **COLUMNS)
    return specimen, record


def test_the_imported_curve_is_the_specimen_curve(tmp_path):
    quiet = replace(MachineSpec(), stress_noise=0.0, strain_noise=0.0, lateral_noise=0.0)
    curve = model_curve()
    specimen, record = imported(tmp_path, quiet, curve)
    c = specimen.curve.used
    truth = ucs_responses(*curve[:1], curve[2], curve[1])
    found = ucs_responses(c["axial_strain"], c["lateral_strain"], c["axial_stress"])
    # 1 Hz rows sample the rounded top: the logged peak is within one row's rise of it
    assert found["ucs_pa"] == pytest.approx(truth["ucs_pa"], rel=2e-3)
    assert found["young_pa"] == pytest.approx(truth["young_pa"], rel=5e-3)
    assert found["poisson"] == pytest.approx(0.25, abs=2e-3)
    assert abs(specimen.curve.info["seating"]["row"] - record.truth["seating_row"]) <= 2


def test_noise_and_offset_are_those_of_the_machine_spec():
    machine = MachineSpec(seed=4)
    record = record_of_curve(*model_curve(), DIAMETER, HEIGHT, machine)
    area = math.pi * DIAMETER**2 / 4
    seating = record.columns["load_kN"][: record.truth["seating_row"]] * 1e3 / area
    # ~180 unloaded rows: the sample sd is within 15 % of the true one (3 standard errors)
    assert len(seating) > 150
    assert np.std(seating, ddof=1) == pytest.approx(0.003 * 150e6, rel=0.15)
    assert np.mean(seating) == pytest.approx(machine.offset, abs=3 * 0.003 * 150e6
                                             / math.sqrt(len(seating)))


def test_a_drop_steeper_than_the_machine_snaps_back_at_constant_stroke():
    # a drop of -2000 GPa in strain is steeper than h / (c_m A) allows: stroke would go back
    eps, sig, lat = model_curve(post_peak_modulus=-2000e9)
    machine = MachineSpec(stress_noise=0.0, strain_noise=0.0, lateral_noise=0.0)
    record = record_of_curve(eps, sig, lat, DIAMETER, HEIGHT, machine)
    area = math.pi * DIAMETER**2 / 4
    stress = record.columns["load_kN"] * 1e3 / area - machine.offset
    stroke = record.columns["stroke_mm"]
    loading = slice(0, record.truth["retraction_row"] + 1)
    assert np.all(np.diff(stroke[loading]) > 0.0)  # the ram never goes back while loading
    after = stress[record.truth["peak_row"] + 1: record.truth["retraction_row"] + 1]
    assert after.max() < 0.45 * sig.max()  # one row later the load is at the drop's end


def stiff_start_curve(samples=120):
    """A virtual test's start: its platens start at full speed, so its first sample is
    already at 4 % of the peak and the stress rises linearly from there; sparse samples
    (a curve sampled every few steps), linear to a 150 MPa peak at 60 GPa."""
    young, peak = 60e9, 150e6
    eps = np.linspace(0.0, peak / young, samples)[1:]
    s = 0.04 * peak + (young - 0.04 * peak / eps[-1]) * eps
    return eps, s, -0.25 * eps


@pytest.mark.parametrize("seed", [0, 3])
def test_a_curve_that_starts_loaded_is_recorded_from_rest_and_leaves_no_toe(tmp_path,
                                                                           seed):
    # found before: a virtual test's curve starts at its first sample, already at 4 % of
    # its peak; the machine logged that load at once on contact, a step a machine in
    # series with its compliance cannot show, and the importer's change-point fit put
    # the seating point 6-16 rows early: a toe of 4-13 % of the peak strain that the
    # specimen did not have.  From rest, the load rises through the compliance.
    eps, sig, lat = stiff_start_curve()
    specimen, record = imported(tmp_path, MachineSpec(seed=seed), (eps, sig, lat))
    assert abs(specimen.curve.info["seating"]["row"] - record.truth["seating_row"]) <= 4
    c = specimen.curve.used
    strain, stress = np.asarray(c["axial_strain"]), np.asarray(c["axial_stress"])
    peak = int(np.argmax(stress))
    # the strain at half the peak is the curve's, to within the seating error: a row's
    # stroke is 0.6 % of the peak strain (2.7 parts of the stroke are the machine's
    # compliance), 4 rows 2.5 %; before, the toe alone was 4-13 %
    half = np.interp(0.5 * stress[peak], stress[: peak + 1], strain[: peak + 1])
    assert half == pytest.approx(np.interp(0.5 * sig.max(), sig, eps), abs=0.03 * eps[-1])


def test_a_sparse_curve_is_logged_between_its_samples_not_ahead_of_them(tmp_path):
    # 40 samples for 600 rows: each row's stress is the curve's at the row's stroke
    # (linear between samples), not that of the next sample, which would shift the
    # whole curve by half a sample spacing
    eps, sig, lat = stiff_start_curve(samples=40)
    quiet = replace(MachineSpec(), stress_noise=0.0, strain_noise=0.0, lateral_noise=0.0,
                    compliance=0.0, offset=0.0)
    record = record_of_curve(eps, sig, lat, DIAMETER, HEIGHT, quiet)
    on = slice(record.truth["seating_row"], record.truth["peak_row"] + 1)
    area = math.pi * DIAMETER**2 / 4.0
    logged = record.columns["load_kN"][on] * 1e3 / area
    strain = (record.columns["stroke_mm"][on] * 1e-3 - quiet.seating_strain * HEIGHT) / HEIGHT
    # (from rest: the curve's first sample is already loaded)
    curve = np.interp(strain, np.concatenate([[0.0], eps]), np.concatenate([[0.0], sig]))
    assert np.max(np.abs(logged - curve)) < 1e-6 * sig.max()
