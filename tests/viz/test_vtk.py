"""VTK output: a well-formed binary UnstructuredGrid with particles as vertices and every
bond as a line, broken bonds carrying their break mode (also after the model has dropped
them from its bond list), and a ParaView collection of the snapshots."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from bpmpipe.dem.bonds import BondedPairs
from bpmpipe.dem.constants import BOND_BROKEN, BREAK_SHEAR, BREAK_TENSION
from bpmpipe.dem.model import Laws, Model
from bpmpipe.dem.state import Particles
from bpmpipe.viz.vtk import VTK_LINE, VTK_VERTEX, VtkSeries, read_vtu, write_vtu


def chain_model():
    """Four touching balls in a row, bonded 0-1, 1-2, 2-3; 1-2 broke in tension and
    2-3 in shear, and 2-3 has been pruned from the bond list."""
    pos = np.array([[0.0, 0, 0], [0.002, 0, 0], [0.004, 0, 0], [0.006, 0, 0]])
    particles = Particles.from_spheres(pos, np.full(4, 0.001), 2650.0)
    bonds = BondedPairs.install([0, 1, 2], [1, 2, 3], particles.pos, particles.radius,
                                particles.gid, 1e8, 1e8)
    laws = Laws(bond_modulus=1e10, bond_ratio=2.5, radius_multiplier=1.0, moment_factor=1.0,
                tan_friction=0.5, contact_modulus=1e10, contact_ratio=2.5, friction=0.5,
                damping=0.0)
    model = Model(particles, bonds, laws)
    model.bonds.state[1:] = BOND_BROKEN
    model.bonds = model.bonds.subset(np.array([True, True, False]))
    for a, b, mode in ((1, 2, BREAK_TENSION), (2, 3, BREAK_SHEAR)):
        model.breaks.step.append(10)
        model.breaks.gid_a.append(a)
        model.breaks.gid_b.append(b)
        model.breaks.mode.append(mode)
        model.breaks.position.append(0.5 * (pos[a] + pos[b]))
    return model


def test_vtu_holds_particles_and_every_bond_with_its_break_mode(tmp_path):
    model = chain_model()
    write_vtu(tmp_path / "chain.vtu", model)
    root = ET.parse(tmp_path / "chain.vtu").getroot()
    piece = root.find(".//Piece")
    assert root.get("type") == "UnstructuredGrid"
    assert (int(piece.get("NumberOfPoints")), int(piece.get("NumberOfCells"))) == (4, 7)
    assert {a.get("format") for a in root.iter("DataArray")} == {"binary"}
    a = read_vtu(tmp_path / "chain.vtu")
    np.testing.assert_array_equal(a["cell_type"], [VTK_VERTEX] * 4 + [VTK_LINE] * 3)
    np.testing.assert_array_equal(a["lines"], [[0, 1], [1, 2], [2, 3]])
    np.testing.assert_array_equal(a["kind"], [0] * 4 + [1] * 3)
    np.testing.assert_array_equal(a["bond_state"], [-1] * 4 + [1, 0, 0])
    np.testing.assert_array_equal(a["break_mode"], [-1] * 4 + [0, BREAK_TENSION, BREAK_SHEAR])
    np.testing.assert_array_equal(a["position"], model.particles.pos)
    np.testing.assert_array_equal(a["gid"], [0, 1, 2, 3])
    np.testing.assert_allclose(a["radius"], 0.001)
    assert a["velocity"].shape == (4, 3)


def test_vtu_of_a_model_without_bonds(tmp_path):
    model = chain_model()
    model.bonds = model.bonds.subset(np.zeros(len(model.bonds.state), bool))
    model.breaks = type(model.breaks).empty()
    write_vtu(tmp_path / "loose.vtu", model)
    a = read_vtu(tmp_path / "loose.vtu")
    np.testing.assert_array_equal(a["cell_type"], [VTK_VERTEX] * 4)
    assert a["lines"].shape == (0, 2)


def test_vtu_bytes_do_not_depend_on_the_write(tmp_path):
    model = chain_model()
    write_vtu(tmp_path / "a.vtu", model)
    write_vtu(tmp_path / "b.vtu", model)
    assert (tmp_path / "a.vtu").read_bytes() == (tmp_path / "b.vtu").read_bytes()


def test_series_writes_snapshots_every_n_steps_and_a_collection(tmp_path):
    model = chain_model()
    series = VtkSeries(tmp_path, "test", every=100)
    for step in (40, 80, 120, 160, 240):
        model.step_count = step
        model.time = step * 1e-7
        series(model)
    series.write(model)  # the final state, already written at this step
    pvd = ET.parse(tmp_path / "test.pvd").getroot()
    entries = [(float(d.get("timestep")), d.get("file")) for d in pvd.iter("DataSet")]
    assert [f for _, f in entries] == ["test_00000040.vtu", "test_00000160.vtu",
                                       "test_00000240.vtu"]
    assert entries[1][0] == pytest.approx(160e-7)
    for _, name in entries:
        ET.parse(tmp_path / name)


def test_series_writes_the_first_sample_at_or_after_each_chosen_step(tmp_path):
    model = chain_model()
    series = VtkSeries(tmp_path, "test", at_steps=(150, 100, 155))
    for step in (40, 80, 120, 160, 200):
        model.step_count = step
        series(model)
    files = [d.get("file") for d in ET.parse(tmp_path / "test.pvd").getroot().iter("DataSet")]
    assert files == ["test_00000040.vtu", "test_00000120.vtu", "test_00000160.vtu"]
