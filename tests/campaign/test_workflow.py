"""End to end: the CI profile runs the whole DAG; an interrupted campaign resumes.

Part of ``make test`` (a few minutes together on 2 cores): the campaign issue asks for
both.

The command is the one of `make run-ci`: the campaign launcher (`python -m
bpmpipe.campaign run`, Snakemake under a lock of the folder; see
bpmpipe.campaign.launch).  The reference campaign runs uninterrupted in one copy of the
workflow.  A second copy is interrupted twice with the same command each time, as a
terminal's Ctrl-C does (SIGINT to the process group) and as a crash does (SIGKILL to the
process group), then run to the end with the same command again (no `snakemake
--unlock`: the launcher removes the lock the SIGKILL left).  While the first of those
runs, a second campaign started in the same folder is refused.  The copy must finish
with the same results as the reference (the DEM is deterministic given the seed) without
redoing a run that had finished before an interruption.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from bpmpipe.campaign.launch import LOCKED_EXIT_CODE
from bpmpipe.campaign.layout import CampaignLayout
from bpmpipe.campaign.tracking import campaign_status
from bpmpipe.data.provenance import git_commit
from conftest import copy_workflow

#: `make run-ci`
COMMAND = [sys.executable, "-m", "bpmpipe.campaign", "run", "--workflow-profile", "profiles/ci"]

#: longest a whole CI campaign may take on a loaded 2-core machine [s]
CAMPAIGN_TIMEOUT = 1200

#: how long a run file must have existed before an interruption to count as finished [s]
SETTLED = 3.0

#: compared between the reference and the resumed campaign
RESULT_VARIABLES = ("ucs_pa", "young_pa", "poisson", "steps", "curve_axial_stress",
                    "curve_lateral_strain", "status")


def start(root, log):
    """Start the campaign in its own process group (as a shell job is)."""
    return subprocess.Popen(COMMAND, cwd=root, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def run_to_end(root, name):
    with open(root / f"{name}.log", "w") as log:
        process = start(root, log)
        code = process.wait(timeout=CAMPAIGN_TIMEOUT)
    assert code == 0, (root / f"{name}.log").read_text()[-3000:]


def finished_files(layout):
    """Run and specimen files that exist now: path -> (mtime_ns, created_utc)."""
    files = {}
    for folder in ("runs", "specimens", "validation"):
        for path in sorted((layout.root / folder).glob("*.nc")):
            with xr.open_dataset(path) as ds:
                files[path] = (path.stat().st_mtime_ns, ds.attrs.get("created_utc"))
    return files


def interrupt_after(root, layout, runs_done, signum, name, check_refused=False):
    """Start the campaign, wait for ``runs_done`` run files (and one of this start) while
    Snakemake holds its lock, send ``signum`` to the group.

    Returns the files that existed :data:`SETTLED` seconds before the signal, with their
    stamps just before it (Snakemake touches an output when it registers the job as
    finished): they must never be redone.  With ``check_refused``, a second campaign
    started meanwhile in the same folder must be refused.
    """
    def runs():
        return len(list((layout.root / "runs").glob("*.nc")))

    # at least one run of this start, and Snakemake holding its lock: an earlier phase
    # may have gone past ``runs_done`` (a Ctrl-C that Snakemake was slow to act on)
    target = max(runs_done, runs() + 1)
    locks = root / ".snakemake" / "locks"
    with open(root / f"{name}.log", "w") as log:
        process = start(root, log)
        deadline = time.monotonic() + CAMPAIGN_TIMEOUT
        while runs() < target or not any(locks.glob("*.lock")):
            assert process.poll() is None, "campaign ended before the interruption"
            assert time.monotonic() < deadline
            time.sleep(0.5)
        if check_refused:
            second = subprocess.run(COMMAND, cwd=root, capture_output=True, text=True,
                                    timeout=120)
            assert second.returncode == LOCKED_EXIT_CODE, second.stderr[-3000:]
            assert "refused: another campaign is running in" in second.stderr
            assert f"pid {process.pid} " in second.stderr
        existing = set(finished_files(layout))
        time.sleep(SETTLED)
        settled = {path: stamp for path, stamp in finished_files(layout).items()
                   if path in existing}
        os.killpg(process.pid, signum)
        process.wait(timeout=120)
    assert not campaign_status(layout.root)["complete"]
    return settled


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    root = copy_workflow(tmp_path_factory.mktemp("reference"))
    started, commit = time.monotonic(), git_commit()
    run_to_end(root, "reference")
    wall = time.monotonic() - started
    print(f"\nCI campaign, uninterrupted: {wall:.0f} s wall")
    return root, CampaignLayout(root / "results" / "ci"), commit


def test_ci_profile_runs_the_whole_dag(reference):
    root, layout, commit = reference
    status = campaign_status(layout.root)
    assert status["complete"], status
    assert all(status["stages"].values())
    assert status["runs"]["design"]["done"] == 29
    assert status["runs"]["validation"]["total"] == 3
    page = Path(layout.report).read_text()
    assert "Validation" in page and "data:image/png;base64," in page
    assert page.count("<img alt='crack pattern, seed") == 3
    again = subprocess.run(COMMAND + ["-n"], cwd=root, capture_output=True, text=True,
                           timeout=300)
    if git_commit() == commit:
        assert "Nothing to be done" in again.stdout + again.stderr
    else:  # a commit to this source tree meanwhile: only the numba warm-up reruns
        assert set(re.findall(r"^(?:local)?rule (\w+):", again.stdout, re.M)) == {"warm_cache"}, \
            again.stdout[-3000:]
    report = subprocess.run(COMMAND + ["--report", "snakemake-report.html"], cwd=root,
                            capture_output=True, text=True, timeout=600)
    assert report.returncode == 0, report.stderr[-3000:]
    assert (root / "snakemake-report.html").stat().st_size > 100_000


def test_interrupted_campaign_resumes_with_the_same_results(reference):
    _, reference_layout, _ = reference
    root = copy_workflow(reference_layout.root.parents[2] / "interrupted")
    layout = CampaignLayout(root / "results" / "ci")
    kept = interrupt_after(root, layout, 6, signal.SIGINT, "sigint", check_refused=True)
    kept |= interrupt_after(root, layout, 16, signal.SIGKILL, "sigkill")
    assert any((root / ".snakemake" / "locks").glob("*.lock"))  # left by the SIGKILL
    run_to_end(root, "resumed")
    assert "removing its stale Snakemake lock" in (root / "resumed.log").read_text()

    now = finished_files(layout)
    for path, stamp in kept.items():
        assert now[path] == stamp, f"{path} was redone"
    with xr.open_dataset(reference_layout.dataset) as expected, \
            xr.open_dataset(layout.dataset) as resumed:
        for name in RESULT_VARIABLES:
            np.testing.assert_array_equal(resumed[name].values, expected[name].values,
                                          err_msg=name)
    for name in ("optimum", "validation"):
        expected = json.loads(Path(getattr(reference_layout, name)).read_text())
        assert json.loads(Path(getattr(layout, name)).read_text()) == expected, name
