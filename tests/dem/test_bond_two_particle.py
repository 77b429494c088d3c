"""Two-particle verification of the linear parallel bond (docs/design.md §3; Potyondy & Cundall
2004, eqs. 2-6) against closed forms.

Every particle is driven (prescribed velocity and spin), so the relative motion is
known exactly.  The bond is total (hyperelastic, docs/design.md §3): step ``n`` evaluates
it at the positions and orientations of ``n - 1`` moves (the centres move, and the
spheres turn, after the evaluation), so the closed forms are evaluated there.
Damping is zero throughout.

What is checked, and the tolerances
-----------------------------------
* pull apart: ``F_n = k_n A delta`` (rel 1e-9: the increments add exactly, only
  round-off remains); tensile break when ``F_n / A`` reaches ``sigma_c``, at the first
  step where it does, and the break displacement within 1e-3 of ``sigma_c L / E`` (the
  step resolution is 5e-4 of it); no force once broken and open.
* shear under a held normal stress (compressive and tensile): ``|F_s| = k_s A |delta_s|``
  (rel 1e-9) with the total shear displacement of the material points,
  ``|delta_s| = s L0 / hypot(d, s)`` (the normal preload d - L0 turns partly into the
  shear plane as the line of centres tilts); shear break at
  ``tau = c - sigma_n tan(phi)`` for phi = 0 and 40 degrees, break displacement within
  1e-3 of the root of that condition (step resolution 2e-4; the root accounts for the
  ``sqrt(L^2 + s^2) - L`` separation that the tangential translation adds, a 1e-3
  effect on ``sigma_n``).  The pair is installed with a gap larger than the push, so
  the linear contact never acts.
* bending by equal and opposite spins about an axis normal to n (no contact-point
  slip): ``M_b = k_n I theta`` (rel 1e-9), zero shear force, tensile break where
  ``beta M_b R / I = sigma_c`` (within 1e-3, step resolution 2.5e-4), for beta 1 and
  0.5 and radius multiplier 1 and 0.6.
* twisting by equal and opposite spins about n: ``M_t = k_s J theta`` (rel 1e-9), shear
  break where ``beta M_t R / J = c`` (within 1e-3), beta 1 and 0.5.
* shear/normal stiffness ratio ``(F_s / delta_s) / (F_n / delta_n) = 1 / kappa`` (rel 1e-6).
* objectivity: a rigid rotation of the pair about n and about an axis normal to n turns
  the shear force and bending moment with the pair and keeps their magnitudes (rel
  1e-9, direction within 1e-7 rad).
"""

import math

import numpy as np
import pytest
from dem_setup import (
    STRONG,
    R,
    bond_constants,
    bonded_pair,
    first_step_at_or_above,
    gap_of,
    make_laws,
)
from scipy.spatial.transform import Rotation

from bpmpipe.dem.constants import BOND_BROKEN, BOND_INTACT, BREAK_SHEAR, BREAK_TENSION

DT = 1.0e-7


def test_pull_apart_normal_force_and_tensile_break():
    laws = make_laws()
    c = bond_constants(laws, R, R)
    sigma_c = 1.0e6
    speed = 0.0099                      # 9.9e-10 m per step
    m = bonded_pair(tensile=sigma_c, cohesion=STRONG, laws=laws, dt=DT)
    p, b = m.particles, m.bonds
    p.vel[1, 0] = speed
    delta_break = sigma_c * (2 * R) / laws.bond_modulus        # sigma_c L / E
    # step n evaluates the bond at the gap of n - 1 moves (its force is total,
    # F_n = k_n A (gap - rest gap); the centres move after the evaluation)
    n_break = 1 + first_step_at_or_above(delta_break / (speed * DT))

    done = 0
    for n in (1, 7, 100, 1000, n_break - 1):
        m.step(n - done)
        done = n
        delta = gap_of(m)
        assert delta == pytest.approx(n * speed * DT, rel=1e-9)
        evaluated = delta - speed * DT
        assert b.fn[0] == pytest.approx(c.knb * c.area * evaluated, rel=1e-9,
                                        abs=1e-9 * c.knb * c.area * speed * DT)
        assert b.state[0] == BOND_INTACT
        # tension pulls j back towards i and i towards j
        np.testing.assert_allclose(p.force[1], [-b.fn[0], 0.0, 0.0], rtol=1e-12, atol=0)
        np.testing.assert_allclose(p.force[0], [b.fn[0], 0.0, 0.0], rtol=1e-12, atol=0)
        assert len(m.breaks) == 0

    m.step(1)
    b = m.bonds
    assert b.state[0] == BOND_BROKEN
    assert len(m.breaks) == 1
    assert m.breaks.step[0] == n_break
    assert m.breaks.mode[0] == BREAK_TENSION
    assert (n_break - 1) * speed * DT == pytest.approx(delta_break, rel=1e-3)
    # recorded on the line of centres, in the middle of the gap, at the positions the
    # breaking step's forces were computed from (before that step's move)
    gap = gap_of(m) - speed * DT
    np.testing.assert_allclose(m.breaks.position[0], [R + 0.5 * gap, 0.0, 0.0],
                               rtol=0, atol=1e-12)

    m.step(5)
    assert gap_of(m) > 0.0
    b = m.bonds
    assert b.state[0] == BOND_BROKEN
    assert b.fn[0] == 0.0 and not b.fs.any() and b.mt[0] == 0.0 and not b.mb.any()
    assert not p.force.any() and not p.torque.any()
    assert len(m.breaks) == 1


def _shear_displacement(s, d0, rest):
    """|delta_s| of a bond (no rotation) whose centres were ``rest`` apart at bonding and
    are now ``d0`` apart along x and ``s`` along y: the material points are ``rest``
    apart along x, so delta = (d0 - rest, s, 0) and its part normal to the line of
    centres is |delta x n| = s rest / hypot(d0, s)."""
    return s * rest / math.hypot(d0, s)


def _shear_break_displacement(c, cohesion, tan_phi, sigma_n0, d0, rest):
    """Root s of k_s |delta_s|(s) = c - sigma_n(s) tan(phi), sigma_n(s) = sigma_n0
    + k_n (sqrt(d0^2 + s^2) - d0): the tangential translation also separates the centres
    slightly, and the normal preload d0 - rest turns partly into the shear plane."""
    s = cohesion / c.ksb
    for _ in range(50):
        sigma_n = sigma_n0 + c.knb * (math.hypot(d0, s) - d0)
        s *= (cohesion - sigma_n * tan_phi) / (c.ksb * _shear_displacement(s, d0, rest))
    return s


@pytest.mark.parametrize("sigma_n", [-5.0e5, 2.0e5], ids=["compression", "tension"])
@pytest.mark.parametrize("phi_deg", [0.0, 40.0])
def test_shear_force_and_shear_break_under_normal_stress(phi_deg, sigma_n):
    tan_phi = math.tan(math.radians(phi_deg))
    laws = make_laws(tan_friction=tan_phi)
    c = bond_constants(laws, R, R)
    cohesion = 1.0e6
    g0 = 2.0e-6                              # larger than any push: no contact overlap
    m = bonded_pair(gap=g0, tensile=STRONG, cohesion=cohesion, laws=laws, dt=DT)
    p, b = m.particles, m.bonds

    # 1) load normally to sigma_n (1e-9 m per step), then hold
    dn = sigma_n / c.knb
    speed = 0.01
    n_push = round(abs(dn) / (speed * DT))
    assert n_push * speed * DT == pytest.approx(abs(dn), rel=1e-12)
    p.vel[1] = [math.copysign(speed, dn), 0.0, 0.0]
    m.step(n_push)
    p.vel[1] = 0.0
    m.step(10)
    assert b.fn[0] == pytest.approx(sigma_n * c.area, rel=1e-9)
    assert gap_of(m) > 0.0

    # 2) translate j tangentially at constant speed, no rotation
    d0 = 2 * R + g0 + dn
    rest = 2 * R + g0
    s_break = _shear_break_displacement(c, cohesion, tan_phi, sigma_n, d0, rest)
    vs = 0.01
    start = m.step_count
    p.vel[1] = [0.0, vs, 0.0]
    n_check = 1000
    m.step(n_check)
    # evaluated at the positions of n_check - 1 tangential moves (shear is total, as F_n)
    s_check = p.pos[1, 1] - vs * DT
    assert s_check == pytest.approx((n_check - 1) * vs * DT, rel=1e-9)
    assert np.linalg.norm(b.fs[0]) == pytest.approx(
        c.ksb * c.area * _shear_displacement(s_check, d0, rest), rel=1e-9)
    assert b.fs[0, 1] < 0.0                  # opposes the motion of j
    assert len(m.breaks) == 0
    m.step(round(1.5 * s_break / (vs * DT)))

    assert len(m.breaks) == 1
    assert m.breaks.mode[0] == BREAK_SHEAR
    s_at_break = (m.breaks.step[0] - start - 1) * vs * DT    # the moves its step saw
    assert s_at_break == pytest.approx(s_break, rel=1e-3)
    # the strength really depends on sigma_n: compression raises it, tension lowers it
    if phi_deg > 0.0:
        plain = cohesion / c.ksb
        assert (s_at_break - plain) * -sigma_n > 0.0
    assert not b.contact_fs.any()            # the linear contact never acted


@pytest.mark.parametrize(("beta", "lam"), [(1.0, 1.0), (0.5, 1.0), (1.0, 0.6)])
def test_bending_moment_and_tensile_break(beta, lam):
    laws = make_laws(moment_factor=beta, radius_multiplier=lam)
    c = bond_constants(laws, R, R)
    sigma_c = 1.0e6
    m = bonded_pair(gap=1.0e-6, tensile=sigma_c, cohesion=STRONG, laws=laws, dt=DT)
    p, b = m.particles, m.bonds
    w = 2.47
    # equal radii: (c_a w_a + c_b w_b) = 0, the contact point does not slip
    p.angvel[0] = [0.0, 0.0, -w]
    p.angvel[1] = [0.0, 0.0, w]
    theta_step = 2 * w * DT
    theta_break = sigma_c / (beta * c.knb * c.rbar)       # beta k_n I theta R / I = sigma_c
    # step n evaluates the rotation of n - 1 turns (the bond is total in the spheres'
    # orientations; they turn after the evaluation)
    n_break = 1 + first_step_at_or_above(theta_break / theta_step)

    m.step(1000)
    theta = 999 * theta_step
    np.testing.assert_allclose(b.mb[0], [0.0, 0.0, -c.knb * c.inertia * theta],
                               rtol=1e-9, atol=0)
    # no normal or shear load and no twist: zero up to the round-off of c_a w_a + c_b w_b
    f_scale = c.knb * c.area * R * theta
    assert abs(b.fn[0]) < 1e-12 * f_scale and np.linalg.norm(b.fs[0]) < 1e-12 * f_scale
    assert abs(b.mt[0]) < 1e-12 * abs(b.mb[0, 2])
    assert np.abs(p.force).max() < 1e-12 * f_scale
    mb = abs(b.mb[0, 2])
    np.testing.assert_allclose(p.torque[1], b.mb[0], rtol=1e-12, atol=1e-12 * mb)
    np.testing.assert_allclose(p.torque[0], -b.mb[0], rtol=1e-12, atol=1e-12 * mb)

    m.step(n_break - 1000 - 1)
    assert len(m.breaks) == 0
    m.step(10)
    assert len(m.breaks) == 1
    assert m.breaks.mode[0] == BREAK_TENSION
    assert m.breaks.step[0] == n_break
    assert (n_break - 1) * theta_step == pytest.approx(theta_break, rel=1e-3)


@pytest.mark.parametrize("beta", [1.0, 0.5])
def test_twisting_moment_and_shear_break(beta):
    laws = make_laws(moment_factor=beta)
    c = bond_constants(laws, R, R)
    cohesion = 1.0e6
    m = bonded_pair(gap=1.0e-6, tensile=STRONG, cohesion=cohesion, laws=laws, dt=DT)
    p, b = m.particles, m.bonds
    w = 2.47
    p.angvel[0] = [-w, 0.0, 0.0]
    p.angvel[1] = [w, 0.0, 0.0]
    theta_step = 2 * w * DT
    theta_break = cohesion / (beta * c.rbar * c.ksb)      # beta M_t R / J = c
    n_break = 1 + first_step_at_or_above(theta_break / theta_step)   # as for bending

    m.step(1000)
    theta = 999 * theta_step
    assert b.mt[0] == pytest.approx(-c.ksb * c.polar * theta, rel=1e-9)
    f_scale = c.knb * c.area * R * theta
    assert abs(b.fn[0]) < 1e-12 * f_scale and np.linalg.norm(b.fs[0]) < 1e-12 * f_scale
    assert np.linalg.norm(b.mb[0]) < 1e-12 * abs(b.mt[0])
    np.testing.assert_allclose(p.torque[1], [b.mt[0], 0.0, 0.0], rtol=1e-12,
                               atol=1e-12 * abs(b.mt[0]))

    m.step(n_break - 1000 - 1)
    assert len(m.breaks) == 0
    m.step(10)
    assert len(m.breaks) == 1
    assert m.breaks.mode[0] == BREAK_SHEAR
    assert m.breaks.step[0] == n_break
    assert (n_break - 1) * theta_step == pytest.approx(theta_break, rel=1e-3)


@pytest.mark.parametrize("kappa", [1.0, 2.5, 4.0])
def test_shear_to_normal_stiffness_ratio(kappa):
    laws = make_laws(bond_ratio=kappa)
    speed, n = 0.01, 1000
    normal = bonded_pair(laws=laws, dt=DT)
    normal.particles.vel[1] = [speed, 0.0, 0.0]
    normal.step(n)
    shear = bonded_pair(laws=laws, dt=DT)
    shear.particles.vel[1] = [0.0, 0.0, speed]
    shear.step(n)
    # both are total, from the positions the last evaluation saw (n - 1 moves)
    k_normal = normal.bonds.fn[0] / ((n - 1) * speed * DT)
    k_shear = np.linalg.norm(shear.bonds.fs[0]) / ((n - 1) * speed * DT)
    assert k_shear / k_normal == pytest.approx(1.0 / kappa, rel=1e-6)


def _preload(m, shear_axis, bend_axis, w=2.0, n=2000):
    """Shear the bond without moving the centres (both spin the same way about
    ``shear_axis``: the contact point slips by d w dt a step) and then bend it (opposite
    spins about ``bend_axis``: no slip)."""
    p = m.particles
    p.angvel[:] = shear_axis * w
    m.step(n)
    p.angvel[0] = -bend_axis * w
    p.angvel[1] = bend_axis * w
    m.step(n)
    p.angvel[:] = 0.0


def test_history_turns_with_a_rigid_spin_about_the_normal():
    m = bonded_pair(gap=1.0e-6, dt=DT)
    p, b = m.particles, m.bonds
    ex, ey, ez = np.eye(3)
    _preload(m, ez, ez)
    fs0, mb0 = np.linalg.norm(b.fs[0]), np.linalg.norm(b.mb[0])
    np.testing.assert_allclose(b.fs[0] / fs0, ey, atol=1e-12)
    np.testing.assert_allclose(b.mb[0] / mb0, -ez, atol=1e-12)

    omega = 1.0e3                                   # 1e-4 rad per step
    theta = 0.5
    p.angvel[:] = omega * ex
    m.step(round(theta / (omega * DT)))
    c, s = math.cos(theta), math.sin(theta)
    assert np.linalg.norm(b.fs[0]) == pytest.approx(fs0, rel=1e-9)
    assert np.linalg.norm(b.mb[0]) == pytest.approx(mb0, rel=1e-9)
    np.testing.assert_allclose(b.fs[0] / fs0, [0.0, c, s], atol=1e-7)
    np.testing.assert_allclose(b.mb[0] / mb0, [0.0, s, -c], atol=1e-7)
    assert abs(b.mt[0]) < 1e-12 * mb0


def test_history_turns_with_a_rigid_rotation_normal_to_the_bond():
    m = bonded_pair(gap=1.0e-6, dt=DT)
    p, b = m.particles, m.bonds
    ex, ey, ez = np.eye(3)
    _preload(m, ey, ey)
    fs0, mb0 = np.linalg.norm(b.fs[0]), np.linalg.norm(b.mb[0])
    np.testing.assert_allclose(b.fs[0] / fs0, -ez, atol=1e-12)
    np.testing.assert_allclose(b.mb[0] / mb0, -ey, atol=1e-12)

    omega = 100.0                                   # 1e-5 rad per step
    theta = 0.05
    centre = p.pos.mean(axis=0)
    turn = Rotation.from_rotvec(omega * DT * ez)
    for k in range(round(theta / (omega * DT))):
        # a rigid rotation: each centre moves along the chord of its circle; the spin an
        # evaluation sees is the turn of the step before it (none before the first move)
        p.vel[:] = (turn.apply(p.pos - centre) - (p.pos - centre)) / DT
        p.angvel[:] = omega * ez if k else 0.0
        m.step(1)
    # the history lies in the contact plane of its last evaluation, i.e. of the
    # positions before the last step's move
    d = (p.pos[1] - p.vel[1] * DT) - (p.pos[0] - p.vel[0] * DT)
    turned = math.atan2(d[1], d[0])
    assert turned == pytest.approx(theta - omega * DT, rel=1e-6)
    c, s = math.cos(turned), math.sin(turned)
    assert np.linalg.norm(b.fs[0]) == pytest.approx(fs0, rel=1e-9)
    assert np.linalg.norm(b.mb[0]) == pytest.approx(mb0, rel=1e-9)
    np.testing.assert_allclose(b.fs[0] / fs0, -ez, atol=1e-7)
    np.testing.assert_allclose(b.mb[0] / mb0, [s, -c, 0.0], atol=1e-7)
    # a rigid motion does not stretch the bond: its normal force stays below that of a
    # 1e-13 strain (the round-off of 5,000 position updates)
    c0 = bond_constants(m.laws, R, R)
    assert abs(b.fn[0]) < c0.knb * c0.area * 1e-13 * 2 * R
