"""Provenance recorded with every run: versions, git commit, host, the machine's SIMD
class, config hash, and the SLURM job it ran in (if any)."""

import hashlib
import json
import os
import platform
import socket
import subprocess
from datetime import UTC, datetime
from pathlib import Path

import numba
import numpy as np

import bpmpipe


def config_hash(params: dict) -> str:
    """SHA-256 (first 16 hex digits) of a parameter mapping in canonical JSON form."""
    text = json.dumps(params, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def simd_class() -> str:
    """The machine class whose runs are bit-identical: ``<machine>-<level>``.

    numpy runs its float64 ``sin``/``cos`` (and other transcendental loops) with Intel's
    SVML where it finds AVX-512 (``AVX512_SKX``) and with the C library elsewhere, and
    OpenBLAS picks its kernels by the same CPU generation; their last bits differ, and a
    DEM grows a last-bit difference into another packing.  So the level is ``avx512``,
    ``avx2`` or ``baseline`` as numpy dispatches on this machine (docs/design.md §10).
    """
    from numpy._core._multiarray_umath import __cpu_features__ as features

    level = ("avx512" if features.get("AVX512_SKX") else
             "avx2" if features.get("AVX2") else "baseline")
    return f"{platform.machine()}-{level}"


def git_commit() -> str:
    """Commit of the bpmpipe source tree, with ``+dirty`` if it has local changes."""
    src = Path(bpmpipe.__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(src), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(src), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def provenance(params: dict, *, seed: int, ranks: int = 1) -> dict[str, object]:
    """Attributes that say where a result came from.

    Parameters
    ----------
    params : dict
        Every parameter of the run (flat, dotted keys).
    seed : int
        The packing seed of the specimen.
    ranks : int
        MPI ranks the run used (``COMM_WORLD.size`` of a decomposed run).

    Under SLURM the record also holds ``slurm_job_id`` (``SLURM_JOB_ID``) and
    ``slurm_ntasks``, the tasks of that job (:func:`slurm_ntasks`), so a run file says
    which cluster job made it and how many tasks it was given (tests/slurm compares
    them with ``ranks``).
    """
    record = {
        "bpmpipe_version": bpmpipe.__version__,
        "git_commit": git_commit(),
        "config_hash": config_hash(params),
        "seed": int(seed),
        "ranks": int(ranks),
        "host": socket.gethostname(),
        "simd_class": simd_class(),
        "python": platform.python_version(),
        "numpy_version": np.__version__,
        "numba_version": numba.__version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    job_id = os.environ.get("SLURM_JOB_ID")
    if job_id:
        record["slurm_job_id"] = job_id
        record["slurm_ntasks"] = slurm_ntasks(job_id)
    return record


def slurm_ntasks(job_id: str) -> int:
    """Tasks of SLURM job ``job_id``: ``SLURM_NTASKS``, else ``scontrol``'s NumTasks, else -1.

    The Snakemake SLURM job step removes ``SLURM_NTASKS`` from its jobs' environment, so
    the job is asked for it (one ``scontrol show job`` per run file written).
    """
    if os.environ.get("SLURM_NTASKS", "").isdigit():
        return int(os.environ["SLURM_NTASKS"])
    try:
        text = subprocess.run(["scontrol", "show", "job", "--oneliner", job_id],
                              capture_output=True, text=True, timeout=20, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return -1
    for field in text.split():
        if field.startswith("NumTasks=") and field[9:].isdigit():
            return int(field[9:])
    return -1
