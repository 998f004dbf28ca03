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

__all__ = ["causal_lagrangian_bound", "best_causal_bound", "chain_greedy", "causal_bound_all_k", "truncate_trajectory",
           "prune_positions"]


def causal_lagrangian_bound(p: SiteVisitProblem, tr: Trajectory, mu: float) -> tuple[float, float]:
    """L(mu) of the module docstring (J, including the motion energy kappa_M L) and the
    subgradient sum_h s_h(mu) - S of the greedy solution. ``inf`` if even the relaxation
    cannot send the demand (then the LP is infeasible too)."""
    return _lagrangian(p, tr, mu, tr.length_m, stop_candidates(tr))


def causal_bound_all_k(p: SiteVisitProblem, tr_full: Trajectory, k_min: int, mu: float) -> float:
    """One lower bound valid for the fixed-order LP of every final position k in k_min..K of
    the order and final route of ``tr_full`` (built with position K).

    Relaxation of position k's LP: the pieces of ``tr_full`` are a superset of those of k (the
    final sub-routes up to N_K, and sub-route N_k keeps its motion time d/v_max instead of 0),
    stops are allowed on every stop sub-route of ``tr_full`` (a superset), and the slack and
    the motion energy are those of the shortest trajectory (k_min): S_{k_min} >= S_k and
    kappa_M L_{k_min} <= kappa_M L_k. With s_h <= S_{k_min} and the price mu on
    sum_h s_h <= S_{k_min}, the greedy value minus mu S_{k_min} is <= L_k(mu) <= LP_k."""
    fr = p.finals[tr_full.order[-1]][tr_full.final_route]
    length = tr_full.poi_length_m + float(fr.d_m[: int(fr.n_acpt[k_min])].sum())
    return _lagrangian(p, tr_full, mu, length, np.flatnonzero(tr_full.stop_ok))[0]


def _lagrangian(p: SiteVisitProblem, tr: Trajectory, mu: float, length_m: float, hs: np.ndarray
                ) -> tuple[float, float]:
    mu = max(float(mu), 0.0)
    r = p.comm.r
    c = p.comm.c
    v = p.motion.v_max
    slack = p.t_tot_s - length_m / v
    motion = p.motion.kappa_m * length_m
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
    res = np.append(qcum, p.q_tot_norm)
    order = np.argsort(mc, kind="stable")
    fill = chain_greedy(cap[order], pl[order], res)
    if fill is None:
        return math.inf, 0.0
    kd = kind[order]
    first = kd > 0
    s_used = float(np.sum(fill[first] / kd[first]))
    return float(fill @ mc[order]) - mu * slack + motion, s_used - slack


def chain_greedy(cap: np.ndarray, g: np.ndarray, res: np.ndarray, rtol: float = 1e-12) -> np.ndarray | None:
    """Greedy fill of pieces (already sorted by marginal cost) under the chain of constraints
    sum_{pieces with g <= r} fill <= res[r] (r = 0..n; the last row is the demand, filled exactly).

    Returns the fill per piece, or None if the demand cannot be met. Each piece is filled to
    min(capacity, least residual of the rows containing it); once a row is tight it blocks
    every later piece with g <= r, so the greedy has at most n + 1 events: between events all
    live pieces are filled full, found at once with cumulative sums (vectorised, exact)."""
    cap = np.asarray(cap, dtype=float)
    g = np.asarray(g, dtype=int)
    res = np.array(res, dtype=float)
    n1 = res.size
    P = cap.size
    fill = np.zeros(P)
    tol = rtol * max(1.0, float(res[-1]))
    inrow_all = (g[None, :] <= np.arange(n1)[:, None]) * cap[None, :]  # (n1, P): capacity counted in row r
    blocked = -1  # pieces with g <= blocked are dead (a row r >= g is tight)
    pos = 0
    while pos < P and res[-1] > tol:
        live = g[pos:] > blocked
        c = np.where(live, cap[pos:], 0.0)
        U = np.cumsum(inrow_all[:, pos:] * live[None, :], axis=1)
        over = U > res[:, None]
        anyo = over.any(axis=1)
        t = int(np.where(anyo, over.argmax(axis=1), P - pos).min())  # first piece overflowing a row
        fill[pos: pos + t] = c[:t]
        if t > 0:
            res = res - U[:, t - 1]
        if t == P - pos:
            pos = P
            break
        k = pos + t
        gk = int(g[k])
        room = res[gk:]
        r_tight = gk + int(np.argmin(room))
        x = max(0.0, min(float(cap[k]), float(room.min())))
        fill[k] = x
        res[gk:] -= x
        blocked = max(blocked, r_tight)
        pos = k + 1
    if res[-1] > tol * 1e3:
        return None
    return fill


def best_causal_bound(p: SiteVisitProblem, tr: Trajectory, mus, target: float, n_bisect: int = 3) -> float:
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


def truncate_trajectory(p: SiteVisitProblem, tr_full: Trajectory, k: int) -> Trajectory:
    """The trajectory of the same order and final route stopping at final position ``k`` <=
    ``tr_full.final_pos``, cut out of ``tr_full`` (equal to :func:`.problem.trajectory`)."""
    fr = p.finals[tr_full.order[-1]][tr_full.final_route]
    if not 0 <= k <= tr_full.final_pos:
        raise ValueError(f"final_pos: must be in [0, {tr_full.final_pos}]")
    hl = int(tr_full.leg_end[-1]) + 1 if tr_full.leg_end.size else 0
    nk = int(fr.n_acpt[k])
    end = hl + nk + 1
    d = tr_full.d_m[:end].copy()
    d[-1] = 0.0  # the final stop sub-route is reached, not traversed
    tau = tr_full.tau_mo_s[:end].copy()
    tau[-1] = 0.0
    stop_ok = tr_full.stop_ok[:end].copy()
    fin = np.zeros(nk + 1, dtype=bool)
    fin[fr.n_acpt[: k + 1]] = True
    stop_ok[hl:] = fin
    return Trajectory(tr_full.order, tr_full.final_route, int(k), d, tr_full.einv[:end], tau, tr_full.starts[:end],
                      tr_full.ends[:end], tr_full.edge_of[:end], tr_full.leg_end, stop_ok, tr_full.poi_length_m,
                      float(fr.d_m[:nk].sum()))


def prune_positions(p: SiteVisitProblem, tr_full: Trajectory, ks, mus, thresh: float) -> tuple[list, float]:
    """Final positions of ``ks`` (sorted) that the range bounds of :func:`causal_bound_all_k`
    (range k_min..k_max, on the trajectory cut at k_max) cannot prune at ``thresh``, and the
    least bound among the pruned ranges (for the proven gap; ``inf`` if none was pruned).
    Ranges are halved until they are pruned or single."""
    keep, least = [], math.inf
    stack = [list(ks)]
    while stack:
        rng = stack.pop()
        tr = truncate_trajectory(p, tr_full, rng[-1])
        b = -math.inf
        for mu in mus:
            b = max(b, causal_bound_all_k(p, tr, rng[0], mu))
            if b >= thresh:
                break
        if b >= thresh:
            least = min(least, b)
        elif len(rng) == 1:
            keep.append(rng[0])
        else:
            h = len(rng) // 2
            stack += [rng[h:], rng[:h]]
    return sorted(keep), least
