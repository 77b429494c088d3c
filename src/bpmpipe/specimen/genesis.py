"""Specimen genesis in the spirit of PFC's material genesis (Potyondy 2019, "Material-
modeling support in PFC"; Potyondy & Cundall 2004, section 3.1).

1. A random cloud of spheres (uniform radii in [R_min, R_max]) at a low solid fraction in
   a cylindrical vessel with two caps.
2. Frictionless rearrangement while the radii grow, with a soft contact modulus so the
   growth can be fast, until the packing jams at the overlap strain of the target stress.
3. The genesis modulus is switched on and the radii are servoed until the isotropic wall
   stress equals the small locked-in stress, then the packing settles.
4. Bonds are installed at every pair with gap <= the installation gap.

Three switches, off by default (docs/specimens.md): ``specimen.even_cloud`` gives every
height band of the cloud of step 1 its share of the solid volume (a random cloud's
surplus at one end stays there through genesis); ``specimen.balanced_servo`` makes the
servo of step 3 shrink no faster than it grew, even the two caps' forces and the mean
contact overlap of every height band before it stops, and bonds the packing at that
stop instead of after the settle;
``specimen.match_ends`` bonds each end layer of a cylinder to the interior's
coordination (:mod:`bpmpipe.specimen.ends`), which the wall layer lacks.

The result depends only on the seed and the specimen parameters, never on the
calibration factors, so one specimen serves every design point.  Removal of the vessel
and relaxation with the run's own bond stiffness is the first stage of every virtual
test (see :mod:`bpmpipe.lab.ucs`), because that relaxation depends on the bond modulus.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.hooks import Boundary
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.neighbour import pairs_within_gap, spatial_order
from bpmpipe.dem.state import Particles
from bpmpipe.dem.walls import PlanarWalls, cylinder_wall_contacts
from bpmpipe.errors import SimulationError
from bpmpipe.specimen.ends import match_end_coordination

#: solid fraction used to choose the number of particles (a frictionless dense packing)
TARGET_SOLID_FRACTION = 0.62
#: radii of the initial cloud, as a fraction of their final size
CLOUD_RADIUS_FRACTION = 0.6
#: soft phase: modulus = this times the locked-in stress (a larger time step)
SOFT_MODULUS_FACTOR = 1.0e3
#: soft phase: the packing is jammed at this overlap strain (stress / modulus) ...
SOFT_OVERLAP_STRAIN = 5.0e-3
#: ... to within this fraction
SOFT_TOLERANCE = 0.1
#: servo: radius strain per step = gain * relative error * target / modulus
SOFT_SERVO_GAIN = 0.05
#: steps at the genesis modulus after the switch, over which the stress is averaged
SETTLE_STEPS = 500
SERVO_EVERY = 20
#: converged when the wall stress is within this fraction of the target ...
STRESS_TOLERANCE = 0.1
#: ... on this many consecutive checks
CONVERGED_CHECKS = 5
#: ... or this many with ``specimen.balanced_servo``: 500 steps held at the target, caps
#: and bands even, so that a servo passing through the target is not taken for one that
#: holds it (docs/specimens.md)
BALANCED_CHECKS = 25
#: ... and within this fraction (stress, caps and height bands).  0.05 was measured too,
#: on the caps and stress alone: 80-98 k steps instead of 6-25 k at resolution 13.5, and
#: the packing crept denser meanwhile (porosity 0.408 against 0.414-0.417)
BALANCED_TOLERANCE = 0.1
#: ``specimen.even_cloud``: a sphere's later tries lie within this many of its radii of
#: its first, in height
EVEN_CLOUD_SPREAD = 2.0
#: ``specimen.balanced_servo`` evens the mean contact overlap strain of this many height
#: bands (about 1,400 balls each at resolution 20, 430 at 13.5)
BALANCE_BANDS = 10
MAX_GENESIS_STEPS = 200_000
HEIGHT_OVER_DIAMETER = {"cylinder": 2.0, "disc": 0.5}


@dataclass
class Specimen:
    """A packed, bonded specimen: what a specimen file holds."""

    position: np.ndarray
    radius: np.ndarray
    bond_a: np.ndarray
    bond_b: np.ndarray
    attrs: dict

    @property
    def count(self):
        return len(self.radius)


def radius_bounds(diameter, resolution, ratio):
    """R_min, R_max of the uniform distribution with mean D / (2 resolution)."""
    mean = diameter / (2.0 * resolution)
    r_min = 2.0 * mean / (1.0 + ratio)
    return r_min, ratio * r_min


def particle_count(volume, r_min, r_max):
    """Number of spheres that fill ``volume`` at :data:`TARGET_SOLID_FRACTION`."""
    if r_max == r_min:
        mean_r3 = r_min**3
    else:
        mean_r3 = (r_max**4 - r_min**4) / (4.0 * (r_max - r_min))
    return int(round(TARGET_SOLID_FRACTION * volume / (4.0 / 3.0 * math.pi * mean_r3)))


class GenesisVessel(Boundary):
    """The frictionless cylinder of genesis, and the growth of every radius.

    A boundary of the genesis model (:mod:`bpmpipe.dem.hooks`): each step it pushes the
    balls back inside the cylinder and measures the isotropic wall stress (cylinder and
    the two caps, the model's planar walls); after the step it scales every radius by
    ``1 + growth``, which the neighbour list counts as travel.
    """

    def __init__(self, radius, height):
        self.radius = radius
        self.height = height
        self.growth = 0.0
        #: an extra radius strain per step, linear in height: -tilt at the bottom cap, +tilt
        #: at the top one (the balls of the end that pushes harder shrink, the others grow)
        self.tilt = 0.0
        #: isotropic wall stress of the last step (Pa)
        self.stress = 0.0
        #: (bottom cap force - top cap force) / their sum, of the last step
        self.cap_imbalance = 0.0
        #: an extra radius strain per step at the centre of each of :data:`BALANCE_BANDS`
        #: height bands, interpolated linearly in height between them (None: none)
        self.band_growth = None

    def forces(self, model):
        p = model.particles
        radial, _ = cylinder_wall_contacts(0.0, 0.0, self.radius, p.pos, p.radius, p.force,
                                           model.laws.contact_modulus)
        bottom, top = abs(model.walls.force[0, 2]), abs(model.walls.force[1, 2])
        caps = 0.5 * (bottom + top)
        self.cap_imbalance = (bottom - top) / (bottom + top) if caps > 0.0 else 0.0
        sigma_r = radial / (2.0 * math.pi * self.radius * self.height)
        sigma_z = caps / (math.pi * self.radius**2)
        self.stress = (2.0 * sigma_r + sigma_z) / 3.0

    def after_integrate(self, model):
        """Scale every radius by (1 + growth), keeping the density; the largest radius
        grew by the returned distance."""
        if self.growth == 0.0 and self.tilt == 0.0 and self.band_growth is None:
            return 0.0
        p = model.particles
        growth = self.growth
        if self.tilt != 0.0:
            growth = growth + self.tilt * (2.0 * p.pos[:, 2] / self.height - 1.0)
        if self.band_growth is not None:
            growth = growth + np.interp(p.pos[:, 2], band_centres(self.height,
                                                                  len(self.band_growth)),
                                        self.band_growth)
        p.radius *= 1.0 + growth
        p.mass *= (1.0 + growth) ** 3
        p.inertia *= (1.0 + growth) ** 5
        return float(np.max(np.abs(growth))) * float(p.radius.max())

    def step(self, model, growth, tilt=0.0):
        """One model step with the radii growing by ``growth`` (and ``tilt``, see the
        attribute); the wall stress (Pa)."""
        self.growth = growth
        self.tilt = tilt
        model.step()
        return self.stress


def band_centres(height, bands):
    """Heights of the centres of ``bands`` equal bands of ``height``."""
    return (np.arange(bands) + 0.5) * (height / bands)


def band_overlap_strain(pos, radius, i, j, height, bands):
    """Mean overlap strain, overlap / (R_i + R_j), of the touching pairs among ``i``, ``j``
    in each of ``bands`` equal height bands (a pair belongs to the band of the mean
    height of its two centres; 0 in a band without one)."""
    d = pos[j] - pos[i]
    reach = radius[i] + radius[j]
    dist = np.sqrt((d * d).sum(axis=1))
    touching = dist < reach
    strain = 1.0 - dist[touching] / reach[touching]
    middle = 0.5 * (pos[i, 2] + pos[j, 2])[touching]
    band = np.clip((middle * (bands / height)).astype(np.int64), 0, bands - 1)
    count = np.bincount(band, minlength=bands)
    return np.bincount(band, weights=strain, minlength=bands) / np.maximum(count, 1)


def _set_contact_modulus(model, modulus):
    """Switch the contact modulus of ``model`` and take half its critical time step."""
    model.laws = replace(model.laws, contact_modulus=modulus)
    model.dt = 0.5 * model.estimate_critical_timestep()


@njit(cache=True)
def first_free_centres(candidates, radius, cell, dims, head, link, pos):
    """Random sequential addition: for each sphere, the first candidate centre that
    overlaps no sphere placed before it (a grid of cells ``cell`` wide; also used by the
    benchmark packing).  Returns how many spheres were placed."""
    n, tries = candidates.shape[0], candidates.shape[1]
    for p in range(n):
        placed = False
        for t in range(tries):
            x, y, z = candidates[p, t, 0], candidates[p, t, 1], candidates[p, t, 2]
            ix, iy, iz = int(x / cell), int(y / cell), int(z / cell)
            free = True
            for jx in range(max(ix - 1, 0), min(ix + 2, dims[0])):
                for jy in range(max(iy - 1, 0), min(iy + 2, dims[1])):
                    for jz in range(max(iz - 1, 0), min(iz + 2, dims[2])):
                        q = head[(jz * dims[1] + jy) * dims[0] + jx]
                        while q >= 0 and free:
                            d2 = ((pos[q, 0] - x) ** 2 + (pos[q, 1] - y) ** 2
                                  + (pos[q, 2] - z) ** 2)
                            if d2 < (radius[p] + radius[q]) ** 2:
                                free = False
                            q = link[q]
            if free:
                pos[p, 0], pos[p, 1], pos[p, 2] = x, y, z
                c = (iz * dims[1] + iy) * dims[0] + ix
                link[p] = head[c]
                head[c] = p
                placed = True
                break
        if not placed:
            return p
    return n


def even_heights(rng, radius, height, tries):
    """Candidate heights (n, tries) that give every height band its share of the volume.

    The spheres are taken in a random order and each one's first candidate is the middle
    of its share of the total volume along the height (its cumulative volume fraction,
    mapped onto the heights its centre can take, ``radius`` to ``height - radius``); its
    later tries lie within :data:`EVEN_CLOUD_SPREAD` of its radii of the first.  So the
    spheres placed at their first try fill the height evenly, to within one sphere.
    """
    n = len(radius)
    order = rng.permutation(n)
    volume = radius[order] ** 3
    share = (np.cumsum(volume) - 0.5 * volume) / volume.sum()
    first = np.empty(n)
    first[order] = radius[order] + share * (height - 2.0 * radius[order])
    later = np.minimum(1, np.arange(tries))[None, :]    # 0 for the first try, 1 after
    z = first[:, None] + (rng.uniform(-EVEN_CLOUD_SPREAD, EVEN_CLOUD_SPREAD, (n, tries))
                          * radius[:, None] * later)
    return np.clip(z, radius[:, None], height - radius[:, None])


def _cloud(rng, radius, vessel_r, height, tries=64, even=False):
    """Non-overlapping random centres inside the vessel (random sequential addition);
    with ``even`` (``specimen.even_cloud``) at the heights of :func:`even_heights`."""
    n = len(radius)
    rho = (vessel_r - radius[:, None]) * np.sqrt(rng.uniform(0.0, 1.0, (n, tries)))
    theta = rng.uniform(0.0, 2.0 * math.pi, (n, tries))
    # drawn with the switch too: the specimens measured with it (docs/specimens.md) came
    # from this sequence of draws
    z = rng.uniform(radius[:, None], height - radius[:, None], (n, tries))
    if even:
        z = even_heights(rng, radius, height, tries)
    # shifted so every coordinate is >= 0 for the cell grid
    candidates = np.stack([rho * np.cos(theta) + vessel_r, rho * np.sin(theta) + vessel_r, z],
                          axis=-1)
    cell = 2.0 * float(radius.max())
    dims = np.array([int(2 * vessel_r / cell) + 1, int(2 * vessel_r / cell) + 1,
                     int(height / cell) + 1])
    head = np.full(int(dims.prod()), -1, dtype=np.int64)
    link = np.full(n, -1, dtype=np.int64)
    pos = np.zeros((n, 3))
    placed = first_free_centres(candidates, radius, cell, dims, head, link, pos)
    if placed < n:
        raise SimulationError(f"genesis could not place sphere {placed} of {n} without overlap")
    pos[:, :2] -= vessel_r
    return pos


def _servo(model, vessel, target, modulus, gain, tolerance, steps, balanced=False):
    """Proportional stress servo on the radii.

    Every step the radii grow by gain * error * target / modulus, a radius strain
    that would correct the relative stress error ``error`` (at most 1, updated
    every :data:`SERVO_EVERY` steps from the averaged wall stress) in a few checks, since
    an isotropic packing's stress responds to a radius strain with a fraction of the
    contact modulus.  Stops when the error is below ``tolerance`` on
    :data:`CONVERGED_CHECKS` consecutive checks (:data:`BALANCED_CHECKS` if balanced).

    ``balanced`` (``specimen.balanced_servo``) clips the error at -1 too, so the radii
    shrink no faster than they grew and a jammed packing stays jammed, and adds two
    radius strains with the same gain.  One is linear in height, on the caps' relative
    force difference: the end that pushes harder shrinks, the other grows.  A static
    packing with frictionless walls carries the same axial force through every
    cross-section, so unequal caps are a packing still flowing.  The other evens the mean
    contact overlap strain of :data:`BALANCE_BANDS` height bands (each band's balls grow
    by its relative shortfall), which the caps cannot see: a packing whose middle is
    more compressed than both ends.  The servo stops only when the caps and every band
    are within ``tolerance`` as well.

    Returns
    -------
    (int, float, float, float) : the step count; over the last check, the wall stress
    and the caps' relative force difference; the bands' largest relative deviation from
    their mean at the stop (NaN unless balanced)
    """
    good = 0
    growth = gain * target / modulus
    tilt = 0.0
    spread = math.nan
    needed = BALANCED_CHECKS if balanced else CONVERGED_CHECKS
    while good < needed:
        mean = imbalance = 0.0
        for _ in range(SERVO_EVERY):
            mean += vessel.step(model, growth, tilt) / SERVO_EVERY
            imbalance += vessel.cap_imbalance / SERVO_EVERY
        steps += SERVO_EVERY
        error = min(1.0, (target - mean) / target)
        settled = abs(error) < tolerance
        if balanced:
            error = max(-1.0, error)
            tilt = gain * imbalance * target / modulus
            p = model.particles
            bands = band_overlap_strain(p.pos, p.radius, model.contacts.i, model.contacts.j,
                                        vessel.height, BALANCE_BANDS)
            shortfall = 1.0 - bands / bands.mean() if bands.mean() > 0.0 \
                else np.zeros(BALANCE_BANDS)
            spread = float(np.abs(shortfall).max())
            vessel.band_growth = gain * np.clip(shortfall, -1.0, 1.0) * target / modulus
            settled = settled and abs(imbalance) < tolerance and spread < tolerance
        good = good + 1 if settled else 0
        growth = gain * error * target / modulus
        if steps > MAX_GENESIS_STEPS:
            raise SimulationError(f"genesis servo did not converge in {steps} steps (stress "
                                  f"{mean:.3g} Pa, target {target:.3g} Pa, caps "
                                  f"{imbalance:+.1%} apart, height bands up to "
                                  f"{spread:.1%} off their mean)")
    vessel.band_growth = None
    return steps, mean, imbalance, spread


def _largest_bonded_cluster(pos, radius, bond_a, bond_b):
    """Keep the largest cluster of bonded balls.

    Balls without bonds (rattlers of the frictionless packing) and small bonded islands
    are not part of the rock: left in, they drift free once the vessel is removed.
    Returns the kept positions, radii, re-indexed bonds and how many balls were removed.
    """
    n = len(radius)
    graph = coo_matrix((np.ones(len(bond_a)), (bond_a, bond_b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    keep = label == np.bincount(label).argmax()
    new_index = np.cumsum(keep) - 1
    bonded = keep[bond_a]
    return (pos[keep], radius[keep], new_index[bond_a[bonded]], new_index[bond_b[bonded]],
            int(n - keep.sum()))


def make_specimen(params: dict, progress: Callable[[str], None] | None = None) -> Specimen:
    """Pack and bond a specimen.

    Parameters
    ----------
    params : dict
        Resolved parameters (``specimen.*`` and ``material.density`` are used).
    progress : callable, optional
        Called with a status string now and then.

    Returns
    -------
    Specimen
    """
    shape = params["specimen.shape"]
    diameter = params["specimen.diameter"]
    height = HEIGHT_OVER_DIAMETER[shape] * diameter
    r_min, r_max = radius_bounds(diameter, params["specimen.resolution"],
                                 params["specimen.radius_ratio"])
    vessel_r = 0.5 * diameter
    n = particle_count(math.pi * vessel_r**2 * height, r_min, r_max)
    rng = np.random.default_rng(params["specimen.seed"])
    radius = rng.uniform(r_min, r_max, n) * CLOUD_RADIUS_FRACTION
    pos = _cloud(rng, radius, vessel_r, height, even=params["specimen.even_cloud"])

    density = params["material.density"]
    target = params["specimen.locked_in_stress"]
    stiff = params["specimen.genesis_modulus"]
    particles = Particles.from_spheres(pos, radius, density)
    walls = PlanarWalls.create([[0, 0, 0], [0, 0, height]], [[0, 0, 1], [0, 0, -1]],
                               np.zeros((2, 3)), 0.0, n)
    soft = SOFT_MODULUS_FACTOR * target
    laws = Laws(bond_modulus=stiff, bond_ratio=1.0, radius_multiplier=1.0, moment_factor=1.0,
                tan_friction=0.0, contact_modulus=soft, contact_ratio=1.0, friction=0.0,
                damping=0.7)
    vessel = GenesisVessel(vessel_r, height)
    unbonded = BondedPairs.install([], [], particles.pos, particles.radius, particles.gid, 1.0,
                                   1.0)
    model = Model(particles, unbonded, laws,
                  walls=walls, boundaries=[vessel])
    # a skin of half the smallest cloud radius from here on (the radii grow); the first
    # list, and with it the first time-step estimate, were made at the default skin
    model.skin = 0.5 * r_min * CLOUD_RADIUS_FRACTION
    _set_contact_modulus(model, soft)
    say = progress or (lambda text: None)
    say(f"genesis: {n} particles, R in [{r_min:.4g}, {r_max:.4g}] m, seed "
        f"{params['specimen.seed']}")

    # phase 2: soft contacts; the radii grow under a proportional stress servo until the
    # packing is jammed at a large overlap strain (cheap to reach with a fast servo)
    soft_target = SOFT_OVERLAP_STRAIN * soft
    steps, _, _, _ = _servo(model, vessel, soft_target, soft, SOFT_SERVO_GAIN, SOFT_TOLERANCE,
                            0)
    say(f"genesis: soft packing jammed after {steps} steps")

    # phase 3: still soft (a 30x larger time step lets the packing rearrange quickly),
    # servo down to the overlap strain of the locked-in stress at the genesis modulus
    balanced = params["specimen.balanced_servo"]
    steps, servo_stress, servo_imbalance, band_spread = _servo(
        model, vessel, target * soft / stiff, soft, SOFT_SERVO_GAIN,
        BALANCED_TOLERANCE if balanced else STRESS_TOLERANCE, steps, balanced=balanced)
    if balanced:
        # bonded at the servo's stop, at the stress it held: with the radii no longer
        # servoed the packing flows (seed 2 at resolution 20: 0.34 of the target at the end
        # of the 500 settle steps, 0.67 on average over them, 6e-5 after 5,000) and the
        # flow grades the overlaps along the axis (bottom band 0.73, top 1.20 of their
        # mean after the settle; docs/specimens.md).  The contact forces are linear in
        # the modulus, so at the genesis modulus the packing holds the servo's stress
        # scaled by stiff / soft.
        stress, imbalance = servo_stress * stiff / soft, servo_imbalance
    else:
        # phase 4 of the earlier genesis (kept bit for bit): switch to the genesis modulus
        # and settle.  Every contact force scales by the same factor, but the packing is
        # not static (above), so the settle's mean stress is below the servo's.
        p = model.particles
        p.vel[:] = 0.0
        p.angvel[:] = 0.0
        _set_contact_modulus(model, stiff)
        stress = imbalance = 0.0
        for _ in range(SETTLE_STEPS):
            stress += vessel.step(model, 0.0) / SETTLE_STEPS
            imbalance += vessel.cap_imbalance / SETTLE_STEPS
        steps += SETTLE_STEPS
    say(f"genesis: locked-in stress {stress:.4g} Pa, cap forces {imbalance:+.1%} apart, after "
        f"{steps} steps")

    p = model.particles
    order = spatial_order(p.pos, 2.0 * float(p.radius.max()))
    pos = p.pos[order]
    radius = p.radius[order]
    install_gap = params["specimen.install_gap_ratio"] * float(radius.mean())
    bond_a, bond_b = pairs_within_gap(pos, radius, install_gap)
    pos, radius, bond_a, bond_b, removed = _largest_bonded_cluster(pos, radius, bond_a, bond_b)
    ends = None
    if params["specimen.match_ends"] and shape == "cylinder":
        extra_a, extra_b, ends = match_end_coordination(pos, radius, bond_a, bond_b, height)
        bond_a, bond_b = np.concatenate([bond_a, extra_a]), np.concatenate([bond_b, extra_b])
        say(f"genesis: {len(extra_a)} end-layer bonds, end coordination "
            f"{ends['bottom']['coordination_after']:.2f}/{ends['top']['coordination_after']:.2f}"
            f" against {ends['interior_coordination']:.2f} inside")
    n = len(radius)
    volume = math.pi * vessel_r**2 * height
    solid = float((4.0 / 3.0 * math.pi * radius**3).sum()) / volume
    attrs = {
        "shape": shape,
        "diameter": diameter,
        "height": height,
        "seed": int(params["specimen.seed"]),
        "resolution": params["specimen.resolution"],
        "radius_ratio": params["specimen.radius_ratio"],
        "locked_in_stress_target": target,
        "locked_in_stress": stress,
        "genesis_modulus": stiff,
        "install_gap_ratio": params["specimen.install_gap_ratio"],
        "density": density,
        "porosity": 1.0 - solid,
        "coordination": 2.0 * len(bond_a) / n,
        "removed_particles": removed,
        "genesis_steps": steps,
        "servo_cap_imbalance": servo_imbalance,
        "cap_imbalance": imbalance,
        "even_cloud": int(params["specimen.even_cloud"]),
        "balanced_servo": int(params["specimen.balanced_servo"]),
        "match_ends": int(params["specimen.match_ends"]),
    }
    if balanced:
        attrs["servo_band_spread"] = band_spread
    if ends is not None:
        attrs["end_bonds"] = len(extra_a)
        attrs["end_bond_gap_ratio"] = max(ends["bottom"]["last_gap_ratio"],
                                          ends["top"]["last_gap_ratio"])
    say(f"genesis: {len(bond_a)} bonds, coordination {attrs['coordination']:.2f}, "
        f"{removed} unbonded balls removed, "
        f"porosity {attrs['porosity']:.3f}")
    return Specimen(pos, radius, bond_a, bond_b, attrs)
