from commaware.channel.pipeline import predict_campaign
from commaware.runlog import logged

with logged(snakemake.log[0]):
    predict_campaign(snakemake.input.csv, snakemake.input.meta, snakemake.input.fit, snakemake.output.npz,
                     snakemake.output.fig, snakemake.wildcards.campaign, snakemake.params.predictors,
                     snakemake.params.sim_spec, snakemake.params.real_grid_cells, snakemake.params.max_samples)
