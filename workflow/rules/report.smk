# The self-contained HTML report (also registered with `snakemake --report`).  Its inputs
# are every file it reads, named by bpmpipe.campaign.report.report_inputs (the stages'
# outputs, the validation runs and their specimens); the command refuses any other list.
# The validation seeds are those of optimum.json's plan (planned_validation_seeds, common.smk).


# lint: software is the bpmpipe environment (common.smk)
rule report:
    input:
        unpack(report_files_before_checkpoint),
        validation_runs=report_files_after_checkpoint("validation_runs"),
        specimens=report_files_after_checkpoint("specimens"),
    output:
        report(L.report, caption="../report/report.rst", category="Report"),
    params:
        seeds=lambda wildcards: quoted(planned_validation_seeds(wildcards)),
    log:
        L.log("report"),
    shell:
        "python -m bpmpipe.campaign report --seeds {params.seeds} --inputs {input}"
        " --out {output} > {log} 2>&1"
