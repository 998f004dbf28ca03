from commaware.fixed_path.pipeline import solve_draw
from commaware.runlog import logged

with logged(snakemake.log[0]):
    solve_draw(snakemake.output[0], calibration_json=snakemake.input.calibration, **dict(snakemake.params.items()))
