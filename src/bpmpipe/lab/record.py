"""What a testing machine's record needs before it is a stress-strain curve: its clock
checked, its load zeroed at the seating point, and the tail after failure cut.

All functions take the raw columns in SI, in recorded order, and return row indices
(0-based data rows) and numbers; none of them changes the data.  ``labimport`` applies
what they find and reports it.

* **Clock.** A logger that steps back or pauses shows up in the time column: a step
  back is a row whose time does not exceed the previous one, a gap a step longer than
  :data:`CLOCK_GAP_FACTOR` times the median step.
* **Seating.** Before the platens seat, the ram travels while the load stays at the
  load cell's offset; then the load rises, slowly at first (the toe).  The seating
  point and the offset are the change point and the level of a continuous segmented
  regression of load on row number, constant before the change point and a cubic
  after it, over the rows below :data:`SEATING_FIT_FRACTION` of the peak load; the
  change point is the one of least squared error (segmented regression with an
  unknown break point, Hudson 1966, J. Am. Stat. Assoc. 61, 1097-1129).  The toe is
  after the change point, so it is kept.
* **Tail.** After failure the machine unloads or retracts.  The tail starts at the
  first row after the peak whose load is below ``tail_fraction`` of the peak, or at the
  row where the ram reverses (the largest stroke after the peak, when the stroke then
  falls by more than :data:`REVERSAL_NOISE_MULTIPLE` times its noise), whichever
  comes first; rows after it are cut.
"""

from dataclasses import dataclass

import numpy as np

from bpmpipe.lab.noise import noise_level

#: a time step longer than this many median steps is a logging gap
CLOCK_GAP_FACTOR = 5.0
#: the segmented seating regression spans the rows below this fraction of the peak load:
#: of 0.1, 0.2, 0.3 with a quadratic or a cubic after the change point, 0.3 with a cubic
#: found the seating point of 16 synthetic records closest (mean error 1.2 rows, at
#: most 3; docs/lab-data.md)
SEATING_FIT_FRACTION = 0.3
#: degree of the polynomial after the change point
SEATING_FIT_DEGREE = 3
#: the load is zeroed only with at least this many rows before the seating point to
#: average (fewer: the record starts in contact and the offset cannot be told)
MIN_OFFSET_ROWS = 5
#: the ram has reversed when the stroke falls this many noise sds below its largest
#: post-peak value (noise alone does not, at 3 sd)
REVERSAL_NOISE_MULTIPLE = 10.0
#: ... and by at least this fraction of the stroke travelled after seating, so that a
#: noise-free record (noise 0) needs a real reversal too
REVERSAL_TRAVEL_FRACTION = 1e-3
#: default: the tail starts where the load falls below this fraction of the peak
TAIL_FRACTION = 0.05


@dataclass(frozen=True)
class ClockEvent:
    """A step back (``kind`` "step back") or a gap ("gap") before data row ``row``."""

    row: int
    kind: str
    step_s: float


def clock_events(time):
    """Every step back and gap of a time column (s), in order (:class:`ClockEvent`)."""
    t = np.asarray(time, float)
    steps = np.diff(t)
    if len(steps) == 0:
        return []
    typical = float(np.median(steps))
    events = []
    for k in np.flatnonzero((steps <= 0.0) | (steps > CLOCK_GAP_FACTOR * typical)):
        kind = "step back" if steps[k] <= 0.0 else "gap"
        events.append(ClockEvent(int(k) + 1, kind, float(steps[k])))
    return events


@dataclass(frozen=True)
class Seating:
    """The seating point (data row) and the load offset (N) found or given; ``offset``
    is None when the record holds too few rows before the seating point to tell."""

    row: int
    offset: float | None
    how: str


def _segmented_rss(load, change):
    k = np.arange(len(load), dtype=float)
    after = np.clip(k - change, 0.0, None)
    design = np.column_stack([after**d for d in range(SEATING_FIT_DEGREE + 1)])
    coef, *_ = np.linalg.lstsq(design, load, rcond=None)
    residual = load - design @ coef
    return float(residual @ residual), float(coef[0])


def _offset(load, row):
    return float(np.mean(load[:row])) if row >= MIN_OFFSET_ROWS else None


def detect_seating(load):
    """The seating point and load offset by segmented regression (module docstring).

    Parameters
    ----------
    load : array_like
        Axial load (N) in recorded order.

    Returns
    -------
    Seating
    """
    f = np.asarray(load, float)
    peak = int(np.argmax(f))
    base = float(np.median(f[: max(1, min(MIN_OFFSET_ROWS, peak))]))
    above = np.flatnonzero(f[: peak + 1] - base > SEATING_FIT_FRACTION * (f[peak] - base))
    end = int(above[0]) + 1 if len(above) else peak + 1
    if end < 4:
        return Seating(0, None, "detected: the load rises from the first row")
    best = min(range(0, end - 3), key=lambda c: _segmented_rss(f[:end], c)[0])
    offset = _offset(f, best)
    return Seating(best, offset, f"detected: change point of load on row (rows 1-{end})")


def seating_at_row(load, row):
    """The seating point given as a data row (0-based); offset from the rows before."""
    return Seating(int(row), _offset(np.asarray(load, float), int(row)), "given (row)")


def seating_at_load(load, seating_load):
    """The seating point at the first row whose load, less the offset of the rows
    before the detected change point, reaches ``seating_load`` (N)."""
    f = np.asarray(load, float)
    detected = detect_seating(f)
    zero = detected.offset or 0.0
    reached = np.flatnonzero(f - zero >= seating_load)
    if len(reached) == 0:
        return None
    return Seating(int(reached[0]), detected.offset, f"given (load {seating_load:g} N)")


@dataclass(frozen=True)
class Tail:
    """The last data row kept and why (``"load"``, ``"reversal"`` or ``"none"``)."""

    last: int
    reason: str


def find_tail(load, stroke, first, offset, tail_fraction=TAIL_FRACTION):
    """The end of the useful record after failure (module docstring).

    Parameters
    ----------
    load, stroke : array_like
        Axial load (N) and ram stroke (m), in recorded order.
    first : int
        The seating row; the search starts there.
    offset : float
        Load offset (N) to subtract.
    tail_fraction : float
        Cut where the load falls below this fraction of the peak (0 disables).
    """
    f = np.asarray(load, float)[first:] - offset
    d = np.asarray(stroke, float)[first:]
    peak = int(np.argmax(f))
    last = len(f) - 1
    reason = "none"
    below = np.flatnonzero(f[peak:] < tail_fraction * f[peak])
    if len(below):
        last, reason = peak + int(below[0]), "load"
    post = d[peak:]
    turn = peak + int(np.argmax(post))
    travel = max(REVERSAL_NOISE_MULTIPLE * noise_level(d[: peak + 1]),
                 REVERSAL_TRAVEL_FRACTION * float(np.ptp(d[: turn + 1])))
    if turn < last and float(d[turn:].min()) < d[turn] - travel:
        last, reason = turn, "reversal"
    return Tail(first + last, reason)
