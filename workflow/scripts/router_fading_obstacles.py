from commaware.router.pipeline import run_fading_obstacles
from commaware.runlog import logged

with logged(snakemake.log[0]):
    run_fading_obstacles(snakemake.output.json, snakemake.output.traj, snakemake.output.ber, snakemake.output.three,
                         M=snakemake.params.M, **snakemake.params.spec)
