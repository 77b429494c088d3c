# Resolution convergence of the calibration (docs/specimens.md): the pick run at
# convergence.resolutions on convergence.seeds fresh seeds, a UCS and a Brazilian test
# each; convergence/convergence.json and .png.  Not part of `all` (it costs about as much
# as the campaign at the finer resolutions): `snakemake convergence`, then rebuild the
# report, which states the result when the file exists.


# lint: software is the bpmpipe environment (common.smk)
rule convergence:
    input:
        optimum=L.optimum,
        config=L.physics,
        design=L.design,
        validation=L.validation,
        warm=ancient(L.warmup),
    output:
        result=f"{CAMPAIGN_DIR}/convergence/convergence.json",
        figure=f"{CAMPAIGN_DIR}/convergence/convergence.png",
    params:
        resolutions=",".join(f"{r:g}" for r in CAMPAIGN.config["convergence"]["resolutions"]),
        seeds=CAMPAIGN.config["convergence"]["seeds"],
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
    log:
        L.log("convergence"),
    shell:
        "bpmpipe convergence --campaign {params.campaign} --resolutions {params.resolutions}"
        " --seeds {params.seeds} --out {output.result} --plot {output.figure} > {log} 2>&1"
