from commaware.runlog import logged
from commaware.site_visit.pipeline import equivalence_step

with logged(snakemake.log[0]):
    equivalence_step(snakemake.output[0], snakemake.input.ws, calib_json=snakemake.input.calib, **dict(snakemake.params.items()))
