# One virtual UCS test per design point.
#
# threads = run.ranks, resources MPI_JOB (Snakefile): with run.ranks = 1 the test runs as
# a plain process (resource tasks = 1, no mpi: the slurm executor refuses a one-task MPI
# job); with ranks > 1 `bpmpipe simulate` starts it as `{launcher} -n {tasks} bpmpipe ucs
# ...`, locally or inside the SLURM allocation (the slurm executor submits a rule with an
# mpi resource as `sbatch --ntasks={tasks}` and runs this command as is; profiles/slurm
# asks for 1 CPU per task).  Locally a job holds one core per rank (`threads`), so
# Snakemake runs at most cores // ranks tests at once: jobs x ranks <= cores, never
# oversubscribed (a local run with ranks > cores is refused when it starts).
#
# Outcome (see bpmpipe.campaign.simulate): done -> run file; a simulation failure (exit 3)
# -> a failure run file, the job succeeds, the report lists the run as failed with the
# message; any other failure -> runs/<id>.failed.json, the job fails, the other runs go
# on (--keep-going) and the next invocation retries it.


# lint: software is the bpmpipe environment (common.smk)
rule simulate:
    input:
        config=L.physics,
        specimen=lambda wildcards: L.specimen(SEED_OF[wildcards.run_id]),
        warm=ancient(L.warmup),
    output:
        L.run("{run_id}"),
    params:
        settings=design_run_settings,
        seed=lambda wildcards: SEED_OF[wildcards.run_id],
        launcher=MPI_LAUNCHER,
    threads: RANKS
    resources:
        **MPI_JOB,
    log:
        L.log("simulate", "{run_id}"),
    shell:
        "python -m bpmpipe.campaign simulate --config {input.config} --specimen {input.specimen}"
        " --seed {params.seed} {params.settings} --out {output} --ranks {resources.tasks}"
        " --mpi-launcher {params.launcher} --label {wildcards.run_id} > {log} 2>&1"


# The design point's other tests of design.tests (bts: the Brazilian test on the disc of
# its seed; triaxial: at test.confining_stress on its cylinder), recorded like the UCS
# test (a simulation failure is a result).
# lint: software is the bpmpipe environment (common.smk)
rule simulate_other_test:
    input:
        config=L.physics,
        specimen=lambda wildcards: L.specimen(SEED_OF[wildcards.run_id], wildcards.test),
        warm=ancient(L.warmup),
    output:
        L.run("{run_id}", "{test}"),
    wildcard_constraints:
        test="|".join(OTHER_TESTS),
    params:
        settings=design_run_settings,
        seed=lambda wildcards: SEED_OF[wildcards.run_id],
        launcher=MPI_LAUNCHER,
    threads: RANKS
    resources:
        **MPI_JOB,
    log:
        L.log("simulate", "{test}", "{run_id}"),
    shell:
        "python -m bpmpipe.campaign simulate --test {wildcards.test} --config {input.config}"
        " --specimen {input.specimen} --seed {params.seed} {params.settings} --out {output}"
        " --ranks {resources.tasks} --mpi-launcher {params.launcher}"
        " --label {wildcards.run_id}-{wildcards.test} > {log} 2>&1"
