# The `ci` campaign as tests/slurm runs it through profiles/slurm: merged over
# config/config.yaml and config/ci.yaml.  Only the campaign name (its own results
# folder) and the ranks differ: every test is a 2-rank MPI job, and MPI runs equal
# serial runs bit for bit, so the results must equal the local ci campaign's (1 rank).
campaign: ci_slurm
run:
  ranks: 2
