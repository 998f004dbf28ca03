from commaware.runlog import logged
from commaware.site_visit.pipeline import speed_step

with logged(snakemake.log[0]):
    speed_step(snakemake.output[0], snakemake.input.ws, calib_json=snakemake.input.calib, **dict(snakemake.params.items()))
