"""Time step estimate, stability of the leapfrog, the blow-up guard and local damping.

What is checked, and the tolerances
-----------------------------------
* the critical time-step estimate of a single bonded pair equals the hand-computed
  ``min(sqrt(m / k_tran), sqrt(I / k_rot))`` of timestep.py's documented form
  (per particle: ``k_tran = max(k_n, k_s) + max(k_n_bar, k_s_bar) A``,
  ``k_rot = k_tran R^2 + max(k_n_bar I, k_s_bar J)``), rel 1e-12;
* the estimate is below the true stability limit ``2 / omega_max`` of the central
  difference scheme, with ``omega_max`` from the eigenvalues of the pair's 12-DOF
  linearised stiffness and mass matrices built from docs/design.md §3; a free pair runs stably
  at 0.97 of that limit and blows up at 1.03 of it (the sharp leapfrog bound);
* at twice the true limit (about six times the estimate, which is conservative by a
  factor ~3 for a bonded pair) the run raises :class:`SimulationError` naming the
  blow-up and the time step, before any position becomes NaN or infinite; a NaN
  velocity is reported on the first step, not propagated silently; a rotational
  instability (pure twisting vibration above its limit) is reported too;
* local damping (Cundall 1987): for a free vibrating bonded pair each out-and-back
  swing multiplies the kinetic-energy peak by ``(1 - alpha) / (1 + alpha)`` (the
  restoring force is scaled by ``1 + alpha`` going out and ``1 - alpha`` coming back),
  checked to 2e-3 with ``omega dt = 0.01`` (measured deviation ~5e-4: peaks sampled on
  the step grid and the damping sign taken from the half-step velocity); undamped, the
  peaks stay equal to 1e-4.
"""

import math

import numpy as np
import pytest
from dem_setup import R, bond_constants, bonded_pair, contact_stiffness, make_laws

from bpmpipe.errors import SimulationError


def _hand_estimate(laws, ra, rb):
    c = bond_constants(laws, ra, rb)
    kn, ks = contact_stiffness(laws, ra, rb)
    k_pair = max(kn, ks) + max(c.knb, c.ksb) * c.area
    k_bend = max(c.knb * c.inertia, c.ksb * c.polar)
    dts = []
    for r in (ra, rb):
        m = 2650.0 * 4.0 / 3.0 * math.pi * r**3
        inertia = 0.4 * m * r**2
        dts += [math.sqrt(m / k_pair), math.sqrt(inertia / (k_pair * r * r + k_bend))]
    return min(dts)


@pytest.mark.parametrize(("bond_ratio", "contact_ratio", "radii", "lam"), [
    (2.5, 2.5, (R, R), 1.0),
    (0.5, 0.8, (R, R), 1.0),
    (1.7, 3.0, (R, 0.6 * R), 0.7),
])
def test_critical_timestep_of_one_bond_by_hand(bond_ratio, contact_ratio, radii, lam):
    laws = make_laws(bond_ratio=bond_ratio, contact_ratio=contact_ratio,
                     radius_multiplier=lam, contact_modulus=3.0e9)
    m = bonded_pair(radii=radii, gap=1.0e-6, driven=False, laws=laws)
    assert m.critical_dt == pytest.approx(_hand_estimate(laws, *radii), rel=1e-12)


def _skew(n):
    return np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])


def _true_limit(model):
    """2 / omega_max of the linearised pair (docs/design.md §3 bond, contact open)."""
    p, law = model.particles, model.laws
    ra, rb = p.radius
    c = bond_constants(law, ra, rb)
    d = p.pos[1] - p.pos[0]
    dist = np.linalg.norm(d)
    n = d / dist
    gap = dist - ra - rb
    ca, cb = ra + 0.5 * gap, rb + 0.5 * gap
    eye, zero, nn = np.eye(3), np.zeros((3, 3)), np.outer(n, n)
    # relative displacement at the contact and relative rotation of b w.r.t. a
    bu = np.hstack([-eye, ca * _skew(n), eye, cb * _skew(n)])
    bt = np.hstack([zero, -eye, zero, eye])
    du = c.knb * c.area * nn + c.ksb * c.area * (eye - nn)
    dt_ = c.ksb * c.polar * nn + c.knb * c.inertia * (eye - nn)
    k = bu.T @ du @ bu + bt.T @ dt_ @ bt
    mass = np.concatenate([[p.mass[0]] * 3, [p.inertia[0]] * 3, [p.mass[1]] * 3,
                           [p.inertia[1]] * 3])
    s = 1.0 / np.sqrt(mass)
    omega_max = math.sqrt(np.linalg.eigvalsh(s[:, None] * k * s[None, :]).max())
    return 2.0 / omega_max


def _free_pair(dt, seed=0):
    laws = make_laws(bond_ratio=1.7, radius_multiplier=0.8)
    m = bonded_pair(radii=(R, 0.7 * R), gap=1.0e-6, driven=False, laws=laws, dt=dt)
    rng = np.random.default_rng(seed)
    m.particles.vel[:] = rng.normal(0.0, 1e-4, (2, 3))
    m.particles.angvel[:] = rng.normal(0.0, 0.1, (2, 3))
    return m


def test_estimate_is_below_the_leapfrog_stability_limit():
    probe = _free_pair(None)
    limit = _true_limit(probe)
    assert probe.critical_dt < limit

    stable = _free_pair(0.97 * limit)
    v0 = np.abs(stable.particles.vel).max()
    vmax = 0.0
    for _ in range(200):
        stable.step(100)
        vmax = max(vmax, np.abs(stable.particles.vel).max())
    assert vmax < 10 * v0
    assert stable.bonds.state[0] == 1

    unstable = _free_pair(1.03 * limit)
    with pytest.raises(SimulationError, match="numerical blow-up"):
        unstable.step(2000)
    assert unstable.step_count < 500


def test_twice_critical_raises_a_clear_simulation_error():
    probe = _free_pair(None)
    limit = _true_limit(probe)
    # the estimate is conservative: it counts the (open) contact's stiffness as well
    # as the bond's, and uses the single-particle bound
    assert 2.0 < limit / probe.critical_dt < 4.0
    m = _free_pair(2.0 * limit)
    with pytest.raises(SimulationError) as err:
        m.step(10_000)
    msg = str(err.value)
    assert "numerical blow-up" in msg and "time step" in msg and "above critical" in msg
    assert m.step_count < 100
    assert np.isfinite(m.particles.pos).all() and np.isfinite(m.particles.vel).all()
    assert SimulationError.exit_code == 3


def test_nan_velocity_is_reported_not_propagated():
    m = _free_pair(1.0e-9)
    m.particles.vel[1, 2] = math.nan
    with pytest.raises(SimulationError, match="numerical blow-up at step 1"):
        m.step(10)


def test_rotational_blow_up_is_reported():
    """A pure twisting vibration (equal and opposite spins about n; no force, so the
    centres never move) at 1.5 times its stability limit ``2 / sqrt(2 k_s J / I)``:
    the spins grow ~7x a step, and the guard must report it as it does for
    translation, not let the spins run away (or break the bond in a spurious 'shear'
    failure)."""
    laws = make_laws(bond_ratio=1.0)
    c = bond_constants(laws, R, R)
    mass = 2650.0 * 4.0 / 3.0 * math.pi * R**3
    omega_twist = math.sqrt(2.0 * c.ksb * c.polar / (0.4 * mass * R**2))
    m = bonded_pair(gap=1.0e-6, driven=False, laws=laws, dt=1.5 * 2.0 / omega_twist)
    m.particles.angvel[0] = [-1.0, 0.0, 0.0]
    m.particles.angvel[1] = [1.0, 0.0, 0.0]
    with pytest.raises(SimulationError, match="numerical blow-up"):
        m.step(200)
    assert np.isfinite(m.particles.angvel).all()


def _ke_peaks(alpha, periods=4):
    laws = make_laws(damping=alpha)
    c = bond_constants(laws, R, R)
    mass = 2650.0 * 4.0 / 3.0 * math.pi * R**3
    omega = math.sqrt(2.0 * c.knb * c.area / mass)       # each particle: m u'' = -2 k u
    dt = 0.01 / omega
    m = bonded_pair(gap=1.0e-6, driven=False, laws=laws, dt=dt)
    p = m.particles
    v0 = 1.0e-3
    p.vel[0] = [-v0, 0.0, 0.0]
    p.vel[1] = [v0, 0.0, 0.0]
    ke = []
    for _ in range(round(periods * 2 * math.pi / omega / dt)):
        m.step(1)
        ke.append(0.5 * float((p.mass * (p.vel**2).sum(axis=1)).sum()))
    ke = np.array([0.5 * 2 * mass * v0**2] + ke)
    inner = (ke[1:-1] >= ke[:-2]) & (ke[1:-1] > ke[2:])
    peaks = np.concatenate([[ke[0]], ke[1:-1][inner]])
    return peaks, m


@pytest.mark.parametrize("alpha", [0.3, 0.7])
def test_local_damping_removes_energy_by_the_closed_form_ratio(alpha):
    peaks, m = _ke_peaks(alpha)
    assert len(peaks) >= 6
    ratios = peaks[1:] / peaks[:-1]
    ratios = ratios[peaks[1:] > 1e-9 * peaks[0]]           # above round-off
    assert len(ratios) >= 3
    np.testing.assert_allclose(ratios, (1 - alpha) / (1 + alpha), rtol=2e-3)
    assert not m.particles.angvel.any()


def test_undamped_vibration_keeps_its_energy():
    peaks, _ = _ke_peaks(0.0)
    assert len(peaks) >= 8
    np.testing.assert_allclose(peaks / peaks[0], 1.0, rtol=1e-4)
