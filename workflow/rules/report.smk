"""Report stage: every stage's claims and sections -> reports/index.html and reports/pages/.

Provenance: ``params.rules`` describes every rule of the workflow (script, params by name), and the
builder reads Snakemake's job metadata (.snakemake/metadata) for the rule and inputs of each artifact.
"""

from commaware.report.provenance import describe_rules


# Snakemake's own report (`snakemake --report reports/workflow.html`): the stages mark their final figures
# and tables with report(...), captions in workflow/report/<stage>.rst, one category per chapter.
report: "../report/workflow.rst"


rule report:
    input:
        claims=lambda wc: sorted(p for paths in REPORT_INPUTS.values() for p in paths if p.startswith("results/claims/")),
        sections=lambda wc: sorted(p for paths in REPORT_INPUTS.values() for p in paths if p.startswith("results/report/")),
        other=lambda wc: sorted(
            p for paths in REPORT_INPUTS.values() for p in paths if not p.startswith(("results/claims/", "results/report/"))
        ),
        metas=expand("results/channel/campaigns/{c}.yaml", c=CAMPAIGNS),
        code=code_of("report_build.py"),
        assets=sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "commaware", "report", "templates", "*.js"))),
    output:
        html="reports/index.html",
        claims="reports/claims.json",
        pages=directory("reports/pages"),
    params:
        config=config,
        title=config.get("report", {}).get("title", "commaware — reproduction report"),
        benchmarks="benchmarks",
        rules=describe_rules(workflow.rules),
    log:
        "logs/report/report.log",
    benchmark:
        "benchmarks/report/report.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/report_build.py"
