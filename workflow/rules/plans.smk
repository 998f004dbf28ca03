"""Plans stage: plans on measured maps, from the channel stage's fit and predicted maps."""

from commaware.plans import CHAPTER_OF_TASK, active_plans, plan_campaigns

PL = config.get("plans", {})
PLANS = active_plans(PL.get("plans", {}), CAMPAIGNS, REAL_PRESENT)
PLANS_SKIPPED = sorted(set(PL.get("plans", {})) - set(PLANS))
# drive and visit plans on measured campaigns, checked against held-out readings (commaware.plans.validate):
# each gets a figure of the predicted and measured CNR along its route
PLANS_ROUTE_CHECKED = sorted(
    p for p, s in PLANS.items()
    if s["task"] in ("drive", "visit") and not any(c in SIM for c in plan_campaigns(s))
    and {**PL.get("validation", {}), **s.get("validation", {})}.get("enabled", True)
)
# online plans (online: true) re-condition the map on the campaign's readings as the robot measures
ONLINE_PLANS = {p for p, spec in PLANS.items() if spec.get("online", False)}


rule plans_run:
    input:
        fit=lambda wc: [f"results/channel/fit/{c}.json" for c in plan_campaigns(PLANS[wc.plan])],
        npz=lambda wc: [f"results/channel/predict/{c}.npz" for c in plan_campaigns(PLANS[wc.plan])],
        meta=lambda wc: [campaign_files(c)["meta"] for c in plan_campaigns(PLANS[wc.plan])],
        truth=lambda wc: [f"results/channel/truth/{c}.npz" for c in plan_campaigns(PLANS[wc.plan]) if c in SIM],
        # the readings: a plan on a measured campaign is checked against a held-out share of them, and an
        # online plan re-conditions the map on them as the robot measures
        csv=lambda wc: [campaign_files(c)["csv"] for c in plan_campaigns(PLANS[wc.plan])
                        if c not in SIM or wc.plan in ONLINE_PLANS],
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
                               "truth": f"results/channel/truth/{c}.npz" if c in SIM else None,
                               "csv": campaign_files(c)["csv"] if c not in SIM or wc.plan in ONLINE_PLANS else None}
                           for c in plan_campaigns(PLANS[wc.plan])},
        validation=PL.get("validation", {}),
        max_samples=config["channel"]["predict"].get("max_samples"),
    log:
        "logs/plans/run_{plan}.log",
    benchmark:
        "benchmarks/plans/run_{plan}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/plans_run.py"


rule plans_validation_figure:
    input:
        plan="results/plans/{plan}/plan.json",
        code=code_of("plans_validation_figure.py"),
    output:
        fig=report("results/plans/{plan}/validation.png", caption="../report/plans_validation.rst", category="Plans on measured maps", subcategory="checked against held-out readings"),
    wildcard_constraints:
        plan=alt_names(PLANS_ROUTE_CHECKED),
    log:
        "logs/plans/validation_figure_{plan}.log",
    benchmark:
        "benchmarks/plans/validation_figure_{plan}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/plans_validation_figure.py"


rule plans_summary:
    input:
        plans=expand("results/plans/{p}/plan.json", p=sorted(PLANS)),
        figures=expand("results/plans/{p}/plan.png", p=sorted(PLANS)),
        validation=expand("results/plans/{p}/validation.png", p=PLANS_ROUTE_CHECKED),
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
    *expand("results/plans/{p}/validation.png", p=PLANS_ROUTE_CHECKED),
]
