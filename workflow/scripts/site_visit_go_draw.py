from commaware.runlog import logged
from commaware.site_visit.pipeline import go_draw_step

with logged(snakemake.log[0]):
    go_draw_step(snakemake.output[0], **dict(snakemake.params.items()))
