from commaware.fixed_path.calibration import calibrate
from commaware.runlog import logged

with logged(snakemake.log[0]):
    calibrate(snakemake.output[0], list(snakemake.input.draws), **dict(snakemake.params.items()))
