"""Router stage (ch. 3): formations with obstacles, closed forms, window-search Monte Carlo, claims, report."""

RT = config["router"]
RT_WIN = RT["window"]
RT_EXPS = sorted(RT_WIN["experiments"])
RT_FIG_EXPS = {}
for _e in RT_EXPS:
    RT_FIG_EXPS.setdefault(RT_WIN["experiments"][_e]["figure"], []).append(_e)
RT_MC_FIGS = sorted(RT_FIG_EXPS)
RT_DRAWS = list(range(int(RT_WIN["n_draws"])))
# the Fig. 3.5 mechanism (expected BER along the TX-RX segment) needs the Fig. 3.5 experiment
RT_PROFILE_EXP = RT_FIG_EXPS["fig3_5"][0] if "fig3_5" in RT_FIG_EXPS else None

RT_FIGURES = [
    {"path": "results/router/figures/fig3_2_3_3.png",
     "caption": "Figs 3.2-3.3: router trajectories (empty circle: start, filled: end) minimising the BER (left) and "
                "maximising the Fiedler eigenvalue (right) around walled obstacles (grey), LP step (3.27)."},
    {"path": "results/router/figures/fig3_4.png",
     "caption": "Fig. 3.4: end-to-end BER along the two trajectories (cut-off SNR (3.28), alpha 2500, n_PL 2)."},
    {"path": "results/router/figures/fig3_5.png",
     "caption": "Fig. 3.5: window search (16 x 16 m) with Det PL, Prob PL, Prob PL/SH; n_PL 2, xi 10 dB, beta 10 m, Rician K 5, 5 % samples.",
     "n_draws": len(RT_DRAWS)},
    {"path": "results/router/figures/fig3_6.png",
     "caption": "Fig. 3.6: Det PL/SH vs Prob PL/SH with two window sizes; xi 8 dB, beta 10 m, K 5.", "n_draws": len(RT_DRAWS)},
    {"path": "results/router/figures/fig3_7.png",
     "caption": "Fig. 3.7: Prob PL/SH with and without the 1.6 x 1.6 m jitter; xi 4 dB, K 2.", "n_draws": len(RT_DRAWS)},
    {"path": "results/router/figures/fig3_9.png",
     "caption": "Fig. 3.9: four routers with the fitted channel of 3.3.3 (alpha 3320, n 2.32, xi^2 11.68, beta 1.2 m, rho^2 9.99): "
                "Prob PL with the gamma objective (3.38), with the exact log-normal objective (3.31), and the Fiedler baseline."},
    {"path": "results/router/figures/footnote3_three_routers.png",
     "caption": "Footnote 3: three routers on layout 1 (top, the L-shaped corridor) and on a second layout (bottom, two offset "
                "walls), same fitted channel: Prob PL with the gamma objective (3.38), with the exact log-normal objective (3.31), "
                "and the Fiedler baseline."},
    {"path": "results/router/figures/fig3_10.png",
     "caption": "Fig. 3.10 and footnote 3: average end-to-end BER (exact log-normal average) along the trajectories, four and three routers (layout 1) and three routers (layout 2)."},
    {"path": "results/router/figures/fig3_11.png", "caption": "Fig. 3.11: power ratio (3.54), p_b,1,m,th = 1e-3, vs m and n_PL."},
    {"path": "results/router/figures/fig3_12.png",
     "caption": "Fig. 3.12: average BER of the path-loss-only design with the same total power (3.55-3.62), one router, vs the fading-aware design."},
    {"path": "results/router/figures/fig3_13.png",
     "caption": "Fig. 3.13: optimal communication-motion trajectories (3.68) for C/varpi = 2.1e-3 (left) and 122.1 (right); "
                "crosses: the solution of (3.49) (Lemma 9)."},
    {"path": "results/router/figures/fig3_16.png",
     "caption": "Fig. 3.16: average BER vs localization error std for a shadowing-dominated and a multipath-dominated channel (step 0.4 m).",
     "n_draws": len(RT_DRAWS)},
]
if RT_PROFILE_EXP is not None:
    RT_FIGURES.append(
        {"path": "results/router/figures/fig3_5_profile.png",
         "caption": "Fig. 3.5 mechanism: expected end-to-end BER of one router along the TX-RX segment at the channel the routers "
                    "estimated (mean alpha-hat, n-hat, sigma-hat over the draws): Det PL (3.14), Prob PL (3.37), exact log-normal (3.31); "
                    "legend: variation over the middle 80 % of the segment.",
         "n_draws": len(RT_DRAWS)})


rule router_obstacles:
    output:
        json="results/router/obstacles.json",
        traj=report("results/router/figures/fig3_2_3_3.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
        ber=report("results/router/figures/fig3_4.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
    input:
        code=code_of("router_obstacles.py"),
    params:
        M=RT["M"],
        spec=RT["obstacles"],
    log:
        "logs/router/obstacles.log",
    benchmark:
        "benchmarks/router/obstacles.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_obstacles.py"


rule router_fading_obstacles:
    output:
        json="results/router/fading_obstacles.json",
        traj=report("results/router/figures/fig3_9.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
        ber=report("results/router/figures/fig3_10.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
        three=report("results/router/figures/footnote3_three_routers.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
    input:
        code=code_of("router_fading_obstacles.py"),
    params:
        M=RT["M"],
        spec=RT["fading_obstacles"],
    log:
        "logs/router/fading_obstacles.log",
    benchmark:
        "benchmarks/router/fading_obstacles.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_fading_obstacles.py"


rule router_closed_forms:
    output:
        json="results/router/closed_forms.json",
        fig311=report("results/router/figures/fig3_11.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
        fig312=report("results/router/figures/fig3_12.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
        fig313=report("results/router/figures/fig3_13.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
    input:
        code=code_of("router_closed_forms.py"),
    params:
        M=RT["M"],
        seed=RT["seed"],
        spec=RT["closed_forms"],
    log:
        "logs/router/closed_forms.log",
    benchmark:
        "benchmarks/router/closed_forms.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_closed_forms.py"


# One job per draw (window.draws_per_job 1), or one per chunk of draws writing the same per-draw files.
for _job in draw_jobs("router_mc_draw", "results/router/mc/{experiment}/draw_{draw}.json", RT_DRAWS,
                      RT_WIN["draws_per_job"]):

    rule:
        name:
            _job.name
        output:
            _job.output,
        wildcard_constraints:
            experiment=alt_names(RT_EXPS),
            draw=r"\d+",
        input:
            code=code_of("router_mc_draw.py"),
        params:
            experiment=lambda wc: wc.experiment,
            draws=_job.draws_param(),
            seed=RT["seed"],
            spec=lambda wc: RT_WIN["experiments"][wc.experiment],
            common=RT_WIN["common"],
        log:
            f"logs/router/mc_{{experiment}}_{_job.tag}.log",
        benchmark:
            f"benchmarks/router/mc_{{experiment}}_{_job.tag}.tsv"
        conda:
            "../envs/commaware.yaml"
        script:
            "../scripts/router_mc_draw.py"


rule router_mc_aggregate:
    output:
        json="results/router/{figure}.json",
        fig=report("results/router/figures/{figure}.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
    wildcard_constraints:
        figure=alt_names(RT_MC_FIGS),
    input:
        draws=lambda wc: expand("results/router/mc/{experiment}/draw_{draw}.json", experiment=RT_FIG_EXPS[wc.figure], draw=RT_DRAWS),
        code=code_of("router_mc_aggregate.py"),
    params:
        figure=lambda wc: wc.figure,
        experiments=lambda wc: {e: RT_WIN["experiments"][e] for e in RT_FIG_EXPS[wc.figure]},
    log:
        "logs/router/mc_aggregate_{figure}.log",
    benchmark:
        "benchmarks/router/mc_aggregate_{figure}.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_mc_aggregate.py"


rule router_profile:
    output:
        json="results/router/profile.json",
        fig=report("results/router/figures/fig3_5_profile.png", caption="../report/router.rst", category="Ch. 3 robotic routers", subcategory="figures"),
    input:
        fig35="results/router/fig3_5.json",
        code=code_of("router_profile.py"),
    params:
        experiment=RT_PROFILE_EXP,
        common=RT_WIN["common"],
    log:
        "logs/router/profile.log",
    benchmark:
        "benchmarks/router/profile.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_profile.py"


rule router_claims:
    output:
        claims="results/claims/router.json",
        section="results/report/router.json",
    input:
        obstacles="results/router/obstacles.json",
        fading="results/router/fading_obstacles.json",
        closed="results/router/closed_forms.json",
        mc=expand("results/router/{figure}.json", figure=RT_MC_FIGS),
        profile=["results/router/profile.json"] if RT_PROFILE_EXP is not None else [],
        figures=[f["path"] for f in RT_FIGURES],
        code=code_of("router_claims.py"),
    params:
        mc_figures=RT_MC_FIGS,
        figures=RT_FIGURES,
        cfg=RT,
        seed=RT["seed"],
    log:
        "logs/router/claims.log",
    benchmark:
        "benchmarks/router/claims.tsv"
    conda:
        "../envs/commaware.yaml"
    script:
        "../scripts/router_claims.py"


REPORT_INPUTS["router"] = ["results/claims/router.json", "results/report/router.json", *[f["path"] for f in RT_FIGURES]]
