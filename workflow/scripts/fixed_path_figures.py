from commaware.fixed_path.pipeline import make_figures
from commaware.runlog import logged

with logged(snakemake.log[0]):
    out = snakemake.output
    make_figures(out.fig42, out.fig43, out.fig44, out.ratios, list(snakemake.input.draws), out_online=out.online,
                 calibration_json=snakemake.input.calibration, out_calibration=out.calibration,
                 **dict(snakemake.params.items()))
