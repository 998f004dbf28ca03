"""Plans stage: plans on measured maps, from the channel stage's fit and predicted maps."""

from commaware.plans import CHAPTER_OF_TASK, active_plans, plan_campaigns

PL = config.get("plans", {})
PLANS = active_plans(PL.get("plans", {}), CAMPAIGNS, REAL_PRESENT)
PLANS_SKIPPED = sorted(set(PL.get("plans", {})) - set(PLANS))


rule plans_run:
    input:
        fit=lambda wc: [f"results/channel/fit/{c}.json" for c in plan_campaigns(PLANS[wc.plan])],
        npz=lambda wc: [f"results/channel/predict/{c}.npz" for c in plan_campaigns(PLANS[wc.plan])],
        meta=lambda wc: [campaign_files(c)["meta"] for c in plan_campaigns(PLANS[wc.plan])],
        truth=lambda wc: [f"results/channel/truth/{c}.npz" for c in plan_campaigns(PLANS[wc.plan]) if c in SIM],
        code=code_of("plans_run.py"),
    output:
        json="results/plans/{plan}/plan.json",
        csv="results/plans/{plan}/plan.csv",
        fig=report("results/plans/{plan}/plan.png", caption="../report/plans.rst", category="Plans on measured maps", subcategory="figures"),
    wildcard_constraints:
        plan=alt_names(sorted(PLANS)),
    params:
        spec=lambda wc: PLANS[wc.plan],
        predictor=PL.get("predictor", "prob_plsh"),
        inputs=lambda wc: {c: {"fit": f"results/channel/fit/{c}.json", "npz": f"results/channel/predict/{c}.npz",
                               "meta": campaign_files(c)["meta"],
                               "truth": f"results/channel/truth/{c}.npz" if c in SIM else None}
                           for c in plan_campaigns(PLANS[wc.plan])},
    log:
        "logs/plans/run_{plan}.log",
    benchmark:
        "benchmarks/plans/run_{plan}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/plans_run.py"


rule plans_summary:
    input:
        plans=expand("results/plans/{p}/plan.json", p=sorted(PLANS)),
        figures=expand("results/plans/{p}/plan.png", p=sorted(PLANS)),
        code=code_of("plans_summary.py"),
    output:
        section="results/report/plans.json",
    params:
        skipped=PLANS_SKIPPED,
    log:
        "logs/plans/summary.log",
    benchmark:
        "benchmarks/plans/summary.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/plans_summary.py"


REPORT_INPUTS["plans"] = [
    "results/report/plans.json",
    *expand("results/plans/{p}/plan.png", p=sorted(PLANS)),
]
