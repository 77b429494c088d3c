"""Compile every numba kernel once, into the on-disk cache.

numba compiles a kernel on first call and caches it (``cache=True``) under
``NUMBA_CACHE_DIR``.  Many processes compiling into one cache at the same moment (MPI
ranks, parallel Snakemake jobs) race on the cache files, so the workflow and the MPI
start-up warm the cache in one process first (docs/design.md §6): this module runs a tiny bonded
model with platens and a tiny genesis cloud, which calls every kernel with the argument
types the real runs use.
"""

import time

import numpy as np

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.neighbour import pairs_within_gap
from bpmpipe.dem.servo_wall import PlatenServo, ServoCylinder
from bpmpipe.dem.state import Particles
from bpmpipe.dem.walls import PlanarWalls, cylinder_wall_contacts


def warm_kernels():
    """Call every kernel once; returns the seconds it took (compile or cache load)."""
    from bpmpipe.specimen.genesis import _cloud

    start = time.perf_counter()
    r = 1e-3
    pos = np.array([[0, 0, 0], [2 * r, 0, 0], [0, 2 * r, 0], [2 * r, 2 * r, 0],
                    [r, r, 1.9 * r]], dtype=float)
    radius = np.full(len(pos), r)
    p = Particles.from_spheres(pos, radius, 2650.0)
    a, b = pairs_within_gap(pos, radius, 0.01 * r)
    bonds = BondedPairs.install(a[:-1], b[:-1], p.pos, p.radius, p.gid, 1e6, 1e6)
    walls = PlanarWalls.create([[0, 0, -r], [0, 0, 3 * r]], [[0, 0, 1], [0, 0, -1]],
                               [[0, 0, 0.01], [0, 0, -0.01]], 0.1, p.count)
    laws = Laws(1e9, 2.5, 1.0, 1.0, 0.5, 1e9, 2.5, 0.5, 0.7)
    model = Model(p, bonds, laws, walls=walls)
    model.step(3)
    model.rebuild()  # carries contact history from the previous list
    # the triaxial test's servo walls, with their exact sums
    cylinder = ServoCylinder(centre=np.array([r, r]), radius=4 * r, target=1e5, gain=0.5,
                             max_speed=1e-3)
    model.add_boundary(cylinder)
    model.add_boundary(PlatenServo(cylinder, 1e5, 0.5, 1e-3))
    model.step(2)
    model.stability_limit()
    cylinder_wall_contacts(0.0, 0.0, 3 * r, p.pos, p.radius, p.force, 1e9)
    _cloud(np.random.default_rng(0), np.full(4, r), 5 * r, 5 * r)
    return time.perf_counter() - start
