# All design runs in one dataset (dimension `run`; curves on a common strain grid), with
# each run's other tests of design.tests (bts, triaxial).
#
# It reads exactly the run file of every design run: a run that failed as a simulation
# has a failure run file (the job succeeded, see simulate.smk), so it is collected as
# failed; a run that did not finish has none, so collect waits for it (the other runs go
# on, and the next invocation retries it).


# lint: software is the bpmpipe environment (common.smk)
rule collect:
    input:
        design=L.design,
        runs=[L.run(run_id) for run_id in RUN_IDS],
        **{
            f"{test}_runs": [L.run(run_id, test) for run_id in RUN_IDS]
            for test in CAMPAIGN.other_tests
        },
    output:
        L.dataset,
    log:
        L.log("collect"),
    shell:
        "python -m bpmpipe.campaign collect --design {input.design} --runs {input.runs}"
        + other_test_options()
        + " --out {output} > {log} 2>&1"
