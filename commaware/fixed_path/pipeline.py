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
from ..io import read_json, write_csv, write_json
from ..motion import MotionParams
from .coopt import (
    FixedPathProblem,
    check_corollary1,
    check_corollary2,
    check_theorem2,
    heavy_load_solution,
    no_planning,
    separate_optimization,
    solve_coopt,
    solve_coopt_general,
    solve_coopt_kkt,
)
from .online import brute_force_dp, discrete_nested_expectations, nested_expectations, threshold_decisions
from .scenario import PathSetup, online_stop_chunks, predict_segments, realized_energy, simulate_path_channel
from .sensing import SensingProblem, check_theorem3, solve_online_sensing

__all__ = ["build_setup", "solve_draw", "aggregate_claims", "make_figures", "write_report_section", "dp_check"]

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


def _motion(motion: Mapping[str, Any]) -> MotionParams:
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


def dp_check(values, probs, n_chunks: int, n_units: int) -> dict[str, Any]:
    """Lemma 18 vs the brute-force DP on one discretised channel."""
    dp = brute_force_dp(values, probs, n_chunks, n_units)
    th = threshold_decisions(values, probs, n_chunks, n_units)
    c = discrete_nested_expectations(values, probs, n_chunks)
    same = bool(np.array_equal(dp.decision[~dp.tie], th[~dp.tie]))
    v_ok = bool(np.allclose(dp.value[0], c[-1] * np.arange(n_units + 1), rtol=1e-10, atol=1e-12))
    return {"decisions_equal": same, "value_equals_4_9": v_ok, "matches": same and v_ok,
            "n_ties": int(dp.tie.sum()), "n_decisions": int(dp.tie.size)}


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
    **_unused: Any,
) -> None:
    """One Monte Carlo draw of the 4.3 experiment (seed [seed, draw]); writes ``out_json``.

    ``alpha_offsets_db``: sensitivity of the default case to the (assumed) path-loss
    intercept: the CNR of the draw shifted by Δ dB everywhere (exact for the likelihood and
    Lemma 1 fits, whose residuals do not change, so E{1/Υ_i} and 1/γ scale by 10^(−Δ/10)).
    """
    setup = build_setup(path, channel, noise_dbm, sample_fraction, predictor, fit)
    mp = _motion(motion)
    rng = np.random.default_rng([int(seed), int(draw)])
    sim = simulate_path_channel(setup, rng)
    ch = predict_segments(setup, sim, rng)
    inv = ch.inv_gamma_w
    out: dict[str, Any] = {
        "draw": int(draw),
        "seed": int(seed),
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
        real = {
            "coopt": realized_energy(prob, sol, inv),
            "coopt_online": realized_energy(prob, sol, inv, stops),
            "no_planning": realized_energy(prob, nop, inv),
            "separate": realized_energy(prob, sep, inv),
        }
        kb = int(np.argmin(ch.einv_w))
        heavy = heavy_load_solution(prob)
        c = {
            "q_bits_per_hz": prob.q_bits_per_hz,
            "t_tot_s": prob.t_tot_s,
            "k_best": kb,
            "coopt": _sol_dict(sol),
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
            "time_at_best_s": float(sol.time_s[kb]),
            "mean_speed_mps": float(prob.length_m / sol.t_mo_s.sum()),
            "heavy_closed_form": {
                "applies": heavy["applies"],
                "t_best_s": heavy["t_best_s"],
                "matches": bool(np.allclose(kkt.speed_mps, heavy["speed_mps"], rtol=1e-6)
                                and np.allclose(kkt.t_st_s, heavy["t_st_s"], atol=1e-6 * prob.t_tot_s)),
            },
        }
        if name == "default":
            gen = solve_coopt_general(prob)
            c["lemma12_rel_gap"] = abs(gen.objective_j - kkt.objective_j) / kkt.objective_j
            c["lemma12_status"] = gen.status
        out["cases"][name] = c
        log.info("draw %s case %s: %s, J=%.1f J, conic %.3f s, KKT %.3f s", draw, name, sol.status,
                 sol.objective_j, sol.solve_time_s, kkt.solve_time_s)
    # sensitivity of the headline ratios to the path-loss intercept (communication/motion balance)
    dcase = cases["default"]
    sens = []
    for off in alpha_offsets_db:
        f = 10.0 ** (-float(off) / 10.0)
        prob = FixedPathProblem(setup.d_m, ch.einv_w * f, float(dcase["q_bits_per_hz"]), float(dcase["t_tot_s"]), mp, p_b_th)
        sol = solve_coopt(prob)
        stops = online_stop_chunks(sol, inv * f, ch.mean_db + float(off), ch.var_db, 1e-6 * prob.t_tot_s)
        base = realized_energy(prob, sol, inv * f)
        sens.append({
            "alpha_offset_db": float(off),
            "status": sol.status,
            "ratio_no_planning": realized_energy(prob, no_planning(prob), inv * f)["total_j"] / base["total_j"],
            "ratio_separate": realized_energy(prob, separate_optimization(prob), inv * f)["total_j"] / base["total_j"],
            "online_saving_pct": 100.0 * (1.0 - realized_energy(prob, sol, inv * f, stops)["total_j"] / base["total_j"]),
            "comm_share": base["comm_j"] / base["total_j"],
        })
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


# ------------------------------------------------------------------------------ aggregation
def _quantiles(x) -> dict[str, float]:
    a = np.asarray([v for v in x if v is not None and np.isfinite(v)], dtype=float)
    if a.size == 0:
        return {"q05": math.nan, "q25": math.nan, "q50": math.nan, "q75": math.nan, "q95": math.nan, "n": 0}
    q = np.quantile(a, [0.05, 0.25, 0.5, 0.75, 0.95])
    return {"q05": q[0], "q25": q[1], "q50": q[2], "q75": q[3], "q95": q[4], "n": int(a.size)}


def _per_draw_rows(draws: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for d in draws:
        c = d["cases"]["default"]
        r = c["realized"]
        rows.append({
            "draw": d["draw"],
            "ratio_no_planning": r["no_planning"]["total_j"] / r["coopt"]["total_j"],
            "ratio_separate": r["separate"]["total_j"] / r["coopt"]["total_j"],
            "online_saving_pct": 100.0 * (1.0 - r["coopt_online"]["total_j"] / r["coopt"]["total_j"]),
            "ratio_no_planning_predicted": c["no_planning"]["total_energy_j"] / c["coopt"]["total_energy_j"],
            "ratio_separate_predicted": c["separate"]["total_energy_j"] / c["coopt"]["total_energy_j"],
            "ratio_no_planning_wo_kappa2": r["no_planning"]["total_wo_kappa2_j"] / r["coopt"]["total_wo_kappa2_j"],
            "ratio_separate_wo_kappa2": r["separate"]["total_wo_kappa2_j"] / r["coopt"]["total_wo_kappa2_j"],
            "heavy_time_at_best_s": d["cases"]["heavy"]["time_at_best_s"],
            "heavy_lemma16_applies": d["cases"]["heavy"]["heavy_closed_form"]["applies"],
            "light_mean_speed_mps": d["cases"]["light"]["mean_speed_mps"],
            "light_speed_spread_mps": float(np.ptp(d["cases"]["light"]["coopt"]["speed_mps"])),
            "default_stop_s": float(np.sum(c["coopt"]["t_st_s"])),
            "lemma1_fit_ok": bool(d.get("fit_info", {}).get("lemma1_ok", False)),
            "fitted_n_pl": d["fitted"]["n_pl"],
            "fitted_xi2_db": d["fitted"]["xi2_db"],
            "fitted_beta_m": d["fitted"]["beta_m"],
            "fitted_rho2_db": d["fitted"]["rho2_db"],
        })
    return rows


def _random_dp_checks(seed: int, n: int) -> list[dict[str, Any]]:
    rng = np.random.default_rng([int(seed), 4, 18])
    out = []
    for _ in range(int(n)):
        k = int(rng.integers(2, 9))
        vals = np.exp(rng.normal(0.0, 1.0, k))
        probs = rng.dirichlet(np.ones(k))
        out.append(dp_check(vals, probs, int(rng.integers(2, 9)), int(rng.integers(1, 10))))
    return out


def _sensitivity(ds: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Medians over draws of the headline numbers for each path-loss intercept offset."""
    by: dict[float, list] = {}
    for d in ds:
        for r in d.get("alpha_sensitivity", []):
            by.setdefault(r["alpha_offset_db"], []).append(r)
    out = []
    for off in sorted(by):
        rs = by[off]
        out.append({"alpha_offset_db": off, "n": len(rs),
                    **{k: float(np.median([r[k] for r in rs])) for k in
                       ("ratio_no_planning", "ratio_separate", "online_saving_pct", "comm_share")}})
    return out


def aggregate_claims(out_claims: str, out_csv: str, out_sensitivity: str, draws: Sequence[str], *, seed: int,
                     dp: Mapping[str, int], **_unused) -> None:
    """Evaluate the ch. 4 claims over all draws; write the claims JSON, a per-draw CSV and the
    medians of the headline numbers per path-loss intercept offset (JSON list)."""
    import pandas as pd

    from ..claims import evaluate, write_stage

    ds = [read_json(p) for p in sorted(draws, key=lambda p: int(os.path.basename(p).split(".")[0]))]
    n = len(ds)
    rows = _per_draw_rows(ds)
    frame = pd.DataFrame(rows)
    write_csv(out_csv, frame)
    inst = [(d["draw"], name, c) for d in ds for name, c in sorted(d["cases"].items())]
    solved = [x for x in inst if x[2]["coopt"]["status"] == "optimal"]
    not_optimal = [(dr, nm, c["coopt"]["status"]) for dr, nm, c in inst if c["coopt"]["status"] != "optimal"]

    def frac(pred, items):
        return (sum(1 for x in items if pred(x)) / len(items)) if items else None

    res = []
    det = {"n_instances": len(inst), "not_optimal": not_optimal}
    res.append(evaluate("ch4.theorem2_monotone",
                        frac(lambda x: x[2]["theorem2"]["monotone"] and x[2]["theorem2"]["threshold"], solved),
                        details={**det, "kkt_fraction": frac(lambda x: x[2]["theorem2_kkt"]["monotone"] and x[2]["theorem2_kkt"]["threshold"], inst),
                                 "worst_speed_violation_mps": max(x[2]["theorem2"]["worst_speed_violation_mps"] for x in inst)},
                        n_draws=n))
    res.append(evaluate("ch4.theorem2_single_stop", frac(lambda x: x[2]["theorem2"]["single_stop"], solved),
                        details={**det, "max_stops": max(x[2]["theorem2"]["n_stops"] for x in inst)}, n_draws=n))
    res.append(evaluate("ch4.corollary1_speed", frac(lambda x: x[2]["corollary1"]["holds"], solved),
                        details={**det, "min_speed_mps": min(x[2]["corollary1"]["min_speed_mps"] for x in inst),
                                 "corollary2_fraction": frac(lambda x: x[2]["corollary2"]["holds"], solved)},
                        n_draws=n))
    gaps = [d["cases"]["default"].get("lemma12_rel_gap") for d in ds if d["cases"]["default"].get("lemma12_status") == "optimal"]
    res.append(evaluate("ch4.lemma12_general_equals_42", max(gaps) if len(gaps) == n and gaps else None,
                        details={"n_solved": len(gaps)}, n_draws=n))
    hq = _quantiles(frame["heavy_time_at_best_s"])
    res.append(evaluate("ch4.lemma16_heavy", hq["q50"], spread=hq,
                        details={"lemma16_conditions_hold_fraction": float(frame["heavy_lemma16_applies"].mean()),
                                 "closed_form_matches_fraction": frac(lambda d: d["cases"]["heavy"]["heavy_closed_form"]["matches"], ds),
                                 "closed_form_t_best_s": ds[0]["cases"]["heavy"]["heavy_closed_form"]["t_best_s"]},
                        n_draws=n))
    lq = _quantiles(frame["light_mean_speed_mps"])
    res.append(evaluate("ch4.lemma17_light", lq["q50"], spread=lq,
                        details={"median_speed_range_mps": float(frame["light_speed_spread_mps"].median())}, n_draws=n))
    rand = _random_dp_checks(seed, int(dp.get("n_random", 20)))
    checks = [d["dp_check"] for d in ds] + rand
    res.append(evaluate("ch4.lemma18_matches_dp", frac(lambda x: x["matches"], checks),
                        details={"n_channels": len(checks), "n_from_draws": n, "n_random": len(rand),
                                 "n_ties": sum(x["n_ties"] for x in checks)}, n_draws=n))
    for cid, col, pred_col in (("ch4.ratio_no_planning", "ratio_no_planning", "ratio_no_planning_predicted"),
                               ("ch4.ratio_separate", "ratio_separate", "ratio_separate_predicted")):
        q = _quantiles(frame[col])
        res.append(evaluate(cid, q["q50"], spread=q, details={
            "predicted_energy_median": float(frame[pred_col].median()),
            "without_kappa2_median": float(frame[col.replace("ratio_", "ratio_") + "_wo_kappa2"].median()),
        }, n_draws=n))
    write_json(out_sensitivity, _sensitivity(ds))
    oq = _quantiles(frame["online_saving_pct"])
    res.append(evaluate("ch4.online_saving", oq["q50"], spread=oq,
                        details={"median_stop_time_s": float(frame["default_stop_s"].median())}, n_draws=n))
    res.append(evaluate("ch4.theorem3_properties",
                        frac(lambda d: d["sensing"]["theorem3"]["holds"], [d for d in ds if d["sensing"]["solution"]["status"] == "optimal"]),
                        details={"n_optimal": sum(d["sensing"]["solution"]["status"] == "optimal" for d in ds),
                                 "max_stops": max(d["sensing"]["theorem3"]["n_stops"] for d in ds)}, n_draws=n))
    write_stage(out_claims, res)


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
    fig.suptitle(title, fontsize=10)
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
                 out_online: str | None = None, **_unused) -> None:
    """Figs. 4.2 (a–e), 4.3, 4.4 for draw 0, the online stop-time example and the
    distributions of the headline numbers."""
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
    rows = _per_draw_rows([read_json(p) for p in ordered])
    fig, axes = plt.subplots(1, 3, figsize=(10, 3))
    for ax, col, paper, label in ((axes[0], "ratio_no_planning", 2.06, "no planning / co-opt."),
                                  (axes[1], "ratio_separate", 1.76, "separate / co-opt."),
                                  (axes[2], "online_saving_pct", 18.4, "online saving (%)")):
        vals = np.array([r[col] for r in rows], dtype=float)
        ax.hist(vals, bins=max(5, min(30, len(vals) // 2)), color="0.6")
        ax.axvline(paper, color="C3", lw=1.5, label=f"dissertation {paper:g}")
        ax.axvline(float(np.median(vals)), color="C0", ls="--", lw=1.5, label=f"median {np.median(vals):.3g}")
        ax.set_xlabel(label)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("channel draws")
    fig.suptitle(f"4.3 headline numbers over {len(rows)} simulated channel draws (Q/B 250, T 120 s)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out_ratios)


# -------------------------------------------------------------------------------- report
def write_report_section(out_json: str, claims_json: str, summary_csv: str, sensitivity_json: str,
                         figures: Mapping[str, str],
                         *, n_draws: int, path: Mapping[str, Any], channel: Mapping[str, Any], noise_dbm: float,
                         sample_fraction: float, predictor: str, fit: str, p_b_th: float,
                         motion: Mapping[str, Any], cases: Mapping[str, Any], sensing: Mapping[str, Any],
                         dp: Mapping[str, Any], **_unused) -> None:
    """The chapter-4 report section (figures, headline table, assumptions)."""
    import pandas as pd

    from ..report import assumption, figure, table, write_section

    claims = read_json(claims_json)
    frame = pd.read_csv(summary_csv)
    rows = []
    for c in claims:
        sp = c.get("spread") or {}
        band = f"[{sp.get('q05'):.3g}, {sp.get('q95'):.3g}]" if isinstance(sp, dict) and sp.get("q05") is not None else ""
        meas = c["measured"]
        rows.append([c["id"], c["source"], c["paper"] if c["paper"] is not None else "",
                     f"{meas:.4g}" if isinstance(meas, (int, float)) else str(meas), band, c["status"]])
    med = frame.median(numeric_only=True)
    energy_rows = [[k, f"{med[k]:.4g}"] for k in (
        "ratio_no_planning", "ratio_separate", "online_saving_pct", "ratio_no_planning_predicted",
        "ratio_separate_predicted", "ratio_no_planning_wo_kappa2", "ratio_separate_wo_kappa2",
        "heavy_time_at_best_s", "light_mean_speed_mps", "default_stop_s", "fitted_n_pl", "fitted_xi2_db",
        "fitted_beta_m", "fitted_rho2_db")]
    sx, sy = path["station_xy_m"]
    assumptions = [
        assumption("channel along the path", "simulated (downtown parameters of 5.3: n_PL 4.4, ξ 2.6 dB, β 22.6 m, Rician K 3.9)",
                   "the measured San Francisco waveform of Fig. 4.2 (a) is not public; 4.3 footnote 5 says simulated channels give similar results"),
        assumption("path and remote station", f"straight path (0,0)–({path['length_m']:g},0) m; station at ({sx:g}, {sy:g}) m",
                   "not given; the text says the waveform is dominated by shadowing and multipath, so the station is far from the "
                   "path (path-loss variation along it ≈ 2.9 dB)"),
        assumption("path-loss intercept α_PL,dB", f"{channel['alpha_db']} dB (CNR at 1 m)",
                   "not given; chosen so that the path-loss CNR at the path's closest point is 0 dB (−80 dBm received with 1 W, at "
                   "the noise floor): communication and motion energies are then of the same order for Q/B 250, T 120 s"),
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
        assumption("energy accounting", "total = communication (required power on the true channel, chunk by chunk) + motion (2.22) incl. κ2 d",
                   "the text does not say whether its ratios use the predicted or the true channel, nor whether κ2 D is included; "
                   "the other variants are in the table"),
        assumption("stop location without online adaptation", "uniformly random chunk of the stop sub-trajectory (expectation over it)",
                   "4.1 fixes the stop sub-trajectory but not the point; this is the baseline of the 18.4 % saving"),
        assumption("points of interest of 4.4", f"at {list(sensing['poi_m'])} m with Q_j/B = {list(sensing['poi_bits_per_hz'])}, Q_0/B = {sensing['q0_bits_per_hz']}, T_tot = {sensing['t_tot_s']} s",
                   "4.4 has no numerical example"),
        assumption("DP discretisation (Lemma 18 check)", f"{dp['n_values']} equal-probability values of the predicted law, {dp['n_units']} stop-time units, plus {dp.get('n_random', 20)} random discrete laws",
                   "a brute-force DP over all integer splits of the stop time"),
        assumption("number of channel draws", n_draws, "config fixed_path.n_draws"),
    ]
    figs = [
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
    sens_rows = [[f"{r['alpha_offset_db']:+g}", f"{float(channel['alpha_db']) + r['alpha_offset_db']:g}",
                  f"{r['comm_share']:.2f}", f"{r['ratio_no_planning']:.3g}", f"{r['ratio_separate']:.3g}",
                  f"{r['online_saving_pct']:.3g}"] for r in sens]
    tables = [
        table("Chapter 4 claims: our value (median over draws), 5–95 % range and the dissertation's value",
              ["claim", "source", "dissertation", "ours", "5–95 %", "status"], rows),
        table("Medians over draws (energies on the true channel unless 'predicted')", ["quantity", "median"], energy_rows),
        table("Sensitivity of the 4.3 headline numbers to the assumed path-loss intercept (medians over draws; "
              "the claims use offset 0)",
              ["offset (dB)", "α_PL,dB", "comm. share of co-opt. energy", "no planning / co-opt.",
               "separate / co-opt.", "online saving (%)"], sens_rows),
    ]
    intro = (
        "Co-optimization of speed, stop time and spectral efficiency along a fixed 240 m trajectory (4.2), solved "
        "exactly as an exponential-cone program (cvxpy/Clarabel) and cross-checked against a KKT solver; baselines "
        "of 4.3, heavy/light loads (Lemmas 16–17), online stop-time adaptation (Lemma 18) on the simulated multipath, "
        f"and online sensing (4.12). {n_draws} simulated channel draws."
    )
    write_section(out_json, "fixed_path", "Chapter 4 — co-optimization along a fixed trajectory", 4, intro=intro,
                  figures=figs, tables=tables, assumptions=assumptions)
