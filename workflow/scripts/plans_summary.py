from commaware.runlog import logged
from commaware.plans.pipeline import summarise

with logged(snakemake.log[0]):
    summarise(snakemake.output.section, snakemake.input.plans, snakemake.input.figures,
              validation_figures=snakemake.input.validation, **snakemake.params)
