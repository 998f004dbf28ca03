"""Workflow edge of the router stage: one function per workflow script (files in, files out).

Every function takes plain parameters (from the rule's ``params:``), calls the algorithms of
:mod:`commaware.router`, and writes its artifacts with :mod:`commaware.io`.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
from typing import Any, Mapping, Sequence

import numpy as np

from .. import io as cio
from .fiedler import FiedlerParams, cutoff_snr, fiedler, fiedler_gradient
from . import formation as FM
from . import objectives as O
from . import power as P
from .montecarlo import Strategy, WindowExperiment, run_window_draw

log = logging.getLogger(__name__)

__all__ = [
    "run_obstacles",
    "run_fading_obstacles",
    "run_closed_forms",
    "run_mc_draw",
    "aggregate_mc",
    "write_claims_and_report",
    "figure_draws",
]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _env(spec: Mapping[str, Any]) -> FM.Environment:
    return FM.Environment.from_rectangles(tuple(spec["bounds_m"]), [tuple(r) for r in spec.get("rectangles", [])])


def _draw_env(ax, env: FM.Environment, tx, rx):
    from matplotlib.patches import Polygon

    x0, x1, y0, y1 = env.bounds_m
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="k", lw=1.5)
    for poly in env.obstacles:
        ax.add_patch(Polygon(poly, closed=True, color="0.7"))
    ax.plot(*tx, "k^", ms=9, label="TX")
    ax.plot(*rx, "ks", ms=8, label="RX")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _plot_traj(ax, positions, title):
    n = positions.shape[1]
    for i in range(1, n - 1):
        ax.plot(positions[:, i, 0], positions[:, i, 1], "-", lw=1.2)
        ax.plot(positions[0, i, 0], positions[0, i, 1], "o", mfc="none", color="C%d" % ((i - 1) % 10))
        ax.plot(positions[-1, i, 0], positions[-1, i, 1], "o", color="C%d" % ((i - 1) % 10))
    ax.set_title(title, fontsize=9)


def _best_order_ber(q, ber_fn):
    """Lowest end-to-end BER over the relay orders of the routers (multihop route of the Fiedler configuration)."""
    m = q.shape[0]
    best, best_perm = math.inf, None
    for perm in itertools.permutations(range(1, m - 1)):
        b = ber_fn(q[[0, *perm, m - 1]])
        if b < best:
            best, best_perm = b, perm
    return best, list(best_perm)


def _formation_pair(env, q0, obj_ours, grad_ours, fp, n_steps, max_step_m):
    ours = FM.simulate_formation(q0, env, obj_ours, grad_ours, n_steps=n_steps, max_step_m=max_step_m)
    fied = FM.simulate_formation(
        q0, env, lambda q: fiedler(q, fp)[0], lambda q: fiedler_gradient(q, fp), n_steps=n_steps, max_step_m=max_step_m
    )
    return ours, fied


def _pad(series, n):
    s = np.asarray(series, dtype=float)
    return np.concatenate([s, np.full(n - s.size, s[-1])]) if s.size < n else s


def run_obstacles(out_json, fig_traj, fig_ber, *, M, env, tx_m, rx_m, routers0_m, alpha_snr, n_pl,
                  r_sat_m, r_cut_m, n_steps, max_step_m):
    """Figs 3.2–3.4: BER (3.14) vs Fiedler (3.29) formations around obstacles, path loss only."""
    plt = _plt()
    c = O.c_of_m(M)
    e = _env(env)
    q0 = np.vstack([tx_m, routers0_m, rx_m]).astype(float)
    fp = FiedlerParams(r_sat_m=r_sat_m, r_cut_m=r_cut_m, n_pl=n_pl, alpha_snr=alpha_snr)
    ours, fied = _formation_pair(
        e, q0, lambda q: O.chain_objective(q, alpha_snr, n_pl, c), lambda q: O.chain_gradient(q, alpha_snr, n_pl, c),
        fp, n_steps, max_step_m)

    def ber(q):  # end-to-end BER with the cut-off SNR (3.28), both approaches
        return float(O.end_to_end_ber(cutoff_snr(O.link_distances(q), fp), c))

    ber_ours = np.array([ber(q) for q in ours.positions])
    final_f, order_f = _best_order_ber(fied.final, ber)
    route = [0, *order_f, q0.shape[0] - 1]
    ber_fied = np.array([ber(q[route]) for q in fied.positions])
    n = max(ber_ours.size, ber_fied.size)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, tr, ttl in ((axes[0], ours, "Fig. 3.2: minimising the BER (ours)"),
                        (axes[1], fied, "Fig. 3.3: maximising the Fiedler eigenvalue")):
        _draw_env(ax, e, tx_m, rx_m)
        _plot_traj(ax, tr.positions, ttl)
    axes[0].legend(loc="upper left", fontsize=8)
    cio.save_figure(fig, fig_traj)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.semilogy(_pad(ber_ours, n), label="BER approach (ours)")
    ax.semilogy(_pad(ber_fied, n), label="Fiedler eigenvalue [46]")
    ax.set_xlabel("step")
    ax.set_ylabel("end-to-end BER")
    ax.set_title("Fig. 3.4", fontsize=9)
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    cio.save_figure(fig, fig_ber)
    res = {
        "ber_ours_final": float(ber_ours[-1]),
        "ber_fiedler_final": float(final_f),
        "fiedler_relay_order": order_f,
        "log10_ratio": float(np.log10(final_f / ber_ours[-1])),
        "steps_ours": int(ours.positions.shape[0] - 1),
        "steps_fiedler": int(fied.positions.shape[0] - 1),
        "converged": [bool(ours.converged), bool(fied.converged)],
        "lp_status_nonzero": int(np.sum(ours.lp_status != 0) + np.sum(fied.lp_status != 0)),
        "final_ours_m": ours.final,
        "final_fiedler_m": fied.final,
        "lambda2_final": float(fiedler(fied.final, fp)[0]),
        "n_draws": 0,  # path loss only, cut-off SNR (3.28): no random channel draw
    }
    cio.write_json(out_json, res)
    log.info("obstacles: ours %.3g, Fiedler %.3g", res["ber_ours_final"], res["ber_fiedler_final"])


def _ln_ber(q, alpha_snr, n_pl, sigma_db, c):
    """Average end-to-end BER at q over independent log-normal links (3.32) (exact, Gauss–Hermite)."""
    d = O.link_distances(q)
    with np.errstate(divide="ignore"):
        snr = alpha_snr / d**n_pl
    succ = np.where(np.isinf(snr), 1.0, O.lognormal_link_success(np.where(np.isinf(snr), 1.0, snr), sigma_db, c))
    return float(1.0 - np.prod(succ))


def run_fading_obstacles(out_json, fig_traj, fig_ber, *, M, env, tx_m, rx_m, routers0_m, routers0_three_m,
                         alpha_snr, n_pl, xi2_db, rho2_db, r_sat_m, r_cut_m, n_steps, max_step_m):
    """Figs 3.9–3.10 and footnote 3: Prob PL (3.38) vs Fiedler with the fitted channel of 3.3.3.

    The routers plan with the Probabilistic Path Loss predictor, σ² = ξ̂² + ρ̂² (3.4). The
    reported average BER is the exact log-normal average over independent links (3.32) at
    each configuration (Gauss–Hermite), not the gamma approximation the routers optimise.
    """
    plt = _plt()
    c = O.c_of_m(M)
    e = _env(env)
    sigma = math.sqrt(xi2_db + rho2_db)
    fp = FiedlerParams(r_sat_m=r_sat_m, r_cut_m=r_cut_m, n_pl=n_pl, alpha_snr=alpha_snr)

    def ber(q):
        return _ln_ber(q, alpha_snr, n_pl, sigma, c)

    # exact log-normal average (Gauss–Hermite) and deterministic gradient flows: no channel realisation is drawn
    res: dict[str, Any] = {"sigma_db": sigma, "n_draws": 0}
    runs = {}
    for key, r0 in (("four", routers0_m), ("three", routers0_three_m)):
        q0 = np.vstack([tx_m, r0, rx_m]).astype(float)
        ours, fied = _formation_pair(
            e, q0, lambda q: O.chain_objective(q, alpha_snr, n_pl, c, sigma),
            lambda q: O.chain_gradient(q, alpha_snr, n_pl, c, sigma), fp, n_steps, max_step_m)
        exact = FM.simulate_formation(
            q0, e, lambda q: O.chain_objective(q, alpha_snr, n_pl, c, sigma, law="lognormal"),
            lambda q: O.chain_gradient(q, alpha_snr, n_pl, c, sigma, law="lognormal"), n_steps=n_steps, max_step_m=max_step_m)
        b_o = np.array([ber(q) for q in ours.positions])
        b_x = np.array([ber(q) for q in exact.positions])
        _, order_f = _best_order_ber(fied.final, ber)
        route = [0, *order_f, q0.shape[0] - 1]
        b_f = np.array([ber(q[route]) for q in fied.positions])
        min_sep = float(np.min([np.linalg.norm(a - b) for a, b in itertools.combinations(fied.final[1:-1], 2)]))
        runs[key] = (ours, fied, exact, b_o, b_f, b_x)
        res[key] = {
            "ber_ours_final": float(b_o[-1]),
            "ber_fiedler_final": float(b_f[-1]),
            "ber_ours_lognormal_objective_final": float(b_x[-1]),
            "gamma_ber_ours_final": float(-np.expm1(O.chain_objective(ours.final, alpha_snr, n_pl, c, sigma))),
            "fiedler_min_router_separation_m": min_sep,
            "fiedler_relay_order": order_f,
            "max_hop_ours_m": float(O.link_distances(ours.final).max()),
            "max_hop_lognormal_objective_m": float(O.link_distances(exact.final).max()),
            "converged": [bool(ours.converged), bool(fied.converged), bool(exact.converged)],
            "final_ours_m": ours.final,
            "final_fiedler_m": fied.final,
            "final_lognormal_objective_m": exact.final,
        }
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ours, fied, exact, b_o, b_f, b_x = runs["four"]
    for ax, tr, ttl in ((axes[0], ours, "Fig. 3.9 (left): Prob PL, objective (3.38) (gamma)"),
                        (axes[1], exact, "Prob PL, exact log-normal objective (3.31)"),
                        (axes[2], fied, "Fig. 3.9 (right): maximising the Fiedler eigenvalue")):
        _draw_env(ax, e, tx_m, rx_m)
        _plot_traj(ax, tr.positions, ttl)
    cio.save_figure(fig, fig_traj)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for key, ls in (("four", "-"), ("three", "--")):
        _, _, _, b_o, b_f, b_x = runs[key]
        n = max(b_o.size, b_f.size, b_x.size)
        ax.semilogy(_pad(b_o, n), ls, color="C0", label=f"Prob PL (3.38), {key} routers")
        ax.semilogy(_pad(b_x, n), ls, color="C2", label=f"Prob PL exact (3.31), {key} routers")
        ax.semilogy(_pad(b_f, n), ls, color="C1", label=f"Fiedler, {key} routers")
    ax.set_xlabel("step")
    ax.set_ylabel("average end-to-end BER")
    ax.set_title("Fig. 3.10 (log-normal average, fitted channel of 3.3.3)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    cio.save_figure(fig, fig_ber)
    cio.write_json(out_json, res)


def run_closed_forms(out_json, fig311, fig312, fig313, *, M, seed, lemma9_cases, fig311_spec, fig312_spec,
                     fig313_spec, lemma56_spec, remark_spec):
    """Lemmas 5, 6, 9, 10, (3.54), (3.55)–(3.62), (3.67)–(3.69), Remarks 4 and 6, Figs 3.11–3.13."""
    plt = _plt()
    rng = np.random.default_rng(seed)
    c = O.c_of_m(M)
    # closed forms and exact solves: no channel is drawn; ``rng`` only draws test instances (recorded in "sampled")
    res: dict[str, Any] = {"n_draws": 0, "sampled": {}}

    # Lemma 9 vs a convex solve of (3.49)
    errs, cases = [], []
    for case in lemma9_cases:
        alpha = np.asarray(case["alpha_pl"], dtype=float)
        th = P.snr_threshold(np.asarray(case["p_b_th"], dtype=float), M) * np.ones_like(alpha)
        sol = P.solve_power_problem(alpha, th, case["n_pl"], case["D_m"])
        d9 = P.lemma9_spacing(alpha, th, case["n_pl"], case["D_m"])
        p9 = P.lemma9_power(alpha, th, case["n_pl"], case["D_m"])
        err = float(max(np.max(np.abs(sol.d_m - d9) / d9), np.max(np.abs(sol.power - p9) / p9)))
        ok = sol.status == "optimal"
        errs.append(err if ok else math.inf)
        cases.append({"n_pl": case["n_pl"], "status": sol.status, "rel_err": err, "d_closed_m": d9, "d_numeric_m": sol.d_m})
    res["lemma9"] = {"max_rel_err": float(max(errs)), "cases": cases}

    # Lemma 10
    l10 = []
    for k in range(5):
        C = rng.uniform(0.2, 5.0, size=k + 3)
        w = float(rng.uniform(0.5, 10.0))
        inv = np.linalg.inv(P.z_matrix(C, w))
        l10.append(float(np.max(np.abs(P.lemma10_inverse(C, w) - inv) / np.max(np.abs(inv)))))
    res["lemma10_max_rel_err"] = float(max(l10))
    res["sampled"]["lemma10"] = (f"{len(l10)} random instances (C_i ~ U(0.2, 5), varpi ~ U(0.5, 10), sizes 3..{len(l10) + 2}) "
                                 "of the matrix Z; no channel draw")

    # (3.68) limit = Lemma 9 for n_PL = 2
    alpha = np.array([1e-3, 2e-3, 1e-3, 0.5e-3])
    pb = np.array([1e-3, 1e-3, 1e-4, 1e-3])
    C = P.comm_cost_coefficient(pb, M, alpha)
    q_tx, q_rx = np.array([0.0, 0.0]), np.array([40.0, 30.0])
    q0 = rng.uniform(-10, 40, size=(3, 2))
    qT = P.optimal_control_trajectory([10.0], 10.0, q_tx, q_rx, q0, C, varpi=1e-6)[0]
    hops = np.linalg.norm(np.diff(np.vstack([q_tx, qT, q_rx]), axis=0), axis=1)
    d9 = P.lemma9_spacing(alpha, P.snr_threshold(pb, M), 2.0, 50.0)
    res["limit_368_rel_err"] = float(np.max(np.abs(hops - d9) / d9))
    res["sampled"]["limit_368"] = "one random start configuration of 3 routers, uniform on [-10, 40]^2 m; no channel draw"

    # Remarks 4 and 6
    res["remark4_db"] = O.remark4_threshold_db(remark_spec["n_pl"], M)
    res["remark6"] = O.remark6_thresholds_db(remark_spec["n_pl"], math.sqrt(remark_spec["xi2_db"] + remark_spec["rho2_db"]), M)
    res["remark6_sigma_text_4_66"] = O.remark6_thresholds_db(remark_spec["n_pl"], 4.66, M)

    # Lemmas 5 and 6: gradient flow without obstacles
    env = FM.Environment((-200.0, 200.0, -200.0, 200.0))
    D = float(lemma56_spec["D_m"])
    off, dev = [], []
    for _ in range(int(lemma56_spec["n_runs"])):
        nr = int(lemma56_spec["n_routers"])
        q0 = np.vstack([[0.0, 0.0], rng.uniform(-0.3 * D, 1.3 * D, size=(nr, 2)), [D, 0.0]])
        tr = FM.simulate_formation(q0, env, lambda q: O.chain_objective(q, lemma56_spec["alpha_snr"], 2.0, c),
                                   lambda q: O.chain_gradient(q, lemma56_spec["alpha_snr"], 2.0, c),
                                   n_steps=int(lemma56_spec["n_steps"]), max_step_m=0.5, tol_m=1e-6)
        qf = tr.final
        seg_x = np.clip(qf[1:-1, 0], 0.0, D)
        off.append(float(np.max(np.hypot(qf[1:-1, 0] - seg_x, qf[1:-1, 1]))))
        d = O.link_distances(qf)
        dev.append(float(np.max(np.abs(d - D / (nr + 1)) / (D / (nr + 1)))))
    alpha_u = np.asarray(lemma56_spec["alpha_unequal"], dtype=float)
    q0 = np.vstack([[0.0, 0.0], np.column_stack([np.linspace(0.2, 0.8, alpha_u.size - 1) * D, np.full(alpha_u.size - 1, 5.0)]), [D, 0.0]])
    tr = FM.simulate_formation(q0, env, lambda q: O.chain_objective(q, alpha_u, 2.0, c),
                               lambda q: O.chain_gradient(q, alpha_u, 2.0, c), n_steps=int(lemma56_spec["n_steps"]),
                               max_step_m=0.5, tol_m=1e-6)
    d_u = O.link_distances(tr.final)
    order_ok = bool(np.all(np.argsort(d_u, kind="stable") == np.argsort(alpha_u, kind="stable")))
    res["lemma5_max_offset_m"] = float(max(off))
    res["sampled"]["lemma5_6"] = (f"{int(lemma56_spec['n_runs'])} random start configurations of {int(lemma56_spec['n_routers'])} "
                                  "routers (uniform on the box around TX-RX), path loss only; no channel draw")
    res["lemma6"] = {"max_rel_dev": float(max(dev)), "order_ok": order_ok, "alpha_unequal": alpha_u, "hops_unequal_m": d_u}

    # Fig 3.11: (3.54)
    ns = np.asarray(fig311_spec["n_pl"], dtype=float)
    ms = np.arange(int(fig311_spec["m_min"]), int(fig311_spec["m_max"]) + 1)
    ratio = P.power_ratio(fig311_spec["p_b_end_th"], M, ns[:, None], ms[None, :])
    res["power_ratio"] = {"n_pl": ns, "m": ms, "ratio": ratio,
                          # with routers (m >= 3); m = 2 is the direct link itself (ratio 1 for every n_PL)
                          "ok": bool(np.all(ratio[:, ms >= 3] < 1) and np.all(np.diff(ratio[:, ms >= 3], axis=0) < 0)
                                     and np.all(np.diff(ratio, axis=1) < 0))}
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for k, n in enumerate(ns):
        ax.semilogy(ms, ratio[k], "o-", label=f"n_PL = {n:g}")
    ax.set_xlabel("m (number of nodes)")
    ax.set_ylabel("J*_RR / P_C,DT (3.54)")
    ax.set_title(f"Fig. 3.11 (p_b,1,m,th = {fig311_spec['p_b_end_th']:g}, M = {M})", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    cio.save_figure(fig, fig311)

    # Fig 3.12: (3.55)–(3.62), one router
    c12 = float(fig312_spec["c"])
    s12 = np.linspace(*fig312_spec["sigma12_range_db"], int(fig312_spec["n_points"]))
    s23s = np.asarray(fig312_spec["sigma23_db"], dtype=float)
    curves = np.array([[P.fading_loss_ber(fig312_spec["p_b_th"], [a, b], c12)["ber_fd"] for a in s12] for b in s23s])
    aware = P.fading_loss_ber(fig312_spec["p_b_th"], [1.0, 1.0], c12)["ber_aware"]
    diag_gap = max(abs(P.fading_loss_ber(fig312_spec["p_b_th"], [s, s], c12)["ber_fd"] - aware) / aware for s in s23s)
    off_gap = all(P.fading_loss_ber(fig312_spec["p_b_th"], [s, s + 1.0], c12)["ber_fd"] > aware for s in s23s)
    res["fig312"] = {"sigma12_db": s12, "sigma23_db": s23s, "ber_fd": curves, "ber_aware": aware,
                     "diag_rel_gap": float(diag_gap), "off_diag_worse": bool(off_gap)}
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for k, s23 in enumerate(s23s):
        ax.semilogy(s12, curves[k], label=f"path-loss-only design, σ_23 = {s23:g} dB")
    ax.axhline(aware, color="k", ls="--", label=f"fading-aware design ({aware:.2g})")
    ax.set_xlabel("σ_dB,Prob,PL,1,2 (dB)")
    ax.set_ylabel("average end-to-end BER")
    ax.set_title(f"Fig. 3.12 (p̄_b,th = {fig312_spec['p_b_th']:g}, n_PL = 2, c = {c12:g})", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    cio.save_figure(fig, fig312)

    # Fig 3.13: optimal control, two cases
    T = float(fig313_spec["T_s"])
    t = np.linspace(0.0, T, int(fig313_spec["n_t"]))
    q_tx, q_rx = np.asarray(fig313_spec["tx_m"], float), np.asarray(fig313_spec["rx_m"], float)
    q0 = np.asarray(fig313_spec["routers0_m"], float)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ratios = []
    for ax, case in zip(axes, fig313_spec["cases"]):
        Cc = float(P.comm_cost_coefficient(case["p_b_th"], case["M"], case["alpha_pl"]))
        ratios.append(Cc / case["varpi"])
        C = np.full(q0.shape[0] + 1, Cc)
        q = P.optimal_control_trajectory(t, T, q_tx, q_rx, q0, C, case["varpi"])
        lim = P.limit_positions(q_tx, q_rx, C)
        ax.plot(*q_tx, "k^", ms=9)
        ax.plot(*q_rx, "ks", ms=8)
        for i in range(q0.shape[0]):
            ax.plot(q[:, i, 0], q[:, i, 1], "-", color=f"C{i}")
            ax.plot(*q0[i], "o", mfc="none", color=f"C{i}")
            ax.plot(*q[-1, i], "o", color=f"C{i}")
        ax.plot(lim[:, 0], lim[:, 1], "kx", ms=9, label="solution of (3.49) (Lemma 9)")
        ax.set_aspect("equal")
        ax.set_title(f"M = {case['M']}, p_b,th = {case['p_b_th']:g}, ϖ = {case['varpi']:g}: C/ϖ = {Cc / case['varpi']:.4g}", fontsize=9)
        ax.legend(fontsize=7)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    res["fig313_ratios"] = ratios
    cio.save_figure(fig, fig313)
    cio.write_json(out_json, res)


_STRATEGY_LABELS = {"det_pl": "Det PL", "prob_pl": "Prob PL", "det_plsh": "Det PL/SH", "prob_plsh": "Prob PL/SH"}


def _experiment(spec: Mapping[str, Any], common: Mapping[str, Any]) -> WindowExperiment:
    strategies = tuple(Strategy(s["name"], s["predictor"], float(s["window_m"]), s.get("jitter_m"), s.get("law", "gamma"))
                       for s in spec["strategies"])
    return WindowExperiment(
        alpha_snr_db=float(common["alpha_snr_db"]), n_pl=float(spec.get("n_pl", common["n_pl"])),
        xi2_db=float(spec["xi_db"]) ** 2, beta_m=float(spec.get("beta_m", common["beta_m"])), k_ric=float(spec["k_ric"]),
        extent_m=tuple(common["extent_m"]), step_m=float(common["step_m"]), tx_m=tuple(common["tx_m"]), rx_m=tuple(common["rx_m"]),
        fraction=float(common["fraction"]), M=int(common["M"]), strategies=strategies, n_starts=int(common["n_starts"]),
        max_steps=int(common["max_steps"]), localization_m=tuple(spec.get("localization_m", ())),
        localization_strategy=spec.get("localization_strategy"),
    )


def run_mc_draw(out_json, *, experiment: str, draw: int, seed: int, spec, common):
    """One channel draw of a window-search experiment (one job per draw); seed = [seed, exp index, draw]."""
    exp = _experiment(spec, common)
    rng = np.random.default_rng([int(seed), int(spec["index"]), int(draw)])
    out = run_window_draw(exp, rng)
    out["experiment"] = experiment
    out["draw"] = int(draw)
    cio.write_json(out_json, out)


def _mean_over_starts(draws, key, name):
    return np.array([np.mean(d[key][name], axis=0) for d in draws])


def aggregate_mc(inputs: Sequence[str], out_json, fig_path, *, figure: str, experiments: Mapping[str, Any]):
    """Gather the draws of the experiments of one figure: mean over draws × starts with the
    25–75 % spread over draws (per-draw means), and the figure."""
    plt = _plt()
    by_exp: dict[str, list] = {}
    for path in sorted(inputs):
        d = cio.read_json(path)
        by_exp.setdefault(d["experiment"], []).append(d)
    summary: dict[str, Any] = {"figure": figure, "experiments": {}}
    if figure == "fig3_16":
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
    else:
        fig, ax = plt.subplots(figsize=(5.8, 3.9))
    for k, (exp_name, draws) in enumerate(sorted(by_exp.items())):
        spec = experiments[exp_name]
        es: dict[str, Any] = {"n_draws": len(draws), "strategies": {}}
        if figure == "fig3_16":
            locs = np.asarray(spec["localization_m"], dtype=float)
            per_draw = np.array([np.mean(np.asarray(d["ber_localization"]), axis=1) for d in draws])
            mean = per_draw.mean(axis=0)
            q25, q75 = np.quantile(per_draw, [0.25, 0.75], axis=0)
            es["localization_m"] = locs
            es["ber_mean"] = mean
            es["ber_q25"], es["ber_q75"] = q25, q75
            es["sensitivity_decades"] = float(np.log10(mean[-1] / mean[0]))
            ax.semilogy(locs, mean, "o-", color=f"C{k}", label=spec.get("label", exp_name))
            ax.fill_between(locs, q25, q75, color=f"C{k}", alpha=0.2)
        else:
            for j, s in enumerate(spec["strategies"]):
                name = s["name"]
                paths = _mean_over_starts(draws, "ber_path", name)  # (draws, steps+1)
                finals = np.array([np.mean(d["ber_final"][name]) for d in draws])
                mean_path = paths.mean(axis=0)
                q25, q75 = np.quantile(paths, [0.25, 0.75], axis=0)
                es["strategies"][name] = {
                    "predictor": s["predictor"], "window_m": s["window_m"], "jitter_m": s.get("jitter_m"), "law": s.get("law", "gamma"),
                    "ber_final_mean": float(finals.mean()),
                    "ber_final_q25": float(np.quantile(finals, 0.25)), "ber_final_q75": float(np.quantile(finals, 0.75)),
                    "ber_final_median_all": float(np.median(np.concatenate([d["ber_final"][name] for d in draws]))),
                    "mean_steps": float(np.mean([np.mean(d["steps"][name]) for d in draws])),
                }
                label = s.get("label") or _STRATEGY_LABELS[s["predictor"]] + f", {s['window_m']:g} m window" + (
                    f" + jitter {s['jitter_m']:g} m" if s.get("jitter_m") else "") + (
                    " (exact log-normal objective)" if s.get("law") == "lognormal" else "")
                steps = np.arange(mean_path.size)
                ax.semilogy(steps, mean_path, color=f"C{j}", ls=":" if s.get("law") == "lognormal" else "-", label=label)
                ax.fill_between(steps, q25, q75, color=f"C{j}", alpha=0.15)
        es["fit_tx_mean"] = {p: float(np.mean([d["fit_tx"][p] for d in draws])) for p in draws[0]["fit_tx"]}
        es["ber_best_mean"] = float(np.mean([d["ber_best"] for d in draws]))
        es["fit_fallbacks"] = [f"draw {d['draw']}: {n}" for d in draws for n in d.get("fit_fallbacks", [])]
        summary["experiments"][exp_name] = es
    n_draws = min(len(v) for v in by_exp.values())
    if figure == "fig3_16":
        ax.set_xlabel("localization error std (m)")
        ax.set_ylabel("average end-to-end BER")
    else:
        ax.set_xlabel("step of the window search")
        ax.set_ylabel("average end-to-end BER")
    ax.set_title(f"{figure.replace('fig', 'Fig. ').replace('_', '.')} ({n_draws} channel draws; band: 25–75 % over draws)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    cio.save_figure(fig, fig_path)
    summary["n_draws"] = n_draws
    cio.write_json(out_json, summary)


def figure_draws(figures: Sequence[Mapping[str, Any]], step_draws: Mapping[str, int]) -> list[int]:
    """Number of draws behind each report figure: its own ``n_draws`` if given, else the count of the
    step that wrote it, looked up by file stem in ``step_draws`` (0 = deterministic, no random draw)."""
    out = []
    for f in figures:
        n = f.get("n_draws")
        if n is None:
            stem = os.path.splitext(os.path.basename(os.fspath(f["path"])))[0]
            if stem not in step_draws:
                raise ValueError(f"figures: {f['path']!r} has no n_draws and is not written by a router step "
                                 f"(known: {sorted(step_draws)})")
            n = step_draws[stem]
        if int(n) < 0:
            raise ValueError(f"figures: n_draws of {f['path']!r} must be >= 0, got {n!r}")
        out.append(int(n))
    return out


def write_claims_and_report(claims_json, section_json, *, obstacles, fading, closed, mc: Mapping[str, str],
                            figures: Sequence[Mapping[str, Any]], assumptions: Sequence[Mapping[str, Any]]):
    """Evaluate the ch. 3 claims on the stage's results and write the report section."""
    from ..claims import evaluate, write_stage
    from ..report import assumption, figure, table, write_section

    ob = cio.read_json(obstacles)
    fa = cio.read_json(fading)
    cf = cio.read_json(closed)
    agg = {k: cio.read_json(v) for k, v in mc.items()}
    nd_cf, nd_ob, nd_fa = int(cf["n_draws"]), int(ob["n_draws"]), int(fa["n_draws"])
    smp = cf["sampled"]
    results = []
    results.append(evaluate("ch3.lemma5_collinear", cf["lemma5_max_offset_m"], details={"sampled": smp["lemma5_6"]},
                            n_draws=nd_cf))
    l6 = cf["lemma6"]
    results.append(evaluate("ch3.lemma6_spacing", [l6["max_rel_dev"], l6["order_ok"]],
                            details={**l6, "sampled": smp["lemma5_6"] + "; plus one fixed start for unequal alpha"},
                            n_draws=nd_cf))
    results.append(evaluate("ch3.lemma9_closed_form", cf["lemma9"]["max_rel_err"], details={"cases": cf["lemma9"]["cases"]},
                            n_draws=nd_cf))
    results.append(evaluate("ch3.lemma10_inverse", cf["lemma10_max_rel_err"], details={"sampled": smp["lemma10"]},
                            n_draws=nd_cf))
    results.append(evaluate("ch3.limit_368_equals_lemma9", cf["limit_368_rel_err"], details={"sampled": smp["limit_368"]},
                            n_draws=nd_cf))
    results.append(evaluate("ch3.remark4_threshold_db", cf["remark4_db"], n_draws=nd_cf))
    r6 = cf["remark6"]
    results.append(evaluate("ch3.remark6_threshold_db", r6["binding_db"],
                            details={"at_sigma_sqrt_21.67": r6, "at_sigma_4.66": cf["remark6_sigma_text_4_66"]},
                            n_draws=nd_cf))
    results.append(evaluate("ch3.ber_vs_fiedler_order", ob["log10_ratio"],
                            details={k: ob[k] for k in ("ber_ours_final", "ber_fiedler_final", "fiedler_relay_order", "converged")},
                            n_draws=nd_ob))
    results.append(evaluate("ch3.fig313_ratios", cf["fig313_ratios"], n_draws=nd_cf))
    results.append(evaluate("ch3.power_ratio_decreasing", cf["power_ratio"]["ok"], n_draws=nd_cf))
    f12 = cf["fig312"]
    results.append(evaluate("ch3.fig312_equal_sigma", [f12["diag_rel_gap"], f12["off_diag_worse"]], n_draws=nd_cf))
    three = fa["three"]
    results.append(evaluate("ch3.three_routers_ber", [three["ber_fiedler_final"], three["ber_ours_final"]],
                            details={"four_routers": fa["four"], "three_routers": three}, n_draws=nd_fa))

    def strat(fig, exp, name):
        return agg[fig]["experiments"][exp]["strategies"][name]

    def spread(fig, exp, names):
        return {n: [strat(fig, exp, n)["ber_final_q25"], strat(fig, exp, n)["ber_final_q75"]] for n in names}

    e35 = next(iter(agg["fig3_5"]["experiments"]))
    names35 = ["det_pl", "prob_pl", "prob_plsh"]
    results.append(evaluate("ch3.predictor_ordering", [strat("fig3_5", e35, n)["ber_final_mean"] for n in names35],
                            spread=spread("fig3_5", e35, names35), n_draws=agg["fig3_5"]["n_draws"],
                            details={"strategies": agg["fig3_5"]["experiments"][e35]["strategies"]}))
    e36 = next(iter(agg["fig3_6"]["experiments"]))
    s36 = agg["fig3_6"]["experiments"][e36]["strategies"]
    gains = [float(np.log10(s36[f"det_plsh_{w}"]["ber_final_mean"] / s36[f"prob_plsh_{w}"]["ber_final_mean"])) for w in ("small", "large")]
    results.append(evaluate("ch3.prob_beats_det_grows_with_window", gains, n_draws=agg["fig3_6"]["n_draws"],
                            spread={k: [v["ber_final_q25"], v["ber_final_q75"]] for k, v in s36.items()}, details={"strategies": s36}))
    e37 = next(iter(agg["fig3_7"]["experiments"]))
    names37 = ["prob_plsh", "prob_plsh_jitter"]
    results.append(evaluate("ch3.jitter_helps", [strat("fig3_7", e37, n)["ber_final_mean"] for n in names37],
                            spread=spread("fig3_7", e37, names37), n_draws=agg["fig3_7"]["n_draws"]))
    ex = agg["fig3_16"]["experiments"]
    sens = [ex["fig3_16_shadowing"]["sensitivity_decades"], ex["fig3_16_multipath"]["sensitivity_decades"]]
    results.append(evaluate("ch3.localization_interplay", sens, n_draws=agg["fig3_16"]["n_draws"],
                            details={k: {kk: v[kk] for kk in ("localization_m", "ber_mean", "ber_q25", "ber_q75")} for k, v in ex.items()}))
    write_stage(claims_json, results)

    rows = [[r["id"], r["status"], r["measured"], r["paper"]] for r in results]
    t_mc = []
    for fig_name, a in sorted(agg.items()):
        for exp_name, es in sorted(a["experiments"].items()):
            for name, s in es.get("strategies", {}).items():
                t_mc.append([fig_name, name, s.get("law", "gamma"), s["ber_final_mean"], s["ber_final_q25"], s["ber_final_q75"],
                             s["mean_steps"], es["n_draws"], len(es.get("fit_fallbacks", []))])
    tables = [
        table("Chapter 3 claims (measured vs dissertation)", ["claim", "status", "measured", "paper"], rows),
        table("Window-search Monte Carlo: final average end-to-end BER (mean over draws x starts; 25-75 % of per-draw means)",
              ["figure", "strategy", "objective law", "mean BER", "q25", "q75", "mean steps", "draws",
               "links where Lemma 1 failed (REML used)"], t_mc),
        table("Obstacles, path loss only (Figs 3.2-3.4)", ["approach", "final end-to-end BER"],
              [["BER (ours)", ob["ber_ours_final"]], ["Fiedler", ob["ber_fiedler_final"]]]),
        table("Fitted channel of 3.3.3 with obstacles (Figs 3.9-3.10, footnote 3): average BER (log-normal)",
              ["routers", "ours (Prob PL)", "Fiedler", "Fiedler min router separation (m)"],
              [[k, fa[k]["ber_ours_final"], fa[k]["ber_fiedler_final"], fa[k]["fiedler_min_router_separation_m"]] for k in ("four", "three")]),
    ]
    # figures of the deterministic steps take the count of the step that drew them; the Monte Carlo figures
    # come with theirs (number of channel draws) from the workflow
    step_draws = {"fig3_2_3_3": nd_ob, "fig3_4": nd_ob, "fig3_9": nd_fa, "fig3_10": nd_fa,
                  "fig3_11": nd_cf, "fig3_12": nd_cf, "fig3_13": nd_cf, **{k: int(a["n_draws"]) for k, a in agg.items()}}
    figs = [figure(f["path"], f["caption"], n) for f, n in zip(figures, figure_draws(figures, step_draws))]
    write_section(
        section_json, stage="router", title="Chapter 3 — Robotic router formation", order=3,
        intro=("BER-based router formation (3.10-3.14, 3.36-3.38) with the gradient law (3.21) and the obstacle-constrained "
               "LP step (3.25-3.27, HiGHS), the Fiedler-eigenvalue baseline (3.29), the localized window search of 3.3.3 with "
               "each channel predictor of 3.1 on simulated channels, jitter, localization errors (3.5.1), and the power "
               "management results of 3.4 (Lemma 9 against a Clarabel solve of (3.49), Lemma 10, (3.54), (3.55-3.62), "
               "the optimal control (3.67-3.69)). Observation (tested in tests/test_router_objectives.py): the gamma "
               "approximation (3.36) is conservative and its error grows quickly with sigma and with the SNR (exact "
               "log-normal average by Gauss-Hermite quadrature as reference); at the sigma of the fitted channel "
               "(4.66 dB) and of Figs 3.5-3.6 (8-10 dB) it overstates the average BER of good links by orders of "
               "magnitude, which changes where the (3.37)/(3.38)-optimal routers go. Where this matters we also show "
               "the routers driven by the exact log-normal objective (3.31); the claims use the dissertation's (3.37)/(3.38)."),
        figures=figs, tables=tables,
        assumptions=[assumption(a["parameter"], a["value"], a["why"]) for a in assumptions],
    )


def router_assumptions(cfg: Mapping[str, Any]) -> list[dict]:
    """Every parameter the text of ch. 3 omits, with the value used (from the stage config) and why."""
    w = cfg["window"]["common"]
    ob, fa = cfg["obstacles"], cfg["fading_obstacles"]
    return [
        {"parameter": "M-QAM constellation", "value": cfg["M"], "why": "M = 4 (c = 0.5) is the value of Remarks 4/6 and Fig. 3.12."},
        {"parameter": "LP velocity bound (3.26)-(3.27)", "value": "|v_ik| <= kappa |dJ/dq_ik|",
         "why": "(3.26)-(3.27) alone are unbounded; this box returns exactly the gradient law (3.21) when no wall is active."},
        {"parameter": "step integration", "value": f"forward Euler, fastest router moves <= max_step_m; step halved until J does not decrease",
         "why": "the text gives the continuous-time law only; the halving makes the discrete flow monotone."},
        {"parameter": "wall activation distance", "value": "2 x max_step_m",
         "why": "constraint (3.25) is applied to the walls a router is near; the distance is not given."},
        {"parameter": "obstacle layout Figs 3.2-3.4", "value": {"env": ob["env"], "tx_m": ob["tx_m"], "rx_m": ob["rx_m"], "routers0_m": ob["routers0_m"]},
         "why": "the figure shows obstacles but gives no coordinates; TX-RX 50 m with two walled rectangles; start connected for r-bar = 35.4 m."},
        {"parameter": "multihop route of the Fiedler configuration", "value": "relay order with the lowest end-to-end BER at the final configuration",
         "why": "lambda_2 ignores the route; the best order is the most favourable one for the baseline."},
        {"parameter": "end-to-end BER in Figs 3.2-3.4", "value": "cut-off SNR (3.28) for both approaches",
         "why": "the comparison of 3.2.3 is set up with the cut-off model."},
        {"parameter": "layout Figs 3.9-3.10", "value": {"env": fa["env"], "tx_m": fa["tx_m"], "rx_m": fa["rx_m"], "routers0_m": fa["routers0_m"],
                                                        "routers0_three_m": fa["routers0_three_m"]},
         "why": "an L-shaped corridor (basement-like) of our choosing; the start positions are spread along it so links start in the concave region (Remark 6)."},
        {"parameter": "average BER in Figs 3.9-3.10", "value": "exact log-normal average over independent links, sigma^2 = xi^2 + rho^2 = 21.67 dB^2",
         "why": "beta-hat = 1.2 m is short compared with the hops; links treated as independent as in (3.36). The routers optimise (3.38) (gamma approximation); the exact log-normal objective (3.31) is shown as well."},
        {"parameter": "alpha_SNR,PL of Figs 3.5-3.7, 3.16", "value": f"{w['alpha_snr_db']} dB",
         "why": "not given; the fitted value 3320 (35.21 dB) of 3.3.3 is used; the simulated CNR is taken as the SNR (transmit power included)."},
        {"parameter": "workspace, TX/RX of Figs 3.5-3.7, 3.16", "value": {"extent_m": w["extent_m"], "tx_m": w["tx_m"], "rx_m": w["rx_m"]},
         "why": "40 x 40 m as in the text; TX and RX positions are not given."},
        {"parameter": "grid / robot step", "value": f"{w['step_m']} m", "why": "the step of Fig. 3.16 (0.4 m); the window search moves one cell per step."},
        {"parameter": "window search rule", "value": "move one cell (8-neighbourhood) towards the best cell of the window; stop when the current cell is the best",
         "why": "3.3.3 describes the search only in words."},
        {"parameter": "Fig. 3.6 window sizes", "value": "8 x 8 m and 16 x 16 m", "why": "the text says 'two different window sizes'."},
        {"parameter": "Rician multipath dB variance", "value": "from K_ric (exact quadrature)", "why": "the simulator of commaware.channel; rho^2 follows from K."},
        {"parameter": "channel estimation", "value": "Lemma 1 fit from the 5 % a priori samples of each link (TX and RX), then Lemma 2",
         "why": "3.3.3: the router estimates the parameters from the samples."},
        {"parameter": "jitter", "value": "measure the true CNR (with multipath) of both links at every cell of the 1.6 x 1.6 m square and move to the best",
         "why": "3.1 describes the jitter strategy only in words."},
        {"parameter": "localization error", "value": "zero-mean Gaussian per axis on the final position, snapped to the grid",
         "why": "3.5.1 models it as additive zero-mean Gaussian noise; where it enters is not stated."},
        {"parameter": "Monte Carlo sizes", "value": {"n_draws": cfg["window"]["n_draws"], "n_starts": w["n_starts"], "max_steps": w["max_steps"]},
         "why": "default-config sizes (paper scale: 100 draws x 20 starts in config/paper.yaml); random start cells uniform on the grid."},
        {"parameter": "Fig. 3.12 axes", "value": cfg["closed_forms"]["fig312_spec"], "why": "one router, n_PL = 2, c = 0.5 as in the text; the sigma ranges are ours."},
        {"parameter": "Fig. 3.13 geometry", "value": {k: cfg["closed_forms"]["fig313_spec"][k] for k in ("tx_m", "rx_m", "routers0_m")},
         "why": "the text gives M, p_b,th, alpha_PL, T and varpi of the two cases, not the positions."},
        {"parameter": "Remark 6 sigma", "value": "sqrt(11.68 + 9.99) = 4.655 dB (4.66 in the text)",
         "why": "the threshold moves by 0.2 dB between 4.655 and 4.66, hence the 0.25 dB band of the claim."},
    ]
