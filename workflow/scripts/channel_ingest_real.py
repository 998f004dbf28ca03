from commaware.channel.pipeline import ingest_real
from commaware.runlog import logged

with logged(snakemake.log[0]):
    ingest_real(snakemake.params.dataset, snakemake.params.dataset_dir, snakemake.params.outputs,
                snakemake.params.min_samples)
