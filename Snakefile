# bpmpipe calibration campaign: CCD -> virtual UCS tests -> response surfaces -> optimum
# -> validation on fresh seeds -> report.  See config/config.yaml (the user manual) and
# docs/design.md §7-§10.
#
#   make run      = .venv/bin/python -m bpmpipe.campaign run    (default campaign)
#   make run-ci   = .venv/bin/python -m bpmpipe.campaign run --workflow-profile profiles/ci
#   .venv/bin/python -m bpmpipe.campaign run --workflow-profile profiles/slurm  # SLURM
#   .venv/bin/snakemake --report results/<campaign>/snakemake-report.html
# `bpmpipe.campaign run` runs Snakemake with these arguments under a lock of its own: a
# second campaign started in this folder is refused, and after a kill the same command
# resumes (it removes the killed run's stale Snakemake lock); see docs/campaign.md.
#
# The logic lives in the bpmpipe package; each rule runs one `bpmpipe` subcommand that
# reads exactly its rule's `input:` files, given on its command line, and writes its
# `output:` files; its options carry exactly the part of the configuration that the rule
# depends on, so Snakemake reruns a step when (and only when) its inputs or settings
# change.  Every rule has a log.  `snakemake --lint` is clean but for the warnings
# justified in workflow/rules/common.smk (checked by tests/campaign/test_lint.py).
import json
import os
import shlex
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version

import bpmpipe
from bpmpipe.campaign.config import ConfigError, validate_config
from bpmpipe.campaign.layout import (
    DERIVED_RESPONSES,
    FIT_FIGURES,
    FIT_TABLES,
    OTHER_TESTS,
    SENSITIVITY_FIGURES,
    CampaignLayout,
)
from bpmpipe.campaign.optimize import (
    extreme_settings,
    planned_extreme_runs,
    planned_seeds,
    validation_settings,
)
from bpmpipe.campaign.report import report_inputs
from bpmpipe.campaign.simulate import bpmpipe_executable, set_arguments
from bpmpipe.data.provenance import git_commit
from bpmpipe.effects.registry import EFFECTS
from bpmpipe.effects.runs import default_levels

min_version("9.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


# ---- the configuration, validated before the DAG is built (no job runs on a bad one)
try:
    CAMPAIGN = validate_config(
        config, Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"
    )
except ConfigError as error:
    raise WorkflowError(str(error)) from None

# The rules run `bpmpipe` (genesis, warm-up) and `python -m bpmpipe.campaign` (the
# campaign steps) of the environment running Snakemake: its bin folder goes first on the
# PATH of every job (jobs inherit Snakemake's environment; a cluster job re-reads this
# file).  So the shell commands name no path: they stay the same text, and no job looks
# changed, when the environment moves.
envvars:
    "PATH",


ENVIRONMENT_BIN = str(Path(bpmpipe_executable()).parent)
SEARCH_PATH = os.environ["PATH"]
if SEARCH_PATH.split(os.pathsep)[:1] != [ENVIRONMENT_BIN]:
    os.environ["PATH"] = os.pathsep.join([ENVIRONMENT_BIN, SEARCH_PATH])
# the version of the code, which the numba cache warm-up depends on
CODE_VERSION = f"{bpmpipe.__version__} {git_commit()}"
CAMPAIGN_DIR = f"results/{CAMPAIGN.name}"
L = CampaignLayout(CAMPAIGN_DIR)

# ---- the runs of the DAG: the design is deterministic, so it is known at parse time
DESIGN = CAMPAIGN.design_table()
FACTORS = list(CAMPAIGN.factors)
RUN_IDS = list(DESIGN["run_id"])
SEED_OF = dict(zip(DESIGN["run_id"], (int(s) for s in DESIGN["seed"])))
SETTINGS_OF = {
    row["run_id"]: {name: float(row[name]) for name in FACTORS} for _, row in DESIGN.iterrows()
}
VALIDATION_SEEDS = CAMPAIGN.validation_seeds()
RANKS = CAMPAIGN.run["ranks"]
MPI_LAUNCHER = CAMPAIGN.run["mpi_launcher"]

# A simulation job holds `threads: RANKS` (one core per MPI rank), so locally Snakemake
# runs at most cores // RANKS simulations at once: jobs x ranks <= cores.  Its resources:
# the slurm executor submits a job with an `mpi` resource as `sbatch --ntasks={tasks}`
# and runs its command as is (`bpmpipe simulate` starts `{mpi} -n {tasks} bpmpipe ucs`),
# and it refuses an `mpi` job of one task, so a one-rank test is a plain process with
# `tasks` (which the local profile's global `tasks` limit counts) but no `mpi`.
MPI_JOB = {"mpi": MPI_LAUNCHER, "tasks": RANKS} if RANKS > 1 else {"tasks": 1}


wildcard_constraints:
    run_id=r"[fac]\d+",
    seed=r"\d+",


# bookkeeping steps run on the submitting host under a cluster executor
localrules:
    all,
    campaign_config,
    physics_config,
    specimen_config,
    design,
    collect,
    fit,
    sensitivity,
    optimize,
    validate,
    report,
    gap_benchmark,


rule all:
    input:
        L.report,


include: "workflow/rules/common.smk"


onstart:
    refuse_oversubscription()


include: "workflow/rules/design.smk"
include: "workflow/rules/specimens.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/optimize.smk"
include: "workflow/rules/validate.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/signatures.smk"
include: "workflow/rules/gap.smk"
