from commaware.clustering.pipeline import tour_study
from commaware.runlog import logged

with logged(snakemake.log[0]):
    tour_study(snakemake.output.csv, snakemake.output.json, snakemake.output.fig, **dict(snakemake.params.items()))
