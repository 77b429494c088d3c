"""The LAMMPS side of the benchmark comparison (bpmpipe.bench_lammps): the data and input
writer on a tiny packing, and (with the optional ``lammps`` module) a 10-step run whose
bond count must be bpmpipe's."""

import importlib.util
import math

import numpy as np
import pytest

from bpmpipe.bench import BENCH, bench_model, read_packing
from bpmpipe.bench_lammps import (
    BOTTOM,
    TOP,
    bond_coefficients,
    pool_bond_types,
    time_lammps,
    write_lammps_case,
)


@pytest.fixture
def tiny_packing(tmp_path):
    """A 4 x 4 x 6 lattice of spheres spaced 1.9 mm with radii in [0.93, 0.96] mm: some
    neighbours overlap (bonded, by at most 1 % of R_A + R_B), some do not."""
    rng = np.random.default_rng(7)
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(4), np.arange(6), indexing="ij"),
                    axis=-1).reshape(-1, 3)
    pos = grid * 1.9e-3 + rng.uniform(-1e-5, 1e-5, grid.shape)
    radius = rng.uniform(0.93e-3, 0.96e-3, len(grid))
    path = tmp_path / "tiny.txt"
    np.savetxt(path, np.column_stack([pos, radius]), header="x y z r")
    return path


def _section(text, name):
    """The non-empty lines of a data-file section."""
    lines = text.split(f"\n{name}")[1].split("\n\n", 2)[1]
    return [line for line in lines.splitlines() if line.strip()]


def test_writer_matches_bpmpipe_model(tiny_packing, tmp_path):
    case = write_lammps_case(tiny_packing, tmp_path / "case")
    model = bench_model(*read_packing(tiny_packing))
    n, m = len(model.particles.radius), model.bonds.count
    assert 20 < m < 200  # of the 224 lattice neighbours, some bonded and some not
    data = (tmp_path / "case" / "bench.data").read_text()
    atoms, bonds = _section(data, "Atoms"), _section(data, "Bonds")
    assert case["atoms"] == len(atoms) == n
    assert case["bonds"] == len(bonds) == m
    assert f"{n} atoms" in data and f"{m} bonds" in data
    assert case["bond_types"] == m  # one type per bond by default
    coeffs = (tmp_path / "case" / "bond_coeffs.in").read_text().splitlines()
    assert len(coeffs) == m and all(c.startswith("bond_coeff ") for c in coeffs)
    # the platen layers are bpmpipe's driven particles
    types = np.array([int(line.split()[2]) for line in atoms])
    assert (np.count_nonzero(types == BOTTOM) + np.count_nonzero(types == TOP)
            == np.count_nonzero(model.particles.driven))
    # every bond joins two distinct atoms with centre distance < R_A + R_B
    rows = {int(line.split()[0]): [float(v) for v in line.split()[3:]] for line in atoms}
    for line in bonds:
        _, _, i, j = map(int, line.split())
        di, dj = rows[i], rows[j]
        dist = math.dist(di[2:], dj[2:])
        assert i != j and dist < 0.5 * (di[0] + dj[0])
    script = (tmp_path / "case" / "in.bench").read_text()
    assert "bond_style bpm/rotational overlay/pair yes" in script
    assert f"timestep {BENCH['dt']!r}" in script
    assert "overlay/pair no" in (tmp_path / "case" / "in.bench_bonds_only").read_text()


def test_bond_coefficients_and_pooling():
    radius = np.array([1.0e-3, 0.5e-3, 0.8e-3])
    a, b = np.array([0, 0]), np.array([1, 2])
    c = bond_coefficients(radius, a, b)
    r, length = 0.5e-3, 1.5e-3
    assert c[0, 0] == pytest.approx(10e9 * math.pi * r**2 / length)  # K_r = E A / L
    assert c[0, 1] == pytest.approx(c[0, 0] / 2.5)  # K_s
    assert c[0, 3] == pytest.approx(10e9 * math.pi * r**4 / 4 / length)  # K_b = E I / L
    assert c[0, 4] == pytest.approx(100e6 * math.pi * r**2)  # F_rc = sigma_c A
    assert np.all(c[:, 8:] == 0.0)  # no bond damping
    types, table = pool_bond_types(radius, a, b, c, 1)
    assert list(types) == [1, 1] and np.allclose(table[0], c.mean(axis=0))
    types, table = pool_bond_types(radius, a, b, c, 0)
    assert list(types) == [1, 2] and np.array_equal(table, c)


@pytest.mark.skipif(importlib.util.find_spec("lammps") is None,
                    reason="the lammps module is not installed (optional extra 'bench')")
def test_lammps_run_keeps_bpmpipe_bond_count(tiny_packing, tmp_path):
    case = write_lammps_case(tiny_packing, tmp_path / "case")
    model = bench_model(*read_packing(tiny_packing))
    for script in (case["input"], case["input_bonds_only"]):
        fig = time_lammps(script, 10)
        assert fig["particles"] == len(model.particles.radius)
        assert fig["bonds"] == model.bonds.count
        assert fig["bonds_broken"] == 0
        assert fig["particle_steps_per_s"] > 0
