from commaware.runlog import timing_job

timing_job()  # before numpy: this job takes every core, its timings one BLAS thread

from commaware.channel.quality_steps import real_link_quality_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    real_link_quality_step(snakemake.input.csv, snakemake.input.meta, snakemake.output[0], snakemake.wildcards.dataset,
                           snakemake.wildcards.link, snakemake.params.index, snakemake.params.quality,
                           load_processes=snakemake.params.load_processes)
