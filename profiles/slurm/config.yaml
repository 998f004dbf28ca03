# Slurm workflow profile: `snakemake --workflow-profile profiles/slurm all` submits every job
# (one per Monte Carlo draw, see CONTRIBUTING.md) to Slurm through snakemake-executor-plugin-slurm.
# Adjust `default-resources` (partition, runtime) and, on a cluster with accounting, drop
# `slurm-no-account` or give `slurm_account` in default-resources. See docs/cluster.md.
executor: slurm
jobs: 100                       # jobs queued/running at a time
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
latency-wait: 60                # shared file systems: wait for outputs written on another node
retries: 1                      # a node lost mid-job is retried once (jobs are deterministic)
max-status-checks-per-second: 2
local-cores: 1                  # the aggregation of small jobs on the submit host stays light
default-resources:
  mem_mb: 2000
  runtime: 60                   # minutes
  cpus_per_task: 1
# Single-threaded BLAS in every job: one job per core is how the workflow scales (workflow/Snakefile).
slurm-no-account: true          # clusters without Slurm accounting (sacctmgr); remove if you charge an account
slurm-status-command: squeue    # works without slurmdbd; use sacct where accounting is on
slurm-init-seconds-before-status-checks: 5
