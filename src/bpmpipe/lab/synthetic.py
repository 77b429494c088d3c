"""A synthetic machine record of a uniaxial test with every defect of a real one, and
the answers it was built with.

The specimen's pre-peak curve has the compliance

    d eps / d sigma = (1 + beta (s - s_m)^2) / E_max,      s = sigma / sigma_peak,

so its tangent modulus E_t(s) = E_max / (1 + beta (s - s_m)^2) is largest at s_m, lower
in the toe below it and rounding off towards the peak, and every curve-shape feature of
:mod:`bpmpipe.lab.comparable` has a closed form (:func:`shape_truth`).  After the peak
the stress falls linearly with the post-peak modulus; the lateral strain is linear
(Poisson's ratio) until crack initiation and then grows quadratically, so that the
volumetric strain reverses at a known stress.

The machine runs at a constant ram speed and logs at ``rate``: the ram first travels
``seating_strain`` times the height with no load (seating), the load cell reads a
constant offset, the stroke includes the machine's compliance c_m F (Hudson, Crouch &
Fairhurst 1972), each logged channel carries independent normal noise, the clock
steps back once and pauses once, and after the post-peak drop the ram retracts.
"""

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from bpmpipe.data.atomic import atomic_path


@dataclass(frozen=True)
class RecordSpec:
    """What the synthetic record is made of (SI units)."""

    diameter: float = 0.05
    height: float = 0.1
    peak: float = 150e6
    young_max: float = 50e9
    beta: float = 10.0                 # curvature of the compliance profile
    s_max_tangent: float = 0.6         # stress / peak where the tangent is largest
    poisson: float = 0.25
    ci_fraction: float = 0.45          # crack initiation / peak
    cd_fraction: float = 0.85          # volumetric reversal / peak
    post_peak_modulus: float = -15e9
    drop_to: float = 0.4               # the drop ends at this fraction of the peak
    compliance: float = 2.3e-9         # machine compliance m/N (0.0023 mm/kN)
    offset: float = -1.8e6             # load-cell offset, as a stress (Pa)
    seating_strain: float = 3e-3       # ram travel before contact / height
    rate: float = 1.0                  # logging rate, Hz
    prepeak_rows: int = 2000           # rows from contact to the peak
    stress_noise: float = 0.003        # sd / peak
    strain_noise: float = 3e-5         # sd of the stroke / height
    lateral_noise: float = 2e-6        # sd of the lateral strain (as a strain)
    clock_step_row: int | None = 900   # the clock steps back before this row ...
    clock_step_s: float = 12.9         # ... by this much
    gap_row: int | None = 2550         # the logger pauses before this row (post-peak)
    gap_s: float = 103.0               # ... for this long (the test goes on)
    retraction_speed: float = 5.0      # retraction speed / loading speed
    rows_after_unloading: int = 50
    seed: int = 1

    @property
    def area(self):
        return math.pi * self.diameter**2 / 4.0


@dataclass
class MachineRecord:
    """Raw columns as logged (time s, load kN, stroke mm, chain circumference change mm)
    and the answers (``truth``, SI; rows are 0-based data rows)."""

    columns: dict
    truth: dict = field(default_factory=dict)


def specimen_strain(spec, s):
    """Pre-peak axial strain at stress/peak ``s``: the integral of the compliance."""
    b, m = spec.beta, spec.s_max_tangent
    return spec.peak / spec.young_max * (s + b / 3.0 * ((s - m) ** 3 + m**3))


def tangent(spec, s):
    """Exact tangent modulus E_t(s) (Pa)."""
    return spec.young_max / (1.0 + spec.beta * (s - spec.s_max_tangent) ** 2)


def lateral_strain(spec, s):
    """Lateral strain at stress/peak ``s`` (expansion negative): -nu times the elastic
    axial strain to s_ci; above it as much extra expansion as makes the volumetric
    strain eps_a + 2 eps_l a parabola in s with its maximum at s_cd."""
    s = np.asarray(s, float)
    p, e, nu = spec.peak, spec.young_max, spec.poisson
    ci, cd = spec.ci_fraction, spec.cd_fraction
    rate_ci = p / e * (1.0 + spec.beta * (ci - spec.s_max_tangent) ** 2) - 2.0 * nu * p / e
    over = np.clip(s - ci, 0.0, None)
    volumetric = (specimen_strain(spec, np.minimum(s, ci)) - 2.0 * nu * p / e * np.minimum(s, ci)
                  + rate_ci * (over - over**2 / (2.0 * (cd - ci))))
    return 0.5 * (volumetric - specimen_strain(spec, s))


def windowed_line(spec, s, half):
    """Slope (as a tangent modulus, Pa) and strain intercept of the least-squares line
    of strain on stress over samples spread evenly over s +- half: for the cubic
    eps(s) the slope is eps'(s) + eps'''(s) half^2 / 10, and the line passes through
    the window's mean strain eps(s) + eps''(s) half^2 / 6 (moments of a uniform
    window)."""
    p, e, b, m = spec.peak, spec.young_max, spec.beta, spec.s_max_tangent
    slope = p / e * (1.0 + b * (s - m) ** 2 + b * half**2 / 5.0)  # d eps / d s
    mean = specimen_strain(spec, s) + p / e * 2.0 * b * (s - m) * half**2 / 6.0
    return p / slope, mean - slope * s


def shape_truth(spec, window=None):
    """The curve-shape features of the specimen's exact curve (definitions in
    :mod:`bpmpipe.lab.comparable`): with the tangent taken exactly, or, given the
    ``window`` of :func:`bpmpipe.lab.shape.tangent_profile`, as that estimator gives
    them on evenly spread noise-free samples (:func:`windowed_line`; the reference
    line over 40-60 %).  The largest tangent and the rounding are the exact ones."""
    if window is None:
        e50 = tangent(spec, 0.5)
        intercept = specimen_strain(spec, 0.5) - 0.5 * spec.peak / e50
        initial = tangent(spec, 0.1) / e50
    else:
        e50, intercept = windowed_line(spec, 0.5, 0.1)
        initial = windowed_line(spec, 0.1, min(0.5 * window, 0.1))[0] / e50
    peak_strain = specimen_strain(spec, 1.0)
    return {
        "toe_fraction": intercept / peak_strain,
        "secant_over_tangent": 0.5 * spec.peak / (intercept + 0.5 * spec.peak / e50) / e50,
        "initial_over_tangent": initial,
        "rounding": tangent(spec, 0.95) / spec.young_max,
        "stress_at_max_tangent": spec.s_max_tangent,
        "tangent_at_50_pa": e50,
        "strain_at_peak": peak_strain,
        "peak_pa": spec.peak,
        "post_peak_modulus_pa": spec.post_peak_modulus,
        "sigma_ci_pa": spec.ci_fraction * spec.peak,
        "sigma_cd_pa": spec.cd_fraction * spec.peak,
    }


def machine_record(spec=None):
    """Make the record (:class:`MachineRecord`) of ``spec`` (default :class:`RecordSpec`)."""
    spec = spec or RecordSpec()
    rng = np.random.default_rng(spec.seed)
    h, a, cm = spec.height, spec.area, spec.compliance
    # pre-peak: stroke after contact as a function of stress, inverted on a fine grid
    s_grid = np.linspace(0.0, 1.0, 20001)
    stroke_grid = h * specimen_strain(spec, s_grid) + cm * s_grid * spec.peak * a
    speed = stroke_grid[-1] / spec.prepeak_rows * spec.rate  # m/s
    step = speed / spec.rate
    seating_rows = int(math.ceil(spec.seating_strain * h / step))
    travel = (np.arange(seating_rows + spec.prepeak_rows + 1) * step
              - spec.seating_strain * h)  # ram travel past contact, per row
    contact = int(np.argmax(travel > 0.0))
    s = np.interp(np.clip(travel, 0.0, None), stroke_grid, s_grid)
    eps = np.where(travel > 0.0, specimen_strain(spec, s), 0.0)
    lat = np.where(travel > 0.0, lateral_strain(spec, s), 0.0)
    # post-peak at the same speed: stroke = h eps + cm sigma a, sigma = P + M (eps - eps_p)
    eps_p, lat_p, stroke_p = float(eps[-1]), float(lat[-1]), float(travel[-1])
    drop_strain = (1.0 - spec.drop_to) * spec.peak / -spec.post_peak_modulus
    post_stroke_rate = h + cm * a * spec.post_peak_modulus  # d stroke / d eps
    post_rows = int(math.ceil(drop_strain * post_stroke_rate / step))
    d_eps = np.arange(1, post_rows + 1) * step / post_stroke_rate
    s_post = np.maximum(1.0 + spec.post_peak_modulus * d_eps / spec.peak, spec.drop_to)
    eps_post = eps_p + d_eps
    lat_post = lat_p - spec.poisson * 2.0 * d_eps
    travel_post = stroke_p + np.arange(1, post_rows + 1) * step
    # retraction: the ram backs off; the specimen unloads elastically (E_max) to zero
    back = spec.retraction_speed * step
    unload_compliance = h / (spec.young_max * a) + cm  # stroke per newton
    f_start = spec.drop_to * spec.peak * a
    n_unload = int(math.ceil(f_start * unload_compliance / back))
    n_back = n_unload + spec.rows_after_unloading
    f_back = np.maximum(f_start - np.arange(1, n_back + 1) * back / unload_compliance, 0.0)
    s_back = f_back / (spec.peak * a)
    eps_back = eps_post[-1] - (f_start - f_back) / (spec.young_max * a)
    lat_back = np.full(n_back, lat_post[-1])
    travel_back = travel_post[-1] - np.arange(1, n_back + 1) * back

    stress = np.concatenate([s, s_post, s_back]) * spec.peak
    strain = np.concatenate([eps, eps_post, eps_back])
    lateral = np.concatenate([lat, lat_post, lat_back])
    ram = np.concatenate([travel, travel_post, travel_back]) + spec.seating_strain * h
    rows = len(stress)
    load = (stress + spec.offset + rng.normal(0.0, spec.stress_noise * spec.peak, rows)) * a
    stroke = ram + rng.normal(0.0, spec.strain_noise * h, rows) + 0.012345
    chain = -math.pi * spec.diameter * (lateral + rng.normal(0.0, spec.lateral_noise, rows))
    time = np.arange(rows) / spec.rate
    if spec.gap_row is not None:
        # the logger pauses: the test goes on, the rows of the pause are missing
        missing = int(round(spec.gap_s * spec.rate)) - 1
        keep = np.ones(rows, bool)
        keep[spec.gap_row: spec.gap_row + missing] = False
        time, load, stroke, chain = time[keep], load[keep], stroke[keep], chain[keep]
        stress, strain = stress[keep], strain[keep]
    if spec.clock_step_row is not None:
        time[spec.clock_step_row:] -= spec.clock_step_s + 1.0 / spec.rate
    kept_rows = len(time)
    truth = {
        "offset_n": spec.offset * a,
        "seating_row": contact,
        "retraction_row": kept_rows - n_back - 1,
        "peak_row": int(np.argmax(stress)),
        "clock_step_row": spec.clock_step_row,
        "gap_row": spec.gap_row,
        "stress_noise_pa": spec.stress_noise * spec.peak,
        # the compliance correction adds c_m times the load noise to the displacement
        "strain_noise": math.hypot(spec.strain_noise,
                                   cm * spec.stress_noise * spec.peak * a / h),
        "speed_m_s": float(speed),
        **shape_truth(spec),
    }
    columns = {"time_s": time, "load_kN": load / 1e3, "stroke_mm": stroke * 1e3,
               "chain_mm": chain * 1e3}
    return MachineRecord(columns, truth)


def write_machine_record(path, record, comments=()):
    """Write a record's columns as a CSV with a header line, after ``comments`` as
    ``#`` lines, atomically."""
    names = list(record.columns)
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        for line in comments:
            fh.write(f"# {line}\n")
        out = csv.writer(fh)
        out.writerow(names)
        for row in zip(*(record.columns[n] for n in names), strict=True):
            out.writerow([f"{v:.6f}" if n != "time_s" else f"{v:.1f}"
                          for n, v in zip(names, row, strict=True)])


@dataclass(frozen=True)
class MachineSpec:
    """The testing machine and logger a curve is recorded through (SI units): what
    :func:`record_of_curve` adds to a specimen's curve (the defaults are those of
    :class:`RecordSpec`, without its clock faults)."""

    compliance: float = 2.3e-9         # machine compliance m/N
    offset: float = -1.8e6             # load-cell offset, as a stress (Pa)
    seating_strain: float = 3e-3       # ram travel before contact / height
    prepeak_rows: int = 600            # rows from contact to the peak
    rate: float = 1.0                  # logging rate, Hz
    stress_noise: float = 0.003        # sd / peak
    strain_noise: float = 3e-5         # sd of the stroke / height
    lateral_noise: float = 2e-6        # sd of the lateral strain (as a strain)
    retraction_speed: float = 5.0      # retraction speed / loading speed
    rows_after_unloading: int = 20
    seed: int = 1


def record_of_curve(strain, stress, lateral, diameter, height, machine=None):
    """The raw record a machine of ``machine`` (:class:`MachineSpec`) would log of a
    specimen whose curve is ``strain``, ``stress``, ``lateral`` (compression positive,
    lateral expansion negative; from the start of loading to the end of the test).

    The ram moves at a constant speed, chosen so that the pre-peak part takes
    ``prepeak_rows`` rows; it first travels the seating distance with no load, and its
    stroke past contact is h eps + c_m F (the machine's compliance, Hudson, Crouch &
    Fairhurst 1972).  Where that stroke would have to go back (a post-peak drop steeper
    than the machine's stiffness allows), the record jumps at constant stroke to the
    next point the ram reaches, the snap-back a stroke-controlled machine shows.  After
    the curve ends the ram retracts and the specimen unloads along its 40-60 % tangent.
    Noise and the load offset are those of :func:`machine_record`.

    Returns
    -------
    MachineRecord
        Columns ``time_s``, ``load_kN``, ``stroke_mm``, ``chain_mm``; ``truth`` has the
        seating and retraction rows and the offset.
    """
    machine = machine or MachineSpec()
    rng = np.random.default_rng(machine.seed)
    eps, sig, lat = (np.asarray(v, float) for v in (strain, stress, lateral))
    if eps[0] > 0.0:
        # the specimen at rest before loading (a virtual test's curve starts at its
        # first sample, already loaded): the load then rises through the machine's
        # compliance over the rows the first sample's stroke takes, as a machine's does
        eps, sig, lat = (np.concatenate([[0.0], v]) for v in (eps, sig, lat))
    area = math.pi * diameter**2 / 4.0
    peak = int(np.argmax(sig))
    stroke_curve = np.maximum.accumulate(height * eps + machine.compliance * sig * area)
    step = stroke_curve[peak] / machine.prepeak_rows
    seating_rows = int(math.ceil(machine.seating_strain * height / step))
    loading_rows = int(stroke_curve[-1] / step)
    travel = (np.arange(seating_rows + loading_rows + 1) * step
              - machine.seating_strain * height)
    contact = int(np.argmax(travel > 0.0))
    # the curve at each stroke, linear between the last point below it and the first
    # that reaches it (a snap-back is a run of points at one stroke: skipped, a jump);
    # taking the first point that reaches it would log each sample's stress ahead of
    # its stroke, a sparse curve shifted by half a sample spacing
    reach = np.clip(travel, 0.0, None)
    at = np.minimum(np.searchsorted(stroke_curve, reach, side="left"), len(eps) - 1)
    below = np.maximum(at - 1, 0)
    span = stroke_curve[at] - stroke_curve[below]
    w = np.clip(np.divide(reach - stroke_curve[below], span, out=np.ones_like(span),
                          where=span > 0.0), 0.0, 1.0)
    on = travel > 0.0

    def logged(values):
        return np.where(on, values[below] + w * (values[at] - values[below]), 0.0)

    s_log, e_log, l_log = logged(sig), logged(eps), logged(lat)
    # retraction: the ram backs off; the specimen unloads along the 40-60 % tangent
    window = (sig[:peak + 1] >= 0.4 * sig[peak]) & (sig[:peak + 1] <= 0.6 * sig[peak])
    young = float(np.polyfit(eps[:peak + 1][window], sig[:peak + 1][window], 1)[0])
    back = machine.retraction_speed * step
    unload_compliance = height / (young * area) + machine.compliance
    f_start = max(float(s_log[-1]) * area, 0.0)
    n_back = int(math.ceil(f_start * unload_compliance / back)) + machine.rows_after_unloading
    f_back = np.maximum(f_start - np.arange(1, n_back + 1) * back / unload_compliance, 0.0)
    stress_all = np.concatenate([s_log, f_back / area])
    lateral_all = np.concatenate([l_log, np.full(n_back, l_log[-1])])
    ram = (np.concatenate([travel, travel[-1] - np.arange(1, n_back + 1) * back])
           + machine.seating_strain * height)
    rows = len(stress_all)
    noise_sd = machine.stress_noise * float(sig[peak])
    load = (stress_all + machine.offset + rng.normal(0.0, noise_sd, rows)) * area
    stroke = ram + rng.normal(0.0, machine.strain_noise * height, rows)
    chain = -math.pi * diameter * (lateral_all + rng.normal(0.0, machine.lateral_noise, rows))
    truth = {"offset_n": machine.offset * area, "seating_row": contact,
             "retraction_row": rows - n_back - 1, "peak_row": int(np.argmax(stress_all)),
             "stress_noise_pa": noise_sd, "strain_at_peak": float(e_log.max())}
    return MachineRecord({"time_s": np.arange(rows) / machine.rate, "load_kN": load / 1e3,
                          "stroke_mm": stroke * 1e3, "chain_mm": chain * 1e3}, truth)
