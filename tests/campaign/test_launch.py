"""The campaign launcher (`python -m bpmpipe.campaign run`): one campaign at a time per
folder, and a killed campaign resumes with the same command.

A stand-in for Snakemake (a script that locks and unlocks `.snakemake/locks/` as
Snakemake does) keeps these tests to seconds; tests/campaign/test_workflow.py checks the
same with the real Snakemake and the CI campaign.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from bpmpipe.campaign.launch import LOCK_FILE, LOCKED_EXIT_CODE, SNAKEMAKE_VARIABLE, WARM_RULE

FAKE_SNAKEMAKE = f"""#!{sys.executable}
# stand-in for Snakemake: logs its arguments, refuses a locked folder, locks it while it
# runs (FAKE_SLEEP seconds), unlocks it at the end; --unlock removes the locks
import json, os, sys, time
from pathlib import Path
locks = Path(".snakemake/locks")
with open("calls.jsonl", "a") as log:
    log.write(json.dumps(sys.argv[1:]) + "\\n")
if "--unlock" in sys.argv or "-n" in sys.argv:
    if "--unlock" in sys.argv:
        for lock in locks.glob("*.lock"):
            lock.unlink()
    sys.exit(0)
if any(locks.glob("*.lock")):
    print("Error: Directory cannot be locked.", file=sys.stderr)
    sys.exit(1)
locks.mkdir(parents=True, exist_ok=True)
(locks / "0.output.lock").write_text("results/x\\n")
time.sleep(float(os.environ.get("FAKE_SLEEP", "0")))
(locks / "0.output.lock").unlink()
"""


@pytest.fixture
def folder(tmp_path, monkeypatch):
    fake = tmp_path / "fake-snakemake"
    fake.write_text(FAKE_SNAKEMAKE)
    fake.chmod(0o755)
    monkeypatch.setenv(SNAKEMAKE_VARIABLE, str(fake))
    work = tmp_path / "workflow"
    work.mkdir()
    return work


def launch(folder, *args, sleep=0, wait=True):
    command = [sys.executable, "-m", "bpmpipe.campaign", "run", "--workflow-profile",
               "profiles/ci", *args]
    env = os.environ | {"FAKE_SLEEP": str(sleep)}
    if not wait:
        return subprocess.Popen(command, cwd=folder, env=env, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    return subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True,
                          timeout=60)


def calls(folder):
    return [json.loads(line) for line in (folder / "calls.jsonl").read_text().splitlines()]


def record(folder):
    return json.loads((folder / LOCK_FILE).read_text())


def wait_running(folder, process):
    deadline = time.monotonic() + 30
    while not (folder / ".snakemake" / "locks" / "0.output.lock").exists():
        assert process.poll() is None, process.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_second_campaign_in_the_folder_is_refused(folder):
    first = launch(folder, sleep=30, wait=False)
    try:
        wait_running(folder, first)
        second = launch(folder)
        assert second.returncode == LOCKED_EXIT_CODE
        assert "refused: another campaign is running in" in second.stderr
        assert f"pid {first.pid} " in second.stderr
        assert "--workflow-profile profiles/ci" in second.stderr
        assert len(calls(folder)) == 1  # the second never started Snakemake
        assert launch(folder, "-n").returncode == 0  # a dry run takes no lock
    finally:
        os.killpg(first.pid, signal.SIGTERM)
        first.wait(timeout=30)


def test_killed_campaign_resumes_with_the_same_command(folder):
    first = launch(folder, sleep=30, wait=False)
    wait_running(folder, first)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait(timeout=30)
    assert record(folder)["state"] == "running"  # nobody could say it ended
    again = launch(folder)
    assert again.returncode == 0, again.stderr
    assert "the last campaign started here was killed" in again.stderr
    assert calls(folder)[1:] == [["--workflow-profile", "profiles/ci", "--unlock"],
                                 ["--workflow-profile", "profiles/ci", "--until", WARM_RULE],
                                 ["--workflow-profile", "profiles/ci"]]
    assert record(folder)["state"] == "ended"


def test_lock_of_a_snakemake_started_otherwise_is_left_alone(folder):
    assert launch(folder).returncode == 0  # a campaign that ended by itself
    locks = folder / ".snakemake" / "locks"
    (locks / "0.input.lock").write_text("results/x\n")  # a plain `snakemake` holds it
    refused = launch(folder)
    assert refused.returncode == 1
    assert "a Snakemake started without `make run` holds it" in refused.stderr
    assert ["--workflow-profile", "profiles/ci", "--unlock"] not in calls(folder)
    assert (locks / "0.input.lock").exists()


def test_the_warm_up_runs_first_unless_the_user_stops_elsewhere(folder):
    """Snakemake 9 schedules nothing past the optimize checkpoint while the warm-up is
    pending (it reruns with every code change), so a first pass runs it alone."""
    assert launch(folder, "all").returncode == 0
    assert calls(folder) == [["--workflow-profile", "profiles/ci", "all", "--until",
                              WARM_RULE], ["--workflow-profile", "profiles/ci", "all"]]
    assert launch(folder, "--until", "fit").returncode == 0
    assert calls(folder)[2:] == [["--workflow-profile", "profiles/ci", "--until", "fit"]]
