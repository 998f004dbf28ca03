"""Workflow edge of ch. 6: one function per workflow script (reads/writes files with commaware.io).

Scripts: curve (Fig. 6.2, (6.1), Lemma 24, Lemma 25), tours (curve-tour quality), plan (the two 6.6
examples: Algorithms 1+2 / 3+2 on p(x)), draw (realised costs for one sensor draw), sweep (one point of
Figs. 6.5-6.7), aggregate (figures, claims, report section).
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any, Mapping, Sequence

import numpy as np

from ..io import read_json, read_npz, save_figure, write_csv, write_json, write_npz
from ..motion import MotionParams
from .algorithms import (
    Plan,
    algorithm1,
    algorithm2,
    algorithm3,
    evaluate_plan,
    no_clustering_plan,
    optimal_single_stop,
    visit_all_plan,
)
from .bounds import theorem8
from .cost import (
    ClusteringParams,
    assign_cells,
    comm_cost_j,
    density_demand,
    gaussian_mixture_density,
    sample_sensors,
    sensor_demand,
    uniform_density,
)
from .motion_times import energy_accel_upper_j, lemma25_optimal_value_j, upper_bound_times
from .sfc import Workspace, curve_polyline, locality_ratio, sf_inverse
from .tours import BHH_CONSTANT, curve_tour, exact_tour, ortools_tour, tour_length_m, two_opt

log = logging.getLogger(__name__)

CASES = ("uniform", "nonuniform")
SWEEP_KINDS = ("rate", "chi2")

__all__ = [
    "CASES",
    "SWEEP_KINDS",
    "alpha_pl_db",
    "build_params",
    "build_demand",
    "curve_study",
    "tour_study",
    "plan_case",
    "realise_draw",
    "sweep_point",
    "aggregate",
]


# ---------------------------------------------------------------- configuration

def alpha_pl_db(setup: Mapping[str, Any]) -> float:
    """alpha_PL,dB = path gain at 1 m (dB) - noise power (dBW) = G_1m - (N0 + 10 log10 B) (CNR at 1 m, 1/W)."""
    return float(setup["path_gain_1m_db"]) - (float(setup["noise_dbw_per_hz"]) + 10 * math.log10(setup["bandwidth_hz"]))


def build_params(setup: Mapping[str, Any], sensing_rate_bps: float, chi2_db: float | None = None) -> ClusteringParams:
    """ClusteringParams from the config's ``setup`` block (kappa = [kappa1, kappa2, kappa3, kappa4])."""
    k = [float(v) for v in setup["kappa"]]
    if len(k) != 4:
        raise ValueError(f"setup.kappa must list kappa1..kappa4, got {setup['kappa']!r}")
    return ClusteringParams(
        workspace=Workspace(float(setup["side_m"])),
        m_sensors=int(setup["m_sensors"]),
        n_pl=float(setup["n_pl"]),
        chi2_db=float(setup["chi2_db"] if chi2_db is None else chi2_db),
        alpha_pl_db=alpha_pl_db(setup),
        rate_bits=float(setup["rate_bits"]),
        p_b_th=float(setup["p_b_th"]),
        bandwidth_hz=float(setup["bandwidth_hz"]),
        sensing_rate_bps=float(sensing_rate_bps),
        t_tot_s=float(setup["t_tot_s"]),
        varpi=float(setup["varpi"]),
        motion=MotionParams(kappa1=k[0], kappa2=k[1], kappa3=k[2], kappa4=k[3]),
    )


def _pdf(case: str, params: ClusteringParams, nonuniform: Mapping[str, Any]):
    if case == "uniform":
        return uniform_density(params.workspace)
    if case == "nonuniform":
        return gaussian_mixture_density(nonuniform["means_m"], float(nonuniform["sigma_m"]))
    raise ValueError(f"case must be one of {CASES}, got {case!r}")


def build_demand(case: str, params: ClusteringParams, nonuniform: Mapping[str, Any], n_grid: int):
    return density_demand(_pdf(case, params, nonuniform), params.workspace, int(n_grid))


def _sensors(case, params, nonuniform, rng):
    if case == "uniform":
        return sample_sensors(rng, params.m_sensors, params.workspace)
    return sample_sensors(rng, params.m_sensors, params.workspace, nonuniform["means_m"], float(nonuniform["sigma_m"]))


def _plan(case, params, demand, depth, tour_method, max_iter) -> tuple[Plan, Plan, Plan, float]:
    """(initial plan, refined plan, no-clustering plan, wall seconds)."""
    t0 = time.perf_counter()
    if case == "uniform":
        init = algorithm1(params, demand, depth=depth)
        base = no_clustering_plan(params, demand)
    else:
        init = algorithm3(params, demand, depth=depth)
        base = no_clustering_plan(params, demand, np.asarray(init.info["q1_star_m"]))
    final = algorithm2(params, demand, init, tour_method=tour_method, max_iter=max_iter, depth=depth)
    return init, final, base, time.perf_counter() - t0


def _plan_summary(init: Plan, final: Plan, base: Plan) -> dict:
    return {
        "n_stops_initial": init.n_stops,
        "n_stops": final.n_stops,
        "initial_total_j": init.total_j,
        "total_j": final.total_j,
        "comm_j": final.comm_j,
        "motion_j": final.motion_j,
        "no_clustering_j": base.total_j,
        "ratio_initial": init.total_j / base.total_j,
        "ratio": final.total_j / base.total_j,
        "tour_length_m": final.tour_length_m,
        "motion_time_s": float(final.times_s.sum()),
        "time_constraint_active": final.motion.active,
        "motion_status": final.motion.status,
        "alg2_iterations": final.info.get("iterations"),
        "alg2_tour_rejections": final.info.get("tour_rejections"),
        "alg2_history_j": list(final.history),
        "stop_step_status": sorted(set(final.info.get("stop_step_status", []))),
        "initial_info": {k: v for k, v in init.info.items() if k != "stop_step_status"},
    }


# ---------------------------------------------------------------- curve / Lemma 24 / Lemma 25 / Fig. 6.2

def curve_study(out_json, out_fig, seed: int, depth: int, n_pairs: int, n_uniform: int, fig_level: int,
                fig_points: int) -> None:
    """(6.1) sampled locality constant, Lemma 24 KS test, Lemma 25 checks, and Fig. 6.2."""
    from scipy import stats
    from scipy.optimize import minimize

    rng = np.random.default_rng([seed, 62])
    ratios = {}
    for k in range(1, 31):
        phi = rng.random(n_pairs)
        ratios[k] = float(locality_ratio(phi, phi + 2.0**-k, depth).max())
    rand = float(locality_ratio(rng.random(n_pairs * 4), rng.random(n_pairs * 4), depth).max())
    loc_max = max(max(ratios.values()), rand)
    phi_u = sf_inverse(rng.random((n_uniform, 2)), depth)
    ks = stats.kstest(phi_u, "uniform")

    # Lemma 25: closed forms (6.9)/(6.10) vs a generic solve of (6.8); monotone in d_tot
    mp = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=5.47, kappa4=4.24)
    c2 = 2 * math.sqrt(mp.kappa3 / mp.kappa1)
    legs0 = rng.uniform(20, 120, 6)
    checks = []
    values = []
    for budget in (3000.0, 400.0):
        vals = []
        for scale in np.linspace(0.5, 3.0, 6):
            d = legs0 * scale
            _, closed = upper_bound_times(d, budget, mp)
            f = lambda t: float(energy_accel_upper_j(d, t, mp).sum())  # noqa: E731
            res = minimize(f, np.full(d.size, budget / d.size), method="SLSQP",
                           bounds=[(c2 + 1e-6, None)] * d.size,
                           constraints=[{"type": "ineq", "fun": lambda t: budget - t.sum()}],
                           options={"maxiter": 1000, "ftol": 1e-14})
            checks.append(abs(res.fun - float(closed)) / float(closed) < 1e-6)
            vals.append(float(closed))
        values.append(vals)
        checks.append(bool(np.all(np.diff(vals) > 0)))
    dense = lemma25_optimal_value_j(np.linspace(1, 1e4, 2000), 6, 400.0, mp)
    checks.append(bool(np.all(np.diff(dense) > 0)))

    write_json(out_json, {
        "locality_max_ratio": loc_max,
        "locality_by_k": ratios,
        "locality_random_pairs": rand,
        "ks_statistic": float(ks.statistic),
        "ks_pvalue": float(ks.pvalue),
        "n_pairs": n_pairs,
        "n_uniform": n_uniform,
        "depth": depth,
        "lemma25_all_checks": bool(all(checks)),
        "lemma25_n_checks": len(checks),
        "lemma25_values_j": values,
        "fig_points": int(fig_points),
        # what the random generator drew here (test points of the curve, leg lengths): no channel or sensor draw
        "n_draws": 0,
        "sampled": {
            "locality": f"30 x {n_pairs} random curve parameters phi ~ U(0, 1) (pairs at arc 2^-k, k = 1..30) "
                        f"and {4 * n_pairs} random pairs (phi1, phi2)",
            "lemma24": f"{n_uniform} i.i.d. uniform points in the unit square (KS test of SF^-1)",
            "lemma25": "one set of 6 random leg lengths ~ U(20, 120) m, scaled by 6 factors, 2 time budgets",
        },
    })

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = rng.random((fig_points, 2))
    phi = sf_inverse(pts, depth)
    order = np.argsort(phi)
    poly = curve_polyline(fig_level)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.8))
    a.plot(poly[:, 0], poly[:, 1], "-", color="tab:blue", lw=1)
    a.plot(np.r_[0, 1, 1, 0, 0], np.r_[0, 0, 1, 1, 0], "k-", lw=0.8)
    tp = pts[np.r_[order, order[:1]]]
    a.plot(tp[:, 0], tp[:, 1], "-", color="k", lw=1.2)
    a.plot(pts[:, 0], pts[:, 1], "o", color="tab:red")
    a.set_aspect("equal")
    a.set_title(f"Sierpinski curve (level {fig_level}) and curve tour")
    th = np.linspace(0, 2 * np.pi, 400)
    b.plot(np.cos(th), np.sin(th), "-", color="tab:blue")
    ang = np.pi / 2 - 2 * np.pi * phi  # clockwise from the reference point at the top
    b.plot(np.cos(ang), np.sin(ang), "o", color="tab:red")
    b.plot([0], [1], "k^")
    for i, (x, y) in enumerate(zip(np.cos(ang), np.sin(ang))):
        b.annotate(f"{phi[i]:.2f}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    b.set_aspect("equal")
    b.axis("off")
    b.set_title("SF$^{-1}$: positions on the unit circle C")
    save_figure(fig, out_fig)


# ---------------------------------------------------------------- tour quality

def tour_study(out_csv, out_json, out_fig, seed: int, exact_sizes: Sequence[int], heuristic_sizes: Sequence[int],
               reps: int, ortools_time_s: float, large_sizes: Sequence[int] = ()) -> None:
    """Curve-tour length against exact tours (small N), OR-Tools (medium N) and BHH (large N), i.i.d. uniform."""
    import pandas as pd

    ws = Workspace(1.0)
    rows = []
    for n in list(exact_sizes) + list(heuristic_sizes) + list(large_sizes):
        for r in range(int(reps)):
            rng = np.random.default_rng([seed, int(n), r])
            p = rng.random((int(n), 2))
            o = curve_tour(p, ws)
            L = tour_length_m(p, o)
            L2 = tour_length_m(p, two_opt(p, o)) if n <= 1000 else float("nan")
            if n in exact_sizes:
                ref, how = exact_tour(p)[1], "exact (python-tsp DP)"
            elif n in heuristic_sizes:
                _, ref, _status = ortools_tour(p, time_limit_s=ortools_time_s)
                ref = min(ref, L2)
                how = "OR-Tools GLS (or 2-opt if shorter)"
            else:
                ref, how = BHH_CONSTANT * math.sqrt(n), "BHH asymptote 0.7124 sqrt(N A)"
            rows.append({"n": int(n), "rep": r, "curve_m": L, "two_opt_m": L2, "reference_m": ref,
                         "reference": how, "ratio": L / ref})
    df = pd.DataFrame(rows)
    write_csv(out_csv, df)
    summ = df.groupby("n").agg(ratio_mean=("ratio", "mean"), ratio_min=("ratio", "min"),
                               ratio_max=("ratio", "max")).reset_index()
    refs = df.groupby("n")["reference"].first()
    largest_heur = max(heuristic_sizes) if heuristic_sizes else max(exact_sizes)
    write_json(out_json, {
        "summary": [dict(n=int(r.n), ratio_mean=r.ratio_mean, ratio_min=r.ratio_min, ratio_max=r.ratio_max,
                         reference=refs[r.n]) for r in summ.itertuples()],
        "largest_reference_n": int(largest_heur),
        "ratio_at_largest_reference_n": float(summ.set_index("n").loc[largest_heur, "ratio_mean"]),
        "ratio_spread": {"min": float(df[df.n == largest_heur].ratio.min()),
                         "max": float(df[df.n == largest_heur].ratio.max())},
        "reps": int(reps),
    })
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for how, g in df.groupby("reference"):
        gg = g.groupby("n").ratio.agg(["mean", "min", "max"])
        ax.errorbar(gg.index, gg["mean"], yerr=[gg["mean"] - gg["min"], gg["max"] - gg["mean"]], fmt="o-",
                    label=how, capsize=3)
    ax.axhspan(1.25, 1.35, color="0.9", label="25-35 % above optimal (6.1)")
    ax.set_xscale("log")
    ax.set_xlabel("number of i.i.d. uniform points N")
    ax.set_ylabel("curve tour length / reference")
    ax.legend(fontsize=7)
    save_figure(fig, out_fig)


# ---------------------------------------------------------------- the 6.6 examples

def plan_case(out_json, out_npz, case: str, setup: Mapping[str, Any], case_cfg: Mapping[str, Any],
              nonuniform: Mapping[str, Any], n_grid: int, depth: int, tour_method: str, max_iter: int,
              sensitivity_gain_1m_db: Sequence[float] = ()) -> None:
    """Plan one 6.6 example on p(x): Algorithm 1 (uniform) or 3 (non-uniform), then Algorithm 2.

    ``sensitivity_gain_1m_db``: offsets of the (assumed) path gain at 1 m for which the example is
    planned again, to show how the headline ratio depends on that choice.
    """
    params = build_params(setup, float(case_cfg["sensing_rate_bps"]))
    demand = build_demand(case, params, nonuniform, n_grid)
    init, final, base, wall = _plan(case, params, demand, depth, tour_method, max_iter)
    out = {"case": case, "params": params, "wall_s": wall, **_plan_summary(init, final, base)}
    if case == "uniform":
        th = theorem8(params)
        out["theorem8"] = {**th.__dict__, "applies": th.applies}
        out["algorithm1_curve"] = [list(h) for h in init.history]
    else:
        pdf = _pdf(case, params, nonuniform)
        dens_grid = pdf(demand.points_m)
        med = float(np.median(dens_grid))
        out["fraction_stops_dense_half"] = float(np.mean(pdf(final.stops_m) >= med))
        out["fraction_mass_dense_half"] = float(demand.weights[dens_grid >= med].sum())
    sens = []
    for off in sensitivity_gain_1m_db:
        s2 = {**setup, "path_gain_1m_db": float(setup["path_gain_1m_db"]) + float(off)}
        p2 = build_params(s2, float(case_cfg["sensing_rate_bps"]))
        i2, f2, b2, _ = _plan(case, p2, build_demand(case, p2, nonuniform, n_grid), depth, tour_method, max_iter)
        sens.append({"gain_offset_db": float(off), "alpha_pl_db": p2.alpha_pl_db, "n_stops": f2.n_stops,
                     "ratio_initial": i2.total_j / b2.total_j, "ratio": f2.total_j / b2.total_j})
    out["intercept_sensitivity"] = sens
    log.info("%s: N=%d ratio=%.4g wall=%.2fs", case, final.n_stops, out["ratio"], wall)
    write_json(out_json, out)
    write_npz(out_npz, stops_m=final.stops_m, times_s=final.times_s, initial_stops_m=init.stops_m,
              no_clustering_stop_m=base.stops_m[0])


def _realise(case, params, nonuniform, stops, times, base_stop, rng, depth):
    sensors = _sensors(case, params, nonuniform, rng)
    dem = sensor_demand(sensors)
    from .motion_times import energy_accel_j
    from .tours import tour_legs_m

    motion = float(energy_accel_j(tour_legs_m(stops), times, params.motion).sum())
    total = comm_cost_j(params, dem, stops) + params.varpi * motion
    nocl = comm_cost_j(params, dem, base_stop[None, :])
    visit = visit_all_plan(params, sensors, depth)
    return sensors, {"total_j": float(total), "no_clustering_j": float(nocl), "visit_all_j": visit.total_j,
                     "ratio_no_clustering": float(total / nocl), "ratio_visit_all": float(total / visit.total_j),
                     "visit_all_time_budget_binds": visit.motion.active}


def realise_draw(out_json, plan_json, plan_npz, case: str, draw: int, seed: int, setup, case_cfg, nonuniform,
                 depth: int) -> None:
    """Realised costs of a planned example for one i.i.d. sensor draw (and the two baselines)."""
    params = build_params(setup, float(case_cfg["sensing_rate_bps"]))
    arr = read_npz(plan_npz)
    rng = np.random.default_rng([int(seed), CASES.index(case), int(draw)])
    sensors, res = _realise(case, params, nonuniform, arr["stops_m"], arr["times_s"], arr["no_clustering_stop_m"],
                            rng, depth)
    cells, _ = assign_cells(sensor_demand(sensors), arr["stops_m"])
    write_json(out_json, {"case": case, "draw": int(draw), **res,
                          "sensors_per_stop": np.bincount(cells, minlength=arr["stops_m"].shape[0])})


def sweep_point(out_json, case: str, kind: str, value: float, seed: int, setup, case_sweep, nonuniform,
                n_grid: int, depth: int, tour_method: str, max_iter: int, n_draws: int) -> None:
    """One point of Figs. 6.5-6.7: plan for a sensing rate (kind 'rate') or channel variance ('chi2')."""
    if kind not in SWEEP_KINDS:
        raise ValueError(f"kind must be one of {SWEEP_KINDS}, got {kind!r}")
    if kind == "rate":
        params = build_params(setup, float(value))
    else:
        params = build_params(setup, float(case_sweep["rate_for_chi2_bps"]), chi2_db=float(value))
    demand = build_demand(case, params, nonuniform, n_grid)
    init, final, base, wall = _plan(case, params, demand, depth, tour_method, max_iter)
    draws = []
    for d in range(int(n_draws)):
        rng = np.random.default_rng([int(seed), 100 + CASES.index(case), SWEEP_KINDS.index(kind), d])
        _, res = _realise(case, params, nonuniform, final.stops_m, final.times_s, base.stops_m[0], rng, depth)
        draws.append(res)
    out = {"case": case, "kind": kind, "value": float(value), "wall_s": wall, **_plan_summary(init, final, base),
           "draws": draws}
    if case == "uniform":
        th = theorem8(params)
        out["theorem8"] = {**th.__dict__, "applies": th.applies}
    write_json(out_json, out)


# ---------------------------------------------------------------- aggregation

def _q(vals):
    v = np.asarray(vals, dtype=float)
    return {"median": float(np.median(v)), "q25": float(np.quantile(v, 0.25)), "q75": float(np.quantile(v, 0.75)),
            "min": float(v.min()), "max": float(v.max())}


def _spearman(x, y) -> float:
    from scipy.stats import spearmanr

    if len(x) < 3:
        return float("nan")
    return float(spearmanr(x, y).statistic)


def aggregate(out_claims, out_section, out_summary, fig64, fig65, fig66, fig67, curve_json, tours_json, tour_fig, fig62,
              plan_jsons: Mapping[str, str], plan_npzs: Mapping[str, str], draw_jsons: Mapping[str, Sequence[str]],
              sweep_jsons: Sequence[str], setup, nonuniform, seed: int) -> None:
    """Figures 6.4-6.7, the ch. 6 claims and the report section."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..claims import evaluate, write_stage
    from ..report import assumption, figure, table, write_section

    curve = read_json(curve_json)
    tours = read_json(tours_json)
    plans = {c: read_json(plan_jsons[c]) for c in CASES}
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
        sensors = _sensors(case, params, nonuniform, rng)
        stops = npz[case]["stops_m"]
        cells, _ = assign_cells(sensor_demand(sensors), stops)
        cmap = plt.get_cmap("tab20")
        for i in range(stops.shape[0]):
            s = sensors[cells == i]
            ax.plot(s[:, 0], s[:, 1], markers[i % len(markers)], color=cmap(i % 20), ms=3.5, alpha=0.8)
        tp = np.vstack([stops, stops[:1]])
        ax.plot(tp[:, 0], tp[:, 1], "-", color="tab:blue", lw=1.5)
        ax.plot(stops[:, 0], stops[:, 1], "o", mfc="none", mec="k", ms=9, mew=1.5)
        ax.set_xlim(0, params.side_m)
        ax.set_ylim(0, params.side_m)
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

    # ---- trends
    trends = {}
    for case in CASES:
        for kind in SWEEP_KINDS:
            x, pred, nocl, visit, _ = series(case, kind)
            r_nocl = _spearman(x, [v["median"] for v in nocl])
            r_visit = _spearman(x, [v["median"] for v in visit])
            trends[f"{case}.{kind}.vs_no_clustering"] = {"spearman": r_nocl, "holds": bool(r_nocl <= -0.8)}
            trends[f"{case}.{kind}.vs_visit_all"] = {
                "spearman": r_visit, "holds": bool(r_visit >= 0.8), "x": x,
                "median_ratio": [v["median"] for v in visit],
                "visit_all_time_budget_binds": [any(d.get("visit_all_time_budget_binds", False) for d in p["draws"])
                                                for p in series(case, kind)[4]]}
            trends[f"{case}.{kind}.vs_no_clustering"]["x"] = x
            trends[f"{case}.{kind}.vs_no_clustering"]["median_ratio"] = [v["median"] for v in nocl]
    trend_frac = float(np.mean([t["holds"] for t in trends.values()]))

    # ---- Theorem 8 over uniform configurations
    th_rows = []
    for s in [plans["uniform"]] + [s for s in sweeps if s["case"] == "uniform"]:
        th = s["theorem8"]
        th_rows.append({"config": s.get("kind", "6.6") + ("" if "kind" not in s else f"={s['value']:g}"),
                        "total_j": s["total_j"], "initial_total_j": s["initial_total_j"],
                        "bound_619_j": th["bound_619_j"], "ratio": s["ratio"], "ratio_bound_620": th["ratio_bound_620"],
                        "cond_617": th["cond_617"], "cond_618": th["cond_618"], "n_c_star": th["n_c_star"],
                        "n_stops": s["n_stops"]})
    th_max = max(max(r["total_j"], r["initial_total_j"]) / r["bound_619_j"] for r in th_rows)

    # ---- claims
    real = {c: _q([d["ratio_no_clustering"] for d in draws[c]]) for c in CASES}
    runtime = max(plans[c]["wall_s"] for c in CASES)
    results = [
        evaluate("ch6.sfc_locality", curve["locality_max_ratio"], None,
                 {"by_arc_2^-k": curve["locality_by_k"], "random_pairs": curve["locality_random_pairs"],
                  "n_pairs": curve["n_pairs"], "depth": curve["depth"], "sampled": curve["sampled"]["locality"]},
                 int(curve["n_draws"])),
        evaluate("ch6.lemma24_uniform", curve["ks_pvalue"], None,
                 {"ks_statistic": curve["ks_statistic"], "n_points": curve["n_uniform"],
                  "sampled": curve["sampled"]["lemma24"]}, int(curve["n_draws"])),
        evaluate("ch6.lemma25_monotone", curve["lemma25_all_checks"], None,
                 {"n_checks": curve["lemma25_n_checks"], "sampled": curve["sampled"]["lemma25"]}, int(curve["n_draws"])),
        evaluate("ch6.theorem8_bound_holds", th_max, None, {"rows": th_rows}, nd_plan),
        evaluate("ch6.uniform_ratio", plans["uniform"]["ratio"], real["uniform"],
                 {"initial_ratio_algorithm1": plans["uniform"]["ratio_initial"], "n_stops": plans["uniform"]["n_stops"],
                  "spread_is": "realised ratio over sensor draws"}, n_draws["uniform"]),
        evaluate("ch6.nonuniform_ratio", plans["nonuniform"]["ratio"], real["nonuniform"],
                 {"initial_ratio_algorithm3": plans["nonuniform"]["ratio_initial"],
                  "n_stops": plans["nonuniform"]["n_stops"], "spread_is": "realised ratio over sensor draws"},
                 n_draws["nonuniform"]),
        evaluate("ch6.more_clusters_where_dense", plans["nonuniform"]["fraction_stops_dense_half"], None,
                 {"mass_in_dense_half": plans["nonuniform"]["fraction_mass_dense_half"]}, nd_plan),
        evaluate("ch6.trends_fig65_67", trend_frac, None, {"trends": trends}, min(n_draws.values())),
        evaluate("ch6.sfc_tour_ratio", tours["ratio_at_largest_reference_n"], tours["ratio_spread"],
                 {"summary": tours["summary"], "n": tours["largest_reference_n"]}, tours["reps"]),
        evaluate("ch6.runtime", runtime, None, {c: plans[c]["wall_s"] for c in CASES}, nd_plan),
    ]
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
               "dissertation", "wall time (s)"],
              [[c, plans[c]["n_stops_initial"], plans[c]["n_stops"], round(plans[c]["ratio_initial"], 5),
                round(plans[c]["ratio"], 5),
                f"{real[c]['median']:.4f} [{real[c]['q25']:.4f}, {real[c]['q75']:.4f}] ({n_draws[c]} draws)",
                {"uniform": "0.012 (83.9 s)", "nonuniform": "0.097 (73.2 s)"}[c], round(plans[c]["wall_s"], 2)]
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
        table("Curve tours vs reference tours (i.i.d. uniform points)", ["N", "mean ratio", "min", "max", "reference"],
              [[s["n"], round(s["ratio_mean"], 4), round(s["ratio_min"], 4), round(s["ratio_max"], 4), s["reference"]]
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
        assumption("reference tours", "python-tsp DP (N <= 12), OR-Tools guided local search with a time limit "
                   "(the shorter of it and 2-opt; N <= 200), BHH 0.7124 sqrt(N A) (large N, no boundary correction)",
                   "OR-Tools' time-limited search is the one non-deterministic artifact of this stage, with the run "
                   "times (plan wall_s, ch6.runtime)."),
        assumption("motion speed limit", "none", "(2.17) in ch. 6 has no v_max; E_M(0, 0) = 0 for coincident stops."),
    ]
    intro = (
        "Chapter 6: a robot periodically collects data from m sensors i.i.d. with density p(x). Stops are chosen "
        "on the Sierpinski curve (written here from the triangle bisection of Platzman and Bartholdi), refined by "
        "the Lloyd-type Algorithm 2; motion times solve (6.11)/(6.22) exactly through the multiplier of the time "
        "budget with the full motion model (2.17). Predicted costs integrate the communication power over the "
        "Voronoi cells for p(x); realised costs use drawn sensors. Run times are wall-clock on the shared machine. "
        "When the sensing rate grows, the motion budget T_tot (1 - m rho/(B R)) shrinks; visiting all m sensors then "
        "becomes much more expensive, so the ratio to that baseline falls again at high rates (trend table)."
    )
    figs = [
        figure(fig62, "Fig. 6.2: the Sierpinski curve after the construction's recursions (blue), random points (red), "
                      f"their curve tour (black) and their positions SF^-1 on the unit circle (right); one random set of "
                      f"{curve['fig_points']} i.i.d. uniform points.", 1),
        figure(fig64, "Fig. 6.4: clusters (sensor draw 0), stops (black circles) and tours (blue), uniform (left) and "
                      "non-uniform (right).", 1),
        figure(fig65, "Fig. 6.5: ratio of our cost to no clustering vs sensing rate (left) and channel variance (right), "
                      "uniform sensors.", min(n_draws.values())),
        figure(fig66, "Fig. 6.6: ratio of our cost to visiting every sensor, uniform sensors.", min(n_draws.values())),
        figure(fig67, "Fig. 6.7: both ratios for non-uniform sensors.", min(n_draws.values())),
        figure(tour_fig, "Curve-tour length relative to exact/OR-Tools/BHH references (6.1).", tours["reps"]),
    ]
    write_section(out_section, "clustering", "Chapter 6 — clustering and path planning with space-filling curves", 6,
                  intro, figs, tables, assumptions)
