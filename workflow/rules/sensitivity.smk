# Sensitivity: standardized effects (Pareto), main effects, interactions, contours of the
# two strongest factors, and the check of the seed paper's finding (E governed by the bond
# modulus, UCS by tensile strength and cohesion).  The fit is refitted with the same
# options (it is deterministic).  The command is given the summary; it writes the other
# outputs beside it, as bpmpipe.campaign.layout names them.


# lint: software is the bpmpipe environment (common.smk)
rule sensitivity:
    input:
        dataset=L.dataset,
    output:
        summary=report(L.sensitivity_summary, caption="../report/sensitivity_summary.rst",
                       category="Sensitivity"),
        tables=[L.effects_table(response) for response in CAMPAIGN.responses],
        figures=[
            report(L.sensitivity_figure(response, figure),
                   caption="../report/sensitivity_figure.rst", category="Sensitivity",
                   subcategory=response, labels={"response": response, "figure": figure})
            for response in CAMPAIGN.responses
            for figure in SENSITIVITY_FIGURES
        ],
    params:
        args=FIT_ARGUMENTS,
    log:
        L.log("sensitivity"),
    shell:
        "python -m bpmpipe.campaign sensitivity --dataset {input.dataset}"
        " --summary {output.summary} {params.args} > {log} 2>&1"
