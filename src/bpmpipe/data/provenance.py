"""Provenance recorded with every run: versions, git commit, host, config hash, and the
SLURM job it ran in (if any)."""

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

    Under SLURM the record also holds ``slurm_job_id`` and ``slurm_ntasks`` (the job's
    ``SLURM_JOB_ID`` and ``SLURM_NTASKS``), so a run file says which cluster job made it
    and how many tasks that job was given (tests/slurm compares them with ``ranks``).
    """
    record = {
        "bpmpipe_version": bpmpipe.__version__,
        "git_commit": git_commit(),
        "config_hash": config_hash(params),
        "seed": int(seed),
        "ranks": int(ranks),
        "host": socket.gethostname(),
        "python": platform.python_version(),
        "numpy_version": np.__version__,
        "numba_version": numba.__version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    for key, variable in (("slurm_job_id", "SLURM_JOB_ID"), ("slurm_ntasks", "SLURM_NTASKS")):
        if os.environ.get(variable):
            record[key] = os.environ[variable]
    return record
