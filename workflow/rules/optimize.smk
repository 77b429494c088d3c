# Calibration, a checkpoint: its output decides the validation jobs.  Reachable targets ->
# validation runs at the pick on the first n of the reserved fresh seeds (n by the power of
# the equivalence test, optimum.json's validation_plan) and at the family's two extremes;
# unreachable -> no validation run, and optimum.json says which factor range to widen (no
# extrapolation) or which targets conflict.


# lint: software is the bpmpipe environment (common.smk)
checkpoint optimize:
    input:
        models=[L.model(response) for response in CAMPAIGN.responses],
        design=L.design,
    output:
        optimum=report(L.optimum, caption="../report/optimum.rst", category="Calibration"),
        family=L.family,
    params:
        args=quoted(
            [f"--target={name}={value!r}" for name, value in CAMPAIGN.targets.items()]
            + [f"--weight={name}={value!r}" for name, value in CAMPAIGN.weights.items()]
            + [f"--target-sd={name}={value!r}" for name, value in CAMPAIGN.target_sd.items()]
            + [f"--diagnostic={name}={value!r}" for name, value in CAMPAIGN.diagnostic.items()]
            + [
                f"--validation-tolerance={name}={value!r}"
                for name, value in CAMPAIGN.validation["tolerance"].items()
            ]
            + [
                f"--replicates={CAMPAIGN.validation['replicates']}",
                f"--power={CAMPAIGN.validation['power']!r}",
                f"--alpha={CAMPAIGN.validation['alpha']!r}",
                "--extreme-replicates="
                + str(CAMPAIGN.validation["extreme_replicates"] if CAMPAIGN.validation["extremes"]
                      else 0),
                "--validation-seeds",
                *VALIDATION_SEEDS,
            ]
            + [
                f"--rule={CAMPAIGN.optimize['rule']}",
                f"--search={CAMPAIGN.optimize['search']}",
                f"--tolerance={CAMPAIGN.optimize['tolerance']!r}",
                f"--starts={CAMPAIGN.optimize['starts']}",
                f"--seed={CAMPAIGN.optimize['seed']}",
                f"--level={CAMPAIGN.optimize['level']!r}",
            ]
        ),
    log:
        L.log("optimize"),
    shell:
        "python -m bpmpipe.campaign optimize --design {input.design} --models {input.models}"
        " --out {output.optimum} --family {output.family} {params.args} > {log} 2>&1"
