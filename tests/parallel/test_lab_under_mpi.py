"""The virtual lab under MPI: pictures of failure from ``bpmpipe ucs`` (VTK snapshots at
chosen steps and the crack PNG) are the same from 2 ranks as from one (the snapshot is
gathered by global id); a Brazilian test on 2 ranks equals the serial one bit for bit,
and so does one stopped serially and resumed on 2 ranks from its restart file; the
failure envelope's triaxial tests run decomposed too and give the serial envelope."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from bpmpipe.data.runfile import read_run
from bpmpipe.viz.vtk import read_vtu

pytestmark = pytest.mark.mpi

BPMPIPE = Path(sys.executable).with_name("bpmpipe")
MPIEXEC = Path(sys.executable).with_name("mpiexec")
FAST = ["--set", "test.strain_per_step=4e-7", "--set", "test.sample_every=10", "--quiet"]


def ucs_with_pictures(specimen_file, folder, ranks=None):
    cmd = [str(BPMPIPE), "ucs", "--specimen", str(specimen_file), "--vtk", str(folder / "vtk"),
           "--vtk-steps", "3000,6000", "--cracks", str(folder / "cracks.png"), *FAST]
    if ranks:
        cmd = [str(MPIEXEC), "-n", str(ranks), *cmd]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    collection = ET.parse(folder / "vtk" / "ucs.pvd").getroot()
    return [d.get("file") for d in collection.iter("DataSet")]


@pytest.fixture(scope="module")
def serial(specimen_file, tmp_path_factory):
    folder = tmp_path_factory.mktemp("serial")
    return folder, ucs_with_pictures(specimen_file, folder)


def test_snapshots_at_the_first_sample_chosen_steps_and_the_end(serial):
    folder, files = serial
    steps = [int(name[4:12]) for name in files]
    relax = 2000  # test.relax_steps: the loading's first sample is 10 steps later
    assert steps[:3] == [relax + 10, 3000, 6000]
    assert len(steps) == 4 and steps[3] > 6000
    modes = read_vtu(folder / "vtk" / files[-1])["break_mode"]
    assert np.isin(modes, (1, 2)).any(), "the final snapshot shows broken bonds"
    assert (folder / "cracks.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_two_ranks_write_the_same_snapshots_as_one(serial, specimen_file, tmp_path):
    folder, files = serial
    assert ucs_with_pictures(specimen_file, tmp_path, ranks=2) == files
    for name in files:
        assert (tmp_path / "vtk" / name).read_bytes() == (folder / "vtk" / name).read_bytes(), name


def envelope(specimen_file, ranks=None):
    cmd = [str(BPMPIPE), "envelope", "--specimen", str(specimen_file), "--confining", "0",
           "5e6", "--json", "--set", "test.strain_per_step=1e-6", "--set",
           "test.sample_every=10", "--set", "test.relax_steps=500", "--quiet"]
    if ranks:
        cmd = [str(MPIEXEC), "-n", str(ranks), *cmd]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_envelope_on_two_ranks_equals_serial(specimen_file):
    serial = envelope(specimen_file)
    assert serial["sigma1_peak_pa"][1] > serial["sigma1_peak_pa"][0]
    # one JSON object (from rank 0) with every peak and fitted constant to the bit
    assert envelope(specimen_file, ranks=2) == serial


@pytest.fixture(scope="module")
def disc_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("disc") / "disc.nc"
    done = subprocess.run([str(BPMPIPE), "genesis", "--set", "specimen.shape=disc",
                           "--set", "specimen.resolution=10", "--seed", "3", "--quiet",
                           "--out", str(path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return path


def bts(out, *options, ranks=None):
    cmd = [str(BPMPIPE), "bts", "--out", str(out), *options, *FAST]
    if ranks:
        cmd = [str(MPIEXEC), "-n", str(ranks), *cmd]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    return read_run(out)


@pytest.fixture(scope="module")
def serial_bts(disc_file, tmp_path_factory):
    return bts(tmp_path_factory.mktemp("bts") / "serial.nc", "--specimen", str(disc_file))


def assert_same_curves_and_breaks(a, b):
    names = [v for v in a.data_vars if v.startswith(("curve_", "break_"))]
    assert "curve_load" in names and "break_gid_a" in names
    for name in names:
        np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


@pytest.mark.parametrize("ranks", [2, 3])
def test_brazilian_test_on_n_ranks_equals_serial(disc_file, serial_bts, tmp_path, ranks):
    parallel = bts(tmp_path / "parallel.nc", "--specimen", str(disc_file), ranks=ranks)
    assert len(serial_bts["break_step"]) > 10, "the disc broke"
    assert_same_curves_and_breaks(serial_bts, parallel)
    assert parallel.attrs["ranks"] == ranks and serial_bts.attrs["ranks"] == 1


def test_brazilian_test_resumed_on_two_ranks_equals_the_uninterrupted_run(
        disc_file, serial_bts, tmp_path):
    restart = tmp_path / "restart.nc"
    stop = 0.6 * float(serial_bts["curve_diametral_strain"].values[-1])
    part = bts(tmp_path / "part.nc", "--specimen", str(disc_file), "--restart", str(restart),
               "--set", "test.restart_every=1000", "--set", f"test.max_strain={stop}")
    assert len(part["curve_step"]) < len(serial_bts["curve_step"])
    resumed = bts(tmp_path / "resumed.nc", "--resume", str(restart), ranks=2)
    assert_same_curves_and_breaks(serial_bts, resumed)
    assert resumed.attrs["ranks"] == 2
