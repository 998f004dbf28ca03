from commaware.fixed_path.pipeline import aggregate_claims
from commaware.runlog import logged

with logged(snakemake.log[0]):
    aggregate_claims(snakemake.output.claims, snakemake.output.summary, snakemake.output.sensitivity,
                     list(snakemake.input.draws), calibration_json=snakemake.input.calibration,
                     **dict(snakemake.params.items()))
