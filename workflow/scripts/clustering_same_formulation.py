from commaware.clustering.pipeline import same_formulation_case
from commaware.runlog import logged

with logged(snakemake.log[0]):
    same_formulation_case(snakemake.output[0], **dict(snakemake.params.items()))
