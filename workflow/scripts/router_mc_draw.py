from commaware.router.pipeline import run_mc_draw
from commaware.runlog import logged

with logged(snakemake.log[0]):
    run_mc_draw(snakemake.output[0], experiment=snakemake.params.experiment, draw=snakemake.params.draw,
                seed=snakemake.params.seed, spec=snakemake.params.spec, common=snakemake.params.common)
