"""Site-visit stage (ch. 5): workspace channel -> calibration of alpha_PL,dB and the station distance on
the Fig. 5.2 lengths -> (5.26) low/high -> online (5.29) -> plain vs fast,
speed -> Fig. 5.4 (one job per draw + aggregation) -> figures -> claims -> report section."""

SV = config["site_visit"]
SV_DRAWS = list(range(int(SV["go"]["n_draws"])))
SV_DRAW_JSON = expand("results/site_visit/go/draws/{draw}.json", draw=SV_DRAWS)
SV_FIGURES = {
    "fig52": "results/site_visit/figures/fig5_2.png",
    "fig53": "results/site_visit/figures/fig5_3.png",
    "fig54": "results/site_visit/figures/fig5_4.png",
}
SV_COMMON = {k: SV[k] for k in ["rates", "p_b_th", "motion"]}


rule site_visit_workspace:
    output:
        npz="results/site_visit/workspace.npz",
        json="results/site_visit/workspace.json",
    input:
        code=code_of("site_visit_workspace.py"),
    params:
        seed=SV["seed"],
        channel=SV["channel"],
        workspace=SV["workspace"],
    log:
        "logs/site_visit/workspace.log",
    benchmark:
        "benchmarks/site_visit/workspace.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_workspace.py"


rule site_visit_calibrate:
    output:
        "results/site_visit/calibration.json",
    input:
        ws="results/site_visit/workspace.npz",
        code=code_of("site_visit_calibrate.py"),
    params:
        pois_m=SV["pois_m"],
        q1_bits_per_hz=SV["q1_bits_per_hz"],
        cases=SV["cases"],
        max_sub_m=SV["max_sub_m"],
        calibration=SV["calibration"],
        channel=SV["channel"],
        **SV_COMMON,
    log:
        "logs/site_visit/calibrate.log",
    benchmark:
        "benchmarks/site_visit/calibrate.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_calibrate.py"


rule site_visit_solve:
    output:
        "results/site_visit/solution_{case}.json",
    wildcard_constraints:
        case="low|high",
    input:
        calib="results/site_visit/calibration.json",
        ws="results/site_visit/workspace.npz",
        code=code_of("site_visit_solve.py"),
    params:
        case=lambda wc: wc.case,
        pois_m=SV["pois_m"],
        q1_bits_per_hz=SV["q1_bits_per_hz"],
        cases=SV["cases"],
        max_sub_m=SV["max_sub_m"],
        **SV_COMMON,
    log:
        "logs/site_visit/solve_{case}.log",
    benchmark:
        "benchmarks/site_visit/solve_{case}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_solve.py"


rule site_visit_online:
    output:
        "results/site_visit/online_high.json",
    input:
        calib="results/site_visit/calibration.json",
        ws="results/site_visit/workspace.npz",
        solution="results/site_visit/solution_high.json",
        code=code_of("site_visit_online.py"),
    params:
        online=SV["online"],
        seed=SV["seed"],
        k_ric=SV["channel"]["k_ric"],
        **SV_COMMON,
    log:
        "logs/site_visit/online.log",
    benchmark:
        "benchmarks/site_visit/online.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_online.py"


rule site_visit_equivalence:
    output:
        "results/site_visit/equivalence.json",
    input:
        calib="results/site_visit/calibration.json",
        ws="results/site_visit/workspace.npz",
        code=code_of("site_visit_equivalence.py"),
    params:
        seed=SV["seed"],
        equivalence=SV["equivalence"],
        workspace=SV["workspace"],
        pois_m=SV["pois_m"],
        q1_bits_per_hz=SV["q1_bits_per_hz"],
        cases=SV["cases"],
        max_sub_m=SV["max_sub_m"],
        **SV_COMMON,
    log:
        "logs/site_visit/equivalence.log",
    benchmark:
        "benchmarks/site_visit/equivalence.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_equivalence.py"


rule site_visit_speed:
    output:
        "results/site_visit/speed.json",
    input:
        calib="results/site_visit/calibration.json",
        ws="results/site_visit/workspace.npz",
        code=code_of("site_visit_speed.py"),
    params:
        seed=SV["seed"],
        speed=SV["speed"],
        workspace=SV["workspace"],
        max_sub_m=SV["max_sub_m"],
        **SV_COMMON,
    log:
        "logs/site_visit/speed.log",
    benchmark:
        "benchmarks/site_visit/speed.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_speed.py"


# One job per draw (site_visit.draws_per_job 1), or one per chunk of draws writing the same per-draw files.
for _job in draw_jobs("site_visit_go_draw", "results/site_visit/go/draws/{draw}.json", SV_DRAWS, SV["draws_per_job"]):

    rule:
        name:
            _job.name
        output:
            _job.output,
        wildcard_constraints:
            draw=r"\d+",
        input:
            code=code_of("site_visit_go_draw.py"),
        params:
            draws=_job.draws_param(),
            seed=SV["seed"],
            go=SV["go"],
            channel=SV["channel"],
            motion_sets=SV["motion_sets"],
            rates=SV["rates"],
            p_b_th=SV["p_b_th"],
        log:
            f"logs/site_visit/go_draw_{_job.tag}.log",
        benchmark:
            f"benchmarks/site_visit/go_draw_{_job.tag}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/site_visit_go_draw.py"


rule site_visit_go_aggregate:
    output:
        json="results/site_visit/go/aggregate.json",
        png=report(SV_FIGURES["fig54"], caption="../report/site_visit.rst", category="Ch. 5 site visits", subcategory="figures"),
    input:
        draws=SV_DRAW_JSON,
        code=code_of("site_visit_go_aggregate.py"),
    params:
        go=SV["go"],
        motion_sets=SV["motion_sets"],
    log:
        "logs/site_visit/go_aggregate.log",
    benchmark:
        "benchmarks/site_visit/go_aggregate.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_go_aggregate.py"


rule site_visit_figures:
    output:
        fig52=report(SV_FIGURES["fig52"], caption="../report/site_visit.rst", category="Ch. 5 site visits", subcategory="figures"),
        fig53=report(SV_FIGURES["fig53"], caption="../report/site_visit.rst", category="Ch. 5 site visits", subcategory="figures"),
    input:
        calib="results/site_visit/calibration.json",
        ws="results/site_visit/workspace.npz",
        low="results/site_visit/solution_low.json",
        high="results/site_visit/solution_high.json",
        code=code_of("site_visit_figures.py"),
    log:
        "logs/site_visit/figures.log",
    benchmark:
        "benchmarks/site_visit/figures.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_figures.py"


rule site_visit_claims:
    output:
        "results/claims/site_visit.json",
    input:
        calib="results/site_visit/calibration.json",
        low="results/site_visit/solution_low.json",
        high="results/site_visit/solution_high.json",
        online="results/site_visit/online_high.json",
        equivalence="results/site_visit/equivalence.json",
        go="results/site_visit/go/aggregate.json",
        code=code_of("site_visit_claims.py"),
    params:
        go=SV["go"],
        channel=SV["channel"],
        motion_sets=SV["motion_sets"],
        rates=SV["rates"],
        p_b_th=SV["p_b_th"],
    log:
        "logs/site_visit/claims.log",
    benchmark:
        "benchmarks/site_visit/claims.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_claims.py"


rule site_visit_report:
    output:
        "results/report/site_visit.json",
    input:
        calib="results/site_visit/calibration.json",
        claims="results/claims/site_visit.json",
        low="results/site_visit/solution_low.json",
        high="results/site_visit/solution_high.json",
        online="results/site_visit/online_high.json",
        equivalence="results/site_visit/equivalence.json",
        speed="results/site_visit/speed.json",
        go="results/site_visit/go/aggregate.json",
        workspace="results/site_visit/workspace.json",
        figures=list(SV_FIGURES.values()),
        code=code_of("site_visit_report.py"),
    params:
        figures=SV_FIGURES,
        go=SV["go"],
        channel=SV["channel"],
        workspace=SV["workspace"],
        cases=SV["cases"],
        pois_m=SV["pois_m"],
        p_b_th=SV["p_b_th"],
        bandwidth_hz=SV["bandwidth_hz"],
        noise_dbm=SV["noise_dbm"],
        motion_sets=SV["motion_sets"],
        max_sub_m=SV["max_sub_m"],
        online=SV["online"],
    log:
        "logs/site_visit/report.log",
    benchmark:
        "benchmarks/site_visit/report.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/site_visit_report.py"


REPORT_INPUTS["site_visit"] = [
    "results/claims/site_visit.json",
    "results/report/site_visit.json",
    *SV_FIGURES.values(),
]
