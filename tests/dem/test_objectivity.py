"""An objective parallel bond: rigid motion, however fast it turns, does not load it.

A bonded pair driven through a rigid rotation (its centres along the chords of their
circles, both spheres spinning with it) at 2 pi / 1000 rad per step keeps its length,
and its normal and shear forces stay below the force of a 1e-9 strain over 10
revolutions, for an axis normal to the bond and one at 45 degrees to it (the PFC-style
incremental update fails both: its normal force sums |d| (1 - cos dtheta) per step).
A free bonded cluster spinning as a body at 2000 rad/s conserves momentum and angular
momentum to round-off and its energy (kinetic plus the bonds' elastic energy) to
2e-5 over two turns at dt = 1e-7 and 2e-7 s; the incremental update gained 1.2 % and
4.4 % (measured on the earlier kernel).  What remains does not shrink with dt: it is
the path dependence of the incremental (hypoelastic) shear and bending springs, not
the integration.
"""

import math

import numpy as np
import pytest
from dem_setup import R, bond_constants, bonded_pair, make_laws
from scipy.spatial.transform import Rotation

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Model
from bpmpipe.dem.neighbour import pairs_within_gap
from bpmpipe.dem.state import Particles

DT = 1.0e-7
STEPS_PER_TURN = 1000


@pytest.mark.parametrize("tilt_deg", [0.0, 45.0])
def test_a_rigidly_spinning_bonded_pair_carries_no_force(tilt_deg):
    m = bonded_pair(dt=DT)                      # along x
    p, b = m.particles, m.bonds
    tilt = math.radians(tilt_deg)
    axis = np.array([math.sin(tilt), 0.0, math.cos(tilt)])  # 90 or 45 degrees to the bond
    omega = 2.0 * math.pi / (STEPS_PER_TURN * DT)
    centre = p.pos.mean(axis=0)
    start = p.pos - centre
    length0 = np.linalg.norm(p.pos[1] - p.pos[0])
    c = bond_constants(m.laws, R, R)
    limit = c.knb * c.area * 1e-9 * 2 * R       # the force of a 1e-9 strain
    worst_n = worst_s = 0.0
    # the prescribed motion, evaluated as the time loop does: at each evaluation the
    # velocity is the one that brought the centres to where they are
    previous = p.pos.copy()
    for k in range(1, 10 * STEPS_PER_TURN + 1):
        p.pos[:] = centre + Rotation.from_rotvec(k * omega * DT * axis).apply(start)
        p.vel[:] = (p.pos - previous) / DT
        p.angvel[:] = omega * axis
        previous = p.pos.copy()
        m.compute_forces()
        worst_n = max(worst_n, abs(b.fn[0]))
        worst_s = max(worst_s, float(np.linalg.norm(b.fs[0])))
    assert np.linalg.norm(p.pos[1] - p.pos[0]) == pytest.approx(length0, rel=1e-12)
    assert worst_n < limit and worst_s < limit, (worst_n / limit, worst_s / limit)
    assert np.linalg.norm(b.mb[0]) == 0.0 and b.mt[0] == 0.0


def spinning_cluster(dt, spin=2000.0):
    """A 3 x 3 x 3 bonded lattice (touching spheres, slightly stretched so no contact
    closes) spinning as a rigid body about a tilted axis, undamped."""
    r = R
    grid = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = grid * 2.0 * r * (1.0 + 1e-6)
    p = Particles.from_spheres(pos, np.full(len(pos), r), 2650.0)
    a, c = pairs_within_gap(p.pos, p.radius, 1e-5 * r)
    bonds = BondedPairs.install(a, c, p.pos, p.radius, p.gid, 1e12, 1e12)
    m = Model(p, bonds, make_laws(damping=0.0), dt=dt)
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    centre = p.pos.mean(axis=0)
    p.angvel[:] = spin * axis
    p.vel[:] = np.cross(spin * axis, p.pos - centre)
    return m


def invariants(m):
    """Momentum, angular momentum about the origin and total energy (kinetic and the
    elastic energy of the bonds' springs)."""
    p, b = m.particles, m.bonds
    c = bond_constants(m.laws, R, R)
    momentum = (p.mass[:, None] * p.vel).sum(axis=0)
    angular = (p.mass[:, None] * np.cross(p.pos, p.vel)).sum(axis=0) \
        + (p.inertia[:, None] * p.angvel).sum(axis=0)
    kinetic = 0.5 * (p.mass * (p.vel**2).sum(axis=1)).sum() \
        + 0.5 * (p.inertia * (p.angvel**2).sum(axis=1)).sum()
    elastic = (0.5 * b.fn**2 / (c.knb * c.area)).sum() \
        + (0.5 * (b.fs**2).sum(axis=1) / (c.ksb * c.area)).sum() \
        + (0.5 * b.mt**2 / (c.ksb * c.polar)).sum() \
        + (0.5 * (b.mb**2).sum(axis=1) / (c.knb * c.inertia)).sum()
    return momentum, angular, kinetic + elastic


def spin_for_two_turns(dt):
    m = spinning_cluster(dt)
    m.step(1)
    momentum0, angular0, energy0 = invariants(m)
    worst = 0.0
    for _ in range(int(round(2 * 2.0 * math.pi / (2000.0 * dt))) // 10):
        m.step(10)
        momentum, angular, energy = invariants(m)
        worst = max(worst, abs(energy / energy0 - 1.0))
    return momentum0, angular0, momentum, angular, worst


@pytest.mark.parametrize("dt", [DT, 2 * DT])
def test_a_spinning_free_cluster_conserves_momentum_angular_momentum_and_energy(dt):
    momentum0, angular0, momentum, angular, energy_error = spin_for_two_turns(dt)
    scale = float(np.linalg.norm(angular0)) / (4 * R)      # a momentum of the cluster
    np.testing.assert_allclose(momentum, momentum0, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(angular, angular0, rtol=1e-12, atol=0)
    assert energy_error < 2e-5
