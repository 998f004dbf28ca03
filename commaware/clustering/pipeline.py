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
from .tours import BHH_CONSTANT, curve_tour, exact_tour, optimal_tour, tour_length_m, two_opt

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
    "same_formulation_case",
    "plan_solves",
    "nmax_check",
    "realise_draw",
    "sweep_point",
    "aggregate",
    "draw_sensors",
]


# ---------------------------------------------------------------- configuration

def alpha_pl_db(setup: Mapping[str, Any]) -> float:
    """alpha_PL,dB = path gain at 1 m (dB) - noise power (dBW) = G_1m - (N0 + 10 log10 B) (CNR at 1 m, 1/W)."""
    return float(setup["path_gain_1m_db"]) - (float(setup["noise_dbw_per_hz"]) + 10 * math.log10(setup["bandwidth_hz"]))


def build_params(setup: Mapping[str, Any], sensing_rate_bps: float, chi2_db: float | None = None) -> ClusteringParams:
    """ClusteringParams from the config's ``setup`` block (kappa = [kappa1, kappa2, kappa3, kappa4]).

    ``setup.height_m`` (optional) makes W a side_m x height_m rectangle (the square of 6.6 without it).
    """
    k = [float(v) for v in setup["kappa"]]
    if len(k) != 4:
        raise ValueError(f"setup.kappa must list kappa1..kappa4, got {setup['kappa']!r}")
    return ClusteringParams(
        workspace=Workspace(float(setup["side_m"]), height_m=None if setup.get("height_m") is None
                            else float(setup["height_m"])),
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


def draw_sensors(case, params, nonuniform, rng):
    if case == "uniform":
        return sample_sensors(rng, params.m_sensors, params.workspace)
    return sample_sensors(rng, params.m_sensors, params.workspace, nonuniform["means_m"], float(nonuniform["sigma_m"]))


STOP_OK = ("converged", "no improvement")
"""Statuses of Algorithm 2's stop step that count as solved (``"stopped"``: the Newton cap was hit)."""

SAME_FORMULATION = ("the same Algorithms 1/3 + 2 with general-purpose solvers, as a MATLAB fmincon run would solve "
                    "them: SLSQP (finite-difference gradients) for the motion times of (6.11)/(6.22), L-BFGS-B for the "
                    "stop positions of Algorithm 2, step 3")


def _plan(case, params, demand, depth, tour_method, max_iter, motion_solver="exact", stop_method="newton",
          n_max=None) -> tuple[Plan, Plan, Plan, float]:
    """(initial plan, refined plan, no-clustering plan, wall seconds)."""
    t0 = time.perf_counter()
    if case == "uniform":
        init = algorithm1(params, demand, n_max=n_max, depth=depth, motion_solver=motion_solver)
        base = no_clustering_plan(params, demand)
    else:
        init = algorithm3(params, demand, depth=depth, motion_solver=motion_solver)
        base = no_clustering_plan(params, demand, np.asarray(init.info["q1_star_m"]))
    final = algorithm2(params, demand, init, tour_method=tour_method, max_iter=max_iter, depth=depth,
                       motion_solver=motion_solver, stop_method=stop_method)
    return init, final, base, time.perf_counter() - t0


def plan_solves(init: Plan, final: Plan) -> dict:
    """Every solver call behind a plan and how many succeeded (issue: solves that fail must not vanish).

    Counted: the motion-time solves of Algorithm 1/3 and 2 ("optimal"), the (6.21) single-stop
    solve of Algorithm 3 ("optimal"), and the stop steps of Algorithm 2 (:data:`STOP_OK`).
    """
    motion = dict(init.info.get("motion_status", {}))
    for st in final.info.get("motion_status", []):
        motion[st] = motion.get(st, 0) + 1
    stops = list(final.info.get("stop_step_status", []))
    total = sum(motion.values()) + len(stops)
    solved = motion.get("optimal", 0) + sum(st in STOP_OK for st in stops)
    if "q1_status" in init.info:
        total += 1
        solved += init.info["q1_status"] == "optimal"
    return {"solved": int(solved), "total": int(total), "motion_status": motion,
            "stop_step_status": {k: stops.count(k) for k in sorted(set(stops))},
            "q1_status": init.info.get("q1_status")}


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
        "solves": plan_solves(init, final),
        "initial_info": {k: v for k, v in init.info.items() if k not in ("stop_step_status", "motion_status")},
    }


def nmax_check(params: ClusteringParams, demand, init: Plan, final: Plan, depth: int, tour_method: str,
               max_iter: int, factor: int = 2) -> dict:
    """Does Algorithm 1's stop at N_max = ceil(N_c*) (6.15) matter? Algorithm 1 over 1..factor N_max, then 2.

    Returns the best N of Algorithm 1 on the extended range, its cost, and the refined (Algorithm 2)
    cost from it against the plan's, so the report shows whether more stops would be cheaper.
    """
    n_max = int(init.info["n_max"])
    ext = algorithm1(params, demand, n_max=factor * n_max, depth=depth)
    beyond = [h for h in ext.history if h[0] > n_max]
    out = {"n_max": n_max, "n_max_extended": factor * n_max, "n_star": init.n_stops, "n_star_extended": ext.n_stops,
           "alg1_total_j": init.total_j, "alg1_total_extended_j": ext.total_j,
           "best_beyond_n_max_j": min((h[1] for h in beyond), default=float("nan")),
           "final_total_j": final.total_j}
    if ext.n_stops > n_max:
        fin = algorithm2(params, demand, ext, tour_method=tour_method, max_iter=max_iter, depth=depth)
        out["final_total_extended_j"] = fin.total_j
        out["n_stops_extended"] = fin.n_stops
    else:
        out["final_total_extended_j"] = final.total_j
        out["n_stops_extended"] = final.n_stops
    out["relative_saving"] = float((final.total_j - out["final_total_extended_j"]) / final.total_j)
    out["matters"] = bool(ext.n_stops > n_max and out["final_total_extended_j"] < final.total_j)
    return out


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

def _boot_mean_ci(v, seed: int, n_boot: int = 10_000) -> list[float]:
    """Seeded 95 % percentile-bootstrap interval of the mean of ``v``."""
    v = np.asarray(v, dtype=float)
    if v.size < 2:
        return [float(v.mean()), float(v.mean())] if v.size else [float("nan"), float("nan")]
    rng = np.random.default_rng(seed)
    boots = v[rng.integers(0, v.size, size=(n_boot, v.size))].mean(axis=1)
    return [float(x) for x in np.quantile(boots, [0.025, 0.975])]


def tour_study(out_csv, out_json, out_fig, seed: int, exact_sizes: Sequence[int], heuristic_sizes: Sequence[int],
               reps: int, large_sizes: Sequence[int] = ()) -> None:
    """Curve-tour length against tours proven optimal (exact_sizes), 2-opt (heuristic_sizes) and BHH (large_sizes).

    Proven optimal: the DFJ integer program with lazy subtour elimination solved by HiGHS
    (:func:`.tours.optimal_tour`; python-tsp's DP cross-checks it for N <= 12). Every instance's
    solver status is kept; a size's ratio counts only proven instances, and the count is shown.
    Deterministic (no wall-clock limit anywhere).
    """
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
            status = "-"
            if n in exact_sizes:
                _, ref, info = optimal_tour(p)
                status = info["status"]
                how = "proven optimal (DFJ integer program, HiGHS)"
                if n <= 12:  # independent cross-check of the proof on the smallest sizes
                    dp = exact_tour(p)[1]
                    if status == "optimal" and abs(dp - ref) > 1e-9 * ref:
                        status = "mismatch with DP"
            elif n in heuristic_sizes:
                ref, how, status = L2, "2-opt from the curve tour (an upper bound of the optimum)", "heuristic"
            else:
                ref, how, status = BHH_CONSTANT * math.sqrt(n), "BHH asymptote 0.7124 sqrt(N A)", "asymptote"
            rows.append({"n": int(n), "rep": r, "curve_m": L, "two_opt_m": L2, "reference_m": ref,
                         "reference": how, "status": status, "ratio": L / ref})
    df = pd.DataFrame(rows)
    write_csv(out_csv, df)
    summary = []
    for n, g in df.groupby("n", sort=True):
        ok = g[g.status.isin(["optimal", "heuristic", "asymptote"])]
        summary.append({"n": int(n), "reference": g.reference.iloc[0], "n_total": int(len(g)),
                        "n_solved": int(len(ok)), "ratio_mean": float(ok.ratio.mean()) if len(ok) else float("nan"),
                        "ratio_min": float(ok.ratio.min()) if len(ok) else float("nan"),
                        "ratio_max": float(ok.ratio.max()) if len(ok) else float("nan"),
                        "ratio_ci95": _boot_mean_ci(ok.ratio.to_numpy(), seed + int(n)),
                        "two_opt_over_reference": float((ok.two_opt_m / ok.reference_m).mean()) if len(ok) else
                        float("nan")})
    proven = [s_ for s_ in summary if s_["n"] in set(map(int, exact_sizes))]
    heur = [s_ for s_ in summary if s_["n"] in set(map(int, heuristic_sizes))]
    large = [s_ for s_ in summary if s_["n"] in set(map(int, large_sizes))]
    write_json(out_json, {
        "summary": summary,
        "largest_proven": proven[-1] if proven else None,
        "largest_heuristic": heur[-1] if heur else None,
        "largest_asymptote": large[-1] if large else None,
        "reps": int(reps),
        "proven_statuses": {k: int(v) for k, v in df[df.n.isin(list(exact_sizes))].status.value_counts().items()},
    })
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for how, g in df.groupby("reference"):
        gg = g.groupby("n").ratio.agg(["mean", "min", "max"])
        ax.errorbar(gg.index, gg["mean"], yerr=[gg["mean"] - gg["min"], gg["max"] - gg["mean"]], fmt="o-",
                    label=how, capsize=3)
    ax.axhspan(1.30, 1.40, color="0.9", label="roughly 35 % above optimal (6.1), +-5 points")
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
    planned again, to show how the headline ratio depends on that choice. The example is also
    planned on a quadrature grid of half the resolution (``quadrature_error``: the change of the
    ratio, the numerical tolerance of the ratio claims). For the uniform case Algorithm 1 is also run up to 2 N_max (:func:`nmax_check`).
    """
    params = build_params(setup, float(case_cfg["sensing_rate_bps"]))
    demand = build_demand(case, params, nonuniform, n_grid)
    init, final, base, wall = _plan(case, params, demand, depth, tour_method, max_iter)
    out = {"case": case, "params": params, "wall_s": wall, **_plan_summary(init, final, base)}
    half = max(8, int(n_grid) // 2)
    i_h, f_h, b_h, _ = _plan(case, params, build_demand(case, params, nonuniform, half), depth, tour_method, max_iter)
    out["quadrature"] = {"n_grid": int(n_grid), "n_grid_half": half, "ratio_half": f_h.total_j / b_h.total_j,
                         "error": abs(f_h.total_j / b_h.total_j - out["ratio"])}
    if case == "uniform":
        th = theorem8(params)
        out["theorem8"] = {**th.__dict__, "applies": th.applies}
        out["algorithm1_curve"] = [list(h) for h in init.history]
        out["nmax_check"] = nmax_check(params, demand, init, final, depth, tour_method, max_iter)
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


def same_formulation_case(out_json, case: str, setup: Mapping[str, Any], case_cfg: Mapping[str, Any],
                          nonuniform: Mapping[str, Any], n_grid: int, depth: int, tour_method: str,
                          max_iter: int) -> None:
    """The 6.6 example planned again with general-purpose solvers (:data:`SAME_FORMULATION`) and timed.

    The reference for ch6.runtime: our own straightforward implementation of
    what the dissertation ran, on this machine, beside the fast planner of :func:`plan_case`.
    """
    params = build_params(setup, float(case_cfg["sensing_rate_bps"]))
    demand = build_demand(case, params, nonuniform, n_grid)
    init, final, base, wall = _plan(case, params, demand, depth, tour_method, max_iter, motion_solver="generic",
                                    stop_method="lbfgsb")
    write_json(out_json, {"case": case, "what": SAME_FORMULATION, "wall_s": wall, "ratio": final.total_j / base.total_j,
                          "n_stops": final.n_stops, "total_j": final.total_j, "solves": plan_solves(init, final)})


def _realise(case, params, nonuniform, stops, times, base_stop, rng, depth):
    from .motion_times import energy_accel_j, optimal_motion_times
    from .tours import tour_legs_m

    sensors = draw_sensors(case, params, nonuniform, rng)
    dem = sensor_demand(sensors)
    motion = float(energy_accel_j(tour_legs_m(stops), times, params.motion).sum())
    total = comm_cost_j(params, dem, stops) + params.varpi * motion
    nocl = comm_cost_j(params, dem, base_stop[None, :])
    visit = visit_all_plan(params, sensors, depth)
    # time the visit-all tour would take without the budget (lambda = 0): the budget binds iff T_mo is below it
    free = optimal_motion_times(tour_legs_m(visit.stops_m), 1e300, params.motion)
    return sensors, {"total_j": float(total), "no_clustering_j": float(nocl), "visit_all_j": visit.total_j,
                     "ratio_no_clustering": float(total / nocl), "ratio_visit_all": float(total / visit.total_j),
                     "visit_all_time_budget_binds": visit.motion.active,
                     "visit_all_motion_j": float(visit.motion_j), "visit_all_tour_m": visit.tour_length_m,
                     "visit_all_free_time_s": float(free.times_s.sum()),
                     "visit_all_motion_status": visit.motion.status}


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
    """One point of Figs. 6.5-6.7: plan for a sensing rate (kind 'rate') or channel variance ('chi2').

    Also records the share of the period spent transmitting, m rho/(B R), so that the motion budget
    T_tot (1 - m rho/(B R)) of (6.3) is visible per point, the realised visit-all motion energy,
    and (uniform) whether stopping Algorithm 1 at N_max matters (:func:`nmax_check`).
    """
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
           "sensing_rate_bps": params.sensing_rate_bps, "chi2_db": params.chi2_db,
           "transmit_share": params.m_sensors * params.sensing_rate_bps / (params.bandwidth_hz * params.rate_bits),
           "motion_budget_s": params.motion_budget_s, "draws": draws}
    if case == "uniform":
        th = theorem8(params)
        out["theorem8"] = {**th.__dict__, "applies": th.applies}
        out["nmax_check"] = nmax_check(params, demand, init, final, depth, tour_method, max_iter)
    write_json(out_json, out)


# ---------------------------------------------------------------- aggregation (figures, claims, report section)

from .aggregate import aggregate  # noqa: E402  (re-exported: the workflow script imports it from here)
