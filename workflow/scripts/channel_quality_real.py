from commaware.channel.pipeline import real_quality_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    real_quality_step(snakemake.params.links, snakemake.output[0], snakemake.wildcards.dataset,
                      snakemake.params.quality)
