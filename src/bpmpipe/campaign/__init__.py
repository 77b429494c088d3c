"""The calibration campaign: the glue between the Snakemake DAG and bpmpipe.

One module per stage (:mod:`~bpmpipe.campaign.design`, :mod:`~bpmpipe.campaign.simulate`,
:mod:`~bpmpipe.campaign.collect`, :mod:`~bpmpipe.campaign.fit`,
:mod:`~bpmpipe.campaign.optimize`, :mod:`~bpmpipe.campaign.validate`,
:mod:`~bpmpipe.campaign.report`), the configuration (:mod:`~bpmpipe.campaign.config`),
where files live (:mod:`~bpmpipe.campaign.layout`), progress
(:mod:`~bpmpipe.campaign.tracking`) and the command-line subcommands
(:func:`bpmpipe.cli.campaign.register`).
"""
