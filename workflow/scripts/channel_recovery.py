from commaware.channel.pipeline import recovery_study
from commaware.runlog import logged

with logged(snakemake.log[0]):
    recovery_study(snakemake.output[0], snakemake.params.designs, snakemake.params.seeds)
