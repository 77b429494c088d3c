# Response surfaces: quadratic OLS in coded factors, ANOVA, backward elimination, tables,
# model files, predicted-vs-actual and residual figures.  The command is given the
# summary; it writes the other outputs beside it, as bpmpipe.campaign.layout names them.

FIT_ARGUMENTS = quoted(
    [f"--transform={response}={name}" for response, name in CAMPAIGN.fit["transform"].items()]
    + [f"--p-to-remove={CAMPAIGN.fit['p_to_remove']!r}"]
    + ([] if CAMPAIGN.fit["eliminate"] else ["--no-eliminate"])
    + [f"--derived={name}" for name in CAMPAIGN.responses if name in DERIVED_RESPONSES]
)


# lint: software is the bpmpipe environment (common.smk)
rule fit:
    input:
        dataset=L.dataset,
    output:
        summary=report(L.fit_summary, caption="../report/fit_summary.rst",
                       category="Response surfaces"),
        models=[L.model(response) for response in CAMPAIGN.responses],
        tables=[L.fit_table(response, table) for response in CAMPAIGN.responses for table in FIT_TABLES],
        figures=[
            report(L.fit_figure(response, figure), caption="../report/fit_figure.rst",
                   category="Response surfaces", subcategory=response,
                   labels={"response": response, "figure": figure})
            for response in CAMPAIGN.responses
            for figure in FIT_FIGURES
        ],
    params:
        args=FIT_ARGUMENTS,
    log:
        L.log("fit"),
    shell:
        "python -m bpmpipe.campaign fit --dataset {input.dataset} --summary {output.summary}"
        " {params.args} > {log} 2>&1"
