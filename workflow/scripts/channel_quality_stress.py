from commaware.runlog import timing_job

timing_job()  # before numpy: this job takes every core, its timings one BLAS thread

from commaware.channel.quality_steps import stress_quality_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    stress_quality_step(snakemake.output[0], snakemake.params.name, snakemake.params.seed, snakemake.params.stress,
                        snakemake.params.quality)
