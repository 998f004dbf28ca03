from commaware.runlog import timing_job

timing_job()  # before numpy: this job takes every core, its timings one BLAS thread

from commaware.channel.quality_steps import scaling_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    scaling_step(snakemake.params.links, snakemake.output.accuracy, snakemake.output.times, snakemake.wildcards.source,
                 snakemake.params.scaling)
