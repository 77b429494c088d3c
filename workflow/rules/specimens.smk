# Specimens: one packing per seed, shared by every run on that seed (common random
# numbers); the centre replicates and the validation runs have seeds of their own.
#
# Before the fan-out, one job compiles every numba kernel into the cache (`bpmpipe
# warmup`), so that parallel jobs load the cache instead of all compiling into it at once
# (docs/design.md §6).  It reruns when the bpmpipe code version changes, and it is an
# ancient() input: its timestamp never makes a finished job rerun.  (Keep warmup.json:
# if it is deleted, every job that depends on it reruns.)


# lint: software is the bpmpipe environment (common.smk)
rule warm_cache:
    output:
        L.warmup,
    params:
        code=CODE_VERSION,
    log:
        L.log("warm_cache"),
    shell:
        "bpmpipe warmup --json > {output}.tmp 2> {log} && mv {output}.tmp {output}"


# lint: software is the bpmpipe environment (common.smk)
rule specimen:
    input:
        config=L.specimen_config,
        warm=ancient(L.warmup),
    output:
        L.specimen("{seed}"),
    log:
        L.log("specimens", "seed_{seed}"),
    shell:
        "bpmpipe genesis --config {input.config} --seed {wildcards.seed} --out {output}"
        " --json > {log} 2>&1"


# The Brazilian test's disc of a seed (campaigns with bts in design.tests): the same
# genesis on the disc the test loads, so a design point's UCS and BTS share the seed's
# packing statistics (not its balls: a disc is not a slice of the cylinder).
# lint: software is the bpmpipe environment (common.smk)
rule disc_specimen:
    input:
        config=L.specimen_config,
        warm=ancient(L.warmup),
    output:
        L.specimen("{seed}", "bts"),
    log:
        L.log("specimens", "disc_{seed}"),
    shell:
        "bpmpipe genesis --config {input.config} --seed {wildcards.seed}"
        " --set specimen.shape=disc --out {output} --json > {log} 2>&1"
