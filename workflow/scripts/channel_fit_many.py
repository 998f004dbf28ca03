from commaware.channel.pipeline import fit_campaigns
from commaware.runlog import logged

with logged(snakemake.log[0]):
    fit_campaigns(snakemake.input.csv, snakemake.input.meta, snakemake.output.fit, snakemake.params.campaigns,
                  snakemake.params.figures)
