"""Report stage: gather every stage's claims and sections into reports/index.html."""


rule report:
    input:
        claims=lambda wc: sorted(p for paths in REPORT_INPUTS.values() for p in paths if p.startswith("results/claims/")),
        sections=lambda wc: sorted(p for paths in REPORT_INPUTS.values() for p in paths if p.startswith("results/report/")),
        other=lambda wc: sorted(
            p for paths in REPORT_INPUTS.values() for p in paths if not p.startswith(("results/claims/", "results/report/"))
        ),
        metas=expand("results/channel/campaigns/{c}.yaml", c=CAMPAIGNS),
        code=lib("report", "claims"),
    output:
        html="reports/index.html",
        claims="reports/claims.json",
    params:
        config=config,
        title=config.get("report", {}).get("title", "commaware — reproduction report"),
        benchmarks="benchmarks",
    log:
        "logs/report/report.log",
    benchmark:
        "benchmarks/report/report.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/report_build.py"
