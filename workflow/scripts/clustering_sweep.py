from commaware.clustering.pipeline import sweep_point
from commaware.runlog import logged

with logged(snakemake.log[0]):
    sweep_point(snakemake.output[0], **dict(snakemake.params.items()))
