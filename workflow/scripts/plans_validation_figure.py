from commaware.runlog import logged
from commaware.plans.validate_report import validation_figure

with logged(snakemake.log[0]):
    validation_figure(snakemake.output.fig, snakemake.input.plan)
