# Signatures of the effect library (docs/signatures.md): every effect of
# signatures.effects (default: all of `bpmpipe effect list`) at its levels, on the
# calibrated model re-tuned to the targets, on paired seeds (the design's, whose
# specimens are the campaign's).  One job makes the base model's runs, which every
# signature shares; then one job per (effect, level), since each level is re-tuned on
# its own (two cores then stay busy to the end, where one job per effect left the
# heaviest effect running alone); then one job per effect gathers its levels from the
# cached runs.  Each (seed, level, test) run is a file of its own under
# signatures/runs/, so an interrupted target resumes without redoing a finished run.
# The pairs of signatures.interactions get their measured interaction (rule
# signature_interaction, docs/signatures.md).  Not part of `all`: `snakemake
# signatures`.  The runs are one-rank processes.  The settings (SIGNATURES, the seeds
# and options) are read in common.smk.


# lint: software is the bpmpipe environment (common.smk)
rule signature_base:
    input:
        optimum=L.optimum,
        config=L.physics,
        record=L.record,
        design=L.design,
        specimens=[L.specimen(seed) for seed in SIGNATURE_DESIGN_SEEDS],
        warm=ancient(L.warmup),
    output:
        f"{SIGNATURE_DIR}/base.json",
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        options=SIGNATURE_OPTIONS,
    # every job after it waits for it: one worker process per paired seed at most
    # (Snakemake gives at most --cores)
    threads: SIGNATURES["seeds"]
    resources:
        tasks=1,
    log:
        L.log("signatures", "base"),
    shell:
        "bpmpipe effect base --campaign {params.campaign} {params.options}"
        " --workers {threads} --out {output} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule signature_level:
    input:
        base=f"{SIGNATURE_DIR}/base.json",
        optimum=L.optimum,
        config=L.physics,
        record=L.record,
        warm=ancient(L.warmup),
    output:
        f"{SIGNATURE_DIR}/levels/{{effect}}/eta_{{level}}.nc",
    wildcard_constraints:
        effect="|".join(SIGNATURE_EFFECTS),
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        options=SIGNATURE_OPTIONS,
        # the runs cache of the signatures folder, where base.json is
        cache=lambda wildcards, input: str(Path(input.base).parent),
    resources:
        tasks=1,
    log:
        L.log("signatures", "{effect}_eta_{level}"),
    shell:
        "bpmpipe effect signature --effect {wildcards.effect} --levels {wildcards.level}"
        " --campaign {params.campaign} {params.options} --cache {params.cache}"
        " --out {output} > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule signature:
    input:
        levels=lambda wildcards: signature_level_files(wildcards.effect),
        optimum=L.optimum,
        config=L.physics,
        record=L.record,
        warm=ancient(L.warmup),
    output:
        f"{SIGNATURE_DIR}/{{effect}}.nc",
    wildcard_constraints:
        effect="|".join(SIGNATURE_EFFECTS),
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        levels=lambda wildcards: signature_levels(wildcards.effect),
        options=SIGNATURE_OPTIONS,
    resources:
        tasks=1,
    log:
        L.log("signatures", "{effect}"),
    shell:
        "bpmpipe effect signature --effect {wildcards.effect} --levels {params.levels}"
        " --campaign {params.campaign} {params.options} --out {output} > {log} 2>&1"


# A pair's interaction (signatures.interactions): the joint runs at one level of each,
# against the singles' runs at the same levels (shared with their signatures).
# lint: software is the bpmpipe environment (common.smk)
rule signature_interaction:
    input:
        first=lambda wildcards: f"{SIGNATURE_DIR}/levels/{wildcards.first}/eta_"
        f"{interaction_level_list(wildcards.first)}.nc",
        second=lambda wildcards: f"{SIGNATURE_DIR}/levels/{wildcards.second}/eta_"
        f"{interaction_level_list(wildcards.second)}.nc",
        optimum=L.optimum,
        config=L.physics,
        record=L.record,
        warm=ancient(L.warmup),
    output:
        f"{SIGNATURE_DIR}/{{first}}+{{second}}.nc",
    wildcard_constraints:
        first="|".join(SIGNATURE_EFFECTS),
        second="|".join(SIGNATURE_EFFECTS),
    params:
        campaign=lambda wildcards, input: str(Path(input.optimum).parent),
        levels=lambda wildcards: f"{interaction_level_list(wildcards.first)},"
        f"{interaction_level_list(wildcards.second)}",
        options=SIGNATURE_OPTIONS,
    resources:
        tasks=1,
    log:
        L.log("signatures", "{first}+{second}"),
    shell:
        "bpmpipe effect interaction --effects {wildcards.first},{wildcards.second}"
        " --levels {params.levels} --campaign {params.campaign} {params.options}"
        " --out {output} > {log} 2>&1"


rule signatures:
    input:
        signature_files(),
