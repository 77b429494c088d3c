"""The `ci` campaign through profiles/slurm against a real SLURM (`make test-slurm`).

Needs a SLURM whose jobs run on this host and see this file system: `bash
ci/slurm-up.sh` brings up a single-node one (as root); `bash ci/slurm-down.sh` stops it.
Without one the test is skipped, or fails if ``BPMPIPE_REQUIRE_SLURM`` is set (as `make
test-slurm` does, so CI cannot pass without running it).  Not part of `make test`.

One copy of the workflow runs the ci campaign (config/ci.yaml) with every test a 2-rank
MPI job (tests/slurm/ci_slurm.yaml) through profiles/slurm/run.py, the documented
command that starts and resumes it, in this order:

1. one run is made to fail on the cluster (run.mpi_launcher set to `false`): the
   campaign exits non-zero naming the job's SLURM log, which exists, and the run's
   failure record is written;
2. the whole campaign is started and interrupted by SIGINT (Ctrl-C) after some runs:
   Snakemake cancels its jobs (none is left queued or running);
3. it is started again and killed by SIGKILL (process group) while jobs are queued:
   those jobs are orphaned (still in the queue);
4. the same command again: it cancels the orphans first, then runs to the end (the
   failed run of step 1 is retried).

5. one run of the campaign with `run.ranks: 1` (the default), in its own folder: a
   one-task job without the `mpi` resource, which the plugin would refuse.

Checked: the campaign completes; every run file (design, validation and the solution
family's extreme runs) records
the SLURM job that made it and ``ranks`` (COMM_WORLD.size) = the job's tasks = 2; the
runs that had finished before the SIGINT were not submitted again (same SLURM job id);
no job of the campaign is left in the queue; and every curve and break variable of every
run, and the dataset, optimum and validation, equal bit for bit those of the local ci
campaign (`make run-ci`: 1 rank per run; an MPI run equals a serial run by design).  The
local campaign runs in a second copy at the same time, at nice 19, so that it uses the
CPU time the SLURM jobs leave (Snakemake's start-up in every job) without slowing their
MPI ranks (its session's autogroup is niced too: with autogroup scheduling, nice alone
acts only within a session).
"""

import contextlib
import getpass
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.campaign.tracking import campaign_status

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[2]
#: what a campaign folder needs
WORKFLOW_FILES = ("Snakefile", "workflow", "config", "profiles", "tests/slurm/ci_slurm.yaml")

#: the documented one command under SLURM, with the ci campaign's configuration; the
#: first status check after 5 s instead of 40 (a 2-CPU node runs one job at a time)
SLURM_ARGS = ["--configfile", "config/ci.yaml", "tests/slurm/ci_slurm.yaml",
              "--slurm-init-seconds-before-status-checks", "5"]
SLURM_RUN = [sys.executable, "profiles/slurm/run.py"]
#: `make run-ci`
LOCAL_RUN = [sys.executable, "-m", "bpmpipe.campaign", "run", "--workflow-profile",
             "profiles/ci"]

CAMPAIGN = "ci_slurm"
RANKS = 2
#: the run made to fail in step 1
FAILING_RUN = "f01"
#: longest a campaign step may take [s]
TIMEOUT = 1800
ACTIVE = ("PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED")


def slurm_is_up():
    try:
        states = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True,
                                text=True, timeout=30).stdout.split()
    except (OSError, subprocess.SubprocessError):
        return False
    return any(state.rstrip("*~#") in ("idle", "mixed", "allocated") for state in states)


def copy_workflow(destination):
    destination.mkdir(parents=True)
    for name in WORKFLOW_FILES:
        source, target = REPO / name, destination / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, target)
        else:
            shutil.copy2(source, target)
    return destination


def campaign_jobs(root):
    """{job id: state} of this user's jobs named bpmpipe_* in ``root``, still active."""
    out = subprocess.run(["squeue", "-h", "-u", getpass.getuser(), "-o", "%i|%j|%T|%Z"],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    jobs = {}
    for line in out.splitlines():
        job_id, name, state, workdir = line.split("|", 3)
        if (name.startswith("bpmpipe_") and state in ACTIVE
                and Path(workdir).resolve() == root.resolve()):
            jobs[job_id] = state
    return jobs


def wait_no_jobs(root, seconds=120):
    deadline = time.monotonic() + seconds
    while (jobs := campaign_jobs(root)) and time.monotonic() < deadline:
        time.sleep(1)
    return jobs


def finished_runs(log_text):
    """Run files of the simulate jobs Snakemake registered as finished in a log."""
    outputs = dict((jobid, output) for output, jobid in re.findall(
        r"^rule simulate:\n(?:    .*\n)*?    output: (\S+)\n(?:    .*\n)*?    jobid: (\d+)$",
        log_text, re.M))
    done = re.findall(r"Finished jobid: (\d+) \(Rule: simulate\)", log_text)
    return {outputs[jobid] for jobid in done if jobid in outputs}


def job_id_of(path):
    with xr.open_dataset(path) as ds:
        return ds.attrs.get("slurm_job_id")


class Campaign:
    """The SLURM campaign's folder, its started processes and what the steps found."""

    def __init__(self, root, reference):
        self.root, self.reference = root, reference
        self.layout = CampaignLayout(root / "results" / CAMPAIGN)
        self.processes = []
        self.kept = {}

    def start(self, name, extra=(), args=None):
        command = [*SLURM_RUN, *extra, *(SLURM_ARGS if args is None else args)]
        with open(self.root / f"{name}.log", "w") as log:
            process = subprocess.Popen(command, cwd=self.root, stdout=log,
                                       stderr=subprocess.STDOUT, start_new_session=True)
        self.processes.append(process)
        return process

    def log(self, name):
        return (self.root / f"{name}.log").read_text()

    def wait_for(self, process, name, condition):
        deadline = time.monotonic() + TIMEOUT
        while not condition(self.log(name)):
            assert process.poll() is None, \
                f"campaign ended before the interruption:\n{self.log(name)[-3000:]}"
            assert time.monotonic() < deadline, f"{name}: timed out"
            time.sleep(1)


def kill_group(process, signum=signal.SIGKILL):
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signum)
        process.wait(timeout=120)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    if not slurm_is_up():
        message = ("no SLURM node up (sinfo): bring one up with `bash ci/slurm-up.sh` "
                   "(root), or run `make test-slurm` on a SLURM cluster")
        if os.environ.get("BPMPIPE_REQUIRE_SLURM"):
            pytest.fail(message)
        pytest.skip(message)
    # fill the numba cache once, before two campaigns start at once (docs/design.md §6)
    subprocess.run([str(Path(sys.executable).parent / "bpmpipe"), "warmup"], check=True,
                   capture_output=True, timeout=TIMEOUT)
    base = tmp_path_factory.mktemp("slurm")
    state = Campaign(copy_workflow(base / "slurm"), copy_workflow(base / "local"))
    with open(state.reference / "local.log", "w") as log:
        state.local = subprocess.Popen(["nice", "-n", "19", *LOCAL_RUN],
                                       cwd=state.reference, stdout=log,
                                       stderr=subprocess.STDOUT, start_new_session=True)
    state.processes.append(state.local)
    # nice applies within a session's autogroup only (Linux with autogroup scheduling):
    # lower the priority of the local campaign's session as a whole
    with contextlib.suppress(OSError):
        Path(f"/proc/{state.local.pid}/autogroup").write_text("19")
    state.started = time.monotonic()
    yield state
    for process in state.processes:
        kill_group(process)
    left = campaign_jobs(state.root)
    if left:
        subprocess.run(["scancel", *left], check=False)
    print(f"\nSLURM campaign test: {time.monotonic() - state.started:.0f} s wall")


def test_a_job_failing_on_the_cluster_is_reported_with_its_slurm_log(campaign):
    target = f"results/{CAMPAIGN}/runs/{FAILING_RUN}.nc"
    (campaign.root / "failing.yaml").write_text("run:\n  mpi_launcher: 'false'\n")
    process = campaign.start("failing", [target], [
        "--configfile", "config/ci.yaml", "tests/slurm/ci_slurm.yaml", "failing.yaml",
        *SLURM_ARGS[3:]])
    code = process.wait(timeout=TIMEOUT)
    text = campaign.log("failing")
    assert code != 0, text[-3000:]
    logs = re.findall(rf"\.snakemake/slurm_logs/rule_simulate/{FAILING_RUN}/\d+\.log", text)
    assert logs, text[-3000:]
    slurm_log = campaign.root / logs[0]
    assert slurm_log.exists()
    assert "Error in rule simulate" in slurm_log.read_text()
    record = json.loads((campaign.layout.root / "runs" / f"{FAILING_RUN}.failed.json")
                        .read_text())
    assert record["exit_code"] != 0
    assert not (campaign.layout.root / "runs" / f"{FAILING_RUN}.nc").exists()
    assert not wait_no_jobs(campaign.root)


def test_sigint_cancels_the_jobs_and_the_rerun_keeps_the_finished_runs(campaign):
    process = campaign.start("sigint")
    campaign.wait_for(process, "sigint", lambda text: len(finished_runs(text)) >= 4)
    assert campaign_jobs(campaign.root), "no job queued at the interruption"
    os.killpg(process.pid, signal.SIGINT)
    process.wait(timeout=300)
    assert not wait_no_jobs(campaign.root), "jobs left after Ctrl-C"
    campaign.kept = {path: job_id_of(campaign.root / path)
                     for path in finished_runs(campaign.log("sigint"))}
    assert all(campaign.kept.values()), campaign.kept


def test_after_sigkill_the_same_command_cancels_the_orphans_and_resumes(campaign):
    process = campaign.start("sigkill")
    campaign.wait_for(process, "sigkill", lambda text: len(finished_runs(text)) >= 3)
    assert campaign_jobs(campaign.root), "no job queued at the kill"
    kill_group(process, signal.SIGKILL)
    orphans = campaign_jobs(campaign.root)
    assert orphans, "the SIGKILL left no job to cancel"
    resumed = campaign.start("resumed")
    code = resumed.wait(timeout=TIMEOUT)
    text = campaign.log("resumed")
    assert code == 0, text[-3000:]
    assert "orphaned SLURM job(s)" in text
    assert "removing its stale Snakemake lock" in text
    assert not set(orphans) & set(campaign_jobs(campaign.root))
    assert not wait_no_jobs(campaign.root), "jobs left after the campaign"


def test_every_run_was_a_slurm_job_of_its_tasks_and_finished_runs_were_kept(campaign):
    layout = campaign.layout
    status = campaign_status(layout.root)
    assert status["complete"], status
    assert status["runs"]["design"]["done"] == 29
    validation = sorted((layout.root / "validation").glob("s*.nc"))
    extremes = sorted((layout.root / "validation").glob("extreme_*.nc"))
    assert len(validation) == status["runs"]["validation"]["total"]
    assert extremes, "no run at the solution family's extremes"
    runs = sorted((layout.root / "runs").glob("*.nc")) + validation + extremes
    assert len(runs) == 29 + len(validation) + len(extremes)
    job_ids = set()
    for path in runs:
        with xr.open_dataset(path) as ds:
            attrs = ds.attrs
            assert attrs.get("status", "done") != "failed", path
            assert attrs.get("slurm_job_id"), f"{path} not made by a SLURM job"
            assert int(attrs["ranks"]) == int(attrs["slurm_ntasks"]) == RANKS, path
            assert int(ds["ranks"]) == RANKS, path
            job_ids.add(attrs["slurm_job_id"])
    assert len(job_ids) == len(runs)
    assert not list((layout.root / "runs").glob("*.failed.json"))
    for path, job_id in campaign.kept.items():
        assert job_id_of(campaign.root / path) == job_id, f"{path} was submitted again"
    assert not campaign_jobs(campaign.root)


def test_results_equal_the_local_campaign_bit_for_bit(campaign):
    code = campaign.local.wait(timeout=TIMEOUT)
    assert code == 0, (campaign.reference / "local.log").read_text()[-3000:]
    local = CampaignLayout(campaign.reference / "results" / "ci")
    slurm = campaign.layout
    pairs = [(local.root / folder / path.name, path)
             for folder in ("runs", "validation")
             for path in sorted((slurm.root / folder).glob("*.nc"))]
    assert len(pairs) == len(list((local.root / "runs").glob("*.nc"))) + len(
        list((local.root / "validation").glob("*.nc")))
    for expected_path, path in pairs:
        with xr.open_dataset(expected_path) as expected, xr.open_dataset(path) as got:
            names = [n for n in expected.data_vars
                     if n.startswith(("curve_", "break_"))]
            assert names and set(names) <= set(got.data_vars), path
            for name in names:
                np.testing.assert_array_equal(got[name].values, expected[name].values,
                                              err_msg=f"{path.name}: {name}")
            assert int(expected["ranks"]) == 1
    with xr.open_dataset(local.dataset) as expected, xr.open_dataset(slurm.dataset) as got:
        for name in ("ucs_pa", "young_pa", "poisson", "steps", "curve_axial_stress",
                     "curve_lateral_strain", "status"):
            np.testing.assert_array_equal(got[name].values, expected[name].values,
                                          err_msg=name)
    for name in ("optimum", "validation"):
        expected = json.loads(Path(getattr(local, name)).read_text())
        assert json.loads(Path(getattr(slurm, name)).read_text()) == expected, name


def test_a_one_rank_test_is_a_plain_one_task_job(campaign, tmp_path):
    # the default campaign's run.ranks = 1: no `mpi` resource (the plugin refuses an MPI
    # job of one task), so the test runs as a plain process in a one-task allocation
    root = copy_workflow(tmp_path / "one_rank")
    (root / "one_rank.yaml").write_text("campaign: ci_slurm_1\nrun:\n  ranks: 1\n")
    target = "results/ci_slurm_1/runs/f01.nc"
    process = subprocess.run(
        [*SLURM_RUN, target, "--configfile", "config/ci.yaml", "one_rank.yaml",
         "--slurm-init-seconds-before-status-checks", "5"],
        cwd=root, capture_output=True, text=True, timeout=TIMEOUT)
    assert process.returncode == 0, (process.stdout + process.stderr)[-3000:]
    with xr.open_dataset(root / target) as ds:
        assert ds.attrs.get("slurm_job_id"), "not made by a SLURM job"
        assert int(ds.attrs["ranks"]) == int(ds.attrs["slurm_ntasks"]) == 1
    assert not wait_no_jobs(root)
