from commaware.runlog import logged
from commaware.site_visit.pipeline import go_aggregate_step

with logged(snakemake.log[0]):
    go_aggregate_step(snakemake.output.json, snakemake.output.png, list(snakemake.input.draws),
                      **dict(snakemake.params.items()))
