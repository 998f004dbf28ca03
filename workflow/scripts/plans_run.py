from commaware.runlog import logged
from commaware.plans.pipeline import run_plan

with logged(snakemake.log[0]):
    run_plan(snakemake.output.json, snakemake.output.csv, snakemake.output.fig, snakemake.wildcards.plan,
             **snakemake.params)
