from commaware.runlog import logged
from commaware.site_visit.pipeline import figures_step

with logged(snakemake.log[0]):
    figures_step(snakemake.output.fig52, snakemake.output.fig53, snakemake.input.ws, snakemake.input.low,
                 snakemake.input.high,
                 calib_json=snakemake.input.calib)
