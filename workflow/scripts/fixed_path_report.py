from commaware.fixed_path.pipeline import write_report_section
from commaware.runlog import logged

with logged(snakemake.log[0]):
    write_report_section(snakemake.output[0], snakemake.input.claims, snakemake.input.summary,
                         snakemake.input.sensitivity, calibration_json=snakemake.input.calibration,
                         **dict(snakemake.params.items()))
