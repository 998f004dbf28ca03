# Default workflow profile (picked up by a plain `snakemake` in the repository root).
printshellcmds: true
rerun-incomplete: true
show-failed-logs: true
latency-wait: 10
