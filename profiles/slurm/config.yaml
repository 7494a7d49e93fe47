# Run the campaign on a SLURM cluster, one batch job per simulation (docs/workflow.md):
#
#   pip install snakemake-executor-plugin-slurm     # once, on the login node
#   snakemake --workflow-profile profiles/slurm     # replaces profiles/default
#
# Not tested here (no cluster); edit the account, partition and limits for your site.
executor: slurm
jobs: 50                 # batch jobs in the queue at a time
latency-wait: 60         # s: shared file systems show new files late
retries: 1               # a run killed at its time limit resumes from results/checkpoints/
printshellcmds: true
default-resources:
  slurm_account: "my_account"
  slurm_partition: "compute"
  runtime: 30            # min, summary/fit/plots
  mem_mb: 4000
set-threads:
  simulate: 8            # numba threads per run (NUMBA_NUM_THREADS follows)
set-resources:
  simulate:
    cpus_per_task: 8
    runtime: 720         # min per run: see docs/workflow.md for the measured speed
    mem_mb: 8000
