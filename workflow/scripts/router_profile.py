from commaware.router.pipeline import run_profile
from commaware.runlog import logged

with logged(snakemake.log[0]):
    run_profile(snakemake.output.json, snakemake.output.fig, fig35_json=snakemake.input.fig35,
                experiment=snakemake.params.experiment, common=snakemake.params.common)
