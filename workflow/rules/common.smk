# Helper functions of the rules (no rules here).
#
# `snakemake --lint` (tests/campaign/test_lint.py keeps it so) warns about one thing only,
# once per job-running step, "Specify a conda environment or container for each
# rule.".  Justified: every rule runs the bpmpipe package of the environment that runs
# Snakemake (`make setup` installs it from pyproject.toml, with MPI for the local
# machine); a conda environment or container per rule would be a second, untested copy
# of that environment, and a container's MPI would not match a cluster's.  Each rule
# carries the marker `# lint: software is the bpmpipe environment (common.smk)`.


def quoted(arguments):
    """A list of command-line arguments as one shell-quoted string."""
    return " ".join(shlex.quote(str(argument)) for argument in arguments)


def as_json(mapping):
    """Canonical JSON text of a mapping (stable, so params compare equal across runs)."""
    return json.dumps(mapping, sort_keys=True)


def other_test_options():
    """`` --<test>-runs {input.<test>_runs}`` for each test of design.tests besides UCS:
    nothing for a UCS-only campaign, whose shell commands so stay the text they were
    before campaigns could run other tests (its finished jobs do not look changed)."""
    return "".join(f" --{test}-runs {{input.{test}_runs}}" for test in CAMPAIGN.other_tests)


def planned_validation_runs(test):
    """Input function: the ``test`` run of every validation seed of the plan."""
    return lambda wildcards: [
        L.validation_run(seed, test) for seed in planned_validation_seeds(wildcards)
    ]


def design_run_settings(wildcards):
    """--set arguments of a design run: its factor values."""
    return quoted(set_arguments(SETTINGS_OF[wildcards.run_id]))


def planned_validation_seeds(wildcards):
    """The validation seeds of optimum.json's plan (after the checkpoint; none if the
    targets were not reachable)."""
    return planned_seeds(checkpoints.optimize.get().output.optimum)


def planned_extremes(wildcards):
    """The extreme members' run files of optimum.json's plan (after the checkpoint)."""
    optimum = checkpoints.optimize.get().output.optimum
    return [L.extreme_run(end, seed) for end, seed in planned_extreme_runs(optimum)]


# The files the report reads (bpmpipe.campaign.report.report_inputs): those known before
# the checkpoint, and the validation runs and their specimens, known after it.
REPORT_INPUTS = report_inputs(L, [], CAMPAIGN.responses)
REPORT_AFTER_CHECKPOINT = ("validation_runs", "specimens")


def report_files_before_checkpoint(wildcards):
    """Input function: the report's files known before the checkpoint, by name."""
    return {k: v for k, v in REPORT_INPUTS.items() if k not in REPORT_AFTER_CHECKPOINT}


def report_files_after_checkpoint(name):
    """Input function: the report's files ``name`` for the validation seeds."""
    return lambda wildcards: report_inputs(
        L, planned_validation_seeds(wildcards), CAMPAIGN.responses
    )[name]


def refuse_oversubscription():
    """Refuse a local run whose tests have more ranks than Snakemake's cores.

    Snakemake would cut a job's threads down to --cores, but the test would still start
    RANKS ranks.  Checked when the run starts (onstart), where the executor is known: a
    dry run, or a cluster executor (each test its own allocation), is not limited by the
    submitting host's cores.
    """
    executor = workflow.executor_plugin
    cores = workflow.resource_settings.cores
    if (executor is not None and executor.common_settings.local_exec
            and isinstance(cores, int) and RANKS > cores):
        raise WorkflowError(
            f"run.ranks = {RANKS} MPI ranks per test is more than the {cores} cores "
            "Snakemake may use (--cores): lower run.ranks or give more cores")


# ---- the signatures of the effect library (signatures.smk)
SIGNATURES = CAMPAIGN.config["signatures"]
SIGNATURE_DIR = f"{CAMPAIGN_DIR}/signatures"
SIGNATURE_EFFECTS = SIGNATURES["effects"] or list(EFFECTS)
# the design's seeds among the paired seeds (their specimens come from the campaign)
SIGNATURE_DESIGN_SEEDS = (
    []
    if SIGNATURES["first_seed"] is not None
    else sorted({int(s) for s in DESIGN["seed"]})[: SIGNATURES["seeds"]]
)
SIGNATURE_OPTIONS = quoted(
    ["--tests", SIGNATURES["tests"], "--seeds", SIGNATURES["seeds"], "--quiet"]
    + ([] if SIGNATURES["first_seed"] is None else ["--first-seed", SIGNATURES["first_seed"]])
)


def signature_level_list(effect):
    """The levels of an effect's signature, sorted, as text (``repr``: exact)."""
    levels = SIGNATURES["levels"].get(effect) or default_levels(effect)
    return [f"{level!r}" for level in sorted(levels)]


def signature_levels(effect):
    """The levels of an effect's signature, as --levels text."""
    return ",".join(signature_level_list(effect))


def signature_level_files(effect):
    """One file per level of an effect's signature (rule signature_level)."""
    return [f"{SIGNATURE_DIR}/levels/{effect}/eta_{level}.nc"
            for level in signature_level_list(effect)]


# measured interactions of pairs of effects (rule signature_interaction), each "a+b"
# with its effects in name order
SIGNATURE_INTERACTIONS = ["+".join(sorted(pair.split("+")))
                          for pair in SIGNATURES["interactions"]]


def interaction_level_list(effect):
    """The level of ``effect`` its interactions are measured at: the level of its
    signature nearest half its largest (as text), so the single runs are shared."""
    levels = [float(text) for text in signature_level_list(effect)]
    return repr(min(levels, key=lambda level: abs(level - 0.5 * levels[-1])))


def signature_files():
    """Every file of the library the diagnosis reads: the effects' signatures and the
    measured interactions."""
    return [f"{SIGNATURE_DIR}/{name}.nc" for name in SIGNATURE_EFFECTS + SIGNATURE_INTERACTIONS]


# ---- the gap diagnosis and its blind benchmark (gap.smk)
LAB_DATA = CAMPAIGN.config["lab"]
# fresh packings of the diagnosing model (bpmpipe gap --seeds), the benchmark's too
GAP_DIAGNOSIS_SEEDS = CAMPAIGN.config["gap_benchmark"]["seeds"]
GAP_DIR = f"{CAMPAIGN_DIR}/gap"
GAP_BENCHMARK = CAMPAIGN.config["gap_benchmark"]
GAP_BENCHMARK_DIR = (
    f"{CAMPAIGN_DIR}/gap_benchmark/seed_{GAP_BENCHMARK['seed']}"
    + ("_own_resolution" if GAP_BENCHMARK["own_resolution"] else "")
)
# the case ids the plan draws (c000, ...): known from the sizes alone, so the DAG needs
# no checkpoint; what each case holds is drawn by the plan job and kept in its key
GAP_BENCHMARK_CASES = [
    f"c{n:03d}"
    for n in range(
        sum(GAP_BENCHMARK[k] for k in ("effect_cases", "controls", "out_of_library"))
    )
]
GAP_BENCHMARK_OPTIONS = quoted(
    ["--seed", GAP_BENCHMARK["seed"], "--signatures", SIGNATURE_DIR, "--quiet"]
    + [
        f"--{name.replace('_', '-')}={GAP_BENCHMARK[name]}"
        for name in ("effect_cases", "pairs", "controls", "out_of_library",
                     "replicates", "seeds")
    ]
    + (["--own-resolution"] if GAP_BENCHMARK["own_resolution"] else [])
)


def lab_data(wildcards):
    """The lab data set of `snakemake gap`, or a clear refusal when the config names none."""
    if not LAB_DATA:
        raise WorkflowError(
            "lab: the campaign config names no lab data set (lab: path/to/lab.yaml, "
            "docs/lab-data.md); `snakemake gap` diagnoses the model on it"
        )
    return LAB_DATA
