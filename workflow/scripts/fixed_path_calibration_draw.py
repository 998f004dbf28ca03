from commaware.fixed_path.calibration import sweep_draw
from commaware.runlog import logged

with logged(snakemake.log[0]):
    sweep_draw(snakemake.output[0], **dict(snakemake.params.items()))
