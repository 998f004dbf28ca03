from commaware.channel.quality_steps import scaling_figure_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    scaling_figure_step(list(snakemake.input.accuracy), list(snakemake.input.times), snakemake.output[0],
                        snakemake.params.gstools_max_m)
