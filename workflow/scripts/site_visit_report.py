from commaware.runlog import logged
from commaware.site_visit.report_section import report_step

with logged(snakemake.log[0]):
    i = snakemake.input
    report_step(snakemake.output[0], i.claims, i.low, i.high, i.online, i.equivalence, i.speed, i.go, i.workspace,
                calib_json=i.calib,
                **dict(snakemake.params.items()))
