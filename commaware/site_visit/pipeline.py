"""Workflow steps of the site_visit stage (ch. 5): one function per script; files are read and
written here only, with :mod:`commaware.io`."""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from ..io import read_json, read_npz, write_json, write_npz
from .fast import solve_site_visit
from .go_or_not import CommSetup, FinalRouteProblem, LinearMotion, ber_k, solve_final_route, \
    solve_final_route_milp, theorem5_move, theorem5_stay, acceptable_indices, lemma22_move_closer, \
    pathloss_einv
from .milp import solve_site_visit_milp
from .ncomm import fixed_average_rate, j_ncomm, ncomm_lp
from .online import online_chunks, run_online
from .problem import build_problem
from .claims_eval import evaluate_ch5
from .calibration import calibration_objective_m, choose_calibration, grid_points, shift_workspace
from .properties import min_poi_path_lengths, theorem4_violations, theorem6_violations, theorem7_low_condition
from .scenario import (Workspace, best_point, channel_params, einv_function, line_savings, simulate_line,
                       simulate_workspace, true_db_at, rician_db)

log = logging.getLogger("commaware.site_visit")

__all__ = ["workspace_step", "solve_case_step", "online_step", "equivalence_step", "speed_step",
           "go_draw_step", "go_aggregate_step", "figures_step", "claims_step",
           "calibrate_step", "online_chunks"]


def _comm(rates, p_b_th) -> CommSetup:
    return CommSetup(tuple(rates), ber_k(p_b_th))


def _motion(m) -> LinearMotion:
    return LinearMotion(float(m["kappa2"]), float(m["kappa4"]), float(m["v_max"]))


def _load_ws(path, calib=None) -> Workspace:
    """The simulated workspace; with ``calib`` (the calibration artifact) shifted to the
    calibrated intercept (:func:`.calibration.shift_workspace`)."""
    z = read_npz(path)
    from ..channel.types import ChannelParams

    fitted = ChannelParams(*[float(x) for x in z["fitted"]])
    ws = Workspace(z["x_m"], z["y_m"], z["q_b"], z["true_db"], z["large_scale_db"], z["sample_xy"],
                   z["sample_db"], fitted,
                   z["mean_db"], z["var_db"], z["einv"])
    if calib is not None:
        ws = shift_workspace(ws, float(calib["alpha_ref_db"]), float(calib["alpha_db"]))
    return ws


def _final_point(ws_npz, calib=None) -> np.ndarray:
    """S_i: the calibrated best point, or the one stored with the workspace."""
    if calib is not None:
        return np.asarray(calib["best_point_m"], dtype=float)
    return read_npz(ws_npz)["best_point"]


def workspace_step(out_npz, out_json, seed, channel, workspace, **_):
    """Simulate the 5.3 workspace channel, sample 5 %, fit Lemma 1, predict Lemma 2."""
    rng = np.random.default_rng([int(seed), 5])
    params = channel_params(channel["alpha_db"], channel["n_pl"], channel["xi_db"], channel["beta_m"],
                            channel["k_ric"])
    ws = simulate_workspace(params, workspace["extent_m"], workspace["step_m"], workspace["q_b"],
                            workspace["sample_fraction"], channel["k_ric"], rng, workspace["predictor"])
    s = best_point(ws, workspace.get("min_station_dist_m", 1.0))
    f = ws.fitted
    write_npz(out_npz, x_m=ws.x_m, y_m=ws.y_m, q_b=ws.q_b, true_db=ws.true_db, large_scale_db=ws.large_scale_db,
              sample_xy=ws.sample_xy,
              sample_db=ws.sample_db, mean_db=ws.mean_db, var_db=ws.var_db, einv=ws.einv,
              fitted=np.array([f.alpha_db, f.n_pl, f.xi2_db, f.beta_m, f.rho2_db]), best_point=s)
    write_json(out_json, {"true_params": params.as_dict(), "fitted_params": f.as_dict(), "best_point_m": s,
                          "n_samples": int(ws.sample_db.size)})


def _problem(ws_npz, pois_m, q1_bits_per_hz, q_bits_per_hz, t_tot_s, rates, p_b_th, motion, max_sub_m, calib=None):
    ws = _load_ws(ws_npz, calib)
    s = _final_point(ws_npz, calib)
    return ws, _problem_on(ws, s, pois_m, q1_bits_per_hz, q_bits_per_hz, t_tot_s, rates, p_b_th, motion, max_sub_m)


def _problem_on(ws, s, pois_m, q1_bits_per_hz, q_bits_per_hz, t_tot_s, rates, p_b_th, motion, max_sub_m):
    xy = np.asarray(pois_m, dtype=float)
    q = np.r_[float(q1_bits_per_hz), np.full(xy.shape[0] - 1, float(q_bits_per_hz))]
    return build_problem(xy, q, float(t_tot_s), einv_function(ws), np.asarray(s, float)[None, :],
                         _comm(rates, p_b_th), _motion(motion), float(max_sub_m))


def _solution_record(p, sol, extra=None) -> dict:
    tr = sol.trajectory
    span = tr.tau_mo_s + sol.t_st
    rate = np.where(span > 1e-12, sol.t_tr @ p.comm.r / np.where(span > 1e-12, span, 1.0), 0.0)
    cum = np.concatenate([[0.0], np.cumsum(tr.d_m)])
    rec = sol.summary()
    rec.update({
        "sub_start_m": tr.starts, "sub_end_m": tr.ends, "sub_len_m": tr.d_m, "einv": tr.einv,
        "tau_mo_s": tr.tau_mo_s, "t_st_s": sol.t_st, "t_tr_s": sol.t_tr, "avg_rate": rate,
        "bits_norm": sol.t_tr @ p.comm.r, "cum_start_m": cum[:-1], "leg_of": tr.edge_of,
        "poi_cum_m": cum[tr.leg_end + 1], "final_point_m": tr.starts[-1], "xy_m": p.xy_m,
        "best_point_m": p.finals[0][0].ends[-1] if p.finals[0][0].n else None,
    })
    rec.update(extra or {})
    return rec


def _calib(calib_json):
    return None if calib_json is None else read_json(calib_json)


def _case_solve(ws, s, pois_m, q1_bits_per_hz, c, rates, p_b_th, motion, max_sub_m, rel_gap):
    p = _problem_on(ws, s, pois_m, q1_bits_per_hz, c["q_bits_per_hz"], c["t_tot_s"], rates, p_b_th, motion, max_sub_m)
    return p, solve_site_visit(p, rel_gap=rel_gap)


def calibrate_step(out_json, ws_npz, pois_m, q1_bits_per_hz, cases, calibration, channel, rates=(0, 2, 4, 6, 8),
                   p_b_th=1e-6, motion=None, max_sub_m=2.0, rel_gap=1e-6, **_):
    """Calibration rule of 5.3: choose alpha_PL,dB and the minimum station distance
    of S_i on the Fig. 5.2 trajectory lengths (80.1 m low, 94.9 m high demand), by the grid
    search and the selection rule of :func:`.calibration.choose_calibration`; the headline
    online saving is not used. Every solve's status is recorded; a point counts only if both
    solves are proven optimal."""
    ws0 = _load_ws(ws_npz)
    alpha_ref = float(channel["alpha_db"])
    tol_m = 0.5 * float(max_sub_m)
    rows = []
    for alpha, dmin in grid_points(calibration["alpha_db"], calibration["min_station_dist_m"]):
        ws = shift_workspace(ws0, alpha_ref, alpha)
        s = best_point(ws, dmin)
        rec = {"alpha_db": alpha, "min_station_dist_m": dmin, "best_point_m": s}
        for case in ("low", "high"):
            p, sol = _case_solve(ws, s, pois_m, q1_bits_per_hz, cases[case], rates, p_b_th, motion, max_sub_m, rel_gap)
            l_min = min_poi_path_lengths(p)[0]
            rec[case] = {"length_m": sol.length_m, "min_length_m": l_min, "excess_m": sol.length_m - l_min,
                         "final_length_m": sol.trajectory.final_length_m, "status": sol.status, "gap": sol.gap,
                         "energy_j": sol.energy_j, "comm_share": sol.comm_energy_j / sol.energy_j}
        rec["solved"] = rec["low"]["status"] == "optimal" and rec["high"]["status"] == "optimal"
        rec["objective_m"] = calibration_objective_m(rec["low"]["excess_m"], rec["high"]["excess_m"])
        log.info("calibration alpha %.1f dB, d_min %.1f m: low %.2f m, high %.2f m (min %.2f), objective %.2f m",
                 alpha, dmin, rec["low"]["length_m"], rec["high"]["length_m"], rec["low"]["min_length_m"],
                 rec["objective_m"])
        rows.append(rec)
    chosen = choose_calibration(rows, tol_m)
    write_json(out_json, {
        "alpha_db": chosen["alpha_db"], "min_station_dist_m": chosen["min_station_dist_m"],
        "best_point_m": chosen["best_point_m"], "alpha_ref_db": alpha_ref, "objective_m": chosen["objective_m"],
        "tol_m": tol_m, "n_near": chosen["n_near"], "near_alpha_db": chosen["near_alpha_db"],
        "low": chosen["low"], "high": chosen["high"], "grid": rows,
        "n_solved": sum(r["solved"] for r in rows), "n_total": len(rows),
        "objective": "max(|L_low - L_min - 0|, |L_high - L_min - (94.9 - 80.1)|) in m",
        "selection": "the solved point of smallest objective (ties: larger intercept, then smaller station "
                     "distance); points within tol_m = max_sub_m/2 of it are reported as the resolution",
        "selection_history": "changed after the first CI grid (before any validating number was computed): the "
                             "first rule took the lower-median intercept of the points within tol_m, which chose "
                             "60 dB (objective 6.64 m) over the argmin 65 dB (4.84 m)"})


def solve_case_step(out_json, ws_npz, case, pois_m, q1_bits_per_hz, cases, t_tot_s=None, rates=(0, 2, 4, 6, 8),
                    p_b_th=1e-6, motion=None, max_sub_m=2.0, rel_gap=1e-6, calib_json=None, **_):
    """Solve (5.26) for one demand case of 5.3 with the exact fast path (at the calibrated
    intercept and S_i when ``calib_json`` is given); check Theorems 6/7."""
    c = cases[case]
    calib = _calib(calib_json)
    ws, p = _problem(ws_npz, pois_m, q1_bits_per_hz, c["q_bits_per_hz"], c["t_tot_s"], rates, p_b_th, motion,
                     max_sub_m, calib)
    sol = solve_site_visit(p, rel_gap=rel_gap)
    log.info("case %s: order %s, length %.2f m, E %.2f J, %s gap %.2e in %.2f s (%d LPs, %d nodes)", case,
             sol.order, sol.length_m, sol.energy_j, sol.status, sol.gap, sol.solve_time_s, sol.n_lp, sol.n_nodes)
    l_min, l_other, best = min_poi_path_lengths(p)
    e_last = p.finals[best[-1]][0].einv[0]
    extra = {"case": case, "q_bits_per_hz": c["q_bits_per_hz"], "t_tot_s": c["t_tot_s"],
             "min_length_m": l_min, "second_length_m": l_other, "min_length_order": list(best),
             "theorem6_violations": theorem6_violations(p, sol),
             "theorem7_low_condition": theorem7_low_condition(p, e_last, l_min, l_other),
             "max_sub_m": float(max_sub_m)}
    write_json(out_json, _solution_record(p, sol, extra))


def _quartiles(x) -> dict:
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return {"median": math.nan, "q25": math.nan, "q75": math.nan, "mean": math.nan}
    return {"median": float(np.median(x)), "q25": float(np.quantile(x, 0.25)), "q75": float(np.quantile(x, 0.75)),
            "mean": float(np.mean(x))}


def online_step(out_json, ws_npz, solution_json, seed=0, k_ric=3.9, rates=(0, 2, 4, 6, 8), p_b_th=1e-6,
                motion=None, online=None, calib_json=None, **_):
    """Online adaptation (5.29) along the offline solution, evaluated on the true channel: the
    simulated field itself (draw 0) and ``online['n_mp_draws']`` redraws of its multipath
    (the path loss and shadowing of the field are kept).

    Stop model (footnote of 5.1): the robot reaches the final sub-route at its first point and
    stops there, so the final stop is one chunk with one channel value and no motion; the
    moving sub-routes are chunked by :func:`online_chunks`. Per draw: the savings, the offline
    plan's communication share of the total (an upper bound of any saving) and the share sent
    on moving sub-routes (the only part (5.29) can adapt)."""
    ws = _load_ws(ws_npz, _calib(calib_json))
    sol = read_json(solution_json)
    mo = _motion(motion)
    comm = _comm(rates, p_b_th)
    starts, ends = np.asarray(sol["sub_start_m"]), np.asarray(sol["sub_end_m"])
    geo = np.asarray(sol["sub_len_m"], dtype=float).copy()  # 0 on the final stop sub-route
    bits = np.asarray(sol["bits_norm"])
    times = np.asarray(sol["tau_mo_s"]) + np.asarray(sol["t_st_s"])
    cell_m = float(ws.x_m[1] - ws.x_m[0])
    n_chunks, pts = online_chunks(starts, ends, geo, cell_m)
    x0, dx = ws.x_m[0], ws.x_m[1] - ws.x_m[0]
    y0, dy = ws.y_m[0], ws.y_m[1] - ws.y_m[0]
    mean_db, var_db, cells, dt = [], [], [], []
    for h in range(geo.size):
        ix = np.clip(np.rint((pts[h][:, 0] - x0) / dx).astype(int), 0, ws.x_m.size - 1)
        iy = np.clip(np.rint((pts[h][:, 1] - y0) / dy).astype(int), 0, ws.y_m.size - 1)
        mean_db.append(float(np.mean(ws.mean_db[iy, ix])))
        var_db.append(float(np.mean(ws.var_db[iy, ix])))
        cells.append((iy, ix))
        dt.append(geo[h] / n_chunks[h] / mo.v_max if geo[h] > 0 else 0.0)
    moving = geo > 0
    motion_j = float(sol["motion_energy_j"])
    rng = np.random.default_rng([int(seed), 57])
    draws = []
    for d in range(1 + int(online["n_mp_draws"])):
        if d == 0:
            true_chunks = [ws.true_db[iy, ix] for iy, ix in cells]
        else:
            true_chunks = [ws.large_scale_db[iy, ix] + rician_db(iy.size, k_ric, rng) for iy, ix in cells]
        res = run_online(bits, times, n_chunks, mean_db, var_db, true_chunks, comm.r, comm.k, dt,
                         int(online["n_ch"]))
        off_total = res.offline_j + motion_j
        off_moving = float(np.sum(np.asarray(res.offline_h_j)[moving]))
        draws.append({"offline_comm_j": res.offline_j, "online_comm_j": res.online_j,
                      "saving_total": 1.0 - (res.online_j + motion_j) / off_total,
                      "saving_comm": res.saving, "comm_share": res.offline_j / off_total,
                      "moving_comm_share": off_moving / off_total,
                      "n_lp": res.n_lp, "n_lp_failed": res.n_lp_failed})
    redraws = draws[1:] or draws
    sv = [r["saving_total"] for r in redraws]
    off = float(np.mean([r["offline_comm_j"] for r in redraws]))
    on = float(np.mean([r["online_comm_j"] for r in redraws]))
    q_sv = _quartiles(sv)
    write_json(out_json, {"field": draws[0], "mp_draws": draws[1:], "n_mp_draws": len(draws) - 1,
                          "mean_offline_comm_j": off, "mean_online_comm_j": on, "motion_j": motion_j,
                          "offline_total_true_j": off + motion_j, "online_total_true_j": on + motion_j,
                          "saving_of_means": 1.0 - (on + motion_j) / (off + motion_j),
                          "saving_total": q_sv["median"], "saving_total_q25": q_sv["q25"],
                          "saving_total_q75": q_sv["q75"], "saving_total_mean": q_sv["mean"],
                          "saving_draws": sv,
                          "comm_share": _quartiles([r["comm_share"] for r in redraws]),
                          "moving_comm_share": _quartiles([r["moving_comm_share"] for r in redraws]),
                          "stop_bits_share": float(bits[~moving].sum() / bits.sum()) if bits.sum() > 0 else 0.0,
                          "n_lp": int(sum(r["n_lp"] for r in draws)),
                          "n_lp_failed": int(sum(r["n_lp_failed"] for r in draws)),
                          "n_draws_all_lp_optimal": int(sum(r["n_lp_failed"] == 0 for r in redraws)),
                          "n_draws_evaluated": len(redraws),
                          "chunk_m": cell_m, "n_chunks": int(sum(n_chunks)),
                          "n_moving_subroutes": int(moving.sum()), "planned_energy_j": sol["energy_j"],
                          "stop_model": "final stop at the first point of the final sub-route (one chunk, no motion)"})


def _random_pois(rng, n, extent, margin=3.0):
    lo, hi = extent[0] + margin, extent[1] - margin
    return rng.uniform(lo, hi, (n + 1, 2))


def equivalence_step(out_json, ws_npz, seed, equivalence, rates=(0, 2, 4, 6, 8), p_b_th=1e-6, motion=None,
                     workspace=None, pois_m=None, q1_bits_per_hz=0.0, cases=None, max_sub_m=2.0, calib_json=None, **_):
    """Plain (5.26) in Pyomo/HiGHS versus the exact fast path on small random instances and,
    if ``equivalence['include_5_3']``, on the 5.3 low/high instances themselves (at the
    calibrated setting): the plain times are the same-formulation times of Remark 12."""
    calib = _calib(calib_json)
    rows = []
    jobs = [(k, qb, None) for k, qb in enumerate(equivalence["q_bits_per_hz"])]
    if equivalence.get("include_5_3", False):
        jobs += [(f"5.3_{c}", cases[c]["q_bits_per_hz"], c) for c in sorted(cases)]
    for k, qb, case in jobs:
        if case is None:
            rng = np.random.default_rng([int(seed), 51, k])
            xy = _random_pois(rng, int(equivalence["n_pois"]), workspace["extent_m"])
            ws, p = _problem(ws_npz, xy, 0.0, qb, equivalence["t_tot_s"], rates, p_b_th, motion,
                             equivalence["max_sub_m"], calib)
        else:
            ws, p = _problem(ws_npz, pois_m, q1_bits_per_hz, qb, cases[case]["t_tot_s"], rates, p_b_th, motion,
                             max_sub_m, calib)
        fast = solve_site_visit(p)
        t0 = time.perf_counter()
        try:
            plain = solve_site_visit_milp(p, mip_rel_gap=float(equivalence["mip_rel_gap"]),
                                          time_limit_s=float(equivalence["time_limit_s"]))
        except RuntimeError as exc:  # HiGHS found no feasible point: the status is kept, not dropped
            log.warning("equivalence %s: plain (5.26) gave no solution: %s", k, exc)
            rows.append({"instance": k, "q_bits_per_hz": qb, "fast_energy_j": fast.energy_j,
                         "fast_time_s": fast.solve_time_s, "fast_status": fast.status, "fast_gap": fast.gap,
                         "plain_energy_j": math.nan, "plain_time_s": time.perf_counter() - t0,
                         "plain_status": "no_solution", "plain_gap": math.inf, "same_order": False,
                         "rel_diff": math.nan, "theorem6_plain": [], "theorem6_fast": theorem6_violations(p, fast)})
            continue
        rows.append({"instance": k, "q_bits_per_hz": qb, "fast_energy_j": fast.energy_j, "fast_time_s": fast.solve_time_s,
                     "fast_status": fast.status, "fast_gap": fast.gap, "plain_energy_j": plain.energy_j,
                     "plain_time_s": plain.solve_time_s, "plain_status": plain.status, "plain_gap": plain.gap,
                     "same_order": list(fast.order) == list(plain.order),
                     "rel_diff": abs(fast.energy_j - plain.energy_j) / abs(plain.energy_j),
                     "theorem6_plain": theorem6_violations(p, plain, t_mo=plain.t_mo, tol=1e-5),
                     "theorem6_fast": theorem6_violations(p, fast)})
        log.info("equivalence %s: fast %.6f J (%.2f s) plain %.6f J (%.2f s, %s)", k, fast.energy_j,
                 fast.solve_time_s, plain.energy_j, plain.solve_time_s, plain.status)
    write_json(out_json, {"instances": rows})


def speed_step(out_json, ws_npz, seed, speed, rates=(0, 2, 4, 6, 8), p_b_th=1e-6, motion=None, workspace=None,
               max_sub_m=2.0, calib_json=None, **_):
    """Solve times of the fast path on seeded random instances (7 POIs, and a larger one)."""
    calib = _calib(calib_json)
    rows = []
    qs = list(speed["q_bits_per_hz"])
    jobs = [(k, int(speed["n_pois"]), qs[k % len(qs)]) for k in range(int(speed["n_instances"]))]
    jobs += [(100 + k, int(speed["large_pois"]), float(speed["large_q_bits_per_hz"]))
             for k in range(int(speed["n_large"]))]
    for k, n, qb in jobs:
        rng = np.random.default_rng([int(seed), 52, k])
        xy = _random_pois(rng, n, workspace["extent_m"])
        ws, p = _problem(ws_npz, xy, 0.0, qb, speed["t_tot_s"], rates, p_b_th, motion, max_sub_m, calib)
        t0 = time.perf_counter()
        sol = solve_site_visit(p, time_limit_s=float(speed["time_limit_s"]))
        rows.append({"instance": k, "n_pois": n, "q_bits_per_hz": qb, "time_s": time.perf_counter() - t0,
                     "status": sol.status, "gap": sol.gap, "energy_j": sol.energy_j, "n_lp": sol.n_lp,
                     "n_nodes": sol.n_nodes, "length_m": sol.length_m,
                     "comm_share": sol.comm_energy_j / sol.energy_j})
        log.info("speed %d (%d POIs, Q/B %g): %.2f s %s", k, n, qb, rows[-1]["time_s"], sol.status)
    write_json(out_json, {"instances": rows})


def go_draw_step(out_json, draw, seed, go, rates=(0, 2, 4, 6, 8), p_b_th=1e-6, channel=None, motion_sets=None, **_):
    """Fig. 5.4, one channel draw: (5.1) on the 400 m line for the Q/B and T sweeps, both motion
    sets; for the first draws also the full/reduced MILPs and the Theorem 4/5, Lemma 22 checks."""
    rng = np.random.default_rng([int(seed), 54, int(draw)])
    params = channel_params(go["alpha_db"], channel["n_pl"], channel["xi_db"], channel["beta_m"], channel["k_ric"])
    line = simulate_line(params, go["start_xy_m"], [0.0, 0.0], go["sub_m"], go["step_m"], go["sample_fraction"],
                         channel["k_ric"], rng)
    comm = _comm(rates, p_b_th)
    out = {"draw": int(draw), "sweeps": {}}
    for name, m in motion_sets.items():
        mo = _motion(m)
        out["sweeps"][name] = {
            "q": [line_savings(line, q, go["t_fixed_s"], comm, mo) for q in go["q_sweep"]],
            "t": [line_savings(line, go["q_fixed"], t, comm, mo) for t in go["t_sweep"]],
        }
    # Theorem 5 (sufficient conditions) against the exact decisions, on every sweep point
    t5 = {"stay_holds": 0, "stay_violations": 0, "move_holds": 0, "move_violations": 0, "t4_violations": 0}
    for name, m in motion_sets.items():
        mo = _motion(m)
        for q, t in [(q, go["t_fixed_s"]) for q in go["q_sweep"]] + [(go["q_fixed"], t) for t in go["t_sweep"]]:
            p = FinalRouteProblem(line.d_m, line.einv, q, t, comm, mo)
            s = solve_final_route(p)
            n_acpt = acceptable_indices(p.einv)
            if theorem5_stay(p):
                t5["stay_holds"] += 1
                t5["stay_violations"] += int(s.final_index != 0)
            for j in theorem5_move(p):
                t5["move_holds"] += 1
                t5["move_violations"] += int(s.final_index < n_acpt[j])
            t5["t4_violations"] += int(bool(theorem4_violations(p, s)))
    out["theorem5"] = t5
    if int(draw) < int(go["n_milp_checks"]):
        checks = []
        mo = _motion(next(iter(motion_sets.values())))
        for q in go["milp_check_q"]:
            p = FinalRouteProblem(line.d_m, line.einv, q, go["t_fixed_s"], comm, mo)
            ex = solve_final_route(p)
            full = solve_final_route_milp(p, reduced=False)
            red = solve_final_route_milp(p, reduced=True)
            checks.append({"q_norm": q, "exact_j": ex.energy_j, "full_j": full.energy_j, "reduced_j": red.energy_j,
                           "full_status": full.status, "reduced_status": red.status, "full_gap": full.gap,
                           "final_index": [ex.final_index, full.final_index, red.final_index],
                           "t4_full": theorem4_violations(p, full, tol=1e-5), "t4_exact": theorem4_violations(p, ex)})
            # solve times go to the log (the job's benchmark times the whole draw), not into the artifact
            log.info("MILP check at Q %g: exact %.4f s, full MILP %.3f s, reduced MILP %.3f s", q, ex.solve_time_s,
                     full.solve_time_s, red.solve_time_s)
        out["milp_checks"] = checks
    write_json(out_json, out)


def go_aggregate_step(out_json, out_png, draws, go=None, motion_sets=None, **_):
    """Average the Fig. 5.4 savings over draws; plot them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import save_figure

    recs = [read_json(d) for d in draws]
    agg = {"n_draws": len(recs), "q_sweep": go["q_sweep"], "t_sweep": go["t_sweep"], "sets": {}}
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for i_set, name in enumerate(motion_sets):
        for key, xs, ax in (("q", go["q_sweep"], axes[0]), ("t", go["t_sweep"], axes[1])):
            e = np.array([[pt["energy_j"] for pt in r["sweeps"][name][key]] for r in recs])
            st = np.array([[pt["stay_j"] for pt in r["sweeps"][name][key]] for r in recs])
            sv = 1.0 - e.mean(axis=0) / st.mean(axis=0)
            agg["sets"].setdefault(name, {})[key] = {"mean_energy_j": e.mean(axis=0), "mean_stay_j": st.mean(axis=0),
                                                    "saving_of_means": sv,
                                                    "mean_saving": np.mean(1 - e / st, axis=0),
                                                    "q25_saving": np.quantile(1 - e / st, 0.25, axis=0),
                                                    "q75_saving": np.quantile(1 - e / st, 0.75, axis=0)}
            ax.plot(xs, e.mean(axis=0), "-o", ms=3, label=f"optimal (5.1), {name}")
            if i_set == 0:  # sending at the start involves no motion: the same for every motion set
                ax.plot(xs, st.mean(axis=0), "k--", label="send all at the start")
    t5 = {k: int(sum(r["theorem5"][k] for r in recs)) for k in recs[0]["theorem5"]}
    agg["theorem5"] = t5
    agg["milp_checks"] = [c for r in recs for c in r.get("milp_checks", [])]
    axes[0].set_xlabel("Q_tot / B (bits/Hz)")
    axes[0].set_title(f"T_tot = {go['t_fixed_s']:g} s")
    axes[1].set_xlabel("T_tot (s)")
    axes[1].set_title(f"Q_tot / B = {go['q_fixed']:g} bits/Hz")
    for ax in axes:
        ax.set_ylabel("average total energy (J)")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    fig.suptitle(f"Fig. 5.4: moving for connectivity vs. sending at the start ({len(recs)} channel draws)")
    fig.tight_layout()
    save_figure(fig, out_png)
    write_json(out_json, agg)


def figures_step(out_fig52, out_fig53, ws_npz, low_json, high_json, calib_json=None, **_):
    """Figs. 5.2 (trajectories over the predicted channel) and 5.3 (rate/stop profiles)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import save_figure

    ws = _load_ws(ws_npz, _calib(calib_json))
    sols = [read_json(low_json), read_json(high_json)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    pred_db = 10 * np.log10(1.0 / ws.einv)
    for ax, s in zip(axes, sols):
        im = ax.imshow(pred_db, origin="lower", extent=[ws.x_m[0], ws.x_m[-1], ws.y_m[0], ws.y_m[-1]], cmap="gray",
                       vmin=np.percentile(pred_db, 2), vmax=np.percentile(pred_db, 99.5))
        path = np.asarray(s["sub_start_m"])  # the last start is the final communication point
        ax.plot(path[:, 0], path[:, 1], "-", color="tab:orange", lw=2, label="trajectory")
        xy = np.asarray(s["xy_m"])
        ax.plot(xy[1:, 0], xy[1:, 1], "o", color="tab:cyan", ms=6, label="POIs")
        ax.plot(xy[0, 0], xy[0, 1], "s", color="tab:green", ms=7, label="start")
        ax.plot(*ws.q_b, "r*", ms=12, label="remote station")
        ax.plot(*s["final_point_m"], "X", color="yellow", ms=9, label="final comm. point")
        ax.set_title(f"{s['case']} demand: Q_i/B = {s['q_bits_per_hz']:g}, T = {s['t_tot_s']:g} s\n"
                     f"trajectory {s['length_m']:.1f} m (min. {s['min_length_m']:.1f} m)", fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=7, loc="lower right")
    fig.colorbar(im, ax=axes, shrink=0.8, label="predicted 1/E{1/Upsilon} (dB)")
    save_figure(fig, out_fig52)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex="col")
    for col, s in enumerate(sols):
        x = np.asarray(s["cum_start_m"])
        xm = x + 0.5 * np.asarray(s["sub_len_m"])
        axes[0, col].plot(xm, s["avg_rate"], "o-", ms=3, label="average spectral efficiency")
        axes[0, col].set_ylabel("bits/s/Hz")
        ax2 = axes[0, col].twinx()
        ax2.plot(x, 10 * np.log10(1 / np.asarray(s["einv"])), color="gray", lw=0.8)
        ax2.set_ylabel("1/E{1/Upsilon} (dB)", color="gray")
        axes[1, col].bar(xm, s["t_st_s"], width=1.5, color="tab:red")
        axes[1, col].set_ylabel("stop time (s)")
        axes[1, col].set_xlabel("distance along the trajectory (m)")
        for r in range(2):
            for pc in s["poi_cum_m"]:
                axes[r, col].axvline(pc, ls="--", color="k", lw=0.6)
        axes[0, col].set_title(f"{s['case']} demand")
    fig.tight_layout()
    save_figure(fig, out_fig53)


def _lemma20_check(rates) -> float:
    worst = 0.0
    for t in (10.0, 100.0, 300.0):
        for frac in np.linspace(0.0, 1.0, 41):
            q = frac * rates[-1] * t
            j_lp, _ = ncomm_lp(q, t, rates)
            jc = float(j_ncomm(q, t, rates))
            worst = max(worst, abs(jc - j_lp) / max(1.0, abs(j_lp)))
    return worst


def _lemma22_check(go, channel, rates, p_b_th, motion_sets) -> dict:
    """Lemma 22 (5.24) against the direct fixed average-rate cost comparison on the
    uncorrelated channel along the Fig. 5.4 line."""
    from .scenario import channel_params

    prm = channel_params(go["alpha_db"], channel["n_pl"], channel["xi_db"], channel["beta_m"], channel["k_ric"])
    length = float(np.hypot(*go["start_xy_m"]))
    n = int(round(length / go["sub_m"]))
    d = np.full(n, length / n)
    dist = length - np.arange(n) * length / n
    e = pathloss_einv(dist, prm.alpha_db, prm.n_pl, prm.chi2_db)
    comm = _comm(rates, p_b_th)
    bad = checked = moves = 0
    for m in motion_sets.values():
        mo = _motion(m)
        for q in go["q_sweep"]:
            t = float(go["t_fixed_s"])
            p = FinalRouteProblem(d, e, q, t, comm, mo)
            for j in range(min(n - 1, int(t * mo.v_max / d[0]) - 1)):
                _, cj = fixed_average_rate(d, mo.v_max, j, q, t, comm.rates)
                _, cj1 = fixed_average_rate(d, mo.v_max, j + 1, q, t, comm.rates)
                cost_j = float(cj @ e[: j + 1]) / comm.k + mo.kappa_m * d[:j].sum()
                cost_j1 = float(cj1 @ e[: j + 2]) / comm.k + mo.kappa_m * d[: j + 1].sum()
                mv = lemma22_move_closer(p, j)
                bad += int(mv != (cost_j1 < cost_j))
                moves += int(mv)
                checked += 1
    return {"violations": bad, "checked": checked, "move_decisions": moves}


def claims_step(out_json, low_json, high_json, online_json, equivalence_json, go_json, calib_json=None,
                rates=(0, 2, 4, 6, 8), p_b_th=1e-6, go=None, channel=None, motion_sets=None, **_):
    """Evaluate the ch. 5 claims from the stage's artifacts (:func:`.claims_eval.evaluate_ch5`)."""
    from ..claims import write_stage

    g = read_json(go_json)
    n_sweep = g["n_draws"] * len(motion_sets) * (len(go["q_sweep"]) + len(go["t_sweep"]))
    res = evaluate_ch5(read_json(low_json), read_json(high_json), read_json(online_json),
                       read_json(equivalence_json), g, _calib(calib_json), _lemma20_check(list(rates)),
                       _lemma22_check(go, channel, rates, p_b_th, motion_sets), n_sweep)
    write_stage(out_json, res)
