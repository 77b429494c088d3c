"""The stability limit of the time step (bpmpipe.dem.stability): exact on closed forms,
and tight on a bonded lattice, where a run at 1.05 times the limit blows up while one at
the default safety factor (0.8) stays bounded for 10^5 steps, damped or not."""

import math

import numpy as np
import pytest
from dem_setup import MODULUS, R, bond_constants, bonded_pair, make_laws

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Model
from bpmpipe.dem.neighbour import pairs_within_gap
from bpmpipe.dem.stability import largest_frequency
from bpmpipe.dem.state import Particles
from bpmpipe.errors import SimulationError
from bpmpipe.params import SPECS


def test_one_normal_spring_between_two_balls():
    # omega^2 = k (1/m_a + 1/m_b)
    pos = np.array([[0.0, 0.0, 0.0], [2 * R, 0.0, 0.0]])
    radius = np.full(2, R)
    mass = np.array([1.0, 3.0])
    inertia = 0.4 * mass * R**2
    k = 7.0e6
    pairs = (np.array([0]), np.array([1]), np.array([k]), np.zeros(1), np.zeros(1),
             np.zeros(1))
    omega = largest_frequency(pos, radius, mass, inertia, pairs, (np.zeros(0, int),
                                                                   np.zeros(0)))
    assert omega**2 == pytest.approx(k * (1.0 + 1.0 / 3.0), rel=1e-12)


def test_one_shear_spring_couples_translation_and_rotation():
    # delta = u_b - u_a + n x (R theta_a + R theta_b): one spring along a vector b of
    # the DOFs, omega^2 = k sum b_i^2 / m_i = k (2/m + 2 R^2 / I) = 7 k / m for solid spheres
    pos = np.array([[0.0, 0.0, 0.0], [2 * R, 0.0, 0.0]])
    mass = np.full(2, 2.0)
    inertia = 0.4 * mass * R**2
    k = 3.0e6
    pairs = (np.array([0]), np.array([1]), np.zeros(1), np.array([k]), np.zeros(1),
             np.zeros(1))
    omega = largest_frequency(pos, np.full(2, R), mass, inertia, pairs,
                              (np.zeros(0, int), np.zeros(0)))
    assert omega**2 == pytest.approx(7.0 * k / 2.0, rel=1e-12)


def test_a_bonded_pair_limit_counts_bond_and_contact():
    m = bonded_pair(dt=1e-7, driven=False)
    c = bond_constants(m.laws, R, R)
    kc = m.laws.contact_modulus * math.pi * R**2 / (2 * R)
    mass = m.particles.mass[0]
    # the largest mode is the rotational one of the shear springs (7 k_s / m) or the
    # axial one (2 k_n / m), whichever is stiffer
    k_shear = c.ksb * c.area + kc / m.laws.contact_ratio
    k_normal = c.knb * c.area + kc
    omega = max(math.sqrt(7 * k_shear / mass), math.sqrt(2 * k_normal / mass))
    limit = m.stability_limit()
    assert limit <= 2.0 / omega * (1 + 1e-12)
    assert limit > 0.5 * 2.0 / omega


def lattice(damping):
    """5 x 5 x 5 equal spheres 1e-6 R apart, bonded to their face neighbours, shaken a
    little: a linear system.  The contacts are made a million times softer than the
    bonds: the limit counts a bonded pair's contact as closed (a test's compression
    closes it), which would make it conservative here, where none closes."""
    grid = np.stack(np.meshgrid(*[np.arange(5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    p = Particles.from_spheres(grid * 2.0 * R * (1.0 + 1e-6), np.full(len(grid), R), 2650.0)
    a, b = pairs_within_gap(p.pos, p.radius, 1e-5 * R)
    bonds = BondedPairs.install(a, b, p.pos, p.radius, p.gid, 1e12, 1e12)
    laws = make_laws(damping=damping, contact_modulus=1e-6 * MODULUS)
    m = Model(p, bonds, laws, dt=1.0)
    rng = np.random.default_rng(7)
    p.vel[:] = 1e-6 * rng.standard_normal(p.vel.shape)
    p.angvel[:] = 1e-6 / R * rng.standard_normal(p.angvel.shape)
    return m


def run_at(fraction, damping, steps):
    """'bounded' or 'unstable' after ``steps`` steps at ``fraction`` of the limit."""
    m = lattice(damping)
    m.dt = fraction * m.stability_limit()
    p = m.particles
    speed0 = float(np.abs(p.vel).max())
    try:
        for _ in range(steps // 1000):
            m.step(1000)
            if float(np.abs(p.vel).max()) > 1e6 * speed0:
                return "unstable"
    except SimulationError:
        return "unstable"
    return "bounded"


@pytest.mark.parametrize("damping", [0.0, 0.7])
def test_the_limit_is_tight(damping):
    safety = SPECS["test.timestep_safety"].default
    assert run_at(safety, damping, 100_000) == "bounded"
    assert run_at(1.05, damping, 5_000) == "unstable"


def _squeeze(gap, offset=0.0):
    """A bonded pair of grains (2, 0) along x and a small free grain (radius 0.15 R)
    between grain 0 and a fourth grain 1, ``gap`` from each (negative: overlapping),
    moved by ``offset`` towards grain 1.
    The small grain's contacts are stiffer per unit mass than the bond, so
    closing them lowers the stability limit."""
    small = 0.15 * R
    x_small = R + small + gap
    pos = np.array([[0.0, 0.0, 0.0], [x_small + small + R + gap, 0.0, 0.0],
                    [-2.0 * R, 0.0, 0.0], [x_small + offset, 0.0, 0.0]])
    p = Particles.from_spheres(pos, np.array([R, R, R, small]), 2650.0)
    bonds = BondedPairs.install([2], [0], p.pos, p.radius, p.gid, 1e12, 1e12)
    return Model(p, bonds, make_laws(), dt=1.0e-9)


def test_closing_contacts_lower_the_step_at_the_next_check():
    m = _squeeze(0.01 * R)
    m.dt = 0.8 * m.stability_limit()
    old_dt = m.dt
    assert m.limit_pairs == (1, 0) and m.timestep_changes == []
    # the two contacts of the small grain close (2 more acting pairs: +200 %)
    m.particles.pos[3, 0] -= 0.011 * R
    m.particles.pos[1, 0] -= 0.022 * R
    m.particles.driven[:] = 1                 # held there, at rest
    m.step(99)
    assert m.limit_pairs == (1, 0)            # not checked yet
    m.step(1)
    assert m.limit_pairs == (1, 2)
    assert m.timestep_changes == [(100, m.dt)]
    assert m.dt == pytest.approx(0.8 * m.limit, rel=1e-12)
    assert m.dt < 0.8 * old_dt            # the stiffer contacts did lower it
    # and it mattered: at the old step the squeezed grain blows up, at the new one not
    squeezed = _squeeze(-0.001 * R, offset=1e-4 * R)
    limit = squeezed.stability_limit()
    assert old_dt > 1.1 * limit, old_dt / limit
    squeezed.dt = old_dt
    with pytest.raises(SimulationError):
        squeezed.step(2000)
    squeezed = _squeeze(-0.001 * R, offset=1e-4 * R)
    squeezed.dt = m.dt
    squeezed.step(2000)
    assert np.abs(squeezed.particles.vel).max() < 1.0


def test_a_small_change_of_the_acting_pairs_keeps_the_step():
    m = _squeeze(0.01 * R)
    m.dt = 0.8 * m.stability_limit()
    dt, limit = m.dt, m.limit
    m.particles.driven[:] = 1
    m.step(200)                     # nothing closed: no new solve, the same step
    assert (m.dt, m.limit, m.timestep_changes) == (dt, limit, [])
