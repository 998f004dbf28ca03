from commaware.runlog import logged
from commaware.site_visit.pipeline import online_step

with logged(snakemake.log[0]):
    online_step(snakemake.output[0], snakemake.input.ws, snakemake.input.solution,
                calib_json=snakemake.input.calib, **dict(snakemake.params.items()))
