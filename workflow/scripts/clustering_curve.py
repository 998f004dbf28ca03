from commaware.clustering.pipeline import curve_study
from commaware.runlog import logged

with logged(snakemake.log[0]):
    curve_study(snakemake.output.json, snakemake.output.fig, **dict(snakemake.params.items()))
