from commaware.clustering.pipeline import realise_draw
from commaware.runlog import logged

with logged(snakemake.log[0]):
    realise_draw(snakemake.output[0], snakemake.input.plan_json, snakemake.input.plan_npz, **dict(snakemake.params.items()))
