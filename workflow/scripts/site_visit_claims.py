from commaware.runlog import logged
from commaware.site_visit.pipeline import claims_step

with logged(snakemake.log[0]):
    i = snakemake.input
    claims_step(snakemake.output[0], i.low, i.high, i.online, i.equivalence, i.go, calib_json=i.calib,
                **dict(snakemake.params.items()))
