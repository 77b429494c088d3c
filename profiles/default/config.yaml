# Default profile: used by `make run` and a plain `snakemake` in this folder (a
# top-level Snakefile finds profiles/default beside it).  Local execution on every core.
#
# Resume: run the same command again after Ctrl-C, a kill or a failed run.
#   rerun-incomplete  redo jobs whose outputs an interruption left incomplete;
#   keep-going        when one run fails, finish the independent ones.
#
# Snakemake's directory lock is kept: a second campaign started in this folder while one
# runs is refused.  Start campaigns with `make run` (= `.venv/bin/python -m
# bpmpipe.campaign run`, which passes its arguments on to Snakemake): after a SIGKILL or
# a power loss it removes the killed campaign's stale Snakemake lock itself, so the same
# command resumes; a plain `snakemake` would need `snakemake --unlock` first.  See
# docs/campaign.md.
#
# MPI: with run.ranks > 1 each simulation job takes `threads: ranks` cores, so Snakemake
# runs at most cores // ranks simulations at once (jobs x ranks <= cores).
cores: all
rerun-incomplete: true
keep-going: true
printshellcmds: true
show-failed-logs: true
