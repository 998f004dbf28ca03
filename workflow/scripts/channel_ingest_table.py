from commaware.channel.pipeline import ingest_table
from commaware.runlog import logged

with logged(snakemake.log[0]):
    ingest_table(snakemake.input.csv, snakemake.input.meta, snakemake.output.csv, snakemake.output.meta)
