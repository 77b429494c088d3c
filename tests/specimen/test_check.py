"""Specimen profiles and verdict against exact answers on a lattice, the end-quarter
break fractions, and the check of a real (small) specimen, whose end deficit it must
find (genesis's ends are still weaker than its interior: docs/specimens.md)."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bpmpipe import params
from bpmpipe.specimen.check import (
    COORDINATION_TOLERANCE,
    SLICE_FRACTION,
    _sphere_slab_volume,
    end_quarter_break_fractions,
    profiles,
    verdict,
)
from bpmpipe.specimen.genesis import Specimen, make_specimen

RADIUS = 0.5  # centres on integers: distances, overlaps and volumes are exact
LAYERS = 20  # one lattice layer per 5 % slice


def cubic_lattice():
    """A simple cubic lattice of touching balls in a cylinder, 20 layers high, with a
    bond at every touching pair."""
    side = 5
    grid = np.arange(-side, side + 1) * 2 * RADIUS
    x, y, z = np.meshgrid(grid, grid, (np.arange(LAYERS) * 2 + 1) * RADIUS, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    outer = (side + 0.5) * 2 * RADIUS
    pos = pos[np.hypot(pos[:, 0], pos[:, 1]) + RADIUS <= outer]
    radius = np.full(len(pos), RADIUS)
    pairs = cKDTree(pos).query_pairs(2 * RADIUS * (1 + 1e-9), output_type="ndarray")
    a, b = pairs[:, 0], pairs[:, 1]
    attrs = {"shape": "cylinder", "diameter": 2 * outer, "height": 2 * LAYERS * RADIUS}
    return Specimen(pos, radius, a, b, attrs)


def test_spherical_segment_volumes_are_exact():
    z, r = np.array([0.0]), np.array([2.0])
    assert _sphere_slab_volume(z, r, -5.0, 5.0)[0] == pytest.approx(4 / 3 * math.pi * 8)
    assert _sphere_slab_volume(z, r, 0.0, 5.0)[0] == pytest.approx(2 / 3 * math.pi * 8)
    # a cap of height h = 1: pi h^2 (3 r - h) / 3
    assert _sphere_slab_volume(z, r, 1.0, 9.0)[0] == pytest.approx(math.pi * 5 / 3)


def test_lattice_profiles_have_the_exact_coordination_and_porosity():
    spec = cubic_lattice()
    prof = profiles(spec)
    c = prof["coordination_z"]
    # every inner layer is the same; an end layer lacks exactly the bond below (above)
    np.testing.assert_allclose(c[1:-1], c[10], rtol=1e-12)
    np.testing.assert_allclose([c[0], c[-1]], c[10] - 1.0, rtol=1e-12)
    assert prof["coordination"] == pytest.approx(c[10], rel=1e-12)
    # each slab of one layer: n balls of volume 4/3 pi r^3 in pi R^2 * 2r
    n_layer = spec.count / LAYERS
    solid = n_layer * 4 / 3 * math.pi * RADIUS**3 / (
        math.pi * (spec.attrs["diameter"] / 2) ** 2 * 2 * RADIUS)
    np.testing.assert_allclose(prof["porosity_z"], 1.0 - solid, rtol=1e-9)
    # touching lattice: no overlap anywhere -> every slice and the interior are NaN
    assert np.isnan(prof["overlap"])
    # both ends seated: every ball of an end layer touches its plane
    area = math.pi * (spec.attrs["diameter"] / 2) ** 2
    expected = n_layer * math.pi * RADIUS**2 / area
    assert prof["seated_coverage"] == pytest.approx((expected, expected), rel=1e-9)


def test_verdict_names_the_end_deficit():
    prof = profiles(cubic_lattice())
    v = verdict(prof)
    deficit = -1.0 / prof["coordination"]
    assert v["coordination_worst"] == pytest.approx(deficit, rel=1e-12)
    assert abs(deficit) > COORDINATION_TOLERANCE
    assert not v["uniform"]
    assert any("coordination" in reason for reason in v["reasons"])


def _without(spec, drop):
    keep = ~drop
    return Specimen(spec.position, spec.radius, spec.bond_a[keep], spec.bond_b[keep],
                    spec.attrs)


def _layers(spec):
    z, h = spec.position[:, 2], spec.attrs["height"]
    return (z < 2 * RADIUS) | (z > h - 2 * RADIUS), (z >= 0.25 * h) & (z < 0.75 * h)


def test_end_quarter_break_fractions_count_pre_peak_breaks_only():
    z = np.array([0.1, 0.2, 0.5, 0.9, 0.95, 0.05])
    step = np.array([1, 2, 3, 4, 5, 9])
    bottom, top, count = end_quarter_break_fractions(z, step, 5, 1.0)
    assert (bottom, top, count) == (pytest.approx(0.4), pytest.approx(0.4), 5)
    assert math.isnan(end_quarter_break_fractions(z, step, 0, 1.0)[0])


def _end_slice_deficit(spec):
    """Pooled coordination of the two end slices / the interior's - 1 (pooled, so that
    the sampling noise of one 5 % slice of a small specimen, ~4 % at resolution 8,
    does not hide the end effect)."""
    prof = profiles(spec)
    z, h = spec.position[:, 2], spec.attrs["height"]
    n = spec.count
    degree = np.bincount(spec.bond_a, minlength=n) + np.bincount(spec.bond_b, minlength=n)
    ends = (z < SLICE_FRACTION * h) | (z >= (1 - SLICE_FRACTION) * h)
    return degree[ends].mean() / prof["coordination"] - 1.0


def test_the_check_finds_the_end_deficit_of_a_small_specimen():
    spec = make_specimen(params.resolve([("specimen.resolution", 8), ("specimen.seed", 3)]))
    assert _end_slice_deficit(spec) < -COORDINATION_TOLERANCE
    found = verdict(profiles(spec))
    assert not found["uniform"] and "coordination" in " ".join(found["reasons"]), found
