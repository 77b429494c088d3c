# CI profile: the whole campaign DAG in a few minutes on 2 cores.
#   make run-ci  (= .venv/bin/python -m bpmpipe.campaign run --workflow-profile profiles/ci)
# Use it as the workflow profile (--workflow-profile, not --profile): otherwise
# profiles/default is loaded as the workflow profile too and its keys override these.
#
# The overrides (tiny specimen, fewer centre runs, a campaign name of its own) are in
# config/ci.yaml, merged over config/config.yaml: nested values given with --config
# would arrive as strings.
cores: 2
configfile: [config/ci.yaml]
rerun-incomplete: true
keep-going: true
printshellcmds: true
show-failed-logs: true
