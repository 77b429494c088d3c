"""A serial ``bpmpipe`` needs no mpi4py (an optional dependency): it is imported only
under an MPI launcher that started more than one rank."""

import json
import os
import subprocess
import sys

import pytest

from bpmpipe.cli.ranks import RANK_VARIABLES, SIZE_VARIABLES, launched_by_mpi

#: makes mpi4py unimportable: ``import`` fails on a module that is None in sys.modules
HIDE_MPI4PY = "import sys; sys.modules['mpi4py'] = None; sys.modules['mpi4py.MPI'] = None"
#: ``bpmpipe`` without mpi4py
WITHOUT_MPI4PY = HIDE_MPI4PY + "; from bpmpipe.cli import main; sys.exit(main(sys.argv[1:]))"


def bpmpipe_without_mpi4py(*args):
    # a plain start, even if the tests themselves run under a launcher
    env = {k: v for k, v in os.environ.items() if k not in SIZE_VARIABLES + RANK_VARIABLES}
    return subprocess.run([sys.executable, "-c", WITHOUT_MPI4PY, *args], capture_output=True,
                          text=True, env=env, timeout=600)


def test_the_shim_really_hides_mpi4py():
    for module in ("mpi4py", "mpi4py.MPI"):
        done = subprocess.run([sys.executable, "-c", f"{HIDE_MPI4PY}; import {module}"],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 1 and f"import of {module} halted" in done.stderr


def test_ucs_help_genesis_and_a_serial_ucs_run_without_mpi4py(tmp_path):
    assert bpmpipe_without_mpi4py("ucs", "--help").returncode == 0
    specimen = tmp_path / "specimen.nc"
    small = ["--set", "specimen.resolution=6", "--quiet"]
    done = bpmpipe_without_mpi4py("genesis", "--seed", "2", "--out", specimen, "--json", *small)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["particles"] > 0
    done = bpmpipe_without_mpi4py("ucs", "--specimen", specimen, "--json", *small,
                                  "--set", "bond.tensile_strength=1.2e8")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["ranks"] == 1
    bad = bpmpipe_without_mpi4py("ucs", "--specimen", specimen, "--decomposition", "1x1x2")
    assert bad.returncode == 2
    assert bad.stderr.strip() == ("bpmpipe ucs: error: --decomposition = '1x1x2' is not "
                                  "allowed: px*py*pz must equal the number of ranks (1)")


@pytest.mark.parametrize(("environment", "launched"), [
    ({}, False),
    ({"PMI_SIZE": "1", "PMI_RANK": "0"}, False),
    ({"PMI_SIZE": "2", "PMI_RANK": "1"}, True),
    ({"OMPI_COMM_WORLD_SIZE": "4"}, True),
    ({"PMIX_RANK": "0"}, True),
])
def test_an_mpi_launcher_is_recognised_by_its_environment(monkeypatch, environment, launched):
    for name in SIZE_VARIABLES + RANK_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    for name, value in environment.items():
        monkeypatch.setenv(name, value)
    assert launched_by_mpi() is launched
