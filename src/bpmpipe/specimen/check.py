"""How uniform a cylindrical specimen is: coordination, overlap and porosity profiles
along its axis and radius, the seating of its ends, and a verdict (docs/specimens.md).

A specimen whose end layers have fewer bonds per ball than its interior fails at its
ends: the measured strength is then partly that of a layer real specimens do not have.
The profiles here measure that on the specimen file alone (no test is run):

* along the axis, in slices of :data:`SLICE_FRACTION` of the height, the bonded
  coordination (the mean number of bonds of the balls whose centre lies in the slice),
  the mean overlap of the touching bonded pairs whose midpoint lies in it (the
  locked-in contact strain), and the porosity
  (exact sphere-slab volumes);
* along the radius, in :data:`RADIAL_SHELLS` shells of equal area, the same coordination
  and a porosity from a fixed quadrature of each ball;
* each end's *seated coverage*: the area of the balls touching the end plane (within
  :data:`SEATED_GAP` mean radii) over the end's area.

The verdict passes when every height slice is within :data:`COORDINATION_TOLERANCE`
(coordination) and :data:`OVERLAP_TOLERANCE` (mean overlap) of the interior (the
middle half of the height) and both ends are seated (:data:`MIN_SEATED_COVERAGE`).
"""

from __future__ import annotations

import math

import numpy as np

#: height of an axial slice, as a fraction of the specimen height (the issue's 5 %)
SLICE_FRACTION = 0.05
#: the interior the slices are compared with: the middle half of the height
INTERIOR_FRACTION = 0.5
#: number of radial shells (equal area, so each holds about the same number of balls;
#: six keeps the outer one thicker than a mean radius at resolution 6)
RADIAL_SHELLS = 6
#: largest relative deviation of a slice's coordination from the interior's (the issue)
COORDINATION_TOLERANCE = 0.10
#: largest relative deviation of a slice's mean contact overlap from the interior's.  The
#: issue asks for 10 %, but the mean overlap of a 5 % slice scatters by up to +17 %
#: between the slices of the middle half of one homogeneous resolution-13.5 packing (force
#: chains: a few contacts carry much of the load), so 10 % fails every packing; 25 %
#: passes those and still fails a graded packing (-68 % at the loose end, docs/specimens.md)
OVERLAP_TOLERANCE = 0.25
#: a ball is seated on an end when its gap to the end plane is below this many mean radii
#: (1e-3: the overlap strain of the locked-in stress is ~1e-5, so seated balls are far
#: inside it, and a ball recessed by a visible fraction of its radius is outside it)
SEATED_GAP = 1.0e-3
#: smallest seated coverage of an end that passes: a random monolayer on a flat wall
#: covers about half of it; a carved end touches the platen with a few balls (< 0.1)
MIN_SEATED_COVERAGE = 0.3
#: the issue's goal for the share of a UCS test's pre-peak breaks in each end quarter
#: (uniform: 0.25), read by the benchmark :mod:`bpmpipe.bench_ends`
END_QUARTER_GOAL = 0.35
#: points per ball of the quadrature of the radial porosity (a fixed, seedless set)
QUADRATURE_POINTS = 256


def _sphere_slab_volume(z, r, lo, hi):
    """Volume of each sphere (centre height ``z``, radius ``r``) between the planes
    ``lo`` and ``hi``: the integral of pi (r^2 - t^2) dt over the part of [-r, r]
    between them (the volume of a spherical segment)."""
    a = np.clip(lo - z, -r, r)
    b = np.clip(hi - z, -r, r)

    def primitive(t):
        return math.pi * (r**2 * t - t**3 / 3.0)

    return primitive(b) - primitive(a)


def _unit_ball_points(count):
    """``count`` deterministic points filling the unit ball evenly (a Fibonacci spiral on
    shells of equal volume), for the radial porosity quadrature."""
    k = np.arange(count) + 0.5
    shell = np.cbrt(k / count)
    golden = math.pi * (3.0 - math.sqrt(5.0))
    cos_polar = 1.0 - 2.0 * ((k * 0.618033988749895) % 1.0)
    azimuth = golden * np.arange(count)
    sin_polar = np.sqrt(1.0 - cos_polar**2)
    return shell[:, None] * np.stack([sin_polar * np.cos(azimuth), sin_polar * np.sin(azimuth),
                                      cos_polar], axis=1)


def bond_overlaps(specimen):
    """Overlap (m, positive when the balls overlap) and midpoint of every bond."""
    pa = specimen.position[specimen.bond_a]
    pb = specimen.position[specimen.bond_b]
    ra = specimen.radius[specimen.bond_a]
    rb = specimen.radius[specimen.bond_b]
    dist = np.linalg.norm(pb - pa, axis=1)
    midpoint = pa + (ra + 0.5 * (dist - ra - rb))[:, None] * (pb - pa) / dist[:, None]
    return ra + rb - dist, midpoint


def _binned_mean(values, where, bins):
    """Mean of ``values`` in each bin (NaN where a bin is empty)."""
    count = np.bincount(where, minlength=bins).astype(float)
    total = np.bincount(where, weights=values, minlength=bins)
    return np.divide(total, count, out=np.full(bins, np.nan), where=count > 0)


def profiles(specimen):
    """Axial and radial profiles of a cylindrical specimen.

    Parameters
    ----------
    specimen : bpmpipe.specimen.genesis.Specimen
        A cylinder or disc, axis along z from 0 to ``attrs["height"]``, centred on
        x = y = 0.

    Returns
    -------
    dict
        ``z_edges``, ``coordination_z``, ``overlap_z`` (mean bonded overlap, m),
        ``porosity_z``; ``rho_edges``, ``coordination_rho``, ``porosity_rho``; the
        interior's ``coordination`` and ``overlap``; ``seated_coverage`` (bottom, top).
    """
    height = float(specimen.attrs["height"])
    radius_out = 0.5 * float(specimen.attrs["diameter"])
    pos, r = specimen.position, specimen.radius
    overlap, midpoint = bond_overlaps(specimen)
    slices = int(round(1.0 / SLICE_FRACTION))
    z_edges = np.linspace(0.0, height, slices + 1)

    def z_bin(z):
        return np.clip((z / height * slices).astype(np.int64), 0, slices - 1)

    degree = (np.bincount(specimen.bond_a, minlength=specimen.count)
              + np.bincount(specimen.bond_b, minlength=specimen.count)).astype(float)
    coordination_z = _binned_mean(degree, z_bin(pos[:, 2]), slices)
    # the locked-in contact overlaps: pairs bonded at a gap carry no locked-in force
    touching = overlap > 0.0
    overlap, midpoint = overlap[touching], midpoint[touching]
    overlap_z = _binned_mean(overlap, z_bin(midpoint[:, 2]), slices)
    slab = math.pi * radius_out**2 * (height / slices)
    porosity_z = np.array([1.0 - _sphere_slab_volume(pos[:, 2], r, lo, hi).sum() / slab
                           for lo, hi in zip(z_edges[:-1], z_edges[1:], strict=True)])

    lo_i = 0.5 * (1.0 - INTERIOR_FRACTION) * height
    hi_i = height - lo_i
    inner_ball = (pos[:, 2] >= lo_i) & (pos[:, 2] < hi_i)
    inner_contact = (midpoint[:, 2] >= lo_i) & (midpoint[:, 2] < hi_i)
    interior_coordination = float(degree[inner_ball].mean())
    interior_overlap = (float(overlap[inner_contact].mean()) if inner_contact.any()
                        else math.nan)

    rho_edges = radius_out * np.sqrt(np.linspace(0.0, 1.0, RADIAL_SHELLS + 1))

    def rho_bin(xy):
        rho = np.hypot(xy[:, 0], xy[:, 1])
        return np.clip(np.searchsorted(rho_edges, rho, side="right") - 1, 0, RADIAL_SHELLS - 1)

    coordination_rho = _binned_mean(degree, rho_bin(pos), RADIAL_SHELLS)
    points = _unit_ball_points(QUADRATURE_POINTS)
    solid = np.zeros(RADIAL_SHELLS)
    ball_volume = 4.0 / 3.0 * math.pi * r**3
    for start in range(0, QUADRATURE_POINTS, 64):
        chunk = points[start:start + 64]
        where = pos[:, None, :2] + r[:, None, None] * chunk[None, :, :2]
        shell = rho_bin(where.reshape(-1, 2))
        solid += np.bincount(shell, weights=np.repeat(ball_volume / QUADRATURE_POINTS,
                                                      len(chunk)), minlength=RADIAL_SHELLS)
    shell_volume = math.pi * np.diff(rho_edges**2) * height
    porosity_rho = 1.0 - solid / shell_volume

    mean_r = float(r.mean())
    end_area = math.pi * radius_out**2
    bottom = float((pos[:, 2] - r).min())
    top = float((pos[:, 2] + r).max())
    seated_bottom = (pos[:, 2] - r) - bottom < SEATED_GAP * mean_r
    seated_top = top - (pos[:, 2] + r) < SEATED_GAP * mean_r
    coverage = tuple(float(math.pi * (r[s] ** 2).sum() / end_area)
                     for s in (seated_bottom, seated_top))
    return {
        "z_edges": z_edges, "coordination_z": coordination_z, "overlap_z": overlap_z,
        "porosity_z": porosity_z, "rho_edges": rho_edges,
        "coordination_rho": coordination_rho, "porosity_rho": porosity_rho,
        "coordination": float(interior_coordination), "overlap": interior_overlap,
        "seated_coverage": coverage,
    }


def verdict(prof):
    """Summary figures and pass/fail of :func:`profiles`.

    Returns
    -------
    dict
        ``coordination_worst`` and ``overlap_worst``: the largest relative deviation of a
        height slice from the interior (signed, the slice's value / interior - 1; NaN
        when there is nothing to compare, e.g. no bonded pair overlaps);
        ``seated_coverage_min``; ``uniform`` (bool) and ``reasons`` (list of str).
    """
    def worst(values, reference):
        deviation = values / reference - 1.0
        if np.isnan(deviation).all():
            return math.nan  # nothing to compare, e.g. no bonded pair overlaps
        return float(deviation[int(np.nanargmax(np.abs(deviation)))])

    c_worst = worst(prof["coordination_z"], prof["coordination"])
    o_worst = worst(prof["overlap_z"], prof["overlap"])
    seated = min(prof["seated_coverage"])
    reasons = []
    if abs(c_worst) > COORDINATION_TOLERANCE:
        reasons.append(f"a height slice's coordination is {c_worst:+.0%} off the interior's "
                       f"(allowed ±{COORDINATION_TOLERANCE:.0%})")
    if abs(o_worst) > OVERLAP_TOLERANCE:
        reasons.append(f"a height slice's mean overlap is {o_worst:+.0%} off the interior's "
                       f"(allowed ±{OVERLAP_TOLERANCE:.0%})")
    if seated < MIN_SEATED_COVERAGE:
        reasons.append(f"an end is seated on {seated:.0%} of its area (at least "
                       f"{MIN_SEATED_COVERAGE:.0%})")
    return {"coordination_interior": prof["coordination"], "coordination_worst": c_worst,
            "overlap_worst": o_worst, "seated_coverage_min": seated,
            "uniform": not reasons, "reasons": reasons}


def end_quarter_break_fractions(break_z, break_step, peak_step, height):
    """Fractions of the bond breaks up to the peak (``break_step <= peak_step``) whose
    position lies in the bottom and in the top quarter of ``height`` (z from 0); a
    uniformly failing specimen has 0.25 in each, one failing at an end much more.

    Returns
    -------
    (float, float, int) : bottom fraction, top fraction, number of pre-peak breaks
    """
    z = np.asarray(break_z)[np.asarray(break_step) <= peak_step]
    if len(z) == 0:
        return math.nan, math.nan, 0
    return (float((z < 0.25 * height).mean()), float((z > 0.75 * height).mean()), len(z))
