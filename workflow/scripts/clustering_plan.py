from commaware.clustering.pipeline import plan_case
from commaware.runlog import logged

with logged(snakemake.log[0]):
    plan_case(snakemake.output.json, snakemake.output.npz, **dict(snakemake.params.items()))
