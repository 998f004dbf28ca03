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
from .section import figure_draws, router_assumptions, write_claims_and_report  # noqa: F401  (the claims script's edge)

log = logging.getLogger(__name__)

__all__ = [
    "run_obstacles",
    "run_fading_obstacles",
    "run_closed_forms",
    "run_mc_draw",
    "aggregate_mc",
    "run_profile",
    "flow_status",
    "write_claims_and_report",
    "router_assumptions",
    "figure_draws",
    "window_experiment",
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


def flow_status(tr: FM.Trajectory) -> dict[str, Any]:
    """Solve status of one gradient flow: it counts as *solved* only if every LP
    step (3.26)–(3.27) was optimal and the flow stopped because its step fell below the tolerance
    (converged), not because an LP failed or ``n_steps`` ran out. Its final positions are used by
    the claims either way, so this status travels with them."""
    lp_failures = int(np.sum(tr.lp_status != 0))
    return {"converged": bool(tr.converged), "lp_failures": lp_failures, "steps": int(tr.positions.shape[0] - 1),
            "solved": bool(tr.converged and lp_failures == 0)}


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
        "flows": {"ours": flow_status(ours), "fiedler": flow_status(fied)},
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


def _fading_case(e, q0, fp, ber, alpha_snr, n_pl, c, sigma, n_steps, max_step_m):
    """Gamma-driven (3.38), exact-objective (3.31) and Fiedler (3.29) flows from ``q0``; BER along each."""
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
    res = {
        "ber_ours_final": float(b_o[-1]),
        "ber_fiedler_final": float(b_f[-1]),
        "ber_ours_lognormal_objective_final": float(b_x[-1]),
        "gamma_ber_ours_final": float(-np.expm1(O.chain_objective(ours.final, alpha_snr, n_pl, c, sigma))),
        "fiedler_min_router_separation_m": min_sep,
        "fiedler_relay_order": order_f,
        "max_hop_ours_m": float(O.link_distances(ours.final).max()),
        "max_hop_lognormal_objective_m": float(O.link_distances(exact.final).max()),
        "converged": [bool(ours.converged), bool(fied.converged), bool(exact.converged)],
        "flows": {"ours": flow_status(ours), "fiedler": flow_status(fied), "lognormal_objective": flow_status(exact)},
        "final_ours_m": ours.final,
        "final_fiedler_m": fied.final,
        "final_lognormal_objective_m": exact.final,
    }
    return res, (ours, fied, exact, b_o, b_f, b_x)


def _three_panels(axes, e, tx_m, rx_m, run, titles):
    ours, fied, exact = run[:3]
    for ax, tr, ttl in zip(axes, (ours, exact, fied), titles):
        _draw_env(ax, e, tx_m, rx_m)
        _plot_traj(ax, tr.positions, ttl)


def run_fading_obstacles(out_json, fig_traj, fig_ber, fig_three, *, M, env, tx_m, rx_m, routers0_m, routers0_three_m,
                         alpha_snr, n_pl, xi2_db, rho2_db, r_sat_m, r_cut_m, n_steps, max_step_m, layout2):
    """Figs 3.9–3.10 and footnote 3: Prob PL (3.38) vs Fiedler with the fitted channel of 3.3.3.

    The routers plan with the Probabilistic Path Loss predictor, σ² = ξ̂² + ρ̂² (3.4). The
    reported average BER is the exact log-normal average over independent links (3.32) at
    each configuration (Gauss–Hermite), not the gamma approximation the routers optimise.
    Layout 1 (``env``) runs four and three routers; ``layout2`` (a second obstacle layout:
    ``env``, ``tx_m``, ``rx_m``, ``routers0_three_m``) runs the footnote's three routers. On
    both, the gamma-driven, the exact-objective (3.31) and the Fiedler routers are shown
    (``fig_traj``: four routers, layout 1; ``fig_three``: three routers, both layouts).
    """
    plt = _plt()
    c = O.c_of_m(M)
    sigma = math.sqrt(xi2_db + rho2_db)
    fp = FiedlerParams(r_sat_m=r_sat_m, r_cut_m=r_cut_m, n_pl=n_pl, alpha_snr=alpha_snr)

    def ber(q):
        return _ln_ber(q, alpha_snr, n_pl, sigma, c)

    # exact log-normal average (Gauss–Hermite) and deterministic gradient flows: no channel realisation is drawn
    res: dict[str, Any] = {"sigma_db": sigma, "n_draws": 0}
    runs = {}
    e = _env(env)
    e2 = _env(layout2["env"])
    cases = (("four", e, tx_m, rx_m, routers0_m), ("three", e, tx_m, rx_m, routers0_three_m),
             ("three_layout2", e2, layout2["tx_m"], layout2["rx_m"], layout2["routers0_three_m"]))
    for key, env_k, tx_k, rx_k, r0 in cases:
        q0 = np.vstack([tx_k, r0, rx_k]).astype(float)
        res[key], runs[key] = _fading_case(env_k, q0, fp, ber, alpha_snr, n_pl, c, sigma, n_steps, max_step_m)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    _three_panels(axes, e, tx_m, rx_m, runs["four"],
                  ("Fig. 3.9 (left): Prob PL, objective (3.38) (gamma)", "Prob PL, exact log-normal objective (3.31)",
                   "Fig. 3.9 (right): maximising the Fiedler eigenvalue"))
    cio.save_figure(fig, fig_traj)
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))  # footnote 3: three routers on both layouts
    for row, (key, env_k, tx_k, rx_k, _) in zip(axes, cases[1:]):
        lay = "layout 2" if key.endswith("layout2") else "layout 1"
        _three_panels(row, env_k, tx_k, rx_k, runs[key],
                      (f"{lay}, 3 routers: Prob PL, objective (3.38) (gamma)", f"{lay}: exact log-normal objective (3.31)",
                       f"{lay}: maximising the Fiedler eigenvalue"))
    cio.save_figure(fig, fig_three)
    fig, ax = plt.subplots(figsize=(5.8, 3.9))
    for key, ls in (("four", "-"), ("three", "--"), ("three_layout2", ":")):
        _, _, _, b_o, b_f, b_x = runs[key]
        n = max(b_o.size, b_f.size, b_x.size)
        lab = key.replace("_", ", ").replace("layout2", "layout 2")
        ax.semilogy(_pad(b_o, n), ls, color="C0", label=f"Prob PL (3.38), {lab}")
        ax.semilogy(_pad(b_x, n), ls, color="C2", label=f"Prob PL exact (3.31), {lab}")
        ax.semilogy(_pad(b_f, n), ls, color="C1", label=f"Fiedler, {lab}")
    ax.set_xlabel("step")
    ax.set_ylabel("average end-to-end BER")
    ax.set_title("Fig. 3.10 (log-normal average, fitted channel of 3.3.3)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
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
    res["lemma9"] = {"max_rel_err": float(max(errs)), "cases": cases,
                     "n_optimal": int(sum(cs["status"] == "optimal" for cs in cases)), "n_cases": len(cases)}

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
    off, dev, flows56 = [], [], []
    for _ in range(int(lemma56_spec["n_runs"])):
        nr = int(lemma56_spec["n_routers"])
        q0 = np.vstack([[0.0, 0.0], rng.uniform(-0.3 * D, 1.3 * D, size=(nr, 2)), [D, 0.0]])
        tr = FM.simulate_formation(q0, env, lambda q: O.chain_objective(q, lemma56_spec["alpha_snr"], 2.0, c),
                                   lambda q: O.chain_gradient(q, lemma56_spec["alpha_snr"], 2.0, c),
                                   n_steps=int(lemma56_spec["n_steps"]), max_step_m=0.5, tol_m=1e-6)
        flows56.append(flow_status(tr))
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
    flow_u = flow_status(tr)
    d_u = O.link_distances(tr.final)
    order_ok = bool(np.all(np.argsort(d_u, kind="stable") == np.argsort(alpha_u, kind="stable")))
    res["lemma5_max_offset_m"] = float(max(off))
    res["lemma5_flows"] = flows56
    res["lemma6_unequal_flow"] = flow_u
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


def window_experiment(spec: Mapping[str, Any], common: Mapping[str, Any]) -> WindowExperiment:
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
    exp = window_experiment(spec, common)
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
    for draws in by_exp.values():  # draw order, so that per-draw lists of two strategies pair up
        draws.sort(key=lambda d: int(d["draw"]))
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
                    # per draw (in draw order): the average final BER over the starts, the unit of the paired claims
                    "ber_final_per_draw": finals,
                    "draws": [int(d["draw"]) for d in draws],
                    # window searches that stopped at a window optimum (the others used all max_steps)
                    "searches_converged": int(sum(int(np.sum(d["converged"][name])) for d in draws)),
                    "searches": int(sum(len(d["converged"][name]) for d in draws)),
                }
                if s.get("jitter_m"):
                    es["strategies"][name]["jitter_moved"] = int(sum(int(np.sum(d["jitter_moved"][name])) for d in draws))
                label = s.get("label") or _STRATEGY_LABELS[s["predictor"]] + f", {s['window_m']:g} m window" + (
                    f" + jitter {s['jitter_m']:g} m" if s.get("jitter_m") else "") + (
                    " (exact log-normal objective)" if s.get("law") == "lognormal" else "")
                steps = np.arange(mean_path.size)
                ax.semilogy(steps, mean_path, color=f"C{j}", ls=":" if s.get("law") == "lognormal" else "-", label=label)
                ax.fill_between(steps, q25, q75, color=f"C{j}", alpha=0.15)
        es["fit_tx_mean"] = {p: float(np.mean([d["fit_tx"][p] for d in draws])) for p in draws[0]["fit_tx"]}
        es["fit_rx_mean"] = {p: float(np.mean([d["fit_rx"][p] for d in draws])) for p in draws[0]["fit_rx"]}
        # sigma-hat of the Prob PL predictor (3.4) per draw and link: sqrt(xi-hat^2 + rho-hat^2)
        es["sigma_prob_pl_db"] = [[float(math.sqrt(d[k]["xi2_db"] + d[k]["rho2_db"])) for k in ("fit_tx", "fit_rx")]
                                  for d in draws]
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


def run_profile(out_json, fig_path, *, fig35_json, experiment: str, common: Mapping[str, Any]):
    """Expected end-to-end BER along the TX–RX segment at the channel the Fig. 3.5 routers estimated
    (mean over draws of Lemma 1's α̂, n̂ and σ̂ = sqrt(ξ̂² + ρ̂²) of both links), :mod:`.profile`."""
    from .profile import segment_profile

    agg = cio.read_json(fig35_json)
    if experiment not in agg["experiments"]:
        raise ValueError(f"{fig35_json}: experiment {experiment!r} not found (have {sorted(agg['experiments'])})")
    es = agg["experiments"][experiment]
    fit = {k: 0.5 * (es["fit_tx_mean"][k] + es["fit_rx_mean"][k]) for k in ("alpha_db", "n_pl")}
    sig = np.asarray(es["sigma_prob_pl_db"], dtype=float)
    D = float(np.hypot(*(np.asarray(common["rx_m"], float) - np.asarray(common["tx_m"], float))))
    prof = segment_profile(fit["alpha_db"], fit["n_pl"], float(sig.mean()), D, int(common["M"]))
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.8, 3.9))
    labels = {"det_pl": "Det PL (3.14), sigma = 0", "prob_pl_gamma": f"Prob PL (3.37), sigma-hat = {prof.sigma_db:.2f} dB",
              "prob_pl_lognormal": f"exact log-normal (3.31), sigma-hat = {prof.sigma_db:.2f} dB"}
    for k, v in prof.curves.items():
        ax.semilogy(prof.t * D, v, label=f"{labels[k]} ({prof.range_decades[k]:.2f} decades)")
    ax.set_xlabel("router distance from the TX along the TX-RX segment (m)")
    ax.set_ylabel("expected end-to-end BER")
    ax.set_title(f"Fig. 3.5 mechanism: objectives along the segment (alpha-hat {fit['alpha_db']:.2f} dB, "
                 f"n-hat {fit['n_pl']:.2f}, {es['n_draws']} draws)", fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    cio.save_figure(fig, fig_path)
    cio.write_json(out_json, {
        "experiment": experiment, "alpha_db_hat": fit["alpha_db"], "n_pl_hat": fit["n_pl"], "D_m": D,
        "sigma_hat_db_mean": prof.sigma_db, "sigma_hat_db_min": float(sig.min()), "sigma_hat_db_max": float(sig.max()),
        "lemma7_sigma_bound_db": prof.lemma7_sigma_bound_db, "range_decades": prof.range_decades, "t_best": prof.t_best,
        "t": prof.t, "curves": prof.curves, "n_draws": int(es["n_draws"]),
    })


