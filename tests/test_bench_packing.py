"""The seeded benchmark packing reproduces the shared file's geometry (docs/design.md §13).

The reference figures below were measured by hand on 2026-12-15 from
../shared/bench/packing_10k.txt (``bpmpipe.bench_packing.packing_statistics`` of that
file, box 22 x 22 x 44 mm) and are pinned here because CI and fresh clones do not have
../shared.  The generator is tested at its full size (10,000 spheres, about 17 s of
one core), since a smaller box has a larger share of balls at the walls and so a lower
solid fraction and coordination than the shared file.
"""

import numpy as np
import pytest

from bpmpipe.bench import read_packing
from bpmpipe.bench_packing import (
    BOX,
    DEFAULT_SEED,
    cached_packing,
    generate_packing,
    packing_statistics,
    write_packing,
)

#: measured from ../shared/bench/packing_10k.txt (see the module docstring)
SHARED = {
    "count": 10_000,
    "r_min": 0.5022075e-3,
    "r_max": 0.8335654e-3,
    "r_mean": 0.6678865e-3,
    "solid_fraction": 0.6220686,
    "bonded_pairs": 29_135,  # centre distance < R_A + R_B
    "coordination": 5.827,
}
#: tolerances: radii relative, solid fraction and coordination absolute, pairs relative
RADIUS_TOL = 0.01
SOLID_FRACTION_TOL = 0.01
PAIRS_TOL = 0.05
COORDINATION_TOL = 0.2


@pytest.fixture(scope="module")
def generated():
    return generate_packing(seed=DEFAULT_SEED)


def test_generated_packing_matches_the_shared_file(generated):
    pos, radius, figures = generated
    stats = packing_statistics(pos, radius, BOX)
    assert stats["count"] == SHARED["count"]
    for key in ("r_min", "r_max", "r_mean"):
        assert stats[key] == pytest.approx(SHARED[key], rel=RADIUS_TOL), key
    assert stats["solid_fraction"] == pytest.approx(SHARED["solid_fraction"],
                                                    abs=SOLID_FRACTION_TOL)
    assert stats["bonded_pairs"] == pytest.approx(SHARED["bonded_pairs"], rel=PAIRS_TOL)
    assert stats["coordination"] == pytest.approx(SHARED["coordination"],
                                                  abs=COORDINATION_TOL)
    # compacted to about 100 kPa, every ball inside the box
    assert figures["contact_stress"] == pytest.approx(1.0e5, rel=0.15)
    assert np.all(pos - radius[:, None] > -0.05 * radius[:, None])
    assert np.all(pos + radius[:, None] < np.array(BOX) + 0.05 * radius[:, None])


def test_packing_file_round_trip_and_cache(generated, tmp_path):
    pos, radius, _ = generated
    path = tmp_path / "bench" / "packing.txt"
    write_packing(path, pos, radius, "x y z r (m)")
    back_pos, back_radius = read_packing(path)
    np.testing.assert_array_equal(back_pos, pos)
    np.testing.assert_array_equal(back_radius, radius)
    # an existing file is the cache: it is returned, not regenerated
    before = path.read_bytes()
    assert cached_packing(path) == path
    assert path.read_bytes() == before
