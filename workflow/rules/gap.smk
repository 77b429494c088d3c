# The sim-to-real gap (docs/gap.md).  `snakemake gap`: the calibrated model diagnosed on
# the lab data set the config names (`lab:`), with every signature of the library.
# `snakemake gap_benchmark`: the diagnosis scored blind; one plan job (the diagnosing
# model's runs on its fresh seeds, the thresholds, the draw of the cases and their
# answer key), then one job per case (its pseudo-lab data, then its diagnosis), then the
# scores.  Every run is cached as a file of its own and a case with a gap.json is done,
# so an interrupted benchmark resumes where it stopped.  Neither target is part of `all`.


# lint: software is the bpmpipe environment (common.smk)
rule gap_diagnosis:
    input:
        lab=lab_data,
        optimum=L.optimum,
        signatures=signature_files(),
        warm=ancient(L.warmup),
    output:
        f"{GAP_DIR}/gap.json",
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        signatures=lambda wildcards, input: str(Path(input.signatures[0]).parent),
        out=lambda wildcards, output: str(Path(output[0]).parent),
    # one worker process per fresh packing at most (Snakemake gives at most --cores)
    threads: GAP_DIAGNOSIS_SEEDS
    resources:
        tasks=1,
    log:
        L.log("gap", "diagnosis"),
    shell:
        "bpmpipe gap --lab {input.lab} --campaign {params.campaign}"
        " --signatures {params.signatures} --out {params.out} --seeds"
        f" {GAP_DIAGNOSIS_SEEDS} --workers {{threads}} --quiet > {{log}} 2>&1"


rule gap:
    input:
        f"{GAP_DIR}/gap.json",


# lint: software is the bpmpipe environment (common.smk)
rule gap_benchmark_plan:
    input:
        optimum=L.optimum,
        signatures=signature_files(),
        warm=ancient(L.warmup),
    output:
        plan=f"{GAP_BENCHMARK_DIR}/plan.json",
        key=f"{GAP_BENCHMARK_DIR}/key/cases.json",
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        out=lambda wildcards, output: str(Path(output.plan).parent),
        options=GAP_BENCHMARK_OPTIONS,
    resources:
        tasks=1,
    log:
        L.log("gap_benchmark", "plan"),
    shell:
        "bpmpipe gap-benchmark --plan-only --campaign {params.campaign}"
        " --out {params.out} {params.options} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule gap_benchmark_case:
    input:
        plan=f"{GAP_BENCHMARK_DIR}/plan.json",
        key=f"{GAP_BENCHMARK_DIR}/key/cases.json",
        optimum=L.optimum,
        warm=ancient(L.warmup),
    output:
        f"{GAP_BENCHMARK_DIR}/diagnosis/{{case}}/gap.json",
    wildcard_constraints:
        case=r"c\d{3}",
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        out=lambda wildcards, input: str(Path(input.plan).parent),
        options=GAP_BENCHMARK_OPTIONS,
    resources:
        tasks=1,
    log:
        L.log("gap_benchmark", "{case}"),
    shell:
        "bpmpipe gap-benchmark --case {wildcards.case} --campaign {params.campaign}"
        " --out {params.out} {params.options} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule gap_benchmark:
    input:
        cases=[f"{GAP_BENCHMARK_DIR}/diagnosis/{case}/gap.json" for case in GAP_BENCHMARK_CASES],
        optimum=L.optimum,
    output:
        f"{GAP_BENCHMARK_DIR}/benchmark.json",
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        out=lambda wildcards, output: str(Path(output[0]).parent),
        options=GAP_BENCHMARK_OPTIONS,
    log:
        L.log("gap_benchmark", "score"),
    shell:
        "bpmpipe gap-benchmark --score-only --campaign {params.campaign}"
        " --out {params.out} {params.options} > {log} 2>&1"
