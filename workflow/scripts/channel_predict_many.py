from commaware.channel.pipeline import predict_campaigns
from commaware.runlog import logged

with logged(snakemake.log[0]):
    predict_campaigns(snakemake.input.csv, snakemake.input.meta, snakemake.input.fit, snakemake.output.npz,
                      snakemake.params.campaigns, snakemake.params.predictors, snakemake.params.real_grid_cells,
                      snakemake.params.max_samples, snakemake.params.figures)
