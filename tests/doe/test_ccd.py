"""Central composite designs: hand-checked tables, alpha rules, aliasing, validation."""

import itertools

import numpy as np
import pytest
from pyDOE3 import ccdesign

from bpmpipe.doe import (
    assign_seeds,
    axial_distance,
    central_composite,
    coded_column,
    coded_factors,
    factorial_core,
)
from bpmpipe.errors import InputError
from bpmpipe.params import CALIBRATION_FACTORS

#: natural +/-1 levels of the five calibration factors, chosen so that a rotatable
#: full design (alpha = 2.378) stays inside every parameter's allowed range
FIVE = {
    "bond.tensile_strength": (1.5e8, 2.5e8),
    "bond.cohesion": (1.5e8, 2.5e8),
    "bond.effective_modulus": (5.0e10, 8.0e10),
    "bond.friction_angle": (30.0, 50.0),
    "bond.stiffness_ratio": (2.0, 3.0),
}
assert tuple(FIVE) == CALIBRATION_FACTORS

#: the 2^(5-1) core written out by hand: A..D in Yates order, E = ABCD
HALF_FRACTION = np.array(
    [
        # A   B   C   D   E
        [-1, -1, -1, -1, +1],
        [+1, -1, -1, -1, -1],
        [-1, +1, -1, -1, -1],
        [+1, +1, -1, -1, +1],
        [-1, -1, +1, -1, -1],
        [+1, -1, +1, -1, +1],
        [-1, +1, +1, -1, +1],
        [+1, +1, +1, -1, -1],
        [-1, -1, -1, +1, -1],
        [+1, -1, -1, +1, +1],
        [-1, +1, -1, +1, +1],
        [+1, +1, -1, +1, -1],
        [-1, -1, +1, +1, +1],
        [+1, -1, +1, +1, -1],
        [-1, +1, +1, +1, -1],
        [+1, +1, +1, +1, +1],
    ],
    dtype=float,
)

#: hand values of alpha.  Rotatable: 32^(1/4) = 2.378414, 16^(1/4) = 2.
#: Orthogonal, alpha^2 = (sqrt(F N) - F) / 2 with N = F + 10 + n_c:
#:   F = 32, n_c = 8:  N = 50, sqrt(1600) = 40, alpha^2 = 4,  alpha = 2
#:   F = 16, n_c = 10: N = 36, sqrt(576) = 24,  alpha^2 = 4,  alpha = 2
#:   F = 32, n_c = 6:  N = 48, sqrt(1536) = 39.191836, alpha^2 = 3.595918, alpha = 1.896290
#:   F = 16, n_c = 6:  N = 32, sqrt(512) = 22.627417,  alpha^2 = 3.313708, alpha = 1.820359
HAND_ALPHA = [
    ("full", "rotatable", 6, 2.378414),
    ("half", "rotatable", 6, 2.0),
    ("full", "face-centred", 6, 1.0),
    ("half", "face-centered", 6, 1.0),
    ("full", "orthogonal", 8, 2.0),
    ("half", "orthogonal", 10, 2.0),
    ("full", "orthogonal", 6, 1.896290),
    ("half", "orthogonal", 6, 1.820359),
]


def coded(design):
    return coded_factors(design).to_numpy()


def quadratic_matrix(x):
    """Intercept, mains, two-factor interactions and squares (test-local, not bpmpipe's)."""
    k = x.shape[1]
    pairs = list(itertools.combinations(range(k), 2))
    columns = [np.ones(len(x))] + [x[:, i] for i in range(k)]
    columns += [x[:, i] * x[:, j] for i, j in pairs] + [x[:, i] ** 2 for i in range(k)]
    return np.column_stack(columns)


@pytest.mark.parametrize(("fraction", "rule", "n_c", "alpha"), HAND_ALPHA)
def test_five_factor_tables_by_hand(fraction, rule, n_c, alpha):
    design = central_composite(FIVE, fraction=fraction, alpha=rule, center_points=n_c)
    n_fact = 32 if fraction == "full" else 16
    x = coded(design)
    assert len(design) == n_fact + 10 + n_c
    assert list(design["point_type"]) == ["factorial"] * n_fact + ["axial"] * 10 + ["centre"] * n_c
    # axial block: -alpha, +alpha on factor A, then B, ...
    expected_axial = np.zeros((10, 5))
    for j in range(5):
        expected_axial[2 * j, j] = -alpha
        expected_axial[2 * j + 1, j] = alpha
    np.testing.assert_allclose(x[n_fact:n_fact + 10], expected_axial, atol=5e-7)
    np.testing.assert_array_equal(x[n_fact + 10:], np.zeros((n_c, 5)))
    if fraction == "half":
        np.testing.assert_array_equal(x[:16], HALF_FRACTION)
    else:
        # Yates order: in run r (0-based) factor j is +1 exactly when bit j of r is set
        bits = (np.arange(32)[:, None] >> np.arange(5)[None, :]) & 1
        np.testing.assert_array_equal(x[:32], 2.0 * bits - 1.0)


def test_columns_ids_and_order():
    design = central_composite(FIVE, fraction="half", alpha="face-centred", center_points=3)
    names = list(FIVE)
    assert list(design.columns) == (
        ["run_id", "point_type"] + [coded_column(n) for n in names] + names
    )
    assert list(design["run_id"]) == (
        [f"f{i:02d}" for i in range(1, 17)] + [f"a{i:02d}" for i in range(1, 11)]
        + ["c01", "c02", "c03"]
    )
    assert design["run_id"].is_unique


def test_run_ids_widen_past_99_runs():
    seven = {f"x{i}": (0.0, 1.0) for i in range(7)}
    ids = central_composite(seven, alpha="face-centred", center_points=1)["run_id"]
    assert ids.iloc[0] == "f001" and ids.iloc[127] == "f128" and ids.iloc[128] == "a01"


def test_half_fraction_generator_and_resolution_five():
    core = factorial_core(5, "half")
    np.testing.assert_array_equal(core[:, 4], core[:, :4].prod(axis=1))  # E = ABCD
    # mains and two-factor interactions of a resolution V core: 1 + 5 + 10 = 16 columns
    # on 16 runs, mutually orthogonal, so none is aliased with another
    columns = [np.ones(16)] + [core[:, i] for i in range(5)]
    columns += [core[:, i] * core[:, j] for i, j in itertools.combinations(range(5), 2)]
    model = np.column_stack(columns)
    np.testing.assert_array_equal(model.T @ model, 16 * np.eye(16))


def test_full_core_matches_pydoe3_rows():
    for k in (2, 3, 5):
        mine = factorial_core(k, "full")
        theirs = ccdesign(k, center=(0, 0), face="ccf")[: 2**k]
        assert sorted(map(tuple, mine)) == sorted(map(tuple, theirs))


@pytest.mark.parametrize(("rule", "face"), [("rotatable", "ccc"), ("face-centred", "ccf")])
def test_full_design_matches_pydoe3_ccdesign(rule, face):
    # pyDOE3 puts centre points in two blocks: center=(0, 4) gives four, after the axials
    factors = {"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)}
    mine = coded(central_composite(factors, alpha=rule, center_points=4))
    kwargs = {"alpha": "r"} if rule == "rotatable" else {}
    theirs = ccdesign(3, center=(0, 4), face=face, **kwargs)
    np.testing.assert_allclose(np.array(sorted(map(tuple, mine))),
                               np.array(sorted(map(tuple, theirs))), atol=1e-12)


@pytest.mark.parametrize("fraction", ["full", "half"])
@pytest.mark.parametrize("n_c", [1, 4, 7])
def test_orthogonal_alpha_makes_quadratic_columns_orthogonal(fraction, n_c):
    x = coded(central_composite(FIVE, fraction=fraction, alpha="orthogonal", center_points=n_c,
                                levels="axial"))
    squares = x**2 - (x**2).mean(axis=0)
    cross = squares.T @ squares
    np.testing.assert_allclose(cross - np.diag(np.diag(cross)), 0.0, atol=1e-9)


@pytest.mark.parametrize("fraction", ["full", "half"])
def test_rotatable_alpha_gives_equal_variance_at_equal_radius(fraction):
    x = coded(central_composite(FIVE, fraction=fraction, alpha="rotatable", center_points=4,
                                levels="axial"))
    inverse = np.linalg.inv(quadratic_matrix(x).T @ quadratic_matrix(x))
    directions = np.random.default_rng(3).normal(size=(20, 5))
    points = 1.5 * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    rows = quadratic_matrix(points)
    variance = np.einsum("ij,jk,ik->i", rows, inverse, rows)
    np.testing.assert_allclose(variance, variance[0], rtol=1e-9)


def test_axial_distance_formulas():
    assert axial_distance("rotatable", n_factors=5, n_factorial=32, n_centre=0) == pytest.approx(
        2.3784142300054421, rel=1e-15
    )
    # orthogonal with the same numbers as the hand table
    assert axial_distance("orthogonal", n_factors=5, n_factorial=32, n_centre=6) == pytest.approx(
        1.896290, abs=1e-6
    )
    assert axial_distance("face-centered", n_factors=5, n_factorial=16, n_centre=6) == 1.0


def test_levels_factorial_versus_axial():
    factors = {"a": (10.0, 20.0), "b": (0.0, 4.0)}  # rotatable alpha = 4^(1/4) = sqrt(2)
    root2 = np.sqrt(2.0)
    as_unit = central_composite(factors, alpha="rotatable", center_points=1, levels="factorial")
    as_axial = central_composite(factors, alpha="rotatable", center_points=1, levels="axial")
    # factorial convention: +/-1 at 10 and 20, axial points at 15 -/+ 5 sqrt(2)
    assert sorted(set(as_unit.loc[as_unit.point_type == "factorial", "a"])) == [10.0, 20.0]
    np.testing.assert_allclose(as_unit.loc[as_unit.point_type == "axial", "a"].iloc[:2],
                               [15 - 5 * root2, 15 + 5 * root2])
    # axial convention: -/+alpha at 10 and 20, factorial points at 15 -/+ 5/sqrt(2)
    np.testing.assert_allclose(as_axial.loc[as_axial.point_type == "axial", "a"].iloc[:2],
                               [10.0, 20.0])
    np.testing.assert_allclose(
        sorted(set(as_axial.loc[as_axial.point_type == "factorial", "a"])),
        [15 - 5 / root2, 15 + 5 / root2],
    )
    for design in (as_unit, as_axial):
        assert (design.loc[design.point_type == "centre", ["a", "b"]].to_numpy() == [15, 2]).all()


def test_zero_centre_points_allowed():
    design = central_composite(FIVE, fraction="half", center_points=0, levels="axial")
    assert len(design) == 26 and "centre" not in set(design["point_type"])


def test_axial_point_outside_parameter_range_is_rejected():
    factors = dict(FIVE, **{"bond.friction_angle": (0.0, 60.0)})
    with pytest.raises(InputError) as info:
        central_composite(factors, fraction="half", center_points=2)  # axial at -30 deg
    assert info.value.parameter == "bond.friction_angle"
    assert info.value.value == pytest.approx(-30.0)
    assert "run a07" in str(info.value) and "levels='axial'" in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"factors": {"a": (1.0, 1.0), "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"a": (2.0, 1.0), "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"a": None, "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"a": (1.0,), "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"a": (0.0, float("nan")), "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"a": ("0", "1"), "b": (0.0, 1.0)}}, "factors['a']"),
        ({"factors": {"seed": (0.0, 1.0), "b": (0.0, 1.0)}}, "factors['seed']"),
        ({"factors": [("a", (0, 1))]}, "factors"),
        ({"factors": {"a": (0.0, 1.0)}}, "number of factors"),
        ({"fraction": "quarter"}, "fraction"),
        ({"factors": {c: (0.0, 1.0) for c in "abcd"}, "fraction": "half"}, "fraction"),
        ({"alpha": "spherical"}, "alpha"),
        ({"center_points": -1}, "center_points"),
        ({"center_points": 2.0}, "center_points"),
        ({"center_points": True}, "center_points"),
        ({"levels": "extremes"}, "levels"),
    ],
)
def test_bad_input_names_parameter_and_value(kwargs, parameter):
    arguments = {"factors": FIVE, "center_points": 2, "levels": "axial"} | kwargs
    factors = arguments.pop("factors")
    with pytest.raises(InputError) as info:
        central_composite(factors, **arguments)
    assert info.value.parameter == parameter
    assert parameter in str(info.value) and info.value.allowed in str(info.value)


def test_seeds_common_packing_with_a_centre_run_and_fresh_centre_seeds():
    design = assign_seeds(central_composite(FIVE, fraction="half", center_points=4,
                                            levels="axial"), base_seed=1000)
    non_centre = design.loc[design.point_type != "centre", "seed"]
    assert (non_centre == 1000).all()
    assert list(design.loc[design.point_type == "centre", "seed"]) == [1000, 1001, 1002, 1003]
    assert design["seed"].dtype == np.int64


@pytest.mark.parametrize("blocks", [2, 3])
def test_seeds_blocks_keep_the_factorial_core_and_each_axial_pair_on_one_packing(blocks):
    design = assign_seeds(central_composite(FIVE, fraction="half", center_points=6,
                                            levels="axial"), base_seed=10, blocks=blocks)
    coded = design[[c for c in design.columns if c.startswith("coded.")]].to_numpy()
    factorial = design.point_type == "factorial"
    assert (design.loc[factorial, "seed"] == 10).all()
    axial = design[design.point_type == "axial"]
    axis = np.argmax(np.abs(coded[design.point_type == "axial"]), axis=1)
    for i in range(len(FIVE)):
        pair = axial["seed"].to_numpy()[axis == i]
        assert len(set(pair)) == 1 and pair[0] == 11 + i % (blocks - 1)
    centre = list(design.loc[design.point_type == "centre", "seed"])
    # one centre run on every block packing, the rest each on a fresh seed
    assert centre == list(range(10, 10 + blocks)) + list(range(10 + blocks, 16))


@pytest.mark.parametrize("blocks, centre", [(0, 4), (7, 6), (4, 3), (2.0, 4)])
def test_seeds_bad_blocks_named(blocks, centre):
    design = central_composite(FIVE, fraction="half", center_points=centre, levels="axial")
    with pytest.raises(InputError, match="blocks") as info:
        assign_seeds(design, base_seed=1, blocks=blocks)
    assert info.value.value == blocks


def test_seeds_shared_when_centre_replicate_seeds_off():
    design = central_composite(FIVE, fraction="half", center_points=3, levels="axial")
    seeded = assign_seeds(design, base_seed=7, centre_replicate_seeds=False)
    assert (seeded["seed"] == 7).all()
    assert "seed" not in design.columns  # the input is not modified


@pytest.mark.parametrize("seed", [-1, 2.5, True, 2**32])
def test_seeds_bad_base_seed(seed):
    design = central_composite(FIVE, fraction="half", center_points=3, levels="axial")
    with pytest.raises(InputError, match="base_seed"):
        assign_seeds(design, base_seed=seed)
