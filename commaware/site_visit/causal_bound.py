"""A causality-aware lower bound on the fixed-order LP of (5.26), by polymatroid greedy.

The fixed-order LP of :mod:`.order_lp` (order, final route and N_k fixed, Theorem 6.1:
tau_mo = l/v_max) is

    min  sum_h w_h sum_l c_l t_{h,l}           (w_h = E{1/Upsilon_h}/K, c_l = 2^{R^l} - 1)
    s.t. sum_l t_{h,l} <= tau_h + s_h,  s_h >= 0 only on the stop sub-routes,
         sum_h s_h <= S = T_tot - L / v_max,
         sum_h q_h >= Q_tot/B,   sum_{h in legs 0..r} q_h <= Qcum_r   (causality),
    with q_h = sum_l R^l t_{h,l}.

Price the stop budget with mu >= 0 and keep s_h <= S on every stop sub-route. For fixed mu
the time of sub-route h splits into two independent pools: the motion time tau_h (free)
and at most S seconds of stop time that cost mu each. The least cost of sending q bits/Hz
in one pool is convex piecewise linear in q (Lemma 20: J = max_l a_l q - b_l tau), whose
pieces are

- motion pool: capacity tau_h (R^{l+1} - R^l), marginal cost w_h a_l, a_l =
  (2^{R^{l+1}} - 2^{R^l}) / (R^{l+1} - R^l);
- stop pool: the lower convex hull of (0, 0) and (R^l, w_h c_l + mu), l >= 1, scaled by S
  (capacity S (R_b - R_a) on the hull segment a -> b, marginal cost its slope),

so the cost of sub-route h is the infimal convolution of the two pools (their pieces
merged). What is left is: minimise a linear cost over the pieces subject to piece
capacities, the causality rows (a chain of nested prefix sets) and the total demand. A
laminar family of capacity constraints defines a polymatroid, and a linear cost with
non-negative weights is minimised over a (truncated) polymatroid base by the greedy
algorithm (Edmonds 1970): take the pieces by increasing marginal cost, each as full as the
capacity and the tightest causality row containing it allow. Hence, for every mu >= 0,

    L(mu) = greedy(mu) - mu S + kappa_M L <= LP value (weak duality),

and max_mu L(mu) equals the LP value (strong LP duality; the relaxed row is the only
coupling). The branch and bound evaluates L at a few prices (from incumbent LP duals and a
short bisection on the subgradient sum_h s_h(mu) - S) to prune a leaf before its LP.
"""

from __future__ import annotations

import math

import numpy as np

from .order_lp import stop_candidates
from .problem import SiteVisitProblem, Trajectory

__all__ = ["causal_lagrangian_bound", "best_causal_bound"]


def causal_lagrangian_bound(p: SiteVisitProblem, tr: Trajectory, mu: float) -> tuple[float, float]:
    """L(mu) of the module docstring (J, including the motion energy kappa_M L) and the
    subgradient sum_h s_h(mu) - S of the greedy solution. ``inf`` if even the relaxation
    cannot send the demand (then the LP is infeasible too)."""
    mu = max(float(mu), 0.0)
    r = p.comm.r
    c = p.comm.c
    v = p.motion.v_max
    slack = p.t_tot_s - tr.length_m / v
    motion = p.motion.kappa_m * tr.length_m
    if slack < -1e-9:
        return math.inf, 0.0
    slack = max(slack, 0.0)
    H = tr.d_m.size
    n_legs = tr.leg_end.size
    w = tr.einv / p.comm.k
    dr = np.diff(r)
    a = np.diff(np.exp2(r)) / dr
    leg = np.where(tr.edge_of >= 0, tr.edge_of, n_legs).astype(int)
    # motion pieces
    mc = [(w[:, None] * a[None, :]).ravel()]
    cap = [(tr.tau_mo_s[:, None] * dr[None, :]).ravel()]
    pl = [np.repeat(leg, dr.size)]
    kind = [np.full(H * dr.size, -1.0)]  # -1: motion piece; else R of the first stop segment
    if slack > 0:
        hs = stop_candidates(tr)
        if hs.size:
            # stop-pool hull: 0 -> R^{l*} (l* = argmin_l (w c_l + mu)/R^l), then the consecutive
            # rates l* -> l*+1 -> ... (slopes w a_l, increasing since 2^R - 1 is convex in R)
            ws = w[hs]
            first = (ws[:, None] * c[None, 1:] + mu) / r[None, 1:]
            ls = np.argmin(first[:, ::-1], axis=1)
            ls = r.size - 1 - ls  # ties: the highest rate (the farther hull point)
            mc.append(first[np.arange(hs.size), ls - 1])
            cap.append(slack * r[ls])
            pl.append(leg[hs])
            kind.append(r[ls])
            nxt = np.arange(dr.size)[None, :] >= ls[:, None]  # motion-like segments l -> l+1 for l >= l*
            hh, ll = np.nonzero(nxt)
            mc.append(ws[hh] * a[ll])
            cap.append(slack * dr[ll])
            pl.append(leg[hs][hh])
            kind.append(np.zeros(hh.size))
    mc, cap, pl, kind = (np.concatenate(x) for x in (mc, cap, pl, kind))
    qcum = np.cumsum(p.q_norm[list(tr.order)])[:n_legs]
    res = [float(x) for x in qcum] + [p.q_tot_norm]
    order = np.argsort(mc, kind="stable")
    cost, s_used = 0.0, 0.0
    tol = 1e-12 * max(1.0, p.q_tot_norm)
    for g, cp, m_, kd in zip(pl[order].tolist(), cap[order].tolist(), mc[order].tolist(), kind[order].tolist()):
        room = min(res[g:])
        x = cp if cp < room else room
        if x <= 0.0:
            continue
        cost += x * m_
        for j in range(g, n_legs + 1):
            res[j] -= x
        if kd > 0.0:
            s_used += x / kd
        if res[n_legs] <= tol:
            break
    if res[n_legs] > tol * 1e3:
        return math.inf, 0.0
    return cost - mu * slack + motion, s_used - slack


def best_causal_bound(p: SiteVisitProblem, tr: Trajectory, mus, target: float, n_bisect: int = 6) -> float:
    """max of L(mu) over the prices ``mus`` and a short bisection on the subgradient; stops as
    soon as the bound reaches ``target`` (a valid lower bound on the LP in every case)."""
    best = -math.inf
    lo, hi = 0.0, math.inf
    for mu in mus:
        val, sub = causal_lagrangian_bound(p, tr, mu)
        best = max(best, val)
        if best >= target or not math.isfinite(val):
            return best
        if sub > 0:
            lo = max(lo, mu)
        else:
            hi = min(hi, mu)
    if not math.isfinite(hi):
        return best
    for _ in range(n_bisect):
        mu = 0.5 * (lo + hi)
        val, sub = causal_lagrangian_bound(p, tr, mu)
        best = max(best, val)
        if best >= target:
            break
        if sub > 0:
            lo = mu
        else:
            hi = mu
    return best
