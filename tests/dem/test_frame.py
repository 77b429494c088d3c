"""Carrying a history vector into the turned contact plane: a rotation, never an
inflation.  Degenerate vectors (their part in the new plane lost to round-off) are
dropped; for small random turns the result is the exact rotation of the vector to
second order in the angle, and keeps the vector's length to rounding."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bpmpipe.dem.frame import carry_into_plane


@pytest.mark.parametrize("vector, normal", [
    ((1e-6, 1e-12, 0.0), (1.0, 0.0, 0.0)),      # was carried to a length of 0.5
    ((1e-6, 0.0, 0.0), (1.0, 1e-16, 0.0)),      # was carried to a length of 1.2e9
    ((1e-20, 1e-30, 0.0), (1.0, 0.0, 0.0)),
])
def test_a_vector_along_the_new_normal_is_dropped_not_inflated(vector, normal):
    n = np.asarray(normal) / np.linalg.norm(normal)
    carried = carry_into_plane(*vector, *n, 0.0)
    assert carried == (0.0, 0.0, 0.0)


def test_a_vector_in_the_plane_is_only_turned_by_the_spin():
    carried = np.array(carry_into_plane(2.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1e-3))
    assert np.linalg.norm(carried) == pytest.approx(2.0, rel=1e-15)
    assert math.atan2(carried[1], carried[0]) == pytest.approx(1e-3, rel=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_carrying_is_the_exact_rotation_to_second_order(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        n_old = rng.standard_normal(3)
        n_old /= np.linalg.norm(n_old)
        v = np.cross(n_old, rng.standard_normal(3)) * 10.0 ** rng.uniform(-20, 3)
        angle = rng.uniform(0.0, 0.02)
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        turn = Rotation.from_rotvec(angle * axis)
        n_new = turn.apply(n_old)
        spin = angle * float(axis @ n_new)       # the turn's part about the normal
        carried = np.array(carry_into_plane(*v, *n_new, spin))
        exact = turn.apply(v)
        size = np.linalg.norm(v)
        assert np.linalg.norm(carried) == pytest.approx(size, rel=1e-14)
        assert abs(float(carried @ n_new)) < 1e-14 * size
        assert np.linalg.norm(carried - exact) < angle**2 * size + 1e-14 * size
