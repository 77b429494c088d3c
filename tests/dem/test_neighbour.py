"""Neighbour search, contact-history bookkeeping and the pair kernels against
brute-force references.

What is checked, and the tolerances
-----------------------------------
* ``build_contact_list`` lists exactly the pairs with surface gap below the skin that
  are not bonded partners (empty and non-empty partner CSR), each once, stored with
  ``gid[i] < gid[j]`` and sorted by gid: a hypothesis property over seeds, 2-300
  particles, radius ratios 1-4, packing fractions and box shapes (flat, elongated).
  Exact: the brute force uses the same ``d^2 < (R_i + R_j + skin)^2`` arithmetic.
* contact shear history survives rebuilds: a run that rebuilds the list every step is
  bit-for-bit the run that rebuilds only when the skin requires it (driven sliding
  pair; free frictional packing).  History follows the pair's global ids, also when
  the local order of the particles changes or when a particle with the largest gid
  leaves the set between builds (as after a migration).
* one force evaluation of a small random bonded packing (intact, broken and
  crack-gapped bonds, unbonded contacts), taken after 10 steps of history, equals a
  plain-Python brute-force reference written from docs/design.md §3 (:mod:`dem_reference`):
  forces, torques and every history array within 1e-10 of their largest magnitude
  (the only differences are summation order and the reference's exact rotation,
  whose deviation from the kernels' first-order turn is ``spin^3`` ~ 1e-18).
"""

import math

import numpy as np
import pytest
from dem_reference import reference_step
from dem_setup import R, make_laws, unbonded
from hypothesis import given, settings
from hypothesis import strategies as st

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.model import Model
from bpmpipe.dem.neighbour import ContactList, build_contact_list
from bpmpipe.dem.state import Particles


def _brute_pairs(pos, radius, skin):
    i, j = np.triu_indices(len(radius), k=1)
    d = pos[j] - pos[i]
    d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
    reach = radius[i] + radius[j] + skin
    close = d2 < reach * reach
    return i[close], j[close], i[~close], j[~close]


def _empty_csr(n):
    return np.zeros(n + 1, np.int64), np.zeros(0, np.int64)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 300),
       ratio=st.floats(1.0, 4.0), fraction=st.floats(0.01, 0.6),
       shape=st.sampled_from(["cube", "flat", "rod"]), with_bonds=st.booleans())
def test_contact_list_equals_brute_force(seed, n, ratio, fraction, shape, with_bonds):
    rng = np.random.default_rng(seed)
    radius = R * (1.0 + (ratio - 1.0) * rng.random(n))
    aspect = {"cube": (1.0, 1.0, 1.0), "flat": (3.0, 3.0, 0.0), "rod": (8.0, 0.5, 0.5)}[shape]
    side = (float((4.0 / 3.0 * math.pi * radius**3).sum()) / fraction) ** (1.0 / 3.0)
    pos = rng.random((n, 3)) * side * np.array(aspect)
    gid = (rng.permutation(n) * 3 + 5).astype(np.int64)   # not the local index
    skin = 0.5 * radius.min()
    ci, cj, fi, fj = _brute_pairs(pos, radius, skin)

    if with_bonds and n > 2:
        # bond half the close pairs and a few far ones (a partner need not be close)
        take = rng.random(len(ci)) < 0.5
        far = rng.random(len(fi)) < 0.02
        bonds = BondedPairs.install(np.concatenate([ci[take], fi[far]]),
                                    np.concatenate([cj[take], fj[far]]), pos, radius, gid,
                                    1.0, 1.0)
        start, partners = bonds.partners(n)
        ci, cj = ci[~take], cj[~take]
    else:
        start, partners = _empty_csr(n)

    swap = gid[ci] > gid[cj]
    ei, ej = np.where(swap, cj, ci), np.where(swap, ci, cj)
    order = np.lexsort((gid[ej], gid[ei]))
    ei, ej = ei[order], ej[order]

    cl = build_contact_list(pos, radius, gid, skin, start, partners)
    np.testing.assert_array_equal(cl.i, ei)
    np.testing.assert_array_equal(cl.j, ej)
    assert (gid[cl.i] < gid[cl.j]).all()
    assert (np.diff(cl.key) > 0).all()
    assert cl.fs.shape == (len(ei), 3) and not cl.fs.any()


def test_contact_list_of_one_particle_is_empty():
    cl = build_contact_list(np.zeros((1, 3)), np.array([R]), np.array([0]), 0.5 * R,
                            *_empty_csr(1))
    assert cl.count == 0


def _sliding_pair(rebuild_every_step, steps=3000):
    laws = make_laws(friction=0.5)
    dt = 1.0e-8
    m = unbonded([[0.0, 0.0, 0.0], [2 * R - 1.0e-7, 0.0, 0.0]], [R, R], dt, laws=laws,
                 driven=True)
    m.particles.vel[1] = [0.0, 0.01, 0.003]
    out = []
    for _ in range(steps):
        m.step(1)
        if rebuild_every_step:
            m.rebuild()
        out.append((m.particles.force.copy(), m.contacts.fs.copy()))
    return m, out


def test_sliding_contact_history_survives_forced_rebuilds():
    plain, a = _sliding_pair(False)
    forced, b = _sliding_pair(True)
    assert forced.rebuilds >= 3000 > plain.rebuilds
    for (fa, ha), (fb, hb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(fa, fb)
        np.testing.assert_array_equal(ha, hb)
    # and the contact was sliding at the end: |F_s| = mu F_n
    force, hist = a[-1][0][1], a[-1][1][0]
    assert np.linalg.norm(hist) == pytest.approx(0.5 * np.linalg.norm(force - hist),
                                                 rel=1e-9)


def _free_packing(rebuild_every_step, steps=400):
    rng = np.random.default_rng(11)
    n_side = 4
    lattice = np.stack(np.meshgrid(*[np.arange(n_side)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pos = lattice * 2.05 * R + rng.uniform(-0.02 * R, 0.02 * R, (n_side**3, 3))
    radius = R * rng.uniform(0.95, 1.05, n_side**3)
    laws = make_laws(friction=0.4)
    p = Particles.from_spheres(pos, radius, 2650.0)
    p.vel[:] = rng.normal(0.0, 0.5, p.vel.shape)
    p.angvel[:] = rng.normal(0.0, 300.0, p.angvel.shape)
    b = BondedPairs.install([], [], p.pos, p.radius, p.gid, 1.0, 1.0)
    m = Model(p, b, laws, safety=0.3)
    history = []
    for _ in range(steps):
        m.step(1)
        if rebuild_every_step:
            m.rebuild()
        history.append({int(k): f.copy() for k, f in zip(m.contacts.key, m.contacts.fs,
                                                         strict=True) if f.any()})
    return m, history


def test_packing_history_and_forces_identical_with_rebuilds_every_step():
    plain, ha = _free_packing(False)
    forced, hb = _free_packing(True)
    assert plain.rebuilds > 1                    # the plain run rebuilt by itself too
    in_contact = 0
    for a, b in zip(ha, hb, strict=True):
        assert a.keys() == b.keys()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
        in_contact += len(a)
    assert in_contact > 400                      # contacts did form and carry history
    for name in ("pos", "vel", "angvel", "force", "torque"):
        np.testing.assert_array_equal(getattr(plain.particles, name),
                                      getattr(forced.particles, name))


def _history_by_gid(cl, gid):
    return {(int(gid[a]), int(gid[b])): f.copy() for a, b, f in zip(cl.i, cl.j, cl.fs,
                                                                    strict=True)}


def test_history_follows_gids_when_local_order_changes():
    rng = np.random.default_rng(3)
    pos = np.array([[0.0, 0.0, 0.0], [1.9 * R, 0.0, 0.0], [0.0, 1.9 * R, 0.0],
                    [1.9 * R, 1.9 * R, 0.0]])
    radius = np.full(4, R)
    gid = np.array([10, 11, 12, 13])
    first = build_contact_list(pos, radius, gid, 0.5 * R, *_empty_csr(4))
    first.fs[:] = rng.normal(size=first.fs.shape)
    expected = _history_by_gid(first, gid)
    perm = np.array([2, 0, 3, 1])
    second = build_contact_list(pos[perm], radius[perm], gid[perm], 0.5 * R,
                                *_empty_csr(4), previous=first)
    got = _history_by_gid(second, gid[perm])
    assert got.keys() == expected.keys()
    for k in expected:
        np.testing.assert_array_equal(got[k], expected[k])


def test_history_follows_gids_when_the_largest_gid_leaves():
    """A contact's history belongs to its two particles: removing a third, far-away
    particle (here the one with the largest gid, as when it migrates to another
    domain) between two builds must not lose or move it."""
    pos = np.array([[0.0, 0.0, 0.0], [1.9 * R, 0.0, 0.0], [0.0, 1.9 * R, 0.0],
                    [50 * R, 0.0, 0.0]])
    radius = np.full(4, R)
    gid = np.array([3, 4, 5, 9])
    first = build_contact_list(pos, radius, gid, 0.5 * R, *_empty_csr(4))
    assert first.count == 2                      # (3, 4) and (3, 5)
    first.fs[:] = np.arange(1.0, 7.0).reshape(2, 3)
    expected = _history_by_gid(first, gid)
    keep = np.array([0, 1, 2])
    second = build_contact_list(pos[keep], radius[keep], gid[keep], 0.5 * R,
                                *_empty_csr(3), previous=first)
    got = _history_by_gid(second, gid[keep])
    assert got.keys() == expected.keys()
    for k in expected:
        np.testing.assert_array_equal(got[k], expected[k], err_msg=f"pair {k}")


def _bonded_packing(seed=2024):
    rng = np.random.default_rng(seed)
    nx, ny, nz = 3, 3, 2
    lattice = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz),
                                   indexing="ij"), -1).reshape(-1, 3)
    n = len(lattice)
    radius = R * rng.uniform(0.997, 1.003, n)
    pos = lattice * 1.996 * R + rng.uniform(-0.002 * R, 0.002 * R, (n, 3))
    gid = rng.permutation(n).astype(np.int64) + 100
    p = Particles.from_spheres(pos, radius, 2650.0, gid=gid)
    p.vel[:] = rng.normal(0.0, 0.05, (n, 3))
    p.angvel[:] = rng.normal(0.0, 50.0, (n, 3))
    # lattice neighbours: most bonded, some left to the neighbour list
    i, j = np.triu_indices(n, k=1)
    dist = np.linalg.norm(lattice[j] - lattice[i], axis=1)
    nb = dist == 1.0
    bonded = nb & (rng.random(len(i)) < 0.6)
    k = int(bonded.sum())
    intact = np.ones(k, bool)
    intact[:4] = False
    b = BondedPairs.install(i[bonded], j[bonded], p.pos, p.radius, p.gid,
                            tensile_strength=rng.uniform(2e7, 8e7, k),
                            cohesion=rng.uniform(2e7, 8e7, k), intact=intact)
    b.crack_gap[3] = 2.0e-6
    laws = make_laws(bond_modulus=2e9, bond_ratio=2.0, radius_multiplier=0.8,
                     moment_factor=0.7, tan_friction=math.tan(math.radians(35)),
                     contact_modulus=1.5e9, contact_ratio=1.7, friction=0.45)
    return Model(p, b, laws, safety=0.3)


def test_kernel_forces_match_brute_force_reference():
    m = _bonded_packing()
    # within ~1/omega of the contacts (~15 steps) the initially overlapping unbonded
    # pairs still touch and carry shear history
    m.step(10)
    p, b = m.particles, m.bonds
    assert m.contacts.count > 0 and b.count > 10
    snap = {
        "pos": p.pos.copy(), "vel": p.vel.copy(), "angvel": p.angvel.copy(),
        "radius": p.radius.copy(), "gid": p.gid.copy(),
        "bi": b.i.copy(), "bj": b.j.copy(), "state": b.state.copy(), "fn": b.fn.copy(),
        "fs": b.fs.copy(), "mt": b.mt.copy(), "mb": b.mb.copy(),
        "contact_fs": b.contact_fs.copy(), "tensile": b.tensile_strength.copy(),
        "cohesion": b.cohesion.copy(), "crack_gap": b.crack_gap.copy(),
        "rest_gap": b.rest_gap.copy(), "rest_normal": b.rest_normal.copy(),
        "orient_i": b.orient_i.copy(), "orient_j": b.orient_j.copy(),
        "history": _history_by_gid(m.contacts, p.gid),
    }
    # the snapshot exercises every branch: loaded bonds, broken pairs, bonded-pair
    # contacts, unbonded contacts with history
    assert np.abs(snap["fs"]).max() > 0 and np.abs(snap["mb"]).max() > 0
    assert np.abs(snap["mt"]).max() > 0 and np.abs(snap["contact_fs"]).max() > 0
    assert any(np.any(v) for v in snap["history"].values())
    assert (snap["state"] == 0).sum() >= 2
    assert np.abs(snap["contact_fs"][snap["state"] == 0]).max() > 0

    force, torque, out, breaks = reference_step(snap, m.laws, m.dt)
    nbroken = m.compute_forces()

    def close(actual, expected):
        expected = np.asarray(expected)
        scale = np.abs(expected).max()
        assert scale > 0
        np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-10 * scale)

    close(p.force, force)
    close(p.torque, torque)
    for name in ("fn", "fs", "mt", "mb", "contact_fs"):
        close(getattr(b, name), out[name])
    np.testing.assert_allclose(b.orient_i, out["orient_i"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(b.orient_j, out["orient_j"], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(b.state, out["state"])
    assert nbroken == len(breaks)
    got = _history_by_gid(m.contacts, p.gid)
    ref = out["contact_history"]
    assert {k for k, v in got.items() if v.any()} == set(ref)
    close(np.array([got[k] for k in ref]), np.array([ref[k] for k in ref]))


def test_contact_list_empty_constructor():
    assert ContactList.empty().count == 0
