"""End layers bonded to the interior's coordination: exact answers on a lattice, nearest
pairs first; the even cloud's heights; the balanced servo's height bands against a slow
reference; and genesis with all three switches on a small specimen."""

import json
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bpmpipe import params
from bpmpipe.specimen.check import COORDINATION_TOLERANCE, SLICE_FRACTION, profiles
from bpmpipe.specimen.ends import END_LAYER_DIAMETERS, match_end_coordination
from bpmpipe.specimen.genesis import (
    BALANCE_BANDS,
    BALANCED_TOLERANCE,
    CLOUD_RADIUS_FRACTION,
    EVEN_CLOUD_SPREAD,
    _cloud,
    band_centres,
    band_overlap_strain,
    even_heights,
    make_specimen,
    particle_count,
    radius_bounds,
)

SPACING = 1.0  # balls of radius 0.5 touching on a simple cubic lattice
LAYERS = 12


def lattice(jitter=0.0, seed=0):
    """A square prism of a simple cubic lattice, ``LAYERS`` high, bonded where touching
    (to within 1e-9, or the jitter); centres optionally jittered."""
    grid = np.arange(6) * SPACING
    x, y, z = np.meshgrid(grid, grid, (np.arange(LAYERS) + 0.5) * SPACING, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    pos += np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape)
    radius = np.full(len(pos), 0.5 * SPACING)
    pairs = cKDTree(pos).query_pairs(SPACING * (1 + 1e-9), output_type="ndarray")
    return pos, radius, pairs[:, 0], pairs[:, 1], LAYERS * SPACING


def _degree(n, a, b):
    return np.bincount(a, minlength=n) + np.bincount(b, minlength=n)


def _layers(pos, height):
    depth = END_LAYER_DIAMETERS * SPACING
    return pos[:, 2] < depth, pos[:, 2] > height - depth


def test_lattice_end_layers_reach_the_interior_coordination_and_no_more():
    pos, radius, a, b, height = lattice()
    n = len(radius)
    new_a, new_b, summary = match_end_coordination(pos, radius, a, b, height,
                                                   max_gap_ratio=1.0)
    degree = _degree(n, np.concatenate([a, new_a]), np.concatenate([b, new_b]))
    interior = summary["interior_coordination"]
    for name, layer in zip(("bottom", "top"), _layers(pos, height), strict=True):
        # one lattice layer: each ball lacks exactly its neighbour beyond the end
        assert summary[name]["coordination_before"] == pytest.approx(interior - 1.0)
        after = degree[layer].mean()
        assert after == pytest.approx(summary[name]["coordination_after"], rel=1e-12)
        assert after >= interior
        # the last bond added is needed: without it the layer is short (a bond adds 2 to
        # the layer when both balls are in it)
        assert after - 2.0 / layer.sum() < interior
        # the nearest unbonded pairs are the face diagonals
        assert summary[name]["last_gap_ratio"] == pytest.approx((math.sqrt(2) - 1) / 0.5)
    old = set(zip(np.minimum(a, b), np.maximum(a, b), strict=True))
    new = list(zip(np.minimum(new_a, new_b), np.maximum(new_a, new_b), strict=True))
    assert len(set(new)) == len(new) and not old & set(new)
    bottom, top = _layers(pos, height)
    assert np.all(bottom[new_a] | bottom[new_b] | top[new_a] | top[new_b])


def test_nearest_unbonded_pairs_are_bonded_first():
    pos, radius, a, b, height = lattice(jitter=0.08, seed=3)
    new_a, new_b, summary = match_end_coordination(pos, radius, a, b, height,
                                                   max_gap_ratio=1.0)
    gap = np.linalg.norm(pos[new_b] - pos[new_a], axis=1) - 1.0
    for layer in _layers(pos, height):
        mine = layer[new_a] | layer[new_b]
        # every candidate of this end not taken is at least as far as the farthest taken
        cand = cKDTree(pos).query_pairs(1.5 * SPACING, output_type="ndarray")
        touch = layer[cand[:, 0]] | layer[cand[:, 1]]
        cand = cand[touch]
        taken = set(zip(np.minimum(new_a, new_b), np.maximum(new_a, new_b), strict=True))
        bonded = set(zip(np.minimum(a, b), np.maximum(a, b), strict=True))
        free = [tuple(sorted(p)) for p in cand.tolist()]
        free = [p for p in free if p not in taken and p not in bonded]
        free_gap = np.array([np.linalg.norm(pos[j] - pos[i]) - 1.0 for i, j in free])
        assert gap[mine].max() <= free_gap.min()
    assert summary["bottom"]["coordination_after"] >= summary["interior_coordination"]


def test_too_few_candidates_bonds_all_of_them_and_says_so():
    pos, radius, a, b, height = lattice()
    # no unbonded pair of the lattice is closer than the face diagonal (gap 0.83 radii)
    new_a, _, summary = match_end_coordination(pos, radius, a, b, height, max_gap_ratio=0.5)
    assert len(new_a) == 0
    assert summary["bottom"]["coordination_after"] < summary["interior_coordination"]
    assert math.isnan(summary["bottom"]["last_gap_ratio"])


def test_even_heights_share_the_height_by_volume():
    rng = np.random.default_rng(4)
    # equal radii: the first tries are the n equal shares' middles, in a random order
    z = even_heights(rng, np.full(50, 0.1), 10.0, 8)
    np.testing.assert_allclose(np.sort(z[:, 0]), 0.1 + (np.arange(50) + 0.5) / 50 * 9.8,
                               rtol=1e-14)
    assert not (np.diff(z[:, 0]) > 0).all()
    # unequal radii: later tries within the spread of the first, all inside the height
    radius = rng.uniform(0.05, 0.15, 200)
    z = even_heights(rng, radius, 10.0, 8)
    assert (np.abs(z[:, 1:] - z[:, :1]) <= EVEN_CLOUD_SPREAD * radius[:, None]).all()
    assert (z >= radius[:, None]).all() and (z <= 10.0 - radius[:, None]).all()
    assert np.ptp(z[:, 1:] - z[:, :1]) > 0.0


def _cloud_centroid(seed, even):
    """Height of the volume centroid of genesis's cloud at resolution 20, over the
    height (as make_specimen draws it)."""
    p = params.resolve([("specimen.resolution", 20)])
    diameter = p["specimen.diameter"]
    height = 2.0 * diameter
    r_min, r_max = radius_bounds(diameter, 20, p["specimen.radius_ratio"])
    n = particle_count(math.pi * (0.5 * diameter) ** 2 * height, r_min, r_max)
    rng = np.random.default_rng(seed)
    radius = rng.uniform(r_min, r_max, n) * CLOUD_RADIUS_FRACTION
    pos = _cloud(rng, radius, 0.5 * diameter, height, even=even)
    return float((pos[:, 2] * radius**3).sum() / (radius**3).sum() / height)


def test_the_even_cloud_centres_the_volume_a_random_cloud_leaves_off_centre():
    # seed 1 at resolution 20 (measured): the random cloud's volume centroid is 0.26 % of
    # the height above the middle, and its packing ends 0.7 % less porous in the top
    # quarter than in the bottom one (docs/specimens.md)
    assert _cloud_centroid(1, even=False) - 0.5 > 2e-3
    assert abs(_cloud_centroid(1, even=True) - 0.5) < 3e-4


@pytest.fixture(scope="module")
def balanced():
    return make_specimen(params.resolve([("specimen.resolution", 8), ("specimen.seed", 3),
                                         ("specimen.install_gap_ratio", 0.05),
                                         ("specimen.even_cloud", "true"),
                                         ("specimen.balanced_servo", "true"),
                                         ("specimen.match_ends", "true")]))


def slow_band_overlap_strain(pos, radius, i, j, height, bands):
    """One pair at a time: the mean of overlap / (R_i + R_j) over the touching pairs
    whose centres' mean height lies in each band."""
    total, count = np.zeros(bands), np.zeros(bands)
    for a, b in zip(i, j, strict=True):
        dist = math.dist(pos[a], pos[b])
        reach = radius[a] + radius[b]
        if dist < reach:
            band = min(int((pos[a][2] + pos[b][2]) / 2 / height * bands), bands - 1)
            total[band] += (reach - dist) / reach
            count[band] += 1
    return np.divide(total, count, out=np.zeros(bands), where=count > 0)


def test_band_overlap_strain_matches_the_pair_by_pair_reference():
    rng = np.random.default_rng(7)
    pos = rng.uniform(0.0, 1.0, (300, 3))
    radius = rng.uniform(0.04, 0.08, 300)
    i, j = np.triu_indices(300, k=1)
    fast = band_overlap_strain(pos, radius, i, j, 1.0, 6)
    np.testing.assert_allclose(fast, slow_band_overlap_strain(pos, radius, i, j, 1.0, 6),
                               rtol=1e-12)
    assert (fast > 0.0).all()
    # a band without a touching pair reads 0: two touching balls, both in the top band
    lone = band_overlap_strain(np.array([[0, 0, 0.9], [0, 0, 0.95]]), np.array([0.03, 0.03]),
                               np.array([0]), np.array([1]), 1.0, 4)
    np.testing.assert_allclose(lone, [0.0, 0.0, 0.0, 1.0 - 0.05 / 0.06], rtol=1e-12)


def test_the_vessel_band_growth_is_linear_between_band_centres():
    from types import SimpleNamespace

    from bpmpipe.specimen.genesis import GenesisVessel

    centres = band_centres(1.0, 4)   # 0.125, 0.375, 0.625, 0.875
    z = np.array([0.0, 0.125, 0.25, 0.875, 1.0])
    radius = np.full(5, 0.01)
    particles = SimpleNamespace(pos=np.stack([np.zeros(5), np.zeros(5), z], axis=1),
                                radius=radius.copy(), mass=np.ones(5), inertia=np.ones(5))
    vessel = GenesisVessel(0.5, 1.0)
    vessel.band_growth = np.array([1e-5, 3e-5, 0.0, -2e-5])
    vessel.after_integrate(SimpleNamespace(particles=particles))
    # flat beyond the end centres, halfway between the first two
    factor = 1.0 + np.array([1e-5, 1e-5, 2e-5, -2e-5, -2e-5])
    np.testing.assert_allclose(centres, [0.125, 0.375, 0.625, 0.875], rtol=1e-15)
    np.testing.assert_allclose(particles.radius, radius * factor, rtol=1e-15)


def test_balanced_matched_genesis_has_uniform_ends_and_balanced_caps(balanced):
    a = balanced.attrs
    assert (a["even_cloud"], a["balanced_servo"], a["match_ends"]) == (1, 1, 1)
    assert a["end_bonds"] > 0 and a["end_bond_gap_ratio"] <= 0.5
    # the servo stops only with the caps and every height band within its tolerance (10 %)
    assert abs(a["servo_cap_imbalance"]) < BALANCED_TOLERANCE
    assert a["servo_band_spread"] < BALANCED_TOLERANCE
    # bonded at the stop: the bands of the file are those the servo saw last (the
    # touching pairs are all bonded at this gap; the end bonds added do not touch)
    bands = band_overlap_strain(balanced.position, balanced.radius, balanced.bond_a,
                                balanced.bond_b, a["height"], BALANCE_BANDS)
    assert np.abs(1.0 - bands / bands.mean()).max() == pytest.approx(a["servo_band_spread"],
                                                                     rel=1e-9)
    # ... at the stress it held, not the flowing packing's after a settle (0.70-0.79 of
    # the target with the settle, docs/specimens.md)
    assert a["locked_in_stress"] == pytest.approx(a["locked_in_stress_target"],
                                                  rel=BALANCED_TOLERANCE)
    z, h = balanced.position[:, 2], a["height"]
    n = balanced.count
    degree = _degree(n, balanced.bond_a, balanced.bond_b)
    depth = END_LAYER_DIAMETERS * 2.0 * balanced.radius.mean()
    interior = degree[(z >= 0.25 * h) & (z < 0.75 * h)].mean()
    for layer in (z < depth, z > h - depth):
        assert degree[layer].mean() == pytest.approx(interior, rel=0.02)
    # the check's end slices, pooled (one 5 % slice of so small a specimen scatters by
    # ~10 %, docs/specimens.md): the old genesis is more than 10 % short there
    # (tests/specimen/test_check.py), this one is not
    ends = (z < SLICE_FRACTION * h) | (z >= (1 - SLICE_FRACTION) * h)
    assert abs(degree[ends].mean() / profiles(balanced)["coordination"] - 1.0) \
        < COORDINATION_TOLERANCE


def test_the_balanced_servo_evens_caps_the_plain_one_leaves_apart():
    # resolution 8, seed 5: the plain servo stops with the caps 27 % apart (measured)
    common = [("specimen.resolution", 8), ("specimen.seed", 5),
              ("specimen.install_gap_ratio", 0.05)]
    plain = make_specimen(params.resolve(common)).attrs
    even = make_specimen(params.resolve([*common, ("specimen.balanced_servo", "true")])).attrs
    assert abs(plain["servo_cap_imbalance"]) > 0.2
    assert abs(even["servo_cap_imbalance"]) < 0.1
    # and it needs fewer steps: the bounded shrink does not unjam the packing
    assert even["genesis_steps"] < plain["genesis_steps"]


def test_balanced_matched_genesis_is_deterministic(balanced):
    again = make_specimen(params.resolve([("specimen.resolution", 8), ("specimen.seed", 3),
                                          ("specimen.install_gap_ratio", 0.05),
                                          ("specimen.even_cloud", "true"),
                                          ("specimen.balanced_servo", "true"),
                                          ("specimen.match_ends", "true")]))
    np.testing.assert_array_equal(again.position, balanced.position)
    np.testing.assert_array_equal(again.bond_a, balanced.bond_a)
    np.testing.assert_array_equal(again.bond_b, balanced.bond_b)


def test_the_vessel_tilt_grows_the_radii_linearly_in_height():
    from types import SimpleNamespace

    from bpmpipe.specimen.genesis import GenesisVessel

    z = np.array([0.0, 0.25, 0.5, 1.0])
    radius = np.full(4, 0.01)
    particles = SimpleNamespace(pos=np.stack([np.zeros(4), np.zeros(4), z], axis=1),
                                radius=radius.copy(), mass=np.ones(4), inertia=np.ones(4))
    vessel = GenesisVessel(0.5, 1.0)
    vessel.growth, vessel.tilt = 1e-4, 2e-5
    travel = vessel.after_integrate(SimpleNamespace(particles=particles))
    factor = 1.0 + 1e-4 + 2e-5 * np.array([-1.0, -0.5, 0.0, 1.0])
    np.testing.assert_allclose(particles.radius, radius * factor, rtol=1e-15)
    np.testing.assert_allclose(particles.mass, factor**3, rtol=1e-15)
    assert travel == pytest.approx(1.2e-4 * particles.radius.max(), rel=1e-12)


def test_endbench_summary_figures_on_known_lines(tmp_path):
    from bpmpipe.bench_ends import main, summarize

    def row(res, seed, ucs, bottom, top):
        return {"resolution": res, "seed": seed, "ucs_pa": ucs, "young_pa": 4e10,
                "bottom_quarter": bottom, "top_quarter": top,
                "check_coordination_worst": -0.05 * seed}

    rows = [row(13.5, 1, 100e6, 0.2, 0.3), row(13.5, 2, 110e6, 0.4, 0.1),
            row(20, 1, 105e6, 0.25, 0.25), row(20, 2, 115e6, 0.3, 0.2)]
    out = summarize(rows)
    coarse = out["resolutions"]["13.5"]
    assert coarse["ucs_mean_pa"] == pytest.approx(105e6)
    assert coarse["ucs_sd_relative"] == pytest.approx(np.std([100, 110], ddof=1) / 105)
    assert coarse["ucs_lowest_relative"] == pytest.approx(100 / 105 - 1)
    assert coarse["bottom_quarter_mean"] == pytest.approx(0.3)
    assert coarse["seeds_with_both_quarters_within_goal"] == 1
    assert coarse["coordination_worst_max"] == pytest.approx(0.1)
    assert out["ucs_change"]["change"] == pytest.approx(110 / 105 - 1)
    low, high = out["ucs_change"]["interval_95"]
    assert low < out["ucs_change"]["change"] < high
    lines = tmp_path / "runs.jsonl"
    lines.write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    assert main(["--summary", str(lines), "--plot", str(tmp_path / "runs.png")]) == 0
    assert (tmp_path / "runs.png").stat().st_size > 0
