# The configuration files the steps read, and the design table.
#
# Each file is written from params holding exactly its content, so it is rewritten only
# when that content changes (Snakemake's params rerun trigger): a change to, say, the
# validation settings does not touch physics.yaml, so no finished run is redone.


# lint: software is the bpmpipe environment (common.smk)
rule campaign_config:
    output:
        L.record,
    params:
        json=as_json(CAMPAIGN.record()),
    log:
        L.log("campaign_config"),
    shell:
        "python -m bpmpipe.campaign write-config --json {params.json:q} --out {output}"
        " > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule physics_config:
    output:
        L.physics,
    params:
        json=as_json(CAMPAIGN.physics_sections()),
    log:
        L.log("physics_config"),
    shell:
        "python -m bpmpipe.campaign write-config --json {params.json:q} --out {output}"
        " > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule specimen_config:
    output:
        L.specimen_config,
    params:
        json=as_json(CAMPAIGN.specimen_sections()),
    log:
        L.log("specimen_config"),
    shell:
        "python -m bpmpipe.campaign write-config --json {params.json:q} --out {output}"
        " > {log} 2>&1"


# lint: software is the bpmpipe environment (common.smk)
rule design:
    output:
        report(L.design, caption="../report/design.rst", category="Design"),
    params:
        args=quoted(
            [f"--factor={name}={low!r}:{high!r}" for name, (low, high) in CAMPAIGN.factors.items()]
            + [
                f"--fraction={CAMPAIGN.design['fraction']}",
                f"--alpha={CAMPAIGN.design['alpha']}",
                f"--levels={CAMPAIGN.design['levels']}",
                f"--center-points={CAMPAIGN.design['center_points']}",
                f"--base-seed={CAMPAIGN.design['base_seed']}",
                f"--blocks={CAMPAIGN.design['blocks']}",
            ]
            + ([] if CAMPAIGN.design["centre_replicate_seeds"] else ["--shared-centre-seed"])
        ),
    log:
        L.log("design"),
    shell:
        "python -m bpmpipe.campaign design --out {output} {params.args} > {log} 2>&1"
