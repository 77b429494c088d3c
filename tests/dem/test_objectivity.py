"""An objective, hyperelastic parallel bond: rigid motion, however fast it turns, does not
load it, and a free bonded body keeps its energy to the integration error.

A bonded pair driven through a rigid rotation (its centres along the chords of their
circles, both spheres spinning with it) at 2 pi / 1000 rad per step keeps its length,
and its normal and shear forces stay below the force of a 1e-9 strain over 10
revolutions, for an axis normal to the bond and one at 45 degrees to it (the PFC-style
incremental update fails both: its normal force sums |d| (1 - cos dtheta) per step).

A free bonded 3 x 3 x 3 cluster spinning as a body at 2000 rad/s (undamped) conserves
momentum and angular momentum to round-off, and its energy (kinetic, from the
synchronised velocities (v(t - dt/2) + v(t + dt/2)) / 2, plus the bonds' elastic
energy) oscillates boundedly with an amplitude that falls as dt^2: measured over half
a turn at dt = 4e-7, 2e-7, 1e-7 s (0.29, 0.15, 0.07 of the stability limit) the
largest error is 1.48e-7, 3.71e-8, 9.28e-9 (ratios 4.00, 4.00), flat over the window
and unchanged over four turns.  The cluster's bonded neighbours are 1e-3 of a diameter
apart, so their linear contacts never close: with the earlier 1e-6 the vibrating pairs
touched in 29 % of the steps and the frictional contact lost 1.5e-5 of the energy per
two turns whatever the dt (the earlier version of this test blamed that on the
incremental springs).  The earlier incremental shear and bending springs also converge
here but leave a remainder that does not shrink: at 8000 rad/s their error fell
3.4x and then 3.0x per halving of dt against 4.00x for these bonds (docs/design.md §3).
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
    m = bonded_pair(dt=DT)                      # along x, both spheres driven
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

    def on_circle(k):
        return centre + Rotation.from_rotvec(k * omega * DT * axis).apply(start)

    # the prescribed motion, as the time loop sees it: each step moves the centres to the
    # next points of their circles, and the spin an evaluation sees is the turn of the
    # step before it (none before the first move)
    for k in range(10 * STEPS_PER_TURN):
        p.pos[:] = on_circle(k)
        p.vel[:] = (on_circle(k + 1) - p.pos) / DT
        p.angvel[:] = omega * axis if k else 0.0
        m.step(1)
        worst_n = max(worst_n, abs(b.fn[0]))
        worst_s = max(worst_s, float(np.linalg.norm(b.fs[0])))
    assert np.linalg.norm(p.pos[1] - p.pos[0]) == pytest.approx(length0, rel=1e-12)
    assert worst_n < limit and worst_s < limit, (worst_n / limit, worst_s / limit)
    # both ends turned by the same rotations: their relative rotation is exactly none
    assert np.linalg.norm(b.mb[0]) == 0.0 and b.mt[0] == 0.0


#: bonded neighbours' gap in the cluster, as a fraction of the diameter: 20 times the
#: largest compression of a bond while the cluster spins, so no linear contact closes
CLUSTER_GAP = 1.0e-3
SPIN = 2000.0


def spinning_cluster(dt):
    """A 3 x 3 x 3 bonded lattice (spheres CLUSTER_GAP of a diameter apart) spinning at
    SPIN rad/s as a rigid body about a tilted axis, undamped."""
    grid = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = grid * 2.0 * R * (1.0 + CLUSTER_GAP)
    p = Particles.from_spheres(pos, np.full(len(pos), R), 2650.0)
    a, c = pairs_within_gap(p.pos, p.radius, 3.0 * CLUSTER_GAP * R)
    bonds = BondedPairs.install(a, c, p.pos, p.radius, p.gid, 1e12, 1e12)
    m = Model(p, bonds, make_laws(damping=0.0), dt=dt)
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    centre = p.pos.mean(axis=0)
    p.angvel[:] = SPIN * axis
    p.vel[:] = np.cross(SPIN * axis, p.pos - centre)
    return m


def kinetic_energy(p, vel, angvel):
    return 0.5 * (p.mass * (vel**2).sum(axis=1)).sum() \
        + 0.5 * (p.inertia * (angvel**2).sum(axis=1)).sum()


def momenta(p):
    """Momentum and angular momentum about the origin (leapfrog conserves
    sum m x(t + dt) x v(t + dt/2) exactly: x moved along v)."""
    momentum = (p.mass[:, None] * p.vel).sum(axis=0)
    angular = (p.mass[:, None] * np.cross(p.pos, p.vel)).sum(axis=0) \
        + (p.inertia[:, None] * p.angvel).sum(axis=0)
    return momentum, angular


def energy(m, vel, angvel):
    """Kinetic energy with the velocities ``vel`` and spins ``angvel`` plus the elastic
    energy of the bonds' springs at their last evaluation."""
    p, b = m.particles, m.bonds
    c = bond_constants(m.laws, R, R)
    elastic = (0.5 * b.fn**2 / (c.knb * c.area)).sum() \
        + (0.5 * (b.fs**2).sum(axis=1) / (c.ksb * c.area)).sum() \
        + (0.5 * b.mt**2 / (c.ksb * c.polar)).sum() \
        + (0.5 * (b.mb**2).sum(axis=1) / (c.knb * c.inertia)).sum()
    return kinetic_energy(p, vel, angvel) + elastic


def spin_for_half_a_turn(dt, every=10):
    """Relative energy errors sampled every ``every`` steps, and the momenta at the
    start and at the end.  The bonds carry no load at the start, so the initial
    energy is the kinetic energy exactly; each sample is the energy at the positions
    the forces of the last step saw (before its move), with the velocities
    synchronised there."""
    m = spinning_cluster(dt)
    p = m.particles
    momentum0, angular0 = momenta(p)
    energy0 = kinetic_energy(p, p.vel, p.angvel)
    errors = []
    for _ in range(int(round(math.pi / (SPIN * dt))) // every):
        m.step(every - 1)
        before, spin_before = p.vel.copy(), p.angvel.copy()
        m.step(1)
        now = energy(m, 0.5 * (before + p.vel), 0.5 * (spin_before + p.angvel))
        errors.append(now / energy0 - 1.0)
        assert not m.bonds.contact_fs.any()     # no bonded pair's contact closed
    momentum, angular = momenta(p)
    return np.abs(errors), momentum0, angular0, momentum, angular


def test_a_spinning_free_cluster_conserves_momenta_and_its_energy_error_falls_as_dt2():
    worst = []
    for dt in (4.0 * DT, 2.0 * DT, DT):
        errors, momentum0, angular0, momentum, angular = spin_for_half_a_turn(dt)
        scale = float(np.linalg.norm(angular0)) / (4 * R)      # a momentum of the cluster
        np.testing.assert_allclose(momentum, momentum0, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(angular, angular0, rtol=1e-12, atol=0)
        # bounded: the last quarter of the window swings no wider than the first
        quarters = np.array_split(errors, 4)
        assert quarters[-1].max() < 1.1 * quarters[0].max()
        worst.append(errors.max())
    ratios = [worst[0] / worst[1], worst[1] / worst[2]]
    assert all(3.8 < r < 4.2 for r in ratios), (worst, ratios)
    assert worst[-1] < 1e-8
