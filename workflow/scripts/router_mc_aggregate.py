from commaware.router.pipeline import aggregate_mc
from commaware.runlog import logged

with logged(snakemake.log[0]):
    aggregate_mc(snakemake.input.draws, snakemake.output.json, snakemake.output.fig, figure=snakemake.params.figure,
                 experiments=snakemake.params.experiments)
