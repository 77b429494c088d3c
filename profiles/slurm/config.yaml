# SLURM profile (snakemake-executor-plugin-slurm): each simulation is one SLURM job.
#   .venv/bin/python -m bpmpipe.campaign run --workflow-profile profiles/slurm
# (the campaign launcher, as make run: one campaign per folder, resumes after a kill)
# Settings measured on this machine class (../shared/notes/snakemake-slurm.md):
# - rules with an `mpi` resource are submitted as `sbatch --ntasks={tasks}` and their
#   command starts MPI itself (`bpmpipe simulate` runs `{mpi} -n {tasks} bpmpipe ucs`);
# - CPUs requested are threads x tasks, so the MPI rules ask for 1 CPU per task (their
#   `threads: run.ranks` is for local runs, jobs x ranks <= cores; cpus_per_task below
#   takes its place here);
# - without slurmdbd sacct never reports completion: poll with squeue;
# - bookkeeping rules (config, design, collect, fit, optimize, report) are `localrules`
#   in the Snakefile and run on the submitting host.
# SIGINT cancels the submitted jobs; after SIGKILL, `scancel` them before resuming.
executor: slurm
jobs: 64
slurm-status-command: squeue
rerun-incomplete: true
keep-going: true
printshellcmds: true
latency-wait: 60
default-resources:
  runtime: 120
  mem_mb_per_cpu: 2000
set-resources:
  simulate:
    cpus_per_task: 1
  validation_run:
    cpus_per_task: 1
  specimen:
    cpus_per_task: 1
  warm_cache:
    cpus_per_task: 1
