"""Start a campaign's Snakemake run: one at a time per folder, resumable after a kill.

``make run`` and ``make run-ci`` run ``python -m bpmpipe.campaign run [SNAKEMAKE
ARGUMENTS]`` (also ``bpmpipe run``), which runs Snakemake under a lock of its own.

Why
    Snakemake locks its working folder (``.snakemake/locks/``) so that a second
    Snakemake does not write the same outputs at once, but that lock records no owner
    and is removed only by the Snakemake that made it.  A campaign killed by SIGKILL
    (the out-of-memory killer, a power loss, ``kill -9`` of the process group) leaves it
    behind, and the same command then refuses to start until ``snakemake --unlock``.
    Running without the lock (``nolock``) makes the restart work but lets two campaigns
    started at once in one folder write the same files.

Design (the choice, and why it is robust)
    * The lock is an ``flock`` on :data:`LOCK_FILE` (``.snakemake/bpmpipe-campaign.lock``),
      taken without waiting.  The kernel releases an ``flock`` when the last process
      holding its open file ends, however it ends (SIGKILL, crash): the lock is never
      stale, and no process id has to be tested for life (no race, no reused pid).
    * The launcher passes the locked descriptor on to Snakemake, so the lock lasts as
      long as either lives: killing only the launcher does not let a second campaign in
      beside a Snakemake still running.
    * A second launch while the lock is held is refused at once with exit code
      :data:`LOCKED_EXIT_CODE` (75, EX_TEMPFAIL) and a message naming the owner (pid,
      host, start time, command) from the record in the lock file.
    * The record also says whether the last Snakemake launched here ended by itself
      (``state: ended``; it then removed its own locks, whatever its exit code) or not
      (``state: running`` found by the next launch: it was killed).  In the second case
      Snakemake's locks are stale for certain, since this launch holds the flock; the
      launcher runs ``snakemake <the same arguments> --unlock`` before starting and
      says so.  So the same one command resumes a killed campaign.
    * Snakemake locks left by a Snakemake started *without* the launcher (plain
      ``snakemake``) are never removed: it may still be running.  Snakemake then refuses
      with its own message, and the launcher adds what to do.
    * Dry runs (``-n``) take no lock, as in Snakemake.
    * The numba warm-up runs first, on its own (:data:`WARM_RULE`), then the campaign.

Limits: the lock is per folder on one host (``flock`` over NFS is not relied on; run a
campaign from one host).  Ctrl-C reaches Snakemake from the terminal (same process
group); the launcher itself ignores SIGINT and waits for Snakemake to end, and passes
SIGTERM and SIGHUP on to it.
"""

import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path

#: the launcher's lock and record, relative to the workflow folder
LOCK_FILE = Path(".snakemake") / "bpmpipe-campaign.lock"
#: the numba warm-up rule, run first on its own (``--until``): while a job upstream of the
#: optimize checkpoint is pending (the warm-up reruns whenever the code changes),
#: Snakemake schedules nothing that reads the checkpoint's output; it runs that job, says
#: "done" with exit 0 and leaves the campaign unfinished (measured with Snakemake 9.27:
#: after a commit, `snakemake all` with the report missing ran the warm-up only)
WARM_RULE = "warm_cache"

#: Snakemake's own lock folder, relative to the workflow folder
SNAKEMAKE_LOCKS = Path(".snakemake") / "locks"

#: exit code of a launch refused because a campaign is running in the folder (EX_TEMPFAIL)
LOCKED_EXIT_CODE = 75

#: Snakemake options of a dry run (no lock taken)
DRY_RUN_OPTIONS = ("-n", "--dry-run", "--dryrun")

#: signals the launcher passes on to Snakemake (SIGINT reaches it from the terminal)
FORWARDED_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


#: environment variable naming another Snakemake executable (for tests)
SNAKEMAKE_VARIABLE = "BPMPIPE_SNAKEMAKE"


def default_snakemake():
    """The ``snakemake`` of the running Python environment (or ``$BPMPIPE_SNAKEMAKE``)."""
    return os.environ.get(SNAKEMAKE_VARIABLE) or str(Path(sys.executable).parent / "snakemake")


class CampaignLocked(Exception):
    """Another campaign holds the lock of this folder; ``str()`` says which."""


def read_record(path=LOCK_FILE):
    """The record of the last launch in this folder (a dict; empty if none or unreadable)."""
    try:
        record = json.loads(Path(path).read_text() or "{}")
    except (OSError, ValueError):
        return {}
    return record if isinstance(record, dict) else {}


def owner_text(record):
    """One line about the launch a record describes."""
    if not record:
        return "owner unknown"
    return (f"pid {record.get('pid')} on {record.get('host')}, started "
            f"{record.get('started_utc')}: {' '.join(record.get('command', []))}")


def acquire(path=LOCK_FILE):
    """Take the lock without waiting; return its open descriptor and the previous record.

    Raises
    ------
    CampaignLocked
        If a campaign holds it.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise CampaignLocked(
            f"another campaign is running in {Path.cwd()} ({owner_text(read_record(path))}); "
            "wait for it to end or stop it (Ctrl-C in its terminal), then run this command "
            "again") from None
    return fd, read_record(path)


def write_record(fd, record):
    """Replace the record in the locked file (held by ``fd``)."""
    data = (json.dumps(record, indent=2) + "\n").encode()
    os.lseek(fd, 0, os.SEEK_SET)
    os.ftruncate(fd, 0)
    os.write(fd, data)
    os.fsync(fd)


def stale_snakemake_locks(previous):
    """Whether Snakemake's locks here are left by a launch that was killed."""
    return previous.get("state") == "running" and any(SNAKEMAKE_LOCKS.glob("*.lock"))


def launch(snakemake_args, *, snakemake=None, lock_file=LOCK_FILE, out=sys.stderr):
    """Run Snakemake with ``snakemake_args`` under the folder's campaign lock.

    Parameters
    ----------
    snakemake_args : list[str]
        Arguments of Snakemake, e.g. ``["--workflow-profile", "profiles/ci"]``.
    snakemake : str, optional
        The Snakemake executable (default :func:`default_snakemake`).
    lock_file : Path
        The lock and record (default :data:`LOCK_FILE`, in the current folder).

    Returns
    -------
    int
        Snakemake's exit code (128 + signal if it was killed), or
        :data:`LOCKED_EXIT_CODE` if another campaign is running here.
    """
    command = [snakemake or default_snakemake(), *snakemake_args]
    if any(arg in DRY_RUN_OPTIONS for arg in snakemake_args):
        return subprocess.call(command)
    try:
        fd, previous = acquire(lock_file)
    except CampaignLocked as error:
        print(f"bpmpipe run: refused: {error}", file=out)
        return LOCKED_EXIT_CODE
    try:
        if stale_snakemake_locks(previous):
            print("bpmpipe run: the last campaign started here was killed "
                  f"({owner_text(previous)}); removing its stale Snakemake lock "
                  "(snakemake --unlock)", file=out, flush=True)
            code = subprocess.call([*command, "--unlock"], pass_fds=(fd,))
            if code != 0:
                print(f"bpmpipe run: snakemake --unlock failed (exit {code})", file=out)
                return code
        write_record(fd, {"pid": os.getpid(), "host": socket.gethostname(),
                          "started_utc": datetime.now(UTC).isoformat(timespec="seconds"),
                          "command": command, "state": "running"})
        code = _run([*command, "--until", WARM_RULE], fd) \
            if _needs_warm_pass(snakemake_args) else 0
        if code == 0:
            code = _run(command, fd)
        if code >= 0:
            write_record(fd, read_record(lock_file) | {"state": "ended", "exit_code": code})
        if code != 0 and any(SNAKEMAKE_LOCKS.glob("*.lock")):
            print("bpmpipe run: if Snakemake said it cannot lock the folder, a Snakemake "
                  "started without `make run` holds it; if none is running any more, run "
                  "`snakemake --unlock` once", file=out)
        return code if code >= 0 else 128 - code
    finally:
        os.close(fd)


def _needs_warm_pass(snakemake_args):
    """True unless the user gave ``--until`` (their own stopping point)."""
    return not any(arg == "--until" or arg.startswith("--until=") for arg in snakemake_args)


def _run(command, fd):
    """Run Snakemake holding ``fd``; its return code (negative: killed by that signal)."""
    process = subprocess.Popen(command, pass_fds=(fd,))

    def forward(signum, _frame):
        if process.poll() is None:
            process.send_signal(signum)

    def ignore(_signum, _frame):
        pass

    previous = {s: signal.signal(s, forward) for s in FORWARDED_SIGNALS}
    previous[signal.SIGINT] = signal.signal(signal.SIGINT, ignore)
    try:
        return process.wait()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
