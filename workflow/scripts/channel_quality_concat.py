from commaware.channel.quality_steps import concat_quality_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    concat_quality_step(list(snakemake.input.links), snakemake.output[0])
