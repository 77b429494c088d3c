"""Import a raw machine record (load and displacement) into the lab data format.

A testing machine logs the load on its load cell and the stroke of its actuator.  The
stroke includes the machine's own deformation, F / k_m = c_m F for a machine of
stiffness k_m (compliance c_m), so the specimen's displacement is

    delta_specimen = (delta - delta_s) - c_m (F - F_0)

(Hudson, Crouch & Fairhurst 1972, "Soft, stiff and servo-controlled testing machines",
Eng. Geol. 6, 155-189; Fairhurst & Hudson 1999, ISRM suggested method for the complete
stress-strain curve), counted from the seating point s, with F_0 the load cell's
offset.  A UCS or triaxial record becomes axial stress (F - F_0) / (pi D^2 / 4) and
axial strain delta_specimen / H; a Brazilian record keeps the load and the corrected
displacement (its strength needs only the peak load).

Before that (:mod:`bpmpipe.lab.record`): the clock is checked (a step back refuses the
record unless it is imported by sample index at a stated rate; a gap is reported), the
seating point and the load offset are detected or given, and the tail after failure
is found.  Every row is written, zeroed at the seating point; the curve's ``rows``
say which the features use, so a plot still shows what was cut.

Lateral strain comes from a lateral strain column or from a chain extensometer's
circumference change Delta C: a circumference pi D grows by pi Delta D, so

    eps_lateral = -(C - C_s) / (pi D)

(expansion negative, zero at the seating point).

What is written is checked for plausibility (:data:`YOUNG_RANGE`,
:data:`MAX_STRAIN`, :data:`MAX_PREPEAK_FALL`); a violation is an
:class:`~bpmpipe.errors.InputError` naming the column and the likely cause, unless
``force``.
"""

import math

import numpy as np

import bpmpipe
from bpmpipe.errors import FileInputError, InputError, SimulationError
from bpmpipe.lab.labdata import Curve, LabSpecimen, read_curve
from bpmpipe.lab.measure import ucs_responses
from bpmpipe.lab.record import (
    TAIL_FRACTION,
    clock_events,
    detect_seating,
    find_tail,
    seating_at_load,
    seating_at_row,
)

#: plausible Young's moduli of rock (Pa): from weak chalk and tuff to the stiffest
#: basalts and quartzites with margin (Goodman 1989, Introduction to Rock Mechanics,
#: table 6.1: 0.3 to 110 GPa)
YOUNG_RANGE = (0.1e9, 300e9)
#: strains above this are not those of intact rock in compression (units, compliance)
MAX_STRAIN = 0.10
#: before the peak the stress may fall below its running maximum by at most this
#: fraction of the peak (noise of 1 Hz records is < 1 %; more is another column or an
#: unload cycle)
MAX_PREPEAK_FALL = 0.2


def _column_name(spec):
    return f"{'-' if spec.get('sign', 1) < 0 else ''}{spec['column']}"


def _modulus(strain, stress):
    try:
        return ucs_responses(strain, np.zeros_like(strain), stress)["young_pa"]
    except SimulationError:
        return math.nan


def check_plausible(curve, *, test, columns, corrected, uncorrected_young=None):
    """Plausibility of an imported curve over its rows; the list of violations (each
    an :class:`InputError` naming the column and the likely cause)."""
    c = curve.used
    load_col = f"axial_load column {_column_name(columns['axial_load'])!r}"
    disp_col = f"axial_displacement column {_column_name(columns['axial_displacement'])!r}"
    force = c["axial_load"] if test == "bts" else c["axial_stress"]
    problems = []
    peak = int(np.argmax(force))
    if force[peak] <= 0.0:
        problems.append(InputError(load_col, float(force[peak]), "the peak must be > 0; "
                                   "likely a load recorded tension-positive (give -COL)"))
        return problems
    fall = float(np.max(np.maximum.accumulate(force[: peak + 1]) - force[: peak + 1]))
    if fall > MAX_PREPEAK_FALL * force[peak]:
        problems.append(InputError(
            load_col, f"a fall of {fall / force[peak]:.0%} of the peak before it",
            f"the load must rise through the pre-peak (falls up to "
            f"{MAX_PREPEAK_FALL:.0%}); likely another column, or unload cycles"))
    if test == "bts":
        return problems
    strain = c["axial_strain"]
    young = _modulus(strain, c["axial_stress"])
    lo, hi = YOUNG_RANGE
    if not lo <= young <= hi:
        if young < 0 and corrected and uncorrected_young is not None and uncorrected_young > 0:
            cause = ("the compliance correction removes more than the stroke: a machine "
                     "compliance too large, or a stiffness typed as a compliance")
        elif young < 0:
            cause = "a displacement recorded the other way (give -COL)"
        elif young < lo:
            cause = "the displacement or length unit (e.g. um read as mm), or no compliance"
        else:
            cause = "the displacement or length unit, or a compliance removing most of it"
        problems.append(InputError(f"E from {disp_col}", f"{young / 1e9:.4g} GPa",
                                   f"between {lo / 1e9:g} and {hi / 1e9:g} GPa; likely "
                                   f"{cause}"))
    for role, name in (("axial_strain", disp_col), ("lateral_strain", "lateral strain")):
        if role in c:
            k = int(np.argmax(np.abs(c[role])))
            if abs(c[role][k]) > MAX_STRAIN:
                problems.append(InputError(
                    f"{role} from {name}", f"{c[role][k]:.3g}",
                    f"strains must stay below {MAX_STRAIN:.0%}; likely the unit of the "
                    "column or of the specimen size, or the machine compliance"))
    return problems


def import_machine_curve(raw_path, *, specimen_id, test, time, load, displacement,
                         diameter, length, machine_stiffness=math.inf,
                         machine_compliance=None, lateral=None, circumference=None,
                         confining=None, delimiter=",", group=None, from_row=None,
                         seating_load=None, tail_fraction=TAIL_FRACTION, rate=None,
                         refuse_gaps=False, force=False):
    """Read a raw machine CSV and return a specimen of the lab data format (SI).

    Parameters
    ----------
    raw_path : str or Path
    specimen_id : str
    test : {"ucs", "triaxial", "bts"}
    time, load, displacement : dict
        Column specs ``{"column": name, "unit": unit}`` (optionally ``"sign": -1``); units
        from :data:`bpmpipe.lab.labdata.UNITS` (time, force, length).
    diameter, length : float
        Specimen diameter and height (thickness for a disc), in metres.
    machine_stiffness : float
        k_m in N/m; ``inf`` (default) applies no correction.
    machine_compliance : float, optional
        c_m in m/N, instead of ``machine_stiffness``.
    lateral : dict, optional
        Column spec of a lateral strain column (strain unit).
    circumference : dict, optional
        Column spec of a chain extensometer's circumference (length unit), instead.
    confining : float, optional
        Confining stress of a triaxial test (Pa).
    delimiter : str
    group : str, optional
        Rock group of the specimen.
    from_row, seating_load : optional
        The seating point as a data row (0-based) or the load (N) above the offset at
        which it is; default: detected (:func:`bpmpipe.lab.record.detect_seating`).
    tail_fraction : float
        Cut the tail where the load falls below this fraction of the peak (0: only a
        reversing ram cuts).
    rate : float, optional
        Logging rate (Hz): time is then the sample index / rate, and a clock that steps
        back is no obstacle (the rows missing in a logging gap then leave no trace in
        the time column; the gap is still reported).
    refuse_gaps : bool
        Refuse a record with a logging gap instead of reporting it.
    force : bool
        Import even an implausible curve (the violations are then in ``info``).

    Returns
    -------
    LabSpecimen
        Its curve holds every row, zeroed at the seating point, with ``span`` the rows
        the features use and ``info`` what was found and done.

    Raises
    ------
    InputError
        Non-positive dimensions, rate or machine stiffness, both a stiffness and a
        compliance, a missing or extra confining stress, an implausible curve
        (unless ``force``).
    FileInputError
        A bad raw file (as :func:`bpmpipe.lab.labdata.read_curve`), a clock that steps
        back without ``rate``, a seating point outside the record.
    """
    for name, value in (("diameter", diameter), ("length", length),
                        ("machine_stiffness", machine_stiffness)):
        if not value > 0:
            raise InputError(name, value, "must be > 0")
    if machine_compliance is not None:
        if not math.isinf(machine_stiffness):
            raise InputError("machine_compliance", machine_compliance,
                             "give a machine stiffness or a compliance, not both")
        if not machine_compliance >= 0:
            raise InputError("machine_compliance", machine_compliance, "must be >= 0")
    compliance = machine_compliance if machine_compliance is not None else \
        1.0 / machine_stiffness
    if rate is not None and not rate > 0:
        raise InputError("rate", rate, "must be > 0")
    if lateral is not None and circumference is not None:
        raise InputError("circumference", circumference["column"],
                         "give lateral strain or a circumference, not both")
    if (test == "triaxial") != (confining is not None):
        raise InputError("confining", confining,
                         "give it for a triaxial test and only for a triaxial test")
    columns = {"time": time, "axial_load": load, "axial_displacement": displacement}
    extra = {}
    if lateral is not None:
        columns["lateral_strain"] = lateral
    if circumference is not None:
        extra["circumference"] = circumference
    raw, lines = read_curve(raw_path, {**columns, **extra}, delimiter,
                            f"raw record of {specimen_id!r}", check_time=False,
                            with_lines=True)
    rows = len(raw["time"])
    info = {"raw": str(raw_path), "bpmpipe_version": bpmpipe.__version__,
            "settings": {"test": test, "diameter_m": diameter, "length_m": length,
                         "columns": {**columns, **extra}, "from_row": from_row,
                         "seating_load_n": seating_load, "tail_fraction": tail_fraction,
                         "rate_hz": rate, "refuse_gaps": refuse_gaps, "force": force}}

    events = clock_events(raw["time"])
    info["clock"] = [{"row": e.row, "line": int(lines[e.row]), "kind": e.kind,
                      "step_s": e.step_s} for e in events]
    backs = [e for e in events if e.kind == "step back"]
    gaps = [e for e in events if e.kind == "gap"]
    if refuse_gaps and gaps:
        e = gaps[0]
        raise FileInputError(
            "raw record", raw_path,
            f"line {lines[e.row]} (data row {e.row}), column {time['column']!r}: a logging "
            f"gap of {e.step_s:g} s ({len(gaps)} gap(s) in all; refused as asked)")
    if rate is None:
        if backs:
            e = backs[0]
            raise FileInputError(
                "raw record", raw_path,
                f"line {lines[e.row]} (data row {e.row}), column {time['column']!r}: the "
                f"clock steps back by {-e.step_s:g} s ({len(backs)} step(s) back, "
                f"{len(events) - len(backs)} gap(s)); import by sample index with "
                "--rate (e.g. --rate 1Hz) if the rows are evenly logged")
        t = raw["time"]
        info["time"] = "as recorded"
    else:
        t = raw["time"][0] + np.arange(rows) / rate
        info["time"] = f"sample index / {rate:g} Hz"

    f = raw["axial_load"]
    if from_row is not None:
        if not 0 <= from_row < rows - 2:
            raise InputError("from_row", from_row, f"a data row from 0 to {rows - 3}")
        seating = seating_at_row(f, from_row)
    elif seating_load is not None:
        seating = seating_at_load(f, seating_load)
        if seating is None:
            raise InputError("seating_load", seating_load,
                             f"the load never reaches it (largest {f.max():g} N)")
    else:
        seating = detect_seating(f)
    k0 = seating.row
    offset = seating.offset if seating.offset is not None else 0.0
    stroke = raw["axial_displacement"] - raw["axial_displacement"][k0]
    tail = find_tail(f, stroke, k0, offset, tail_fraction)
    info["seating"] = {"row": k0, "how": seating.how,
                       "offset_n": seating.offset if seating.offset is not None else None,
                       "offset_note": None if seating.offset is not None else
                       "too few rows before the seating point: the load is not zeroed",
                       "travel_before_m": float(stroke[0] * -1.0)}
    info["tail"] = {"last_row": tail.last, "reason": tail.reason,
                    "rows_cut": rows - 1 - tail.last, "fraction": tail_fraction}
    info["machine_compliance_m_per_n"] = compliance
    load_zeroed = f - offset
    specimen_disp = stroke - compliance * (load_zeroed - load_zeroed[k0])
    if test == "bts":
        out = {"time": t, "axial_load": load_zeroed, "axial_displacement": specimen_disp}
        geometry = {"diameter": diameter, "thickness": length}
    else:
        out = {"time": t, "axial_stress": load_zeroed / (math.pi * 0.25 * diameter**2),
               "axial_strain": specimen_disp / length}
        geometry = {"diameter": diameter, "height": length}
    if lateral is not None:
        out["lateral_strain"] = raw["lateral_strain"] - raw["lateral_strain"][k0]
        info["lateral"] = "lateral strain column"
    if circumference is not None:
        c = raw["circumference"]
        out["lateral_strain"] = -(c - c[k0]) / (math.pi * diameter)
        info["lateral"] = "circumference: eps_l = -(C - C_s) / (pi D)"
    curve = Curve(out, span=(k0, tail.last), info=info)
    uncorrected = None
    if test != "bts" and compliance > 0:
        strain_raw = (stroke / length)[k0: tail.last + 1]
        uncorrected = _modulus(strain_raw, out["axial_stress"][k0: tail.last + 1])
    problems = check_plausible(curve, test=test, columns=columns, corrected=compliance > 0,
                               uncorrected_young=uncorrected)
    if problems and not force:
        first = problems[0]
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(first.parameter, first.value,
                         f"{first.allowed}{more}; --force imports it anyway")
    info["forced"] = [str(p) for p in problems]
    return LabSpecimen(id=specimen_id, test=test, group=group, confining=confining,
                       geometry=geometry, curve=curve)
