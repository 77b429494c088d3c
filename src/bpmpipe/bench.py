"""The shared DEM benchmark (docs/design.md §13; ../shared/bench/README.md).

10,000 spheres from a packing file, every pair with centre distance < R_A + R_B bonded,
two layers of balls at the ends driven towards each other, a fixed time step, and the
throughput of the bonded steady state.  Without a packing file the seeded packing of
:mod:`bpmpipe.bench_packing` is used (made once and kept under ``results/bench/``), so
the benchmark runs from the repository alone.
"""

import math
import resource
import time

import numpy as np

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.neighbour import pairs_within_gap, spatial_order
from bpmpipe.dem.state import Particles
from bpmpipe.errors import FileInputError

BENCH = {
    "modulus": 10e9,
    "stiffness_ratio": 2.5,
    "strength": 100e6,
    "friction_angle_deg": 30.0,
    "density": 2650.0,
    "damping": 0.7,
    "dt": 5e-8,
    "platen_speed": 0.25,
    "warmup_steps": 10,
}


def read_packing(path):
    """Centres and radii from an ``x y z r`` text file (``#`` comments).  Errors name
    the parameter ``packing`` and the file."""
    try:
        data = np.loadtxt(path, comments="#", ndmin=2)
    except OSError as exc:
        raise FileInputError("packing", path, exc.strerror or str(exc)) from None
    except ValueError as exc:
        raise FileInputError("packing", path, f"not 'x y z r' columns ({exc})") from None
    if data.shape[1] != 4 or len(data) < 2:
        raise FileInputError("packing", path, "need at least two rows of 'x y z r'")
    return data[:, :3], data[:, 3]


def bench_model(pos, radius, domain=None):
    """The benchmark model: bonded overlapping pairs, driven platen layers.  With an MPI
    ``domain``, rank 0 builds it and the first rebuild distributes it."""
    if domain is not None and domain.rank != 0:
        pos, radius = pos[:0], radius[:0]
    order = spatial_order(pos, 2.0 * radius.max()) if len(radius) else np.zeros(0, np.int64)
    pos, radius = pos[order], radius[order]
    b = BENCH
    particles = Particles.from_spheres(pos, radius, b["density"])
    a, c = pairs_within_gap(pos, radius, 0.0)
    bonds = BondedPairs.install(a, c, particles.pos, particles.radius, particles.gid,
                                b["strength"], b["strength"])
    low = pos[:, 2] - radius
    high = pos[:, 2] + radius
    if len(radius):
        r_max = float(radius.max())
        bottom = low - low.min() < r_max
        top = high.max() - high < r_max
    else:
        bottom = top = np.zeros(0, bool)
    particles.driven[bottom | top] = 1
    particles.vel[bottom, 2] = b["platen_speed"]
    particles.vel[top, 2] = -b["platen_speed"]
    laws = Laws(bond_modulus=b["modulus"], bond_ratio=b["stiffness_ratio"],
                radius_multiplier=1.0, moment_factor=1.0,
                tan_friction=math.tan(math.radians(b["friction_angle_deg"])),
                contact_modulus=b["modulus"], contact_ratio=b["stiffness_ratio"],
                friction=math.tan(math.radians(b["friction_angle_deg"])),
                damping=b["damping"])
    return Model(particles, bonds, laws, dt=b["dt"], domain=domain)


def model_bytes(model):
    """Bytes held in the model's arrays (particles, bonded pairs, contacts, walls)."""
    total = 0
    for part in (model.particles, model.bonds, model.contacts, model.walls):
        total += sum(v.nbytes for v in vars(part).values() if isinstance(v, np.ndarray))
    return total + model.partner_start.nbytes + model.partners.nbytes


def tile(pos, radius, counts):
    """Copies of a packing side by side (counts along x, y, z), for larger benchmarks:
    each copy is shifted by the packing's bounding box."""
    span = (pos + radius[:, None]).max(axis=0) - (pos - radius[:, None]).min(axis=0)
    shifts = np.array([(i, j, k) for i in range(counts[0]) for j in range(counts[1])
                       for k in range(counts[2])]) * span
    return (np.concatenate([pos + shift for shift in shifts]),
            np.tile(radius, len(shifts)))


def _generated_packing(cached_packing, domain):
    """The cached generated packing; under MPI rank 0 makes it, the others wait."""
    if domain is None:
        return cached_packing()
    if domain.rank == 0:
        path = cached_packing()
    domain.max(0)  # a collective: every rank passes once the file exists
    return cached_packing() if domain.rank else path


def run_bench(path, steps, domain=None, tiles=(1, 1, 1)):
    """Time ``steps`` steps after the warm-up; returns the figures as a dict (the same on
    every rank; times are the slowest rank's).  ``path`` None: the generated packing
    (:func:`bpmpipe.bench_packing.cached_packing`, made on first use)."""
    if path is None:
        from bpmpipe.bench_packing import cached_packing

        path = _generated_packing(cached_packing, domain)
    pos, radius = tile(*read_packing(path), tiles)
    n = len(radius)
    model = bench_model(pos, radius, domain)
    model.step(BENCH["warmup_steps"])
    if domain is not None:
        domain.halo_seconds = 0.0
    start = time.perf_counter()
    model.step(steps)
    wall = time.perf_counter() - start
    sync = domain.max if domain is not None else (lambda v: v)
    total = domain.sum if domain is not None else (lambda v: v)
    wall = sync(wall)
    nb = total(int(np.count_nonzero(model.bonds.i < model.n_owned)))
    figures = {
        "packing": str(path),
        "particles": n,
        "bonds": nb,
        "ranks": domain.size if domain is not None else 1,
        "decomposition": "x".join(map(str, domain.dims)) if domain is not None else "1x1x1",
        "steps": steps,
        "wall_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "ns_per_bond_step": wall / (nb * steps) * 1e9,
        "bonds_broken": total(int(np.count_nonzero(
            (model.bonds.state == 0) & (model.bonds.i < model.n_owned)))),
        "rebuilds": model.rebuilds,
        "model_bytes_per_particle": total(model_bytes(model)) / n,
        "peak_rss_mb": sync(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0),
    }
    if domain is not None:
        halo = total(domain.halo_doubles_per_step) * 8
        figures["halo_bytes_per_step"] = halo
        figures["halo_share_of_step"] = sync(domain.halo_seconds) / wall
    return figures
