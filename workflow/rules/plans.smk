"""Plans stage: plans on measured maps, from the channel stage's fit and predicted maps."""

from commaware.plans import CHAPTER_OF_TASK, active_plans, plan_campaigns

PL = config.get("plans", {})
PLANS = active_plans(PL.get("plans", {}), CAMPAIGNS, REAL_PRESENT)
PLANS_SKIPPED = sorted(set(PL.get("plans", {})) - set(PLANS))
# what an online plan (online: true) imports besides the map: the campaign table reader and Lemma 2 on the
# campaign's samples plus the robot's measurements (exact or local kriging, commaware.plans.online)
ONLINE_CODE = ["channel/local_predict", "channel/spectral_reml", "channel/kernels", "channel/linalg_kernels",
               "channel/campaign_meta"]
ONLINE_PLANS = {p for p, spec in PLANS.items() if spec.get("online", False)}


rule plans_run:
    input:
        fit=lambda wc: [f"results/channel/fit/{c}.json" for c in plan_campaigns(PLANS[wc.plan])],
        npz=lambda wc: [f"results/channel/predict/{c}.npz" for c in plan_campaigns(PLANS[wc.plan])],
        meta=lambda wc: [campaign_files(c)["meta"] for c in plan_campaigns(PLANS[wc.plan])],
        truth=lambda wc: [f"results/channel/truth/{c}.npz" for c in plan_campaigns(PLANS[wc.plan]) if c in SIM],
        # an online plan re-conditions the map on the campaign's own readings (its canonical table)
        csv=lambda wc: [campaign_files(c)["csv"] for c in plan_campaigns(PLANS[wc.plan]) if wc.plan in ONLINE_PLANS],
        code=lambda wc: lib(CHAPTER_OF_TASK[PLANS[wc.plan]["task"]], "plans", "channel/maps", "channel/types",
                            "channel/table", "channel/predict", "channel/diagnostics", "channel/fit_base",
                            *(ONLINE_CODE if wc.plan in ONLINE_PLANS else [])),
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
                               "csv": campaign_files(c)["csv"] if wc.plan in ONLINE_PLANS else None}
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
        code=lib("plans", "report", "channel/diagnostics"),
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
