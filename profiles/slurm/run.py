"""Start or resume the campaign under SLURM with one command (docs/slurm.md).

    .venv/bin/python profiles/slurm/run.py [SNAKEMAKE ARGS]

= cancel the SLURM jobs that a *killed* campaign of this folder left behind, then run
the campaign launcher, ``python -m bpmpipe.campaign run --workflow-profile
profiles/slurm [SNAKEMAKE ARGS]`` (one campaign per folder; a killed campaign's stale
Snakemake lock removed; docs/campaign.md).

Why: Ctrl-C (SIGINT) makes Snakemake cancel the jobs it submitted, but a Snakemake
killed by SIGKILL (the OOM killer, a lost login node, ``kill -9``) cannot: its jobs stay
queued or running and nobody waits for them.  A resumed campaign would submit the same
runs again beside them, both writing the same files.

Which jobs: those of this user whose name starts with ``bpmpipe_`` (the profile's
``slurm-jobname-prefix``) and whose working folder is this folder, and only if the
campaign launched here last was killed: the launcher's record
(``.snakemake/bpmpipe-campaign.lock``) says ``state: running`` while its ``flock`` is
free.  The flock is taken while cancelling, so no campaign can start here meanwhile, and a
campaign running here (flock held) is never touched: the launcher then refuses as usual.
Orphans are cancelled, not adopted: a cancelled run leaves no run file (``bpmpipe
simulate`` writes atomically) and Snakemake's ``rerun-incomplete`` reruns it.
"""

import fcntl
import getpass
import os
import subprocess
import sys
import time
from pathlib import Path

from bpmpipe.campaign.launch import LOCK_FILE, read_record

#: job-name prefix of this campaign's jobs (profiles/slurm/config.yaml)
JOB_PREFIX = "bpmpipe_"
#: this profile, as the launcher is given it (relative to the folder of the campaign)
PROFILE = os.path.relpath(Path(__file__).resolve().parent)


def campaign_jobs(folder):
    """(job id, name, state) of this user's jobs of the campaign in ``folder``."""
    out = subprocess.run(
        ["squeue", "-h", "-u", getpass.getuser(), "-o", "%i|%j|%T|%Z"],
        capture_output=True, text=True, check=True).stdout
    jobs = []
    for line in out.splitlines():
        job_id, name, state, workdir = line.split("|", 3)
        if name.startswith(JOB_PREFIX) and Path(workdir).resolve() == folder:
            jobs.append((job_id, name, state))
    return jobs


def cancel_orphans(folder=None, out=sys.stderr):
    """Cancel the jobs a killed campaign in ``folder`` left; return their ids."""
    folder = Path(folder or Path.cwd()).resolve()
    lock = folder / LOCK_FILE
    if not lock.exists():
        return []
    fd = os.open(lock, os.O_RDWR)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return []  # a campaign runs here: its jobs are its own (the launcher refuses)
        if read_record(lock).get("state") != "running":
            return []  # the last campaign ended by itself (it cancelled its jobs)
        jobs = [job for job in campaign_jobs(folder)
                if job[2] not in ("COMPLETED", "CANCELLED", "FAILED", "TIMEOUT")]
        if not jobs:
            return []
        ids = [job_id for job_id, _, _ in jobs]
        print(f"bpmpipe slurm: the last campaign here was killed; cancelling its "
              f"{len(ids)} orphaned SLURM job(s): "
              + ", ".join(f"{i} ({state})" for i, _, state in jobs), file=out, flush=True)
        subprocess.run(["scancel", *ids], check=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            left = {i for i, _, state in campaign_jobs(folder)
                    if state in ("PENDING", "RUNNING", "COMPLETING", "CONFIGURING",
                                 "SUSPENDED")}
            if not left & set(ids):
                break
            time.sleep(1)
        return ids
    finally:
        os.close(fd)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    cancel_orphans()
    command = [sys.executable, "-m", "bpmpipe.campaign", "run", "--workflow-profile",
               PROFILE, *argv]
    os.execv(sys.executable, command)


if __name__ == "__main__":
    main()
