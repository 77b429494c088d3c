# SLURM profile (snakemake-executor-plugin-slurm): each simulation is one SLURM job of
# run.ranks MPI tasks; bookkeeping rules run on the submitting host.  docs/slurm.md.
#
#   .venv/bin/python profiles/slurm/run.py [snakemake args]      # start, and resume
#
# run.py = the campaign launcher (`python -m bpmpipe.campaign run --workflow-profile
# profiles/slurm`: one campaign per folder, a killed campaign's stale lock removed), after
# cancelling the SLURM jobs a killed campaign of this folder left behind (SIGKILL orphans
# them).  Use it as the workflow profile (--workflow-profile), as run.py does.
#
# Partition, account, wall time and memory of every job come from these environment
# variables, read when the campaign starts (defaults in brackets):
#   BPMPIPE_SLURM_PARTITION       [the cluster's default partition]
#   BPMPIPE_SLURM_ACCOUNT         [your default account; the plugin guesses it with sacct]
#   BPMPIPE_SLURM_RUNTIME         wall time of a job, minutes [120]
#   BPMPIPE_SLURM_MEM_MB_PER_CPU  memory per CPU (= per MPI rank), MB [2000]
# (or give --default-resources / --set-resources: they replace these keys).
#
# Settings measured on this machine class (docs/slurm.md):
# - rules with an `mpi` resource (simulate, validation_run, validation_extreme_run) go as
#   `sbatch --ntasks={tasks}` with tasks = run.ranks, and their command starts MPI itself
#   (`bpmpipe simulate` runs `{mpi} -n {tasks} bpmpipe ucs`).  The plugin refuses an
#   `mpi` job of 1 task, so with run.ranks = 1 the rules carry no `mpi` resource and a
#   test is a plain one-task job;
# - CPUs requested are tasks x cpus_per_task, and cpus_per_task defaults to the rule's
#   threads (= run.ranks, for local runs): so the MPI rules ask for 1 CPU per task;
# - without slurmdbd sacct never reports completion: poll with squeue (works with
#   accounting too; MinJobAge must exceed 3 x the first status-check delay);
# - job names are bpmpipe_<run uuid> (slurm-jobname-prefix): run.py finds this campaign's
#   orphans by that name and their working folder;
# - SLURM logs: .snakemake/slurm_logs/rule_<rule>/<wildcards>/<jobid>.log (kept for jobs
#   that succeed too); a failed job's log path is in Snakemake's error message.
executor: slurm
jobs: 100
slurm-status-command: squeue
slurm-jobname-prefix: bpmpipe
slurm-keep-successful-logs: true
rerun-incomplete: true
keep-going: true
printshellcmds: true
show-failed-logs: true
latency-wait: 60
default-resources:
  slurm_partition: "__import__('os').environ.get('BPMPIPE_SLURM_PARTITION', '')"
  slurm_account: "__import__('os').environ.get('BPMPIPE_SLURM_ACCOUNT', '')"
  runtime: "int(__import__('os').environ.get('BPMPIPE_SLURM_RUNTIME', '120'))"
  mem_mb_per_cpu: "int(__import__('os').environ.get('BPMPIPE_SLURM_MEM_MB_PER_CPU', '2000'))"
set-resources:
  simulate:
    cpus_per_task: 1
  simulate_other_test:
    cpus_per_task: 1
  validation_run:
    cpus_per_task: 1
  validation_other_test_run:
    cpus_per_task: 1
  validation_extreme_run:
    cpus_per_task: 1
  specimen:
    cpus_per_task: 1
  disc_specimen:
    cpus_per_task: 1
  warm_cache:
    cpus_per_task: 1
