from commaware.router.pipeline import run_obstacles
from commaware.runlog import logged

with logged(snakemake.log[0]):
    run_obstacles(snakemake.output.json, snakemake.output.traj, snakemake.output.ber, M=snakemake.params.M, **snakemake.params.spec)
