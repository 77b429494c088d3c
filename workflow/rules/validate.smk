# Validation: fresh UCS tests (and design.tests' other tests) at the pick
# on the seeds of optimum.json's validation_plan
# (as many as the equivalence test's power needs, from the seeds reserved by the config),
# and at the two extremes of the solution family on the first of them; compared with the
# prediction by a TOST (validation.json).  A validation run is an MPI job like a design
# run (see simulate.smk: threads = ranks).


# lint: software is the bpmpipe environment (common.smk)
rule validation_run:
    input:
        optimum=L.optimum,
        config=L.physics,
        specimen=L.specimen("{seed}"),
        warm=ancient(L.warmup),
    output:
        L.validation_run("{seed}"),
    params:
        settings=lambda wildcards, input: quoted(set_arguments(validation_settings(input.optimum))),
        launcher=MPI_LAUNCHER,
    threads: RANKS
    resources:
        **MPI_JOB,
    log:
        L.log("validation", "s{seed}"),
    shell:
        "python -m bpmpipe.campaign simulate --config {input.config}"
        " --specimen {input.specimen} --seed {wildcards.seed} {params.settings}"
        " --out {output} --ranks {resources.tasks} --mpi-launcher {params.launcher}"
        " --label validation-s{wildcards.seed} > {log} 2>&1"


# The other tests of design.tests at the pick on each validation seed (the family's
# extremes run the UCS test only).
# lint: software is the bpmpipe environment (common.smk)
rule validation_other_test_run:
    input:
        optimum=L.optimum,
        config=L.physics,
        specimen=lambda wildcards: L.specimen(wildcards.seed, wildcards.test),
        warm=ancient(L.warmup),
    output:
        L.validation_run("{seed}", "{test}"),
    wildcard_constraints:
        test="|".join(OTHER_TESTS),
    params:
        settings=lambda wildcards, input: quoted(set_arguments(validation_settings(input.optimum))),
        launcher=MPI_LAUNCHER,
    threads: RANKS
    resources:
        **MPI_JOB,
    log:
        L.log("validation", "{test}_s{seed}"),
    shell:
        "python -m bpmpipe.campaign simulate --test {wildcards.test} --config {input.config}"
        " --specimen {input.specimen} --seed {wildcards.seed} {params.settings}"
        " --out {output} --ranks {resources.tasks} --mpi-launcher {params.launcher}"
        " --label validation-{wildcards.test}-s{wildcards.seed} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule validation_extreme_run:
    input:
        optimum=L.optimum,
        config=L.physics,
        specimen=L.specimen("{seed}"),
        warm=ancient(L.warmup),
    output:
        L.extreme_run("{end}", "{seed}"),
    wildcard_constraints:
        end="low|high",
    params:
        settings=lambda wildcards, input: quoted(
            set_arguments(extreme_settings(input.optimum, wildcards.end))
        ),
        launcher=MPI_LAUNCHER,
    threads: RANKS
    resources:
        **MPI_JOB,
    log:
        L.log("validation", "extreme_{end}_s{seed}"),
    shell:
        "python -m bpmpipe.campaign simulate --config {input.config}"
        " --specimen {input.specimen} --seed {wildcards.seed} {params.settings}"
        " --out {output} --ranks {resources.tasks} --mpi-launcher {params.launcher}"
        " --label extreme-{wildcards.end}-s{wildcards.seed} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule validate:
    input:
        optimum=L.optimum,
        models=[L.model(response) for response in CAMPAIGN.responses],
        dataset=L.dataset,
        runs=lambda wildcards: [
            L.validation_run(seed) for seed in planned_validation_seeds(wildcards)
        ],
        **{f"{test}_runs": planned_validation_runs(test) for test in CAMPAIGN.other_tests},
        extremes=planned_extremes,
    output:
        report(L.validation, caption="../report/validation.rst", category="Validation"),
    params:
        seeds=lambda wildcards: quoted(planned_validation_seeds(wildcards)),
        args=quoted(
            [f"--tolerance={r}={t!r}" for r, t in CAMPAIGN.validation["tolerance"].items()]
            + [
                f"--alpha={CAMPAIGN.validation['alpha']!r}",
                f"--power={CAMPAIGN.validation['power']!r}",
            ]
        ),
    log:
        L.log("validate"),
    shell:
        "python -m bpmpipe.campaign validate --optimum {input.optimum}"
        " --models {input.models} --dataset {input.dataset} --seeds {params.seeds} --runs {input.runs}"
        + other_test_options()
        + " --extreme-runs {input.extremes} --out {output} {params.args} > {log} 2>&1"
