from commaware.router.pipeline import run_closed_forms
from commaware.runlog import logged

with logged(snakemake.log[0]):
    run_closed_forms(snakemake.output.json, snakemake.output.fig311, snakemake.output.fig312, snakemake.output.fig313,
                     M=snakemake.params.M, seed=snakemake.params.seed, **snakemake.params.spec)
