# Run the campaign on a SLURM cluster, one batch job per simulation (docs/workflow.md):
#
#   pip install "snakemake-executor-plugin-slurm~=2.8.0"   # once, on the login node
#   snakemake --workflow-profile profiles/slurm     # replaces profiles/default
#
# Tested with Slurm 22.05.8 (Debian 12's slurm-wlm) and snakemake-executor-plugin-slurm 2.8.0
# on a single node on localhost (tests/test_workflow_slurm.py: this file with the account,
# partition and sizes replaced): every output, a failed job resubmitted by `retries`, and a
# scancelled run resumed from its checkpoint. Not tested on a multi-node cluster. Edit the
# account, partition and limits for your site.
executor: slurm
jobs: 50                 # batch jobs in the queue at a time
latency-wait: 60         # s: shared file systems show new files late
retries: 1               # a failed job is resubmitted once; a run that was stopped (scancel,
                         # its time limit) resumes from its checkpoint in results/checkpoints/
printshellcmds: true
# Job states come from `sacct` (the plugin's default). On a cluster without an accounting
# database (sacct says "accounting storage is disabled"), read them from squeue instead; this
# needs MinJobAge (scontrol show config) of at least 120 s:
# slurm-status-command: squeue
# Only `simulate` is a batch job: the summary, fit and plots are localrules and run where
# Snakemake runs, whatever is set here.
default-resources:
  slurm_account: "my_account"
  slurm_partition: "compute"
  runtime: 30            # min, a batch job without its own runtime
  mem_mb: 4000
set-threads:
  simulate: 8            # numba threads per run (NUMBA_NUM_THREADS follows)
set-resources:
  simulate:
    cpus_per_task: 8
    runtime: 720         # min per run: see docs/workflow.md for the measured speed
    mem_mb: 8000
