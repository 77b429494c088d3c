"""Restart files and failure behaviour of serial and MPI runs.

A run stopped at step K (here by ``test.max_strain``, as a killed job stops at its last
restart) and resumed, with the same or another rank count, must end with the same curve
as the uninterrupted run, bit for bit.  Bad decompositions are refused before any
stepping; a missing or truncated restart file is refused without touching the output;
a rank that dies takes the whole job down promptly.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bpmpipe.data.runfile import read_run

pytestmark = pytest.mark.mpi

BPMPIPE = Path(sys.executable).with_name("bpmpipe")
MPIEXEC = Path(sys.executable).with_name("mpiexec")
FAST = ["--set", "test.strain_per_step=4e-7", "--set", "test.sample_every=10", "--quiet"]


def ucs(*args, ranks=None, timeout=900):
    cmd = [str(BPMPIPE), "ucs", *args]
    if ranks:
        cmd = [str(MPIEXEC), "-n", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def uninterrupted(specimen_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("full") / "run.nc"
    done = ucs("--specimen", str(specimen_file), "--out", str(out), *FAST)
    assert done.returncode == 0, done.stderr
    return read_run(out)


@pytest.fixture(scope="module")
def restart_file(specimen_file, tmp_path_factory):
    folder = tmp_path_factory.mktemp("stopped")
    restart = folder / "restart.nc"
    done = ucs("--specimen", str(specimen_file), "--out", str(folder / "part.nc"),
               "--restart", str(restart), "--set", "test.restart_every=1000",
               "--set", "test.max_strain=0.0015", *FAST)
    assert done.returncode == 0, done.stderr
    return restart


def assert_same_run(a, b):
    names = [v for v in a.data_vars if v.startswith(("curve_", "break_"))]
    assert names
    for name in names:
        np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


@pytest.mark.parametrize("ranks", [None, 2, 3])
def test_resumed_run_equals_uninterrupted_run(uninterrupted, restart_file, tmp_path, ranks):
    out = tmp_path / "resumed.nc"
    done = ucs("--resume", str(restart_file), "--out", str(out), *FAST, ranks=ranks)
    assert done.returncode == 0, done.stderr
    resumed = read_run(out)
    assert_same_run(uninterrupted, resumed)
    assert resumed.attrs["ranks"] == (ranks or 1)


@pytest.mark.parametrize("content", [None, "truncated"])
def test_missing_or_truncated_restart_is_refused_and_nothing_overwritten(
        restart_file, tmp_path, content):
    bad = tmp_path / "restart.nc"
    if content == "truncated":
        data = restart_file.read_bytes()
        bad.write_bytes(data[: len(data) // 2])
    out = tmp_path / "run.nc"
    out.write_text("an earlier result")
    done = ucs("--resume", str(bad), "--out", str(out), *FAST)
    assert done.returncode == 2
    assert "restart file" in done.stderr and str(bad) in done.stderr
    assert out.read_text() == "an earlier result"


def test_decomposition_not_matching_the_rank_count_is_refused(specimen_file, tmp_path):
    out = tmp_path / "run.nc"
    done = ucs("--specimen", str(specimen_file), "--out", str(out),
               "--decomposition", "1x1x3", *FAST, ranks=2, timeout=120)
    assert done.returncode != 0
    assert "--decomposition = '1x1x3'" in done.stderr and "ranks (2)" in done.stderr
    assert not out.exists()


def test_more_ranks_than_the_specimen_can_be_split_into_is_refused(specimen_file, tmp_path):
    out = tmp_path / "run.nc"
    done = ucs("--specimen", str(specimen_file), "--out", str(out),
               "--decomposition", "5x1x1", *FAST, ranks=5, timeout=300)
    assert done.returncode != 0
    assert "ranks = 5" in done.stderr and "sub-domains fit across it" in done.stderr
    assert not out.exists()


def _rank_pids(marker):
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        text = b" ".join(cmd).decode(errors="replace")
        if marker in text and "mpiexec" not in text and "hydra" not in text:
            pids.append(int(entry.name))
    return pids


def test_a_rank_that_dies_ends_the_whole_run_promptly(specimen_file, tmp_path):
    out = tmp_path / "never.nc"
    cmd = [str(MPIEXEC), "-n", "2", str(BPMPIPE), "ucs", "--specimen", str(specimen_file),
           "--out", str(out), "--set", "test.strain_per_step=1e-8", "--quiet"]
    job = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        pids = []
        while len(pids) < 2 and time.monotonic() < deadline:
            time.sleep(0.5)
            pids = _rank_pids(str(out))
        assert len(pids) == 2, "the two ranks did not start"
        time.sleep(3.0)
        os.kill(pids[-1], signal.SIGKILL)
        killed = time.monotonic()
        job.wait(timeout=60)
        assert time.monotonic() - killed < 60
        assert job.returncode != 0
        assert not out.exists()
    finally:
        if job.poll() is None:
            job.kill()
            job.wait()
