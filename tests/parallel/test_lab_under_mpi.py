"""The virtual lab under MPI: pictures of failure from ``bpmpipe ucs`` (VTK snapshots at
chosen steps and the crack PNG) are the same from 2 ranks as from one (the snapshot is
gathered by global id); the tests that are not domain-decomposed refuse 2 ranks."""

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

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
    last = ET.parse(folder / "vtk" / files[-1]).getroot()
    modes = next(a for a in last.iter("DataArray") if a.get("Name") == "break_mode")
    assert {"1", "2"} & set(modes.text.split()), "the final snapshot shows broken bonds"
    assert (folder / "cracks.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_two_ranks_write_the_same_snapshots_as_one(serial, specimen_file, tmp_path):
    folder, files = serial
    assert ucs_with_pictures(specimen_file, tmp_path, ranks=2) == files
    for name in files:
        assert (tmp_path / "vtk" / name).read_text() == (folder / "vtk" / name).read_text(), name


@pytest.mark.parametrize("command", [["bts", "--out", "run.nc"],
                                     ["triaxial", "--out", "run.nc"],
                                     ["envelope", "--confining", "1e6", "5e6"]])
def test_tests_that_are_not_decomposed_refuse_more_than_one_rank(tmp_path, command):
    done = subprocess.run([str(MPIEXEC), "-n", "2", str(BPMPIPE), *command, "--quiet"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 2
    assert "mpiexec -n" in done.stderr and "runs on 1 rank" in done.stderr
    assert list(tmp_path.iterdir()) == []
