"""Calibration of the two set-up parameters of 4.3 that the text omits.

The dissertation gives neither the path-loss intercept α_PL,dB nor where the remote station is.
Both set the balance of communication and motion energy along the 240 m path. They are chosen
here on the two numbers of 4.3 that do not depend on the headline ratios:

- the heavy-load time at the best sub-trajectory, 154 s (Fig. 4.3, Lemma 16), and
- the light-load speed, 1.83 m/s (Fig. 4.4, Lemma 17);

never on the headline numbers (2.06, 1.76, 18.4 %), which are then *evaluated* at the
calibrated setting (they validate). The channel parameters of 5.3 (n_PL 4.4, ξ 2.6 dB,
β 22.6 m, Rician K 3.9) are stated in the text and are not calibrated.

The plane is parametrised by the station distance from the path, h (station at (D/2, −h)),
and the path-loss CNR at the path's closest point, c₀ (dB); the intercept is then
α_PL,dB = c₀ + 10 n_PL log10 h ((2.1)). For one calibration draw the shadowing and multipath
along the path are drawn once (they do not depend on the station: common random numbers over
the plane); for each h the path loss is recomputed, the a priori samples (the same points) are
refitted and Ῡ_dB,i, σ²_dB,i predicted (Lemma 2); a shift of c₀ by Δ is then exact for the
likelihood fit (its residuals do not change), so E{1/Υ_i} and the true 1/γ scale by 10^(−Δ/10).
(4.2) is solved by the KKT solver, whose certificate labels each solve.

Objective: J(h, c₀) = ((t̃_heavy − 154)/154)² + ((ṽ_light − 1.83)/1.83)², medians over the
calibration draws; the calibrated point is the grid point of least J among those whose solves
all succeeded.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..io import read_json, write_json
from .coopt import FixedPathProblem, heavy_load_solution, no_planning, separate_optimization
from .kkt import solve_coopt_kkt
from .scenario import online_stop_chunks, predict_segments, realized_energy, simulate_path_channel

__all__ = ["TARGETS", "HEADLINE", "alpha_for_cnr", "station_xy", "headline_metrics", "sweep_draw",
           "calibrate", "calibrated_setting", "plane_figure"]

#: The calibrating numbers of 4.3 (name -> (dissertation's value, claim id)).
TARGETS = {"heavy_time_at_best_s": (154.0, "ch4.lemma16_heavy"), "light_mean_speed_mps": (1.83, "ch4.lemma17_light")}
#: The validating headline numbers (name -> (dissertation's value, claim id)), on E_C + Ẽ_M.
HEADLINE = {"ratio_no_planning": (2.06, "ch4.ratio_no_planning"), "ratio_separate": (1.76, "ch4.ratio_separate"),
            "online_saving_pct": (18.4, "ch4.online_saving")}
#: Tolerance (relative) of each calibrating number, as in its claim's rule: 3 % for the heavy-load
#: time (tight enough to exclude the 161.7 s that Lemma 16's regime fixes by geometry), 5 % for the
#: light-load speed (the original rule).
TARGET_RTOL = {"heavy_time_at_best_s": 0.03, "light_mean_speed_mps": 0.05}


def alpha_for_cnr(cnr_closest_db: float, distance_m: float, n_pl: float) -> float:
    """α_PL,dB giving a path-loss CNR of ``cnr_closest_db`` at ``distance_m`` from the station (2.1)."""
    if not (math.isfinite(distance_m) and distance_m > 0):
        raise ValueError(f"station distance must be finite and > 0, got {distance_m!r}")
    return float(cnr_closest_db + 10.0 * n_pl * math.log10(distance_m))


def station_xy(distance_m: float, length_m: float) -> list[float]:
    """Remote station facing the middle of the straight path (0,0)–(D,0), ``distance_m`` away."""
    return [0.5 * float(length_m), -float(distance_m)]


def headline_metrics(prob: FixedPathProblem, sol, inv_gamma_w, mean_db, var_db) -> dict[str, float]:
    """The headline numbers of 4.3 for one solved instance on the true channel ``inv_gamma_w``.

    Ratios and the online saving on E_C + Ẽ_M ((4.1)/(4.2): motion without κ2 d, primary) and
    on total energy incl. κ2 D (``*_total``); ``comm_share``: E_C / (E_C + Ẽ_M) of the
    co-optimized plan. NaN everywhere when ``sol`` is not optimal (never computed from a
    failed solve).
    """
    keys = ("ratio_no_planning", "ratio_separate", "online_saving_pct", "ratio_no_planning_total",
            "ratio_separate_total", "online_saving_total_pct", "comm_share", "e_coopt_j", "e_no_planning_j",
            "e_separate_j", "e_online_j")
    if not sol.optimal:
        return {k: math.nan for k in keys}
    stops = online_stop_chunks(sol, inv_gamma_w, mean_db, var_db, 1e-6 * prob.t_tot_s)
    co = realized_energy(prob, sol, inv_gamma_w)
    on = realized_energy(prob, sol, inv_gamma_w, stops)
    nop = realized_energy(prob, no_planning(prob), inv_gamma_w)
    sep = realized_energy(prob, separate_optimization(prob), inv_gamma_w)
    w = "total_wo_kappa2_j"
    return {
        "ratio_no_planning": nop[w] / co[w],
        "ratio_separate": sep[w] / co[w],
        "online_saving_pct": 100.0 * (1.0 - on[w] / co[w]),
        "ratio_no_planning_total": nop["total_j"] / co["total_j"],
        "ratio_separate_total": sep["total_j"] / co["total_j"],
        "online_saving_total_pct": 100.0 * (1.0 - on["total_j"] / co["total_j"]),
        "comm_share": co["comm_j"] / co[w],
        "e_coopt_j": co[w], "e_no_planning_j": nop[w], "e_separate_j": sep[w], "e_online_j": on[w],
    }


def sweep_draw(out_json: str, *, draw: int, calibration: Mapping[str, Any], path: Mapping[str, Any],
               channel: Mapping[str, Any], noise_dbm: float, sample_fraction: float, predictor: str, fit: str,
               p_b_th: float, motion: Mapping[str, Any], cases: Mapping[str, Mapping[str, float]],
               **_unused: Any) -> None:
    """One calibration draw over the (station distance, CNR at the closest point) grid; writes JSON.

    Seeds: shadowing/multipath from ``[calibration.seed, draw]``, the a priori sample points
    from ``[calibration.seed, draw, 1]`` (the same for every station distance).
    """
    from ..channel.simulate import path_loss_db
    from .pipeline import build_setup, motion_params

    seed = int(calibration["seed"])
    dists = [float(h) for h in calibration["station_distance_m"]]
    cnrs = [float(c) for c in calibration["cnr_closest_db"]]
    if not dists or not cnrs:
        raise ValueError("fixed_path.calibration: station_distance_m and cnr_closest_db must not be empty")
    mp = motion_params(motion)
    n_pl = float(channel["n_pl"])
    base = build_setup(path, channel, noise_dbm, sample_fraction, predictor, fit)
    sim0 = simulate_path_channel(base, np.random.default_rng([seed, int(draw)]))
    rows = []
    for h in dists:
        a0 = alpha_for_cnr(0.0, h, n_pl)
        setup = build_setup({**path, "station_xy_m": station_xy(h, base.length_m)}, {**channel, "alpha_db": a0},
                            noise_dbm, sample_fraction, predictor, fit)
        pl = path_loss_db(setup.channel, setup.points, np.asarray(setup.station_xy_m))
        sim = {**sim0, "path_loss_db": pl, "total_db": pl + sim0["shadowing_db"] + sim0["multipath_db"]}
        ch = predict_segments(setup, sim, np.random.default_rng([seed, int(draw), 1]))
        for c0 in cnrs:
            f = 10.0 ** (-c0 / 10.0)
            einv, inv, mean_db = ch.einv_w * f, ch.inv_gamma_w * f, ch.mean_db + c0
            row: dict[str, Any] = {"station_distance_m": h, "cnr_closest_db": c0,
                                   "alpha_db": alpha_for_cnr(c0, h, n_pl), "statuses": {}}
            sols = {}
            for name, case in sorted(cases.items()):
                prob = FixedPathProblem(setup.d_m, einv, float(case["q_bits_per_hz"]), float(case["t_tot_s"]), mp, p_b_th)
                sols[name] = (prob, solve_coopt_kkt(prob))
                row["statuses"][name] = sols[name][1].status
            hp, hs = sols["heavy"]
            lp, ls = sols["light"]
            kb = int(np.argmin(einv))
            row["heavy_time_at_best_s"] = float(hs.time_s[kb]) if hs.optimal else math.nan
            l16 = heavy_load_solution(hp)
            row["lemma16_applies"] = bool(l16["applies"])
            row["lemma16_matches"] = bool(hs.optimal and np.allclose(hs.speed_mps, l16["speed_mps"], rtol=1e-3)
                                          and abs(float(hs.time_s[kb]) - l16["t_best_s"]) <= 1e-3 * hp.t_tot_s)
            row["light_mean_speed_mps"] = float(lp.length_m / ls.t_mo_s.sum()) if ls.optimal else math.nan
            dp_, ds_ = sols["default"]
            row.update(headline_metrics(dp_, ds_, inv, mean_db, ch.var_db))
            row["all_optimal"] = all(s.optimal for _, s in sols.values())
            rows.append(row)
    write_json(out_json, {"draw": int(draw), "seed": seed, "rows": rows})


def _median(values) -> float:
    a = np.asarray(values, dtype=float)
    return float(np.median(a)) if a.size and np.all(np.isfinite(a)) else math.nan


def _q(values, q: float) -> float:
    a = np.asarray(values, dtype=float)
    return float(np.quantile(a, q)) if a.size and np.all(np.isfinite(a)) else math.nan


def calibrate(out_json: str, draws: Sequence[str], *, calibration: Mapping[str, Any], channel: Mapping[str, Any],
              path: Mapping[str, Any], **_unused: Any) -> None:
    """Aggregate the calibration draws, choose the calibrated point, write ``calibration.json``.

    Per grid point: medians (and 5/95 % quantiles) over draws of the calibrating and headline
    numbers, the solve count, J; the calibrated point (least J over fully solved points); the fit
    quality; the set of points whose calibrating numbers are both within tolerance (the identifiability
    of the calibration) and, for the figure and the claims' ``why``, the points whose 5–95 % range
    contains each headline value.
    """
    ds = [read_json(p) for p in draws]
    if not ds:
        raise ValueError("calibrate: no calibration draws")
    n = len(ds)
    by: dict[tuple, list] = {}
    for d in ds:
        for r in d["rows"]:
            by.setdefault((r["station_distance_m"], r["cnr_closest_db"]), []).append(r)
    grid = []
    for (h, c0), rs in sorted(by.items()):
        g: dict[str, Any] = {"station_distance_m": h, "cnr_closest_db": c0, "alpha_db": rs[0]["alpha_db"],
                             "n_solved": sum(bool(r["all_optimal"]) for r in rs), "n_total": len(rs)}
        for k in (*TARGETS, *HEADLINE, "ratio_no_planning_total", "ratio_separate_total", "online_saving_total_pct",
                  "comm_share"):
            vals = [r[k] for r in rs]
            g[k] = _median(vals)
            g[k + "_q05"], g[k + "_q95"] = _q(vals, 0.05), _q(vals, 0.95)
        # Lemma 16 on the heavy instances of the plane (certified KKT optimum vs the closed form)
        g["lemma16_n_applies"] = sum(bool(r.get("lemma16_applies")) for r in rs)
        g["lemma16_n_applies_solved"] = sum(bool(r.get("lemma16_applies")) and r["statuses"]["heavy"] == "optimal" for r in rs)
        g["lemma16_n_matches"] = sum(bool(r.get("lemma16_applies")) and bool(r.get("lemma16_matches")) for r in rs)
        g["objective"] = float(sum(((g[k] - v) / v) ** 2 for k, (v, _) in TARGETS.items()))
        g["targets_within_tol"] = bool(all(abs(g[k] - v) <= TARGET_RTOL[k] * v for k, (v, _) in TARGETS.items()))
        g["headline_in_band"] = {k: bool(g[k + "_q05"] <= v <= g[k + "_q95"]) for k, (v, _) in HEADLINE.items()}
        grid.append(g)
    ok = [g for g in grid if g["n_solved"] == g["n_total"] and math.isfinite(g["objective"])]
    if not ok:
        raise ValueError("calibrate: no grid point has all its solves optimal; cannot calibrate")
    best = min(ok, key=lambda g: (g["objective"], g["station_distance_m"], g["cnr_closest_db"]))
    consistent = [g for g in ok if g["targets_within_tol"]]
    all3 = [g for g in ok if all(g["headline_in_band"].values())]
    out = {
        "objective": "J = ((median heavy time at best − 154 s)/154 s)² + ((median light mean speed − 1.83 m/s)/1.83 m/s)²",
        "targets": {k: v for k, (v, _) in TARGETS.items()},
        "n_draws": n,
        "seed": int(calibration["seed"]),
        "n_grid": len(grid),
        "n_grid_solved": len(ok),
        "calibrated": {
            "station_distance_m": best["station_distance_m"], "cnr_closest_db": best["cnr_closest_db"],
            "alpha_db": best["alpha_db"], "station_xy_m": station_xy(best["station_distance_m"], float(path["length_m"])),
            "objective": best["objective"],
            **{k: best[k] for k in TARGETS},
            **{f"{k}_rel_error": (best[k] - v) / v for k, (v, _) in TARGETS.items()},
        },
        "reference": {"alpha_db": float(channel["alpha_db"]), "station_xy_m": list(path["station_xy_m"])},
        "n_consistent": len(consistent),
        "consistent_range": ({k: [min(g[k] for g in consistent), max(g[k] for g in consistent)]
                              for k in ("station_distance_m", "cnr_closest_db", "alpha_db", *HEADLINE)}
                             if consistent else None),
        "n_headline_in_band": {k: sum(g["headline_in_band"][k] for g in ok) for k in HEADLINE},
        "n_all_three_in_band": len(all3),
        "lemma16": {k: sum(g[f"lemma16_{k}"] for g in grid) for k in ("n_applies", "n_applies_solved", "n_matches")},
        "all_three_in_band_points": [[g["station_distance_m"], g["cnr_closest_db"]] for g in all3],
        "headline_range": {k: [min(g[k] for g in ok), max(g[k] for g in ok)] for k in HEADLINE},
        "target_range": {k: [min(g[k] for g in ok), max(g[k] for g in ok)] for k in TARGETS},
        "target_rtol": dict(TARGET_RTOL),
        "grid": grid,
    }
    write_json(out_json, out)


def calibrated_setting(calibration_json: str | None, path: Mapping[str, Any], channel: Mapping[str, Any]):
    """(path, channel) config dicts with the calibrated station and intercept (unchanged if no file)."""
    if calibration_json is None:
        return dict(path), dict(channel)
    cal = read_json(calibration_json)["calibrated"]
    return ({**path, "station_xy_m": list(cal["station_xy_m"])}, {**channel, "alpha_db": float(cal["alpha_db"])})


def plane_figure(calibration_json: str):
    """The calibrating and headline numbers over the (α_PL,dB, station distance) plane.

    Colour (one square per grid point): median over the calibration draws; black contour: the dissertation's value; dots:
    points whose 5–95 % range contains it (headline panels) or within tolerance (calibrating panels);
    star: the calibrated point; ×: the reference (uncalibrated) setting.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cal = read_json(calibration_json)
    grid = cal["grid"]
    hs = sorted({g["station_distance_m"] for g in grid})
    cs = sorted({g["cnr_closest_db"] for g in grid})
    idx = {(g["station_distance_m"], g["cnr_closest_db"]): g for g in grid}

    def field(key):
        return np.array([[idx[(h, c)][key] if (h, c) in idx else math.nan for c in cs] for h in hs], dtype=float)

    A, H = field("alpha_db"), np.array([[h] * len(cs) for h in hs], dtype=float)
    panels = [(k, v, "calibrates") for k, (v, _) in TARGETS.items()] + [(k, v, "validates") for k, (v, _) in HEADLINE.items()]
    labels = {"heavy_time_at_best_s": "heavy-load time at best (s)", "light_mean_speed_mps": "light-load mean speed (m/s)",
              "ratio_no_planning": "no planning / co-opt. (Ẽ_M)", "ratio_separate": "separate / co-opt. (Ẽ_M)",
              "online_saving_pct": "online saving (%, Ẽ_M)"}
    fig, axes = plt.subplots(2, 3, figsize=(12.5, 7.0))
    axes = axes.ravel()
    c = cal["calibrated"]
    ref_h = abs(float(cal["reference"]["station_xy_m"][1]))
    for ax, (key, paper, role) in zip(axes, panels):
        Z = field(key)
        shade = len(hs) > 1 and len(cs) > 1
        size = float(np.clip(4000.0 / max(len(grid), 1), 12.0, 200.0))
        norm = None
        if key.startswith("ratio_") and np.nanmin(Z) > 0 and np.nanmax(Z) > 2 * np.nanmin(Z):
            from matplotlib.colors import LogNorm

            norm = LogNorm(vmin=np.nanmin(Z), vmax=np.nanmax(Z))
        m = ax.scatter(A.ravel(), H.ravel(), c=Z.ravel(), cmap="viridis", norm=norm, marker="s", s=size)
        fig.colorbar(m, ax=ax)
        if shade and np.nanmin(Z) < paper < np.nanmax(Z):
            ax.contour(A, H, Z, levels=[paper], colors="k", linewidths=1.2)
        ax.set_yscale("log")
        ax.set_ylim(min(hs) / 1.25, max(hs) * 1.25)
        if role == "calibrates":
            hit = np.array([[idx.get((h, x), {}).get("targets_within_tol", False) and
                             abs(idx[(h, x)][key] - paper) <= TARGET_RTOL[key] * paper for x in cs] for h in hs])
        else:
            hit = np.array([[idx.get((h, x), {}).get("headline_in_band", {}).get(key, False) for x in cs] for h in hs])
        if hit.any():
            ax.plot(A[hit], H[hit], ".", color="w", ms=4, mec="k", mew=0.3)
        ax.plot([c["alpha_db"]], [c["station_distance_m"]], "*", color="C3", ms=14, mec="k", label="calibrated")
        ax.plot([cal["reference"]["alpha_db"]], [ref_h], "x", color="C1", ms=9, mew=2, label="reference")
        ax.set_title(f"{labels[key]}\n[{role}; dissertation {paper:g}]", fontsize=9)
        ax.set_xlabel("path-loss intercept α_PL,dB (dB)")
        ax.set_ylabel("station distance from the path (m)")
    axes[0].legend(fontsize=7, loc="best")
    ax = axes[5]
    Z = np.log10(np.maximum(field("objective"), 1e-12))
    m = ax.scatter(A.ravel(), H.ravel(), c=Z.ravel(), cmap="magma_r", marker="s",
                   s=float(np.clip(4000.0 / max(len(grid), 1), 12.0, 200.0)))
    fig.colorbar(m, ax=ax)
    ax.plot([c["alpha_db"]], [c["station_distance_m"]], "*", color="C3", ms=14, mec="k")
    ax.set_yscale("log")
    ax.set_ylim(min(hs) / 1.25, max(hs) * 1.25)
    ax.set_title("calibration objective log10 J", fontsize=9)
    ax.set_xlabel("path-loss intercept α_PL,dB (dB)")
    ax.set_ylabel("station distance from the path (m)")
    fig.suptitle(f"Ch. 4 calibration plane ({cal['n_draws']} calibration draws; medians): black line = the "
                 f"dissertation's value, dots = reproduced there, {cal['n_all_three_in_band']} point(s) reproduce "
                 "all three headline numbers", fontsize=10)
    fig.tight_layout()
    return fig
