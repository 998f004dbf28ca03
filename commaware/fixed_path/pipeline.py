"""Workflow edge of chapter 4: one function per workflow script (files in, files out).

- :func:`solve_draw` — one channel draw: simulate the channel along the path, take the a
  priori samples, predict E{1/Υ_i}, solve (4.2) for the three load cases of 4.3, the
  baselines, (4.1) (Lemma 12), online stop adaptation (Lemma 18) on the true multipath,
  (4.12) with points of interest, and a DP check of Lemma 18; writes one JSON.
- :func:`aggregate_claims` — all draws -> results/claims/fixed_path.json + a per-draw CSV.
- :func:`make_figures` — Figs. 4.2 (a–e), 4.3, 4.4 (draw 0) and the ratio distributions.
- :func:`write_report_section` — the report section with tables and assumptions.
"""

from __future__ import annotations

import logging
import math
import os
from typing import Any, Mapping, Sequence

import numpy as np

from ..channel.types import ChannelParams
from ..io import read_json, write_json
from ..motion import MotionParams
from .checks import check_corollary1, check_corollary2, check_theorem2
from .coopt import (
    FixedPathProblem,
    heavy_load_solution,
    no_planning,
    separate_optimization,
    solve_coopt,
    solve_coopt_general,
)
from .kkt import solve_coopt_kkt
from .aggregate import aggregate_claims, dp_check, per_draw_rows
from .online import nested_expectations
from .calibration import calibrated_setting, headline_metrics, plane_figure
from .scenario import PathSetup, online_stop_chunks, predict_segments, realized_energy, simulate_path_channel
from .sensing import SensingProblem, check_theorem3, solve_online_sensing

__all__ = ["build_setup", "solve_draw", "aggregate_claims", "make_figures", "write_report_section", "dp_check", "motion_params", "lemma16_check"]

log = logging.getLogger(__name__)

CHECK_RTOL = 1e-3  # numerical tolerance of the property checks on the conic solutions
TIE_RTOL = 1e-3  # E{1/Υ} values closer than this (relative) are ties for the property checks


def rician_rho2_db(k_ric: float) -> float:
    """dB variance of unit-mean Rician power with factor K (the ρ²_dB of the simulated multipath)."""
    from ..channel.simulate import rician_db_moments

    return float(rician_db_moments(k_ric)[1])


def build_setup(path: Mapping[str, Any], channel: Mapping[str, Any], noise_dbm: float,
                sample_fraction: float, predictor: str, fit: str) -> PathSetup:
    k_ric = float(channel["k_ric"])
    params = ChannelParams(
        alpha_db=float(channel["alpha_db"]),
        n_pl=float(channel["n_pl"]),
        xi2_db=float(channel["xi_db"]) ** 2,
        beta_m=float(channel["beta_m"]),
        rho2_db=rician_rho2_db(k_ric),
    )
    return PathSetup(
        channel=params,
        length_m=float(path["length_m"]),
        segment_m=float(path["segment_m"]),
        step_m=float(path["step_m"]),
        station_xy_m=tuple(path["station_xy_m"]),
        k_ric=k_ric,
        noise_dbm=float(noise_dbm),
        sample_fraction=float(sample_fraction),
        predictor=str(predictor),
        fit=str(fit),
    )


def motion_params(motion: Mapping[str, Any]) -> MotionParams:
    return MotionParams(
        kappa1=float(motion["kappa1"]), kappa2=float(motion["kappa2"]),
        kappa4=float(motion["kappa4"]), v_max=float(motion["v_max"]),
    )


def _sol_dict(sol) -> dict[str, Any]:
    return {
        "status": sol.status,
        "speed_mps": sol.speed_mps, "rate": sol.rate, "t_mo_s": sol.t_mo_s, "t_st_s": sol.t_st_s,
        "e_comm_j": sol.e_comm_j, "e_motion_j": sol.e_motion_j,
        "objective_j": sol.objective_j, "total_energy_j": sol.total_energy_j,
    }  # solve times go to the log, not the artifact (byte-identical reruns)


def lemma16_check(prob: FixedPathProblem, offset_db: float) -> dict[str, Any]:
    """Lemma 16's closed form against the conic optimum of one heavy-load instance."""
    heavy = heavy_load_solution(prob)
    sol = solve_coopt(prob)
    kb = heavy["k_best"]
    matches = bool(sol.optimal
                   and np.allclose(sol.speed_mps, heavy["speed_mps"], rtol=1e-3)
                   and abs(float(sol.time_s[kb]) - heavy["t_best_s"]) <= 1e-3 * prob.t_tot_s)
    return {"alpha_offset_db": offset_db, "applies": heavy["applies"], "status": sol.status, "matches": matches,
            "t_best_closed_form_s": heavy["t_best_s"],
            "t_best_solver_s": float(sol.time_s[kb]) if sol.optimal else math.nan,
            "max_speed_rel_diff": float(np.max(np.abs(sol.speed_mps - heavy["speed_mps"]) / heavy["speed_mps"]))
            if sol.optimal else math.nan}


def _lognormal_quantiles(mean_db: float, var_db: float, n_values: int):
    """Equal-probability discretisation of 1/Υ (midpoint quantiles of the dB Gaussian)."""
    from scipy.special import ndtri

    u = (np.arange(n_values) + 0.5) / n_values
    z = mean_db + math.sqrt(var_db) * ndtri(u)
    return 10.0 ** (-z / 10.0), np.full(n_values, 1.0 / n_values)


def solve_draw(
    out_json: str,
    *,
    draw: int,
    seed: int,
    path: Mapping[str, Any],
    channel: Mapping[str, Any],
    noise_dbm: float,
    sample_fraction: float,
    predictor: str,
    fit: str,
    p_b_th: float,
    motion: Mapping[str, Any],
    cases: Mapping[str, Mapping[str, float]],
    sensing: Mapping[str, Any],
    dp: Mapping[str, int],
    alpha_offsets_db: Sequence[float] = (),
    calibration_json: str | None = None,
    **_unused: Any,
) -> None:
    """One Monte Carlo draw of the 4.3 experiment (seed [seed, draw]); writes ``out_json``.

    ``calibration_json``: the calibration artifact (:mod:`.calibration`); its calibrated
    intercept and station replace ``channel.alpha_db`` and ``path.station_xy_m``.
    ``alpha_offsets_db``: sensitivity of the default case to the path-loss intercept (the CNR
    of the draw shifted by Δ dB everywhere: exact for the likelihood and Lemma 1 fits, whose
    residuals do not change, so E{1/Υ_i} and 1/γ scale by 10^(−Δ/10)); the heavy case is
    also solved at each offset to check Lemma 16's closed form wherever its conditions hold.
    Energies on the true channel are computed only from optimal solves (NaN otherwise).
    """
    path, channel = calibrated_setting(calibration_json, path, channel)
    setup = build_setup(path, channel, noise_dbm, sample_fraction, predictor, fit)
    mp = motion_params(motion)
    rng = np.random.default_rng([int(seed), int(draw)])
    sim = simulate_path_channel(setup, rng)
    ch = predict_segments(setup, sim, rng)
    inv = ch.inv_gamma_w
    out: dict[str, Any] = {
        "draw": int(draw),
        "seed": int(seed),
        "alpha_db": setup.channel.alpha_db,
        "station_xy_m": list(setup.station_xy_m),
        "x_m": setup.points[:, 0],
        "true_db": ch.true_db.reshape(-1),
        "segment_x_m": setup.segment_centres[:, 0],
        "mean_db": ch.mean_db,
        "var_db": ch.var_db,
        "einv_w": ch.einv_w,
        "fitted": ch.fitted.as_dict(),
        "fit_info": ch.fit_info,
        "n_samples": int(ch.sample_idx.size),
        "cases": {},
    }
    for name, case in sorted(cases.items()):
        prob = FixedPathProblem(setup.d_m, ch.einv_w, float(case["q_bits_per_hz"]), float(case["t_tot_s"]), mp, p_b_th)
        sol = solve_coopt(prob)
        kkt = solve_coopt_kkt(prob)
        nop = no_planning(prob)
        sep = separate_optimization(prob)
        stops = online_stop_chunks(sol, inv, ch.mean_db, ch.var_db, 1e-6 * prob.t_tot_s)
        nan_energy = {"comm_j": math.nan, "stop_comm_j": math.nan, "motion_j": math.nan, "total_j": math.nan,
                      "total_wo_kappa2_j": math.nan}
        real = {
            "coopt": realized_energy(prob, sol, inv) if sol.optimal else nan_energy,
            "coopt_online": realized_energy(prob, sol, inv, stops) if sol.optimal else nan_energy,
            "no_planning": realized_energy(prob, nop, inv),
            "separate": realized_energy(prob, sep, inv),
        }
        kb = int(np.argmin(ch.einv_w))
        c = {
            "q_bits_per_hz": prob.q_bits_per_hz,
            "t_tot_s": prob.t_tot_s,
            "k_best": kb,
            "coopt": _sol_dict(sol),
            "kkt_status": kkt.status,
            "kkt_residual": kkt.kkt_residual,
            "kkt_objective_j": kkt.objective_j,
            "conic_vs_kkt_rel": (sol.objective_j - kkt.objective_j) / kkt.objective_j,
            "no_planning": _sol_dict(nop),
            "separate": _sol_dict(sep),
            "realized": real,
            "stop_chunks": stops,
            "theorem2": check_theorem2(prob, sol, rtol=CHECK_RTOL, rel_gap=TIE_RTOL),
            "theorem2_kkt": check_theorem2(prob, kkt, rtol=1e-6),
            "corollary1": check_corollary1(prob, sol, rtol=CHECK_RTOL),
            "corollary2": check_corollary2(prob, sol, rtol=CHECK_RTOL, rel_gap=TIE_RTOL),
            "time_at_best_s": float(sol.time_s[kb]) if sol.optimal else math.nan,
            "mean_speed_mps": float(prob.length_m / sol.t_mo_s.sum()) if sol.optimal else math.nan,
        }
        if name == "default":
            gen = solve_coopt_general(prob)
            c["lemma12_rel_gap"] = abs(gen.objective_j - kkt.objective_j) / kkt.objective_j
            c["lemma12_status"] = gen.status
        out["cases"][name] = c
        log.info("draw %s case %s: %s, J=%.1f J, conic %.3f s, KKT %s %.3f s", draw, name, sol.status,
                 sol.objective_j, sol.solve_time_s, kkt.status, kkt.solve_time_s)
    # Lemma 16: the conic optimum of the heavy case vs the closed form, at every intercept offset
    hcase = cases["heavy"]
    out["lemma16"] = [
        lemma16_check(FixedPathProblem(setup.d_m, ch.einv_w * 10.0 ** (-float(off) / 10.0), float(hcase["q_bits_per_hz"]),
                                        float(hcase["t_tot_s"]), mp, p_b_th), float(off))
        for off in sorted({0.0, *[float(o) for o in alpha_offsets_db]})
    ]
    # sensitivity of the headline numbers to the path-loss intercept (communication/motion balance)
    dcase = cases["default"]
    sens = []
    for off in alpha_offsets_db:
        f = 10.0 ** (-float(off) / 10.0)
        prob = FixedPathProblem(setup.d_m, ch.einv_w * f, float(dcase["q_bits_per_hz"]), float(dcase["t_tot_s"]), mp, p_b_th)
        sol = solve_coopt(prob)
        sens.append({"alpha_offset_db": float(off), "status": sol.status,
                     **headline_metrics(prob, sol, inv * f, ch.mean_db + float(off), ch.var_db)})
    out["alpha_sensitivity"] = sens
    # online sensing (4.12)
    poi_idx = [int(round(z / setup.segment_m)) for z in sensing["poi_m"]]
    sp = SensingProblem.build(setup.d_m, ch.einv_w, float(sensing["t_tot_s"]), mp, poi_idx,
                              [float(q) for q in sensing["poi_bits_per_hz"]], float(sensing["q0_bits_per_hz"]), p_b_th)
    ss = solve_online_sensing(sp)
    out["sensing"] = {"poi_index": poi_idx, "solution": _sol_dict(ss), "theorem3": check_theorem3(sp, ss, rtol=CHECK_RTOL, rel_gap=TIE_RTOL)}
    # Lemma 18 vs DP on the discretised predicted law of the default case's stop segment
    dc = out["cases"].get("default") or next(iter(out["cases"].values()))
    i = int(dc["k_best"])
    vals, probs = _lognormal_quantiles(float(ch.mean_db[i]), float(ch.var_db[i]), int(dp["n_values"]))
    out["dp_check"] = dp_check(vals, probs, setup.n_chunks, int(dp["n_units"]))
    out["nested_c"] = nested_expectations(float(ch.mean_db[i]), float(ch.var_db[i]), setup.n_chunks)
    write_json(out_json, out)


# ------------------------------------------------------------------------------- figures
def _strategy_figure(d: Mapping[str, Any], case: str, title: str, noise_dbm: float, with_channel: bool):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = d["cases"][case]
    sol = c["coopt"]
    xs = np.asarray(d["segment_x_m"])
    seg = float(xs[1] - xs[0]) if xs.size > 1 else 10.0
    edges = np.append(xs - seg / 2, xs[-1] + seg / 2)
    panels = ["a", "b", "c", "d", "e"] if with_channel else ["b", "c", "d", "e"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.0, 1.9 * len(panels)), sharex=True)

    def steps(ax, y, **kw):
        ax.stairs(np.asarray(y, dtype=float), edges, baseline=None, **kw)

    k = 0
    if with_channel:
        ax = axes[k]
        ax.plot(d["x_m"], np.asarray(d["true_db"]) + noise_dbm, lw=0.6, color="0.3", label="true (simulated)")
        steps(ax, np.asarray(d["mean_db"]) + noise_dbm, color="C1", lw=1.5, label="predicted mean, Lemma 2")
        ax.set_ylabel("received power\n(dBm, 1 W)")
        ax.legend(fontsize=7, loc="lower right")
        ax.set_title(f"(a) channel power along the path (draw {d['draw']})", fontsize=9)
        k += 1
    ax = axes[k]
    steps(ax, d["einv_w"], color="C0", lw=1.5)
    ax.set_yscale("log")
    ax.set_ylabel("E{1/Υ} (W)")
    ax.set_title("(b) predicted channel quality E{1/Υ_i} (2.13)", fontsize=9)
    ax = axes[k + 1]
    steps(ax, sol["speed_mps"], color="C2", lw=1.5)
    ax.axhline(_v_opt(d), ls=":", color="k", lw=0.8, label="√(κ4/κ1)")
    ax.set_ylabel("speed (m/s)")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("(c) optimal speed v_i*", fontsize=9)
    ax = axes[k + 2]
    steps(ax, sol["rate"], color="C3", lw=1.5)
    ax.set_ylabel("R (bits/s/Hz)")
    ax.set_title("(d) optimal spectral efficiency R_i*", fontsize=9)
    ax = axes[k + 3]
    steps(ax, sol["t_st_s"], color="C4", lw=1.5)
    ax.set_ylabel("stop time (s)")
    ax.set_xlabel("position along the path (m)")
    ax.set_title("(e) optimal stop time t_st,i*", fontsize=9)
    fig.suptitle(f"{title} — solver status: {sol['status']}", fontsize=10)
    fig.tight_layout()
    return fig


def _v_opt(d: Mapping[str, Any]) -> float:
    return float(d.get("v_opt_mps", math.nan))


def _online_figure(d: Mapping[str, Any]):
    """Lemma 18 on draw 0: measured 1/γ_j along the stop sub-trajectory, thresholds, chosen chunk."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = d["cases"]["default"]
    st = np.asarray(c["coopt"]["t_st_s"])
    i = int(np.argmax(st)) if st.max() > 0 else int(c["k_best"])
    n_seg = len(d["einv_w"])
    inv = 10.0 ** (-np.asarray(d["true_db"], dtype=float).reshape(n_seg, -1)[i] / 10.0)
    n = inv.size
    cn = np.asarray(nested_expectations(float(d["mean_db"][i]), float(d["var_db"][i]), max(n - 1, 1)))[: n - 1]
    thr = np.append(cn[::-1], np.nan)
    j = int(c["stop_chunks"][i]) if c["stop_chunks"][i] >= 0 else None
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.semilogy(np.arange(1, n + 1), inv, "o-", color="0.3", ms=3, lw=0.8, label="measured 1/γ_i,j (true channel)")
    ax.semilogy(np.arange(1, n + 1), thr, "s--", color="C3", ms=3, lw=0.8, label="threshold c_(N−j), (4.11)")
    ax.axhline(float(d["einv_w"][i]), color="C0", ls=":", lw=1, label="E{1/Υ_i}")
    if j is not None:
        ax.semilogy([j + 1], [inv[j]], "*", color="C2", ms=14, label=f"stop here (chunk {j + 1})")
    ax.set_xlabel(f"chunk j of the stop sub-trajectory {i + 1}")
    ax.set_ylabel("W")
    ax.legend(fontsize=7)
    ax.set_title(f"Online stop-time adaptation, Lemma 18 (draw {d['draw']}, t_st = {st[i]:.1f} s)", fontsize=9)
    fig.tight_layout()
    return fig


def make_figures(out_fig42: str, out_fig43: str, out_fig44: str, out_ratios: str, draws: Sequence[str],
                 *, noise_dbm: float, motion: Mapping[str, Any], cases: Mapping[str, Any],
                 out_online: str | None = None, calibration_json: str | None = None,
                 out_calibration: str | None = None, **_unused) -> None:
    """Figs. 4.2 (a–e), 4.3, 4.4 for draw 0, the online stop-time example, the
    distributions of the headline numbers and (with ``calibration_json``) the calibration plane."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import save_figure

    ordered = sorted(draws, key=lambda p: int(os.path.basename(p).split(".")[0]))
    d0 = dict(read_json(ordered[0]))
    d0["v_opt_mps"] = math.sqrt(float(motion["kappa4"]) / float(motion["kappa1"]))
    for out, case, with_ch in ((out_fig42, "default", True), (out_fig43, "heavy", False), (out_fig44, "light", False)):
        cs = cases[case]
        title = f"{case} load: Q/B = {cs['q_bits_per_hz']:g} bits/Hz, T_tot = {cs['t_tot_s']:g} s"
        save_figure(_strategy_figure(d0, case, title, float(noise_dbm), with_ch), out)
    if out_online is not None:
        save_figure(_online_figure(d0), out_online)
    if out_calibration is not None:
        if calibration_json is None:
            raise ValueError("make_figures: out_calibration needs calibration_json")
        save_figure(plane_figure(calibration_json), out_calibration)
    rows = per_draw_rows([read_json(p) for p in ordered])
    fig, axes = plt.subplots(1, 3, figsize=(10, 3))
    for ax, col, paper, label in ((axes[0], "ratio_no_planning", 2.06, "no planning / co-opt. (E_C + Ẽ_M)"),
                                  (axes[1], "ratio_separate", 1.76, "separate / co-opt. (E_C + Ẽ_M)"),
                                  (axes[2], "online_saving_pct", 18.4, "online saving (%, E_C + Ẽ_M)")):
        vals = np.array([r[col] for r in rows], dtype=float)
        vals = vals[np.isfinite(vals)]
        ax.hist(vals, bins=max(5, min(30, len(vals) // 2)), color="0.6")
        ax.axvline(paper, color="C3", lw=1.5, label=f"dissertation {paper:g}")
        ax.axvline(float(np.median(vals)), color="C0", ls="--", lw=1.5, label=f"median {np.median(vals):.3g}")
        ax.set_xlabel(label)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("channel draws")
    n_ok = sum(1 for r in rows if np.isfinite(r["ratio_no_planning"]))
    fig.suptitle(f"4.3 headline numbers, {n_ok} of {len(rows)} simulated channel draws solved (Q/B 250, T 120 s), "
                 "calibrated setting",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_ratios)


# -------------------------------------------------------------------------------- report
def write_report_section(out_json: str, claims_json: str, summary_csv: str, sensitivity_json: str,
                         figures: Mapping[str, str],
                         *, n_draws: int, path: Mapping[str, Any], channel: Mapping[str, Any], noise_dbm: float,
                         sample_fraction: float, predictor: str, fit: str, p_b_th: float,
                         motion: Mapping[str, Any], cases: Mapping[str, Any], sensing: Mapping[str, Any],
                         dp: Mapping[str, Any], calibration_json: str | None = None,
                         calibration: Mapping[str, Any] | None = None, **_unused) -> None:
    """The chapter-4 report section (figures, claims and headline tables, assumptions incl. the calibration)."""
    import pandas as pd

    from ..report import assumption, figure, table, write_section

    claims = read_json(claims_json)
    frame = pd.read_csv(summary_csv)
    rows = []
    for c in claims:
        sp = c.get("spread") or {}
        if isinstance(sp, dict) and sp.get("q05") is not None:
            band = f"[{sp.get('q05'):.3g}, {sp.get('q95'):.3g}]"
        elif isinstance(sp, dict) and sp.get("ci95") is not None:
            band = f"95 % CI [{sp['ci95'][0]:.4g}, {sp['ci95'][1]:.4g}]"
        else:
            band = ""
        meas = c["measured"]
        sv = c.get("solves")
        rows.append([c["id"], c["source"], c.get("role") or c["kind"], c["paper"] if c["paper"] is not None else "",
                     f"{meas:.4g}" if isinstance(meas, (int, float)) else str(meas), band,
                     f"{sv['solved']}/{sv['total']}" if sv else "", c["status"], c.get("why") or ""])
    med = frame.median(numeric_only=True)
    energy_rows = [[k, f"{med[k]:.4g}"] for k in (
        "ratio_no_planning", "ratio_separate", "online_saving_pct", "ratio_no_planning_total",
        "ratio_separate_total", "online_saving_total_pct", "ratio_no_planning_predicted",
        "ratio_separate_predicted", "comm_share", "heavy_time_at_best_s", "light_mean_speed_mps", "default_stop_s",
        "fitted_n_pl", "fitted_xi2_db", "fitted_beta_m", "fitted_rho2_db")]
    ref_station = list(path["station_xy_m"])
    ref_alpha = float(channel["alpha_db"])
    path, channel = calibrated_setting(calibration_json, path, channel)
    sx, sy = path["station_xy_m"]
    cal_rows = []
    if calibration_json is not None:
        cal = read_json(calibration_json)
        cc = cal["calibrated"]
        cr = cal.get("consistent_range") or {}
        cal_rows = [
            assumption("calibration: objective", cal["objective"],
                       f"rule fixed_path_calibration; {cal['n_draws']} calibration draws (seed {cal['seed']}, not the "
                       f"claims' draws) on a {cal['n_grid']}-point grid of station distance × CNR at the closest point "
                       f"({cal['n_grid_solved']} fully solved); calibrating numbers 154 s (Lemma 16) and 1.83 m/s "
                       "(Lemma 17) only; the headline numbers validate and choose nothing"),
            assumption("calibration: fit quality",
                       f"J = {cc['objective']:.3g}: heavy time {cc['heavy_time_at_best_s']:.1f} s "
                       f"({100 * cc['heavy_time_at_best_s_rel_error']:+.1f} %), light speed "
                       f"{cc['light_mean_speed_mps']:.3f} m/s ({100 * cc['light_mean_speed_mps_rel_error']:+.2f} %)",
                       f"{cal['n_consistent']} grid point(s) match both within tolerance "
                       f"(heavy ±{100 * cal['target_rtol']['heavy_time_at_best_s']:g} %, light "
                       f"±{100 * cal['target_rtol']['light_mean_speed_mps']:g} %)"
                       + (f", spanning station distances {cr['station_distance_m'][0]:g}–{cr['station_distance_m'][1]:g} m "
                          f"and α_PL,dB {cr['alpha_db'][0]:.1f}–{cr['alpha_db'][1]:.1f} dB" if cr else "")
                       + f"; the light-load speed varies only {cal['target_range']['light_mean_speed_mps'][0]:.3f}–"
                       f"{cal['target_range']['light_mean_speed_mps'][1]:.3f} m/s over the plane, so it barely "
                       "identifies the second parameter"),
        ]
        station_why = (f"not given; calibrated (rule fixed_path_calibration): {cc['station_distance_m']:g} m from the "
                       f"path's middle (reference before calibration: ({ref_station[0]:g}, {ref_station[1]:g}) m)")
        alpha_why = (f"not given; calibrated: path-loss CNR {cc['cnr_closest_db']:+g} dB at the closest point "
                     f"(reference before calibration: {ref_alpha:g} dB)")
    else:
        station_why = ("not given; the text says the waveform is dominated by shadowing and multipath, so the station "
                       "is far from the path")
        alpha_why = "not given; the configured value (no calibration artifact)"
    assumptions = [
        assumption("channel along the path", "simulated (downtown parameters of 5.3: n_PL 4.4, ξ 2.6 dB, β 22.6 m, Rician K 3.9)",
                   "the measured San Francisco waveform of Fig. 4.2 (a) is not public; 4.3 footnote 5 says simulated channels give similar results"),
        assumption("path and remote station", f"straight path (0,0)–({path['length_m']:g},0) m; station at ({sx:g}, {sy:g}) m",
                   station_why),
        assumption("path-loss intercept α_PL,dB", f"{float(channel['alpha_db']):.2f} dB (CNR at 1 m)", alpha_why),
        *cal_rows,
        assumption("channel parameters of 5.3", "n_PL 4.4, ξ 2.6 dB, β 22.6 m, K_ric 3.9",
                   "stated in the text (5.3, same downtown San Francisco data); used as given, not calibrated"),
        assumption("target BER p_b,th", p_b_th, "not given in 4.3; 10⁻⁶ as in 6.6"),
        assumption("true-channel resolution / N_MP", f"{path['step_m']} m, N_MP = {int(round(path['segment_m'] / path['step_m']))} chunks per sub-trajectory",
                   "not given; multipath drawn independently per chunk (uncorrelated Rician fading, as in 5.3)"),
        assumption("a priori samples", f"{sample_fraction:.0%} of the path points, uniformly at random; predictor {predictor}",
                   "the text gives the 10 % fraction but not where the samples lie; Lemma 2 (Prob PL/SH) as in 2.1"),
        assumption("channel-parameter estimator", fit,
                   f"Lemma 1's LS correlation fit succeeds on only {frame['lemma1_fit_ok'].mean():.0%} of the draws with "
                   "samples along one line (the empirical correlation often does not decay), so the likelihood fit of "
                   "commaware.channel.fit.fit_ml is used (it always returns; the path-loss pair α, n_PL is poorly "
                   "identified over the 200–233 m distance range, but only its prediction along the path matters)"),
        assumption("prediction point of T_i", "centre of the sub-trajectory", "the text uses 'a point q_i ∈ T_i'"),
        assumption("energy accounting", "E_C (required power on the true channel, chunk by chunk) + Ẽ_M of (4.1)/(4.2) (motion without κ2 d)",
                   "the dissertation counts motion by Ẽ_M in (4.1)/(4.2); the total-energy variant (incl. κ2 D ≈ 5.9 kJ) "
                   "and the predicted-channel variant are in the tables (*_total claims)"),
        assumption("stop location without online adaptation", "uniformly random chunk of the stop sub-trajectory (expectation over it)",
                   "4.1 fixes the stop sub-trajectory but not the point; this is the baseline of the 18.4 % saving"),
        assumption("points of interest of 4.4", f"at {list(sensing['poi_m'])} m with Q_j/B = {list(sensing['poi_bits_per_hz'])}, Q_0/B = {sensing['q0_bits_per_hz']}, T_tot = {sensing['t_tot_s']} s",
                   "4.4 has no numerical example"),
        assumption("DP discretisation (Lemma 18 check)", f"{dp['n_values']} equal-probability values of the predicted law, {dp['n_units']} stop-time units, plus {dp.get('n_random', 20)} random discrete laws",
                   "a brute-force DP over all integer splits of the stop time"),
        assumption("number of channel draws", n_draws, "config fixed_path.n_draws"),
    ]
    figs = [
        *([figure(figures["calibration"], "Calibration plane: the calibrating numbers (154 s, 1.83 m/s), the three "
                  "headline numbers (E_C + Ẽ_M) and the objective over (α_PL,dB, station distance); black line: the "
                  "dissertation's value; dots: reproduced there; star: calibrated point; ×: reference setting.",
                  None)] if "calibration" in figures else []),
        figure(figures["fig42"], "Fig. 4.2 (a–e): channel, predicted E{1/Υ_i}, optimal speed, spectral efficiency and stop "
               "time for Q/B 250 bits/Hz, T_tot 120 s (draw 0).", 1),
        figure(figures["fig43"], "Fig. 4.3: heavy-task load (Q/B 1000 bits/Hz, T_tot 200 s), draw 0.", 1),
        figure(figures["fig44"], "Fig. 4.4: light-task load (Q/B 10 bits/Hz, T_tot 200 s), draw 0.", 1),
        figure(figures["ratios"], "Headline numbers of 4.3 over all channel draws, against the dissertation's values.", n_draws),
        *([figure(figures["online"], "Online stop-time adaptation (Lemma 18) along the stop sub-trajectory of draw 0: "
                  "the robot stops at the first chunk whose measured 1/γ is below its nested-expectation threshold.", 1)]
          if "online" in figures else []),
    ]
    sens = read_json(sensitivity_json)
    sens_rows = [[f"{r['alpha_offset_db']:+g}", f"{float(channel['alpha_db']) + r['alpha_offset_db']:.1f}",
                  f"{r['n_solved']}/{r['n_total']}", f"{r['comm_share']:.2f}", f"{r['ratio_no_planning']:.3g}",
                  f"{r['ratio_separate']:.3g}", f"{r['online_saving_pct']:.3g}"] for r in sens]
    tables = [
        table("Chapter 4 claims at the calibrated setting: our value (median over draws), 5–95 % range (or the paired "
              "95 % bootstrap interval), solves, status and the computed why",
              ["claim", "source", "role/kind", "dissertation", "ours", "5–95 %", "solved", "status", "why"], rows),
        table("Medians over draws (E_C + Ẽ_M on the true channel; '_total' incl. κ2 D; 'predicted' on E{1/Υ})",
              ["quantity", "median"], energy_rows),
        table("Sensitivity of the 4.3 headline numbers (E_C + Ẽ_M) to the path-loss intercept around the calibrated "
              "one (medians over draws; the claims use offset 0)",
              ["offset (dB)", "α_PL,dB", "solved", "comm. share of co-opt. E_C + Ẽ_M", "no planning / co-opt.",
               "separate / co-opt.", "online saving (%)"], sens_rows),
    ]
    intro = (
        "Co-optimization of speed, stop time and spectral efficiency along a fixed 240 m trajectory (4.2), solved "
        "exactly as an exponential-cone program (cvxpy/Clarabel) and cross-checked against a KKT solver; baselines "
        "of 4.3, heavy/light loads (Lemmas 16–17), online stop-time adaptation (Lemma 18) on the simulated multipath, "
        f"and online sensing (4.12). {n_draws} simulated channel draws. The path-loss intercept and the station "
        "distance, which the text omits, are calibrated on the heavy-load time (154 s) and the light-load speed "
        "(1.83 m/s) only; the headline ratios (on E_C + Ẽ_M, as in (4.1)/(4.2)) are then evaluated at that setting."
    )
    write_section(out_json, "fixed_path", "Chapter 4 — co-optimization along a fixed trajectory", 4, intro=intro,
                  figures=figs, tables=tables, assumptions=assumptions)
