# Validation: fresh UCS tests at the pick on validation.replicates new seeds, compared
# with the prediction and its interval (validation.json).  A validation run is an MPI job
# like a design run (see simulate.smk: threads = ranks).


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


# lint: software is the bpmpipe environment (common.smk)
rule validate:
    input:
        optimum=L.optimum,
        models=[L.model(response) for response in RESPONSES],
        runs=validation_runs,
    output:
        report(L.validation, caption="../report/validation.rst", category="Validation"),
    params:
        seeds=lambda wildcards: quoted(planned_validation_seeds(wildcards)),
        args=quoted(
            [f"--tolerance={r}={t!r}" for r, t in CAMPAIGN.validation["tolerance"].items()]
        ),
    log:
        L.log("validate"),
    shell:
        "python -m bpmpipe.campaign validate --optimum {input.optimum}"
        " --models {input.models} --seeds {params.seeds} --runs {input.runs}"
        " --out {output} {params.args} > {log} 2>&1"
