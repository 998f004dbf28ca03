from commaware.runlog import timing_job

timing_job()  # before numpy: this job takes every core, its timings one BLAS thread

from commaware.channel.pipeline import simulated_quality_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    simulated_quality_step(snakemake.input.truth, snakemake.input.csv, snakemake.input.meta,
                           snakemake.input.fit, snakemake.output[0])
