"""Aggregation of the ch. 6 stage: Figs. 6.4-6.7, the claims (:mod:`.verdicts`) and the report section."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..io import read_json, read_npz, save_figure, write_json
from .cost import assign_cells, sensor_demand
from .verdicts import CASES, SWEEP_KINDS, budget_mechanism, evaluate_claims, mechanism_sentence, quantiles, trend_table

__all__ = ["aggregate"]

_q = quantiles


def _sweep_solves(sweeps, case: str) -> str:
    """'solves a/b' over a case's sweep plans and visit-all motion solves (no failed solve is dropped)."""
    pts = [s for s in sweeps if s["case"] == case]
    solved = sum(int(s["solves"]["solved"]) + sum(d.get("visit_all_motion_status") == "optimal" for d in s["draws"])
                 for s in pts)
    total = sum(int(s["solves"]["total"]) + len(s["draws"]) for s in pts)
    return f"solves {solved}/{total} over {len(pts)} sweep points"


def aggregate(out_claims, out_section, out_summary, fig64, fig65, fig66, fig67, curve_json, tours_json, tour_fig, fig62,
              plan_jsons: Mapping[str, str], plan_npzs: Mapping[str, str], draw_jsons: Mapping[str, Sequence[str]],
              sweep_jsons: Sequence[str], setup, nonuniform, seed: int,
              same_jsons: Mapping[str, str] | None = None) -> None:
    """Figures 6.4-6.7, the ch. 6 claims and the report section."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .pipeline import alpha_pl_db, build_params, draw_sensors  # the stage's configuration helpers
    from ..claims import write_stage
    from ..report import assumption, figure, table, write_section

    curve = read_json(curve_json)
    tours = read_json(tours_json)
    plans = {c: read_json(plan_jsons[c]) for c in CASES}
    for c, path in (same_jsons or {}).items():  # the same formulation with general-purpose solvers (ch6.runtime)
        plans[c]["same_formulation"] = read_json(path)
    npz = {c: read_npz(plan_npzs[c]) for c in CASES}
    draws = {c: [read_json(p) for p in draw_jsons[c]] for c in CASES}
    sweeps = [read_json(p) for p in sweep_jsons]
    n_draws = {c: len(draws[c]) for c in CASES}
    # plans (Algorithms 1-3 + 2), Theorem 8 and the run time are computed on the density p(x): no sensor draw
    nd_plan = 0

    # ---- Fig. 6.4
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    markers = "o^sDvP*Xh<>p"
    for ax, case in zip(axes, CASES):
        params = build_params(setup, float(plans[case]["params"]["sensing_rate_bps"]))
        rng = np.random.default_rng([int(seed), CASES.index(case), 0])  # draw 0, as in realise_draw
        sensors = draw_sensors(case, params, nonuniform, rng)
        stops = npz[case]["stops_m"]
        cells, _ = assign_cells(sensor_demand(sensors), stops)
        cmap = plt.get_cmap("tab20")
        for i in range(stops.shape[0]):
            s = sensors[cells == i]
            ax.plot(s[:, 0], s[:, 1], markers[i % len(markers)], color=cmap(i % 20), ms=3.5, alpha=0.8)
        tp = np.vstack([stops, stops[:1]])
        ax.plot(tp[:, 0], tp[:, 1], "-", color="tab:blue", lw=1.5)
        ax.plot(stops[:, 0], stops[:, 1], "o", mfc="none", mec="k", ms=9, mew=1.5)
        (xa, xb), (ya, yb) = params.workspace.bounds
        ax.set_xlim(xa, xb)
        ax.set_ylim(ya, yb)
        ax.set_aspect("equal")
        ax.set_title(f"{case}: N = {stops.shape[0]}, predicted cost = {100 * plans[case]['ratio']:.1f} % of no clustering",
                     fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    save_figure(fig, fig64)

    # ---- sweeps
    def series(case, kind):
        pts = sorted([s for s in sweeps if s["case"] == case and s["kind"] == kind], key=lambda s: s["value"])
        x = np.array([s["value"] for s in pts])
        pred = np.array([s["ratio"] for s in pts])
        nocl = [_q([d["ratio_no_clustering"] for d in s["draws"]]) for s in pts]
        visit = [_q([d["ratio_visit_all"] for d in s["draws"]]) for s in pts]
        return x, pred, nocl, visit, pts

    def panel(ax, x, q, label, color, pred=None, xl=""):
        med = np.array([v["median"] for v in q])
        lo = med - np.array([v["q25"] for v in q])
        hi = np.array([v["q75"] for v in q]) - med
        ax.errorbar(x, med, yerr=[lo, hi], fmt="o-", color=color, capsize=3, label=f"{label} (realised, median, IQR)")
        if pred is not None:
            ax.plot(x, pred, "--", color=color, label=f"{label} (predicted, p(x))")
        ax.set_xlabel(xl)
        ax.set_yscale("log")

    xl = {"rate": "sensing rate per sensor (bps)", "chi2": "channel variance chi^2 (dB^2)"}
    for figpath, case, which in ((fig65, "uniform", "nocl"), (fig66, "uniform", "visit")):
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, kind in zip(axes, SWEEP_KINDS):
            x, pred, nocl, visit, _ = series(case, kind)
            if which == "nocl":
                panel(ax, x, nocl, "ours / no clustering", "tab:blue", pred, xl[kind])
            else:
                panel(ax, x, visit, "ours / visiting every sensor", "tab:red", None, xl[kind])
            ax.set_ylabel("cost ratio")
            ax.legend(fontsize=7)
        save_figure(fig, figpath)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, kind in zip(axes, SWEEP_KINDS):
        x, pred, nocl, visit, _ = series("nonuniform", kind)
        panel(ax, x, nocl, "ours / no clustering", "tab:blue", pred, xl[kind])
        panel(ax, x, visit, "ours / visiting every sensor", "tab:red", None, xl[kind])
        ax.set_ylabel("cost ratio")
        ax.legend(fontsize=7)
    save_figure(fig, fig67)

    # ---- trends, Theorem 8 rows (tables) and the claims (commaware.clustering.verdicts)
    trends = trend_table(sweeps)
    mech = {c: budget_mechanism(sweeps, c) for c in CASES}
    th_rows = []
    for s in [plans["uniform"]] + [s for s in sweeps if s["case"] == "uniform"]:
        th = s["theorem8"]
        th_rows.append({"config": s.get("kind", "6.6") + ("" if "kind" not in s else f"={s['value']:g}"),
                        "total_j": s["total_j"], "initial_total_j": s["initial_total_j"],
                        "bound_619_j": th["bound_619_j"], "ratio": s["ratio"], "ratio_bound_620": th["ratio_bound_620"],
                        "cond_617": th["cond_617"], "cond_618": th["cond_618"], "n_c_star": th["n_c_star"],
                        "n_stops": s["n_stops"], "nmax": s.get("nmax_check")})
    results = evaluate_claims(curve, tours, plans, draws, sweeps)
    real = {c: quantiles([d["ratio_no_clustering"] for d in draws[c]]) for c in CASES}
    write_stage(out_claims, results)
    summary = {"plans": {c: {k: plans[c][k] for k in ("ratio", "ratio_initial", "n_stops", "n_stops_initial", "wall_s",
                                                      "total_j", "no_clustering_j")} for c in CASES},
               "realised": real, "trends": trends, "theorem8": th_rows}
    write_json(out_summary, summary)

    # ---- report section
    a_db = alpha_pl_db(setup)
    tables = [
        table("Headline numbers of 6.6 (predicted on p(x); realised over sensor draws)",
              ["case", "N (initial)", "N (Alg. 2)", "ratio Alg. 1/3", "ratio Alg. 2", "realised median [IQR]",
               "dissertation", "quadrature error", "solves (solved/total)", "wall time (s)",
               "same formulation, general-purpose solvers (s)"],
              [[c, plans[c]["n_stops_initial"], plans[c]["n_stops"], round(plans[c]["ratio_initial"], 5),
                round(plans[c]["ratio"], 5),
                f"{real[c]['median']:.4f} [{real[c]['q25']:.4f}, {real[c]['q75']:.4f}] ({n_draws[c]} draws)",
                {"uniform": "0.012 (83.9 s)", "nonuniform": "0.097 (73.2 s)"}[c],
                f"{plans[c].get('quadrature', {}).get('error', float('nan')):.2g}",
                f"{plans[c]['solves']['solved']}/{plans[c]['solves']['total']}", round(plans[c]["wall_s"], 2),
                round(plans[c]["same_formulation"]["wall_s"], 2) if plans[c].get("same_formulation") else "-"]
               for c in CASES]),
        table("Sensitivity of the headline ratios to the assumed path-loss intercept (not given in the text)",
              ["case", "alpha_PL,dB", "N", "ratio Alg. 1/3", "ratio Alg. 2"],
              [[c, round(r["alpha_pl_db"], 2), r["n_stops"], round(r["ratio_initial"], 5), round(r["ratio"], 5)]
               for c in CASES for r in sorted(plans[c].get("intercept_sensitivity", []) + [
                   {"alpha_pl_db": a_db, "n_stops": plans[c]["n_stops"], "ratio_initial": plans[c]["ratio_initial"],
                    "ratio": plans[c]["ratio"]}], key=lambda r: r["alpha_pl_db"])]),
        table("Theorem 8 on the uniform configurations (cond. (6.18) does not hold for the 6.6 setup; the bound is"
              " evaluated anyway)", ["config", "N", "E*_tot (J)", "bound (6.19) (J)", "ratio", "bound (6.20)",
                                     "(6.17)", "(6.18)"],
              [[r["config"], r["n_stops"], round(r["total_j"], 1), round(r["bound_619_j"], 1), round(r["ratio"], 5),
                round(r["ratio_bound_620"], 5), r["cond_617"], r["cond_618"]] for r in th_rows]),
        table("Trends of Figs. 6.5-6.7 (Spearman rho of the median realised ratio against the swept value; the "
              "benefit over no clustering should grow (rho <= -0.8), the ratio to visiting every sensor should rise "
              "with rate/variance (rho >= 0.8))", ["trend", "rho", "holds", "visit-all time budget binds at"],
              [[name, round(t["spearman"], 3), t["holds"],
                ", ".join(f"{xv:g}" for xv, b in zip(t["x"], t.get("visit_all_time_budget_binds", [])) if b) or "-"]
               for name, t in sorted(trends.items())]),
        table("The time budget T_tot (1 - m rho/(B R)) of (6.3) at every sweep point: share of the period spent "
              "transmitting, the motion budget, the visit-all motion energy (median over draws), whether the budget "
              "binds the visit-all tour, and the median ratios to visiting every sensor and to no clustering",
              ["case", "sweep", "value", "m rho/(B R)", "motion budget (s)", "visit-all motion (J)", "binds",
               "ours / visit-all", "ours / no clustering"],
              [[c, kind, f"{x:g}", round(t["transmit_share"][i], 4), round(t["motion_budget_s"][i], 1),
                round(t["visit_all_motion_j"][i], 1), t["visit_all_time_budget_binds"][i], round(t["median_ratio"][i], 5),
                round(trends[f"{c}.{kind}.vs_no_clustering"]["median_ratio"][i], 5)]
               for c in CASES for kind in SWEEP_KINDS for t in [trends[f"{c}.{kind}.vs_visit_all"]]
               for i, x in enumerate(t["x"])]),
        table("Algorithm 1 stops at N_max = ceil(N_c*) (6.15): Algorithm 1 up to 2 N_max, then Algorithm 2 (uniform)",
              ["config", "N_max", "N* (1..N_max)", "N* (1..2 N_max)", "E_tot Alg. 2 (J)", "E_tot from 2 N_max (J)",
               "saving", "matters"],
              [[r["config"], r["nmax"]["n_max"], r["nmax"]["n_star"], r["nmax"]["n_star_extended"],
                round(r["nmax"]["final_total_j"], 1), round(r["nmax"]["final_total_extended_j"], 1),
                f"{100 * r['nmax']['relative_saving']:.2f} %", r["nmax"]["matters"]] for r in th_rows if r["nmax"]]),
        table("Curve tours vs reference tours (i.i.d. uniform points, seeded)",
              ["N", "mean ratio", "95 % CI of the mean", "min", "max", "solved/total", "reference"],
              [[s["n"], round(s["ratio_mean"], 4), f"[{s['ratio_ci95'][0]:.4f}, {s['ratio_ci95'][1]:.4f}]",
                round(s["ratio_min"], 4), round(s["ratio_max"], 4), f"{s['n_solved']}/{s['n_total']}", s["reference"]]
               for s in tours["summary"]]),
    ]
    assumptions = [
        assumption("path-loss intercept alpha_PL,dB", round(a_db, 2),
                   f"Not in the text. Path gain normalised to {setup['path_gain_1m_db']} dB at the 1 m reference "
                   f"distance, so alpha_PL,dB = G_1m - (N0 + 10 log10 B) with N0 = {setup['noise_dbw_per_hz']} dBW/Hz "
                   f"and B = {setup['bandwidth_hz']:g} Hz. A free-space gain of -40 dB at 1 m (2.4 GHz) would make"
                   " communication dominate by 40 dB (N* of several hundred, ratio ~1e-5)."),
        assumption("Gaussian covariance '125' of 6.6", f"sigma = {nonuniform['sigma_m']} m (covariance sigma^2 I)",
                   "A variance of 125 m^2 (sigma 11 m) would give three dots, not visible blobs; the mixture is "
                   "truncated to W (sensors drawn outside W are redrawn) and p(x) normalised over W as in the text."),
        assumption("sensing rate of Fig. 6.5/6.6 (right)", "0.8 Mbps",
                   "The caption's 0.8 Gbps is infeasible (m rho must be below B R = 1 Gbps); 0.8 Mbps is the 6.6 value."),
        assumption("communication cost when visiting every sensor", 0.0,
                   "With the robot at the sensor the distance in (6.2) is zero; only the motion cost remains."),
        assumption("communication integral over Voronoi cells", "midpoint quadrature of p(x)",
                   "Planning uses the density (the robot knows only p(x)); realised costs use the drawn sensors."),
        assumption("tour in Algorithm 2", "curve order of the new stops improved by 2-opt",
                   "The text allows space-filling curves or other heuristics; tours are accepted only if the cost "
                   "does not increase (Algorithm 2, step 7)."),
        assumption("Algorithm 2 stopping rule", "relative decrease < 1e-4 or 30 iterations",
                   "'until the total cost no longer decreases' needs a tolerance."),
        assumption("curve recursion depth", 40, "SF/SF^-1 resolved to 2^-40 in C (about 1e-3 mm in a 1 km square)."),
        assumption("reference tours", "proven optimal (DFJ integer program with lazy subtour elimination, HiGHS, "
                   "cross-checked by python-tsp's DP for N <= 12) at the exact sizes; 2-opt at the heuristic sizes; "
                   "BHH 0.7124 sqrt(N A) (large N, no boundary correction)",
                   "Deterministic: no wall-clock limit (the earlier time-limited OR-Tools search was not). Only the "
                   "run times (plan wall_s, ch6.runtime) vary between runs."),
        assumption("same formulation for ch6.runtime", "SLSQP motion times, L-BFGS-B stops",
                   "Our own straightforward implementation of what the dissertation ran (Algorithms 1/3 + 2 with "
                   "general-purpose solvers, as MATLAB's fmincon would), timed on this machine beside our planner."),
        assumption("motion speed limit", "none", "(2.17) in ch. 6 has no v_max; E_M(0, 0) = 0 for coincident stops."),
    ]
    intro = (
        "Chapter 6: a robot periodically collects data from m sensors i.i.d. with density p(x). Stops are chosen "
        "on the Sierpinski curve (written here from the triangle bisection of Platzman and Bartholdi), refined by "
        "the Lloyd-type Algorithm 2; motion times solve (6.11)/(6.22) exactly through the multiplier of the time "
        "budget with the full motion model (2.17). Predicted costs integrate the communication power over the "
        "Voronoi cells for p(x); realised costs use drawn sensors. Run times are wall-clock on the shared machine. "
        + " ".join(mechanism_sentence(c, m) for c, m in mech.items() if m)
    )
    figs = [
        figure(fig62, "Fig. 6.2: the Sierpinski curve after the construction's recursions (blue), random points (red), "
                      f"their curve tour (black) and their positions SF^-1 on the unit circle (right); one random set of "
                      f"{curve['fig_points']} i.i.d. uniform points.", 1),
        figure(fig64, "Fig. 6.4: clusters (sensor draw 0), stops (black circles) and tours (blue), uniform (left) and "
                      "non-uniform (right); solves " + ", ".join(
                          f"{c} {plans[c]['solves']['solved']}/{plans[c]['solves']['total']}" for c in CASES) + ".", 1),
        figure(fig65, "Fig. 6.5: ratio of our cost to no clustering vs sensing rate (left) and channel variance (right), "
                      f"uniform sensors; {_sweep_solves(sweeps, 'uniform')}.", min(n_draws.values())),
        figure(fig66, "Fig. 6.6: ratio of our cost to visiting every sensor, uniform sensors; "
                      f"{_sweep_solves(sweeps, 'uniform')}.", min(n_draws.values())),
        figure(fig67, f"Fig. 6.7: both ratios for non-uniform sensors; {_sweep_solves(sweeps, 'nonuniform')}.",
               min(n_draws.values())),
        figure(tour_fig, "Curve-tour length relative to proven-optimal (DFJ), 2-opt and BHH references (6.1); proven "
                         f"optimal: {tours['proven_statuses'].get('optimal', 0)} of "
                         f"{sum(tours['proven_statuses'].values())} instances.", tours["reps"]),
    ]
    write_section(out_section, "clustering", "Chapter 6 — clustering and path planning with space-filling curves", 6,
                  intro, figs, tables, assumptions)
