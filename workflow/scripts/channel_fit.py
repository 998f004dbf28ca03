from commaware.channel.pipeline import fit_campaign
from commaware.runlog import logged

with logged(snakemake.log[0]):
    fit_campaign(snakemake.input.csv, snakemake.input.meta, snakemake.output.fit, snakemake.output.fig,
                 snakemake.wildcards.campaign)
