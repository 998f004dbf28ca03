from commaware.channel.pipeline import decomposition_figure
from commaware.runlog import logged

with logged(snakemake.log[0]):
    decomposition_figure(snakemake.output[0], snakemake.params.spec)
