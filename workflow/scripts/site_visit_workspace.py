from commaware.runlog import logged
from commaware.site_visit.pipeline import workspace_step

with logged(snakemake.log[0]):
    workspace_step(snakemake.output.npz, snakemake.output.json, **dict(snakemake.params.items()))
