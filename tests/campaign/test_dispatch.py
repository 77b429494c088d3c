"""How the campaign's tests are dispatched: MPI resources, and the local core limit.

The slurm executor submits a job with an ``mpi`` resource as ``sbatch --ntasks={tasks}``
and refuses one of a single task, so a one-rank test must carry no ``mpi`` resource
(with the default ``run.ranks: 1`` the default campaign could not go to SLURM at all
before); a local run whose tests have more ranks than Snakemake's cores is refused before
any job starts, but a dry run or a cluster run is not limited by the submitting host's
cores.  The dry runs read the workflow only (no job runs; about 5 s each).
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import copy_workflow

SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")


@pytest.fixture
def workflow_copy(tmp_path):
    return copy_workflow(tmp_path / "wf")


def with_ranks(root, ranks):
    """A config file over the ci campaign with ``run.ranks = ranks``."""
    path = root / f"ranks_{ranks}.yaml"
    path.write_text(yaml.safe_dump({"run": {"ranks": ranks, "mpi_launcher": "mpiexec"}}))
    return str(path)


def snakemake(root, *arguments):
    return subprocess.run([SNAKEMAKE, "--configfile", "config/ci.yaml", *arguments],
                          cwd=root, capture_output=True, text=True, timeout=300)


def simulation_resources(dry_run_output):
    """The resources line of every simulate job of a dry run."""
    jobs = dry_run_output.split("\n\n")
    return [re.search(r"resources: (.*)", job).group(1) for job in jobs
            if re.search(r"^rule simulate:", job, re.MULTILINE)]


@pytest.mark.parametrize("ranks", [1, 4])
def test_slurm_dry_run_gives_mpi_resources_only_to_multi_rank_tests(workflow_copy, ranks):
    # 4 ranks on a 2-core submitting host: a cluster run is not limited by its cores
    result = snakemake(workflow_copy, with_ranks(workflow_copy, ranks),
                       "--workflow-profile", "profiles/slurm", "-n")
    assert result.returncode == 0, result.stderr[-2000:]
    resources = simulation_resources(result.stdout + result.stderr)
    assert len(resources) > 10
    for line in resources:
        assert f"tasks={ranks}" in line
        assert ("mpi=mpiexec" in line) == (ranks > 1), line


def test_a_local_run_with_more_ranks_than_cores_is_refused_before_any_job(workflow_copy):
    result = snakemake(workflow_copy, with_ranks(workflow_copy, 4), "--cores", "2")
    assert result.returncode != 0
    assert ("run.ranks = 4 MPI ranks per test is more than the 2 cores Snakemake may use"
            in result.stderr)
    assert not (workflow_copy / "results").exists()
    # the same campaign dry-runs: nothing would be oversubscribed
    assert snakemake(workflow_copy, with_ranks(workflow_copy, 4), "--cores", "2",
                     "-n").returncode == 0


def jobs_of(dry_run_output, rule):
    """The text of every job of ``rule`` in a dry run."""
    return [job for job in dry_run_output.split("\n\n")
            if re.search(rf"^(?:local)?rule {rule}:", job, re.MULTILINE)]


def test_each_other_test_is_one_job_per_design_run_on_its_seeds_specimen(workflow_copy):
    other_tests = workflow_copy / "other_tests.yaml"
    other_tests.write_text(yaml.safe_dump({"design": {"tests": ["ucs", "bts", "triaxial"]}}))
    result = snakemake(workflow_copy, str(other_tests), "-n", "-p")
    assert result.returncode == 0, result.stderr[-2000:]
    output = result.stdout + result.stderr
    design, others = jobs_of(output, "simulate"), jobs_of(output, "simulate_other_test")
    assert len(design) == 29 and len(others) == 2 * 29
    discs = jobs_of(output, "disc_specimen")
    assert len(discs) == 3 and all("--set specimen.shape=disc" in job for job in discs)
    specimen_of = {"bts": r"specimens/disc_\d+\.nc", "triaxial": r"specimens/seed_\d+\.nc"}
    for job in others:
        test, run_id = re.search(r"runs/(bts|triaxial)/(\w+)\.nc", job).groups()
        assert f"simulate --test {test}" in job and f"--label {run_id}-{test}" in job
        assert re.search(rf"--specimen results/ci/{specimen_of[test]}", job)
    (collect,) = jobs_of(output, "collect")
    assert "--bts-runs results/ci/runs/bts/f01.nc" in collect
    assert "--triaxial-runs results/ci/runs/triaxial/f01.nc" in collect


def test_a_ucs_only_campaign_keeps_its_commands(workflow_copy):
    """No argument of the optional test appears, so a campaign finished before campaigns
    could run it is not rerun."""
    result = snakemake(workflow_copy, "-n", "-p")
    assert result.returncode == 0, result.stderr[-2000:]
    output = result.stdout + result.stderr
    assert not jobs_of(output, "simulate_other_test") and not jobs_of(output, "disc_specimen")
    (collect,) = jobs_of(output, "collect")
    assert re.search(r"collect --design \S+ --runs [^\n]* --out results/ci/campaign\.nc",
                     collect) and "bts" not in collect
