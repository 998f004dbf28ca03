from commaware.runlog import logged
from commaware.site_visit.pipeline import calibrate_step

with logged(snakemake.log[0]):
    calibrate_step(snakemake.output[0], snakemake.input.ws, **dict(snakemake.params.items()))
