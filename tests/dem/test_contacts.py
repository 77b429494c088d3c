"""Unbonded linear contacts (docs/design.md §3, Cundall & Strack 1979) against conservation
laws and closed forms.  Damping is zero throughout.

What is checked, and the tolerances
-----------------------------------
* head-on collision of two equal free spheres: total energy ``KE + k_n overlap^2 / 2``
  with synchronised velocities ``v(t) = (v(t - dt/2) + v(t + dt/2)) / 2`` stays within
  1e-6 of the initial energy over the whole collision, the final kinetic energy equals
  the initial one to 1e-6 and the velocities exchange (to 1e-6 of the speed).  The
  time step is ``dt = 1e-3 / omega`` with ``omega = sqrt(k_n / m_red)``: the leapfrog's
  energy error is of order ``(omega dt)^2 / 4`` = 2.5e-7.
* Coulomb limit, ball pressed on a planar wall at a held overlap and slid
  tangentially: ``|F_s| = min(k_s s, mu_wall F_n)`` at every step (rel 1e-9: the wall
  does not turn, the shear increments add exactly), with the wall's own friction, and
  ``F_n = k_n overlap`` with the wall stiffness ``E* pi R``.
* ball-wall contact-point kinematics include the spin: rolling does not load the
  shear spring, counter-spinning doubles the slip (1e-9 of the sliding shear force);
* the same Coulomb check for a driven ball pair, decomposed along the line of centres of the
  evaluation geometry; ``F_n`` from the actual overlap (rel 1e-9), ``|F_s| = k_s s``
  before slip (rel 1e-6: the plane turns by s / L ~ 1e-4) and ``= mu F_n`` in slip
  (rel 1e-9).
* off-centre 3D collision with friction of two unequal free spheres: total linear
  momentum conserved to rel 1e-12 (forces are equal and opposite, only round-off
  accumulates), angular momentum about the origin ``sum m x × v + I omega``
  conserved to rel 1e-9 (the leapfrog conserves it exactly with ``x(t+dt)`` and
  ``v(t+dt/2)`` because the contact force acts at one point on the line of centres),
  kinetic energy does not increase, and the spins change; without friction they do not.
"""

import math

import numpy as np
import pytest
from dem_setup import R, contact_stiffness, make_laws, sphere_mass, unbonded

from bpmpipe.dem.walls import PlanarWalls


def _energy(p, kn, pos_t, v_sync):
    d = np.linalg.norm(pos_t[1] - pos_t[0])
    overlap = max(0.0, p.radius[0] + p.radius[1] - d)
    ke = 0.5 * float((p.mass * (v_sync**2).sum(axis=1)).sum()
                     + (p.inertia * (p.angvel**2).sum(axis=1)).sum())
    return ke + 0.5 * kn * overlap**2, overlap


def test_head_on_collision_conserves_energy_and_exchanges_velocities():
    laws = make_laws()
    kn, _ = contact_stiffness(laws, R, R)
    m_red = sphere_mass(R) / 2.0
    omega = math.sqrt(kn / m_red)
    dt = 1.0e-3 / omega
    speed = 0.1
    g0 = 2.0e-8
    model = unbonded([[0.0, 0.0, 0.0], [2 * R + g0, 0.0, 0.0]], [R, R], dt, laws=laws)
    p = model.particles
    p.vel[0] = [speed, 0.0, 0.0]
    e0 = 0.5 * p.mass[0] * speed**2

    steps = round((g0 / speed + math.pi / omega) / dt) + 400
    energies, overlaps = [], []
    for _ in range(steps):
        pos_t = p.pos.copy()
        v_before = p.vel.copy()
        model.step(1)
        e, ov = _energy(p, kn, pos_t, 0.5 * (v_before + p.vel))
        energies.append(e)
        overlaps.append(ov)
    energies = np.array(energies)
    overlaps = np.array(overlaps)
    # the collision happened, and is over
    assert overlaps.max() == pytest.approx(2 * speed / 2 / omega, rel=1e-3)
    assert overlaps[-1] == 0.0 and (overlaps > 0).sum() > 3000
    assert np.abs(energies / e0 - 1.0).max() < 1e-6
    ke_final = 0.5 * float((p.mass * (p.vel**2).sum(axis=1)).sum())
    assert ke_final == pytest.approx(e0, rel=1e-6)
    assert abs(p.vel[0, 0]) < 1e-6 * speed
    assert p.vel[1, 0] == pytest.approx(speed, rel=1e-6)
    assert not p.vel[:, 1:].any() and not p.angvel.any()


def test_ball_on_wall_shear_force_capped_at_wall_friction():
    mu_wall = 0.3
    laws = make_laws(friction=0.5, contact_ratio=2.5)        # ball-ball friction unused
    overlap = 1.0e-7
    walls = PlanarWalls.create([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]],
                               mu_wall, 1)
    dt = 1.0e-8
    model = unbonded([[0.0, 0.0, R - overlap]], [R], dt, laws=laws, walls=walls,
                     driven=True)
    p = model.particles
    vx = 0.01                                              # 1e-10 m per step
    p.vel[0] = [vx, 0.0, 0.0]
    kn = laws.contact_modulus * math.pi * R                # wall: r = L = R
    ks = kn / laws.contact_ratio
    fn = kn * overlap
    slip_steps = mu_wall * fn / (ks * vx * dt)             # 750 steps
    fs_seen = []
    for n in range(1, int(2 * slip_steps)):
        model.step(1)
        f = p.force[0]
        assert f[2] == pytest.approx(fn, rel=1e-9)
        np.testing.assert_array_equal(walls.force[0], f)
        assert f[1] == 0.0 and f[0] <= 0.0
        expected = min(ks * n * vx * dt, mu_wall * fn)
        assert -f[0] == pytest.approx(expected, rel=1e-9)
        # the shear force acts at the contact point below the centre
        np.testing.assert_allclose(p.torque[0], np.cross([0.0, 0.0, -R], f), rtol=1e-12)
        fs_seen.append(-f[0])
    assert max(fs_seen) == pytest.approx(mu_wall * fn, rel=1e-12)
    assert sum(1 for f in fs_seen if f == pytest.approx(mu_wall * fn, rel=1e-12)) > 500


@pytest.mark.parametrize(("spin_factor", "slip_factor"), [(1.0, 0.0), (-1.0, 2.0)],
                         ids=["rolling", "counter-spinning"])
def test_ball_on_wall_contact_point_slip_includes_spin(spin_factor, slip_factor):
    """Contact point x - R n moves at v - R (w x n): rolling (v = w_y R) does not load
    the shear spring, spinning backwards doubles the slip."""
    laws = make_laws(contact_ratio=2.5)
    overlap = 1.0e-7
    walls = PlanarWalls.create([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]],
                               0.5, 1)
    dt = 1.0e-8
    model = unbonded([[0.0, 0.0, R - overlap]], [R], dt, laws=laws, walls=walls,
                     driven=True)
    p = model.particles
    vx = 0.01
    p.vel[0] = [vx, 0.0, 0.0]
    p.angvel[0] = [0.0, spin_factor * vx / R, 0.0]
    ks = laws.contact_modulus * math.pi * R / laws.contact_ratio
    n = 200                                              # below the slip limit
    model.step(n)
    expected = ks * slip_factor * n * vx * dt
    assert abs(-p.force[0, 0] - expected) <= 1e-9 * ks * n * vx * dt


def test_ball_pair_shear_force_capped_at_friction():
    mu = 0.5
    laws = make_laws(friction=mu)
    kn, ks = contact_stiffness(laws, R, R)
    overlap0 = 1.0e-7
    dt = 1.0e-8
    model = unbonded([[0.0, 0.0, 0.0], [2 * R - overlap0, 0.0, 0.0]], [R, R], dt,
                     laws=laws, driven=True)
    assert model.contacts.count == 1
    p = model.particles
    vy = 0.01                                             # 1e-10 m per step
    p.vel[1] = [0.0, vy, 0.0]
    slip_s = mu * kn * overlap0 / ks                      # 1.25e-7 m
    n_slip = 0
    for n in range(1, int(2 * slip_s / (vy * dt))):
        model.step(1)
        d = (p.pos[1] - p.vel[1] * dt) - p.pos[0]         # evaluation geometry
        dist = np.linalg.norm(d)
        normal = d / dist
        f = p.force[1]
        f_n = f @ normal
        f_s = np.linalg.norm(f - f_n * normal)
        assert f_n == pytest.approx(kn * (2 * R - dist), rel=1e-9)
        np.testing.assert_array_equal(p.force[0], -f)
        s = n * vy * dt
        if ks * s < 0.999 * mu * f_n:
            assert f_s == pytest.approx(ks * s, rel=1e-6)
        elif ks * s > 1.001 * mu * f_n:
            assert f_s == pytest.approx(mu * f_n, rel=1e-9)
            n_slip += 1
        assert (f - f_n * normal)[1] <= 0.0               # opposes the slip of j
    assert n_slip > 1000


def _momenta(p):
    lin = (p.mass[:, None] * p.vel).sum(axis=0)
    ang = (p.mass[:, None] * np.cross(p.pos, p.vel) + p.inertia[:, None] * p.angvel).sum(axis=0)
    return lin, ang


@pytest.mark.parametrize("mu", [0.5, 0.0], ids=["friction", "frictionless"])
def test_off_centre_collision_conserves_momenta(mu):
    laws = make_laws(friction=mu)
    ra, rb = R, 0.8 * R
    reach = ra + rb
    b_y, b_z = 0.4 * reach, 0.2 * reach
    x_b = math.sqrt(reach**2 - b_y**2 - b_z**2) + 2.0e-8
    kn, _ = contact_stiffness(laws, ra, rb)
    m_red = sphere_mass(ra) * sphere_mass(rb) / (sphere_mass(ra) + sphere_mass(rb))
    omega = math.sqrt(kn / m_red)
    dt = 2.0e-3 / omega
    origin_shift = np.array([0.3e-3, -1.1e-3, 0.7e-3])     # origin off both centres
    model = unbonded(np.array([[0.0, 0.0, 0.0], [x_b, b_y, b_z]]) + origin_shift,
                     [ra, rb], dt, laws=laws)
    p = model.particles
    speed = 0.1
    p.vel[0] = [speed, 0.01, -0.02]
    p.vel[1] = [-0.02, 0.0, 0.01]
    p.angvel[1] = [20.0, -30.0, 50.0]
    lin0, ang0 = _momenta(p)
    ke0 = 0.5 * float((p.mass * (p.vel**2).sum(axis=1)).sum()
                      + (p.inertia * (p.angvel**2).sum(axis=1)).sum())
    touched = 0
    for _ in range(round(1.5 * math.pi / omega / dt) + 200):
        model.step(1)
        touched += bool(p.force.any())
        lin, ang = _momenta(p)
        np.testing.assert_allclose(lin, lin0, rtol=0, atol=1e-12 * np.linalg.norm(lin0))
        np.testing.assert_allclose(ang, ang0, rtol=0, atol=1e-9 * np.linalg.norm(ang0))
    assert touched > 1000 and not p.force.any()             # collided, and separated
    ke = 0.5 * float((p.mass * (p.vel**2).sum(axis=1)).sum()
                     + (p.inertia * (p.angvel**2).sum(axis=1)).sum())
    assert ke <= ke0 * (1 + 1e-6)
    if mu > 0.0:
        assert np.linalg.norm(p.angvel[0]) > 1e-2 * speed / ra
        assert ke < ke0 * (1 - 1e-4)                        # friction dissipated energy
    else:
        assert np.linalg.norm(p.angvel[0]) < 1e-9 * speed / ra
        np.testing.assert_allclose(p.angvel[1], [20.0, -30.0, 50.0], rtol=1e-12)
        assert ke == pytest.approx(ke0, rel=1e-6)
