"""The numba cache is warmed by one process before many start (docs/design.md §6): after
``bpmpipe warmup`` in an empty cache, a genesis and a 2-rank UCS run add nothing to
the cache, so no two processes ever compile into it at once."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.mpi

BIN = Path(sys.executable).parent


def cache_files(folder):
    return sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())


def test_warmup_fills_the_cache_that_genesis_and_mpi_ranks_then_only_read(tmp_path):
    cache = tmp_path / "numba_cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}

    def run(*cmd):
        done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                              env=env, timeout=600)
        assert done.returncode == 0, done.stderr
        return done

    run(BIN / "bpmpipe", "warmup", "--json")
    warmed = cache_files(cache)
    assert warmed
    specimen = tmp_path / "specimen.nc"
    run(BIN / "bpmpipe", "genesis", "--set", "specimen.resolution=6", "--out", specimen,
        "--quiet")
    run(BIN / "mpiexec", "-n", "2", BIN / "bpmpipe", "ucs", "--specimen", specimen,
        "--set", "test.strain_per_step=4e-7", "--set", "test.sample_every=10", "--quiet")
    assert cache_files(cache) == warmed
