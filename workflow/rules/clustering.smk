"""Clustering stage (ch. 6): Sierpinski curve, curve tours, Algorithms 1-3, Theorem 8, Figs. 6.2, 6.4-6.7."""

CL = config["clustering"]
CL_CASES = ["uniform", "nonuniform"]
CL_KINDS = ["rate", "chi2"]
CL_DRAWS = list(range(int(CL["n_draws"])))
CL_SWEEP_VALUES = {
    (case, kind): CL["sweep"][case]["rates_bps" if kind == "rate" else "chi2_db"]
    for case in CL_CASES
    for kind in CL_KINDS
}
CL_SWEEP_JSON = [
    f"results/clustering/sweep/{case}_{kind}_{i}.json"
    for (case, kind), values in CL_SWEEP_VALUES.items()
    for i in range(len(values))
]
CL_DRAW_JSON = expand("results/clustering/draws/{case}_{draw}.json", case=CL_CASES, draw=CL_DRAWS)
CL_FIG = {
    "fig62": "results/clustering/figures/fig6_2.png",
    "fig64": "results/clustering/figures/fig6_4.png",
    "fig65": "results/clustering/figures/fig6_5.png",
    "fig66": "results/clustering/figures/fig6_6.png",
    "fig67": "results/clustering/figures/fig6_7.png",
    "tours": "results/clustering/figures/tour_ratio.png",
}
CL_PLAN = dict(n_grid=CL["n_grid"], depth=CL["depth"], tour_method=CL["tour_method"], max_iter=CL["max_iter"])


rule clustering_curve:
    output:
        json="results/clustering/curve.json",
        fig=report(CL_FIG["fig62"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
    input:
        code=code_of("clustering_curve.py"),
    params:
        seed=CL["seed"],
        depth=CL["curve"]["depth"],
        n_pairs=CL["curve"]["n_pairs"],
        n_uniform=CL["curve"]["n_uniform"],
        fig_level=CL["curve"]["fig_level"],
        fig_points=CL["curve"]["fig_points"],
    log:
        "logs/clustering/curve.log",
    benchmark:
        "benchmarks/clustering/curve.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_curve.py"


rule clustering_tours:
    output:
        csv=report("results/clustering/tours.csv", caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="tables"),
        json="results/clustering/tours.json",
        fig=report(CL_FIG["tours"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
    input:
        code=code_of("clustering_tours.py"),
    params:
        seed=CL["seed"],
        exact_sizes=CL["tours"]["exact_sizes"],
        heuristic_sizes=CL["tours"]["heuristic_sizes"],
        large_sizes=CL["tours"]["large_sizes"],
        reps=CL["tours"]["reps"],
    log:
        "logs/clustering/tours.log",
    benchmark:
        "benchmarks/clustering/tours.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_tours.py"


rule clustering_plan:
    output:
        json="results/clustering/plan_{case}.json",
        npz="results/clustering/plan_{case}.npz",
    wildcard_constraints:
        case=alt_names(CL_CASES),
    input:
        code=code_of("clustering_plan.py"),
    params:
        case=lambda wc: wc.case,
        setup=CL["setup"],
        case_cfg=lambda wc: CL[wc.case],
        nonuniform=CL["nonuniform"],
        sensitivity_gain_1m_db=CL["sensitivity_gain_1m_db"],
        **CL_PLAN,
    log:
        "logs/clustering/plan_{case}.log",
    benchmark:
        "benchmarks/clustering/plan_{case}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_plan.py"


rule clustering_same_formulation:
    output:
        "results/clustering/same_formulation_{case}.json",
    wildcard_constraints:
        case=alt_names(CL_CASES),
    input:
        code=code_of("clustering_same_formulation.py"),
    params:
        case=lambda wc: wc.case,
        setup=CL["setup"],
        case_cfg=lambda wc: CL[wc.case],
        nonuniform=CL["nonuniform"],
        **CL_PLAN,
    log:
        "logs/clustering/same_formulation_{case}.log",
    benchmark:
        "benchmarks/clustering/same_formulation_{case}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_same_formulation.py"


# One job per draw (clustering.draws_per_job 1), or one per chunk of draws of a case writing the same
# per-draw files.
for _job in draw_jobs("clustering_draw", "results/clustering/draws/{case}_{draw}.json", CL_DRAWS, CL["draws_per_job"]):

    rule:
        name:
            _job.name
        output:
            _job.output,
        wildcard_constraints:
            case=alt_names(CL_CASES),
            draw=r"\d+",
        input:
            plan_json="results/clustering/plan_{case}.json",
            plan_npz="results/clustering/plan_{case}.npz",
            code=code_of("clustering_draw.py"),
        params:
            case=lambda wc: wc.case,
            draws=_job.draws_param(),
            seed=CL["seed"],
            setup=CL["setup"],
            case_cfg=lambda wc: CL[wc.case],
            nonuniform=CL["nonuniform"],
            depth=CL["depth"],
        log:
            f"logs/clustering/draw_{{case}}_{_job.tag}.log",
        benchmark:
            f"benchmarks/clustering/draw_{{case}}_{_job.tag}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/clustering_draw.py"


rule clustering_sweep:
    output:
        "results/clustering/sweep/{case}_{kind}_{idx}.json",
    wildcard_constraints:
        case=alt_names(CL_CASES),
        kind=alt_names(CL_KINDS),
        idx=r"\d+",
    input:
        code=code_of("clustering_sweep.py"),
    params:
        case=lambda wc: wc.case,
        kind=lambda wc: wc.kind,
        value=lambda wc: float(CL_SWEEP_VALUES[(wc.case, wc.kind)][int(wc.idx)]),
        seed=CL["seed"],
        setup=CL["setup"],
        case_sweep=lambda wc: CL["sweep"][wc.case],
        nonuniform=CL["nonuniform"],
        n_draws=CL["n_draws"],
        **CL_PLAN,
    log:
        "logs/clustering/sweep_{case}_{kind}_{idx}.log",
    benchmark:
        "benchmarks/clustering/sweep_{case}_{kind}_{idx}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_sweep.py"


rule clustering_aggregate:
    input:
        curve="results/clustering/curve.json",
        fig62=CL_FIG["fig62"],
        tours="results/clustering/tours.json",
        tour_fig=CL_FIG["tours"],
        plan_json=expand("results/clustering/plan_{case}.json", case=CL_CASES),
        plan_npz=expand("results/clustering/plan_{case}.npz", case=CL_CASES),
        same=expand("results/clustering/same_formulation_{case}.json", case=CL_CASES),
        draws=CL_DRAW_JSON,
        sweeps=CL_SWEEP_JSON,
        code=code_of("clustering_aggregate.py"),
    output:
        claims="results/claims/clustering.json",
        section="results/report/clustering.json",
        summary="results/clustering/summary.json",
        fig64=report(CL_FIG["fig64"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
        fig65=report(CL_FIG["fig65"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
        fig66=report(CL_FIG["fig66"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
        fig67=report(CL_FIG["fig67"], caption="../report/clustering.rst", category="Ch. 6 clustering", subcategory="figures"),
    params:
        setup=CL["setup"],
        nonuniform=CL["nonuniform"],
        seed=CL["seed"],
    log:
        "logs/clustering/aggregate.log",
    benchmark:
        "benchmarks/clustering/aggregate.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/clustering_aggregate.py"


REPORT_INPUTS["clustering"] = [
    "results/claims/clustering.json",
    "results/report/clustering.json",
    *CL_FIG.values(),
]
