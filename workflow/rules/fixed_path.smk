"""Fixed-path stage (ch. 4): one job per channel draw -> claims, figures, report section."""

FP = config["fixed_path"]
FP_DRAWS = list(range(int(FP["n_draws"])))
FP_DRAW_JSON = expand("results/fixed_path/draws/{draw}.json", draw=FP_DRAWS)
FP_CAL = FP["calibration"]
FP_CAL_JSON = "results/fixed_path/calibration.json"
FP_CAL_DRAW_JSON = expand("results/fixed_path/calibration/{cdraw}.json", cdraw=list(range(int(FP_CAL["n_draws"]))))
FP_FIGURES = {
    "fig42": "results/fixed_path/figures/fig4_2.png",
    "fig43": "results/fixed_path/figures/fig4_3.png",
    "fig44": "results/fixed_path/figures/fig4_4.png",
    "ratios": "results/fixed_path/figures/headline_numbers.png",
    "online": "results/fixed_path/figures/online_stop.png",
    "calibration": "results/fixed_path/figures/calibration_plane.png",
}
FP_CAL_KEYS = ["path", "channel", "noise_dbm", "sample_fraction", "predictor", "fit", "p_b_th", "motion", "cases"]
FP_KEYS = ["path", "channel", "noise_dbm", "sample_fraction", "predictor", "fit", "p_b_th", "motion", "cases",
           "sensing", "dp", "alpha_offsets_db"]


# One job per draw (fixed_path.draws_per_job 1), or one per chunk of draws writing the same per-draw files;
# the same for the calibration draws.
for _job in draw_jobs("fixed_path_calibration_draw", "results/fixed_path/calibration/{draw}.json",
                      range(int(FP_CAL["n_draws"])), FP["draws_per_job"]):

    rule:
        name:
            _job.name
        output:
            _job.output,
        wildcard_constraints:
            draw=r"\d+",
        input:
            code=code_of("fixed_path_calibration_draw.py"),
        params:
            draws=_job.draws_param(),
            calibration=FP_CAL,
            **{k: FP[k] for k in FP_CAL_KEYS},
        log:
            f"logs/fixed_path/calibration_{_job.tag}.log",
        benchmark:
            f"benchmarks/fixed_path/calibration_{_job.tag}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/fixed_path_calibration_draw.py"


rule fixed_path_calibration:
    """Calibrate the path-loss intercept and station distance on 154 s / 1.83 m/s."""
    input:
        draws=FP_CAL_DRAW_JSON,
        code=code_of("fixed_path_calibration.py"),
    output:
        FP_CAL_JSON,
    params:
        calibration=FP_CAL,
        path=FP["path"],
        channel=FP["channel"],
    log:
        "logs/fixed_path/calibration.log",
    benchmark:
        "benchmarks/fixed_path/calibration.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/fixed_path_calibration.py"


for _job in draw_jobs("fixed_path_draw", "results/fixed_path/draws/{draw}.json", FP_DRAWS, FP["draws_per_job"]):

    rule:
        name:
            _job.name
        output:
            _job.output,
        wildcard_constraints:
            draw=r"\d+",
        input:
            calibration=FP_CAL_JSON,
            code=code_of("fixed_path_draw.py"),
        params:
            draws=_job.draws_param(),
            seed=FP["seed"],
            **{k: FP[k] for k in FP_KEYS},
        log:
            f"logs/fixed_path/draw_{_job.tag}.log",
        benchmark:
            f"benchmarks/fixed_path/draw_{_job.tag}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/fixed_path_draw.py"


rule fixed_path_claims:
    input:
        draws=FP_DRAW_JSON,
        calibration=FP_CAL_JSON,
        code=code_of("fixed_path_claims.py"),
    output:
        claims="results/claims/fixed_path.json",
        summary=report("results/fixed_path/summary.csv", caption="../report/fixed_path.rst", category="Ch. 4 fixed path", subcategory="tables"),
        sensitivity="results/fixed_path/alpha_sensitivity.json",
    params:
        seed=FP["seed"],
        dp=FP["dp"],
    log:
        "logs/fixed_path/claims.log",
    benchmark:
        "benchmarks/fixed_path/claims.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/fixed_path_claims.py"


rule fixed_path_figures:
    input:
        draws=FP_DRAW_JSON,
        calibration=FP_CAL_JSON,
        code=code_of("fixed_path_figures.py"),
    output:
        **{k: report(v, caption="../report/fixed_path.rst", category="Ch. 4 fixed path", subcategory="figures") for k, v in FP_FIGURES.items()},
    params:
        noise_dbm=FP["noise_dbm"],
        motion=FP["motion"],
        cases=FP["cases"],
    log:
        "logs/fixed_path/figures.log",
    benchmark:
        "benchmarks/fixed_path/figures.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/fixed_path_figures.py"


rule fixed_path_report:
    input:
        claims="results/claims/fixed_path.json",
        summary="results/fixed_path/summary.csv",
        sensitivity="results/fixed_path/alpha_sensitivity.json",
        calibration=FP_CAL_JSON,
        figures=list(FP_FIGURES.values()),
        code=code_of("fixed_path_report.py"),
    output:
        "results/report/fixed_path.json",
    params:
        figures=FP_FIGURES,
        n_draws=int(FP["n_draws"]),
        **{k: FP[k] for k in FP_KEYS},
    log:
        "logs/fixed_path/report.log",
    benchmark:
        "benchmarks/fixed_path/report.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/fixed_path_report.py"


REPORT_INPUTS["fixed_path"] = [
    "results/claims/fixed_path.json",
    FP_CAL_JSON,
    "results/report/fixed_path.json",
    *FP_FIGURES.values(),
]
