from commaware.channel.pipeline import simulate_campaign
from commaware.runlog import logged

with logged(snakemake.log[0]):
    simulate_campaign(snakemake.output.csv, snakemake.output.meta, snakemake.output.truth,
                      snakemake.wildcards.campaign, snakemake.params.spec)
