from commaware.report.pipeline import report_step
from commaware.runlog import logged

with logged(snakemake.log[0]):
    report_step(snakemake.output.html, snakemake.output.claims, snakemake.input.claims, snakemake.input.sections,
                snakemake.input.metas, snakemake.params.benchmarks, snakemake.params.config, snakemake.params.title,
                pages_dir=snakemake.output.pages, rules=snakemake.params.rules)
