"""A seeded generator of the benchmark packing (docs/design.md §13).

The shared benchmark file (10,000 spheres, radii uniform in [0.502, 0.834] mm, a
22 x 22 x 44 mm box, frictionless radius-expansion compaction to 100 kPa, solid
fraction 0.622) was made with another DEM code and lives outside the repository.  This
module makes an equivalent packing from a seed with the project's own DEM pieces, so a
fresh clone can run the benchmark:

1. Radii: stratified uniform in [R_min, R_max] (one radius in each of N equal slices,
   in random order), so the moments of the distribution carry no sampling noise.
2. Random sequential addition of the spheres, at :data:`CLOUD_RADIUS_FRACTION` of
   their radii, into the box (a non-overlapping cloud, solid fraction about 0.13).
3. Frictionless radius expansion inside six fixed frictionless planar walls with a soft
   linear contact (modulus :data:`SOFT_MODULUS`): the radii grow by a constant strain
   per step to full size over :data:`GROWTH_STEPS` steps, then the packing relaxes for
   :data:`RELAX_STEPS` steps.  Relaxation is FIRE (Bitzek et al. 2006) on top of the
   DEM's leapfrog, which finds force balance much faster than local damping.
4. A proportional servo on the radii brings the contact stress
   (:func:`contact_stress`) to 100 kPa (a shrink of a few tenths of a percent: at full
   size the packing is slightly over-compressed), then :data:`FINAL_STEPS` steps of
   relaxation at the final radii.

The stress is defined with this code's linear contact law at :data:`SOFT_MODULUS`,
the modulus at which the shared file's own overlaps carry 100 kPa, so the target
means "overlaps of the shared file's size" (mean overlap / (R_A + R_B) 1.6e-3 in
both).  About 9,000 steps, 17 s of one core for 10,000 spheres.

The idea follows :mod:`bpmpipe.specimen.genesis` (a cylinder there, a box here); the
model's own time loop runs it, with the FIRE relaxation and the radius growth as a
boundary (:mod:`bpmpipe.dem.hooks`).
"""

import math
import sys
import time
from pathlib import Path

import numpy as np

from bpmpipe.data.atomic import atomic_path
from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.hooks import Boundary
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.neighbour import pairs_within_gap, spatial_order
from bpmpipe.dem.state import Particles
from bpmpipe.dem.walls import PlanarWalls
from bpmpipe.errors import SimulationError
from bpmpipe.specimen.genesis import first_free_centres

#: the shared benchmark's geometry (../shared/bench/README.md)
BOX = (0.022, 0.022, 0.044)
COUNT = 10_000
R_MIN = 0.502e-3
R_MAX = 0.834e-3
TARGET_STRESS = 1.0e5
DEFAULT_SEED = 2026
#: where ``make bench`` and :func:`cached_packing` keep the generated file
DEFAULT_PATH = Path("results") / "bench" / "packing_10k.txt"

#: radii of the initial cloud, as a fraction of their final size
CLOUD_RADIUS_FRACTION = 0.6
#: contact modulus of the compaction (Pa): the modulus at which the shared file's
#: ball-ball overlaps carry 100 kPa with this code's linear contact law
#: (:func:`contact_stress` of ../shared/bench/packing_10k.txt is 1.279e-3 x modulus,
#: measured 2026-12-15), so "100 kPa" here means overlaps of the shared file's size
SOFT_MODULUS = 7.8e7
#: grain density of the compaction (kg/m^3; only the time scale depends on it)
DENSITY = 2650.0
#: FIRE relaxation: initial mixing, its decay factor and the delay before it decays
FIRE_ALPHA = 0.1
FIRE_ALPHA_SHRINK = 0.99
FIRE_DELAY = 5
#: steps over which the radii grow from the cloud to full size
GROWTH_STEPS = 2000
#: steps of relaxation at full size
RELAX_STEPS = 3000
#: stress servo on the radii after the relaxation: checks every this many steps ...
SERVO_EVERY = 100
#: ... a radius strain of gain x (target - stress) / (stiffness x modulus) per check ...
SERVO_GAIN = 0.2
SERVO_STIFFNESS = 0.8
#: ... until the stress is within this fraction of the target on CONVERGED_CHECKS checks
SERVO_TOLERANCE = 0.05
CONVERGED_CHECKS = 5
MAX_SERVO_STEPS = 20_000
#: steps of relaxation at the final radii
FINAL_STEPS = 2000
#: fraction of the critical time step
SAFETY = 0.8


def _cloud(rng, radius, box, tries=64):
    """Non-overlapping random centres inside the box (random sequential addition)."""
    n = len(radius)
    lo = radius[:, None, None]
    u = rng.uniform(0.0, 1.0, (n, tries, 3))
    size = np.asarray(box, float)
    candidates = lo + u * (size - 2.0 * lo)
    cell = 2.0 * float(radius.max())
    dims = (size / cell).astype(np.int64) + 1
    head = np.full(int(dims.prod()), -1, dtype=np.int64)
    link = np.full(n, -1, dtype=np.int64)
    pos = np.zeros((n, 3))
    placed = first_free_centres(np.ascontiguousarray(candidates), radius, cell, dims, head,
                                link, pos)
    if placed < n:
        raise SimulationError(f"packing: could not place sphere {placed} of {n} without "
                              "overlap")
    return pos


def _box_walls(box, n):
    lx, ly, lz = box
    points = [[0, 0, 0], [lx, 0, 0], [0, 0, 0], [0, ly, 0], [0, 0, 0], [0, 0, lz]]
    normals = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
    return PlanarWalls.create(points, normals, np.zeros((6, 3)), 0.0, n)


def _wall_stress(model, box):
    """Mean normal stress on the six walls (Pa)."""
    lx, ly, lz = box
    f = np.abs(model.walls.force)
    areas = (ly * lz, ly * lz, lx * lz, lx * lz, lx * ly, lx * ly)
    return float(np.mean([f[w, w // 2] / areas[w] for w in range(6)]))


class _Compaction(Boundary):
    """The compaction as a boundary of the model (:mod:`bpmpipe.dem.hooks`): FIRE
    relaxation each step and the growth of every radius after it.

    FIRE (Bitzek et al. 2006, "Structural relaxation made simple", PRL 97:170201) runs on
    top of the model's leapfrog without damping: after the pair and wall forces of the
    step, the velocities are turned toward the forces while the power F.v is positive and
    zeroed when it turns negative, which finds the force-balanced packing far faster than
    viscous or local damping (the time step is kept fixed).  After the integration every
    radius grows by the strain :attr:`growth` (the density kept), and the travel this
    adds is reported to the neighbour-list trigger.
    """

    def __init__(self):
        self.growth = 0.0
        self.alpha = FIRE_ALPHA
        self.positive = 0

    def forces(self, model):
        p = model.particles
        f, v = p.force, p.vel
        power = float(np.vdot(f, v))
        if power > 0.0:
            fnorm = math.sqrt(float(np.vdot(f, f)))
            if fnorm > 0.0:
                vnorm = math.sqrt(float(np.vdot(v, v)))
                v *= 1.0 - self.alpha
                v += (self.alpha * vnorm / fnorm) * f
            self.positive += 1
            if self.positive > FIRE_DELAY:
                self.alpha *= FIRE_ALPHA_SHRINK
        else:
            v[:] = 0.0
            p.angvel[:] = 0.0
            self.alpha = FIRE_ALPHA
            self.positive = 0

    def after_integrate(self, model):
        if self.growth == 0.0:
            return 0.0
        p = model.particles
        scale = 1.0 + self.growth
        p.radius *= scale
        p.mass *= scale**3
        p.inertia *= scale**5
        return abs(self.growth) * float(p.radius.max())


def generate_packing(count=COUNT, box=BOX, r_min=R_MIN, r_max=R_MAX, seed=DEFAULT_SEED,
                     target_stress=TARGET_STRESS, growth_steps=GROWTH_STEPS,
                     relax_steps=RELAX_STEPS, progress=None):
    """Pack ``count`` spheres with radii uniform in [r_min, r_max] into ``box``.

    Returns centres (n, 3), radii (n,) and a dict of figures (solid fraction, wall
    stress, overlapping pairs, coordination, steps, seconds).  The same arguments give
    the same packing.
    """
    start = time.perf_counter()
    say = progress or (lambda text: None)
    rng = np.random.default_rng(seed)
    # stratified: one radius in each of ``count`` equal slices of [r_min, r_max], in a
    # random order, so the distribution is uniform without sampling noise in its moments
    slot = rng.permutation(count) + rng.uniform(0.0, 1.0, count)
    final = r_min + (r_max - r_min) * slot / count
    radius = final * CLOUD_RADIUS_FRACTION
    pos = _cloud(rng, radius, box)
    particles = Particles.from_spheres(pos, radius, DENSITY)
    laws = Laws(bond_modulus=SOFT_MODULUS, bond_ratio=1.0, radius_multiplier=1.0,
                moment_factor=1.0, tan_friction=0.0, contact_modulus=SOFT_MODULUS,
                contact_ratio=1.0, friction=0.0, damping=0.0)
    loop = _Compaction()
    nothing = BondedPairs.install([], [], particles.pos, particles.radius, particles.gid, 1.0,
                                  1.0)
    model = Model(particles, nothing, laws,
                  walls=_box_walls(box, count), dt=1.0, boundaries=[loop])
    model.skin = 0.5 * r_min * CLOUD_RADIUS_FRACTION
    model.rebuild()
    # the critical step of the full-size packing (every ball touching): radii only grow
    full = Particles.from_spheres(pos, final, DENSITY)
    # the smallest ball has the smallest m / k (m ~ r^3, k ~ r); its stiffest spring is a
    # wall (E* pi r); twelve such springs bound the row sum of the stiffness matrix
    m_min = float(full.mass.min())
    k_wall = SOFT_MODULUS * math.pi * r_min
    model.dt = SAFETY * math.sqrt(m_min / (12.0 * k_wall))
    growth = (1.0 / CLOUD_RADIUS_FRACTION) ** (1.0 / growth_steps) - 1.0
    say(f"packing: {count} spheres, seed {seed}, dt {model.dt:.3g} s")
    loop.growth = growth
    model.step(growth_steps)
    # exact final radii (the product of the growth factors is off by rounding)
    p = model.particles
    scale = final / p.radius
    p.radius[:] = final
    p.mass *= scale**3
    p.inertia *= scale**5
    model.rebuild()
    loop.growth = 0.0
    model.step(relax_steps)
    # servo the radii to the target stress (a small shrink: the packing jams below the
    # box's solid fraction, so at full size it is over-compressed)
    steps = growth_steps + relax_steps
    good, servo_steps = 0, 0
    while good < CONVERGED_CHECKS:
        stress = contact_stress(p.pos, p.radius, box, SOFT_MODULUS)
        error = (target_stress - stress) / target_stress
        good = good + 1 if abs(error) < SERVO_TOLERANCE else 0
        strain = SERVO_GAIN * (target_stress - stress) / (SERVO_STIFFNESS * SOFT_MODULUS)
        loop.growth = (1.0 + strain) ** (1.0 / SERVO_EVERY) - 1.0
        model.step(SERVO_EVERY)
        servo_steps += SERVO_EVERY
        if servo_steps > MAX_SERVO_STEPS:
            raise SimulationError(f"packing: stress servo did not converge in {servo_steps} "
                                  f"steps (stress {stress:.3g} Pa, target "
                                  f"{target_stress:.3g} Pa)")
    steps += servo_steps
    loop.growth = 0.0
    model.step(FINAL_STEPS)
    steps += FINAL_STEPS
    stress = contact_stress(p.pos, p.radius, box, SOFT_MODULUS)
    wall = _wall_stress(model, box)
    pos = p.pos.copy()
    order = spatial_order(pos, 2.0 * r_max)
    pos, radius = pos[order], p.radius[order].copy()
    figures = packing_statistics(pos, radius, box)
    figures.update(contact_stress=stress, wall_stress=wall, steps=steps, seed=seed,
                   seconds=time.perf_counter() - start)
    say("packing: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                for k, v in figures.items()))
    return pos, radius, figures


def contact_stress(pos, radius, box, modulus):
    """Mean stress (Pa, compression positive) that the ball-ball overlaps carry with the
    linear contact law of the modulus ``modulus``: sum of f_n d / (3 V) over every
    overlapping pair, f_n = E* pi min(R_A, R_B)^2 / (R_A + R_B) x overlap."""
    a, b = pairs_within_gap(pos, radius, 0.0)
    d = np.linalg.norm(pos[b] - pos[a], axis=1)
    overlap = radius[a] + radius[b] - d
    kn = modulus * math.pi * np.minimum(radius[a], radius[b]) ** 2 / (radius[a] + radius[b])
    return float((kn * overlap * d).sum() / (3.0 * np.prod(box)))


def packing_statistics(pos, radius, box=BOX):
    """The geometry figures the benchmark depends on."""
    a, b = pairs_within_gap(pos, radius, 0.0)
    n = len(radius)
    d = np.linalg.norm(pos[b] - pos[a], axis=1)
    strain = (radius[a] + radius[b] - d) / (radius[a] + radius[b])
    return {
        "mean_overlap_strain": float(strain.mean()),
        "max_overlap_strain": float(strain.max()),
        "count": n,
        "r_min": float(radius.min()),
        "r_max": float(radius.max()),
        "r_mean": float(radius.mean()),
        "solid_fraction": float((4.0 / 3.0 * math.pi * radius**3).sum() / np.prod(box)),
        "bonded_pairs": len(a),
        "coordination": 2.0 * len(a) / n,
    }


def write_packing(path, pos, radius, header):
    """Write an ``x y z r`` text file atomically (``#`` header lines)."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.column_stack([pos, radius]), header=header)


def cached_packing(path=DEFAULT_PATH, seed=DEFAULT_SEED, progress=None):
    """The generated benchmark packing file: ``path`` if it exists, else made now."""
    path = Path(path)
    if not path.exists():
        pos, radius, fig = generate_packing(seed=seed, progress=progress)
        header = (f"x y z r (m); box {BOX[0]} x {BOX[1]} x {BOX[2]}; generated by "
                  f"bpmpipe.bench_packing, seed {seed}; frictionless radius expansion, "
                  f"stress {fig['contact_stress']:.4g} Pa at contact modulus "
                  f"{SOFT_MODULUS:.3g} Pa; solid fraction {fig['solid_fraction']:.4f}; "
                  f"{fig['bonded_pairs']} pairs with centre distance < R_A + R_B "
                  f"(coordination {fig['coordination']:.3f})")
        write_packing(path, pos, radius, header)
    return path


def main(argv=None):
    """``python -m bpmpipe.bench_packing [FILE]``: make the file if it is missing."""
    argv = sys.argv[1:] if argv is None else argv
    path = cached_packing(argv[0] if argv else DEFAULT_PATH,
                          progress=lambda text: print(text, file=sys.stderr, flush=True))
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
