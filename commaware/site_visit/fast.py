"""Exact fast solution of (5.26): branch and bound over visiting orders (ch. 5.2).

For a fixed visiting order, final route and final acceptable index, (5.26) is the LP of
:mod:`.order_lp` (Theorem 6.1 fixes tau_mo = l/v_max). The orders are searched depth
first; each partial order is pruned with a Lagrangian lower bound that is *additive over
the legs*, so that the best completion of a partial order is an exact Held-Karp table:

relax the demand row (price lambda >= 0) and the stop-time budget (price mu), drop the
causality rows. A sub-route of duration tau with channel w = E{1/Upsilon}/K then
contributes tau * g(w, lambda), g = min(0, min_l (w (2^{R^l}-1) - lambda R^l)), and the
dual is bounded whenever mu >= -g on every sub-route a stop may use. Taking mu(lambda) =
max over *all* sub-routes of the instance of -g gives, for every order,

    J_order >= lambda Q/B - mu T + sum_{legs} W_leg(lambda) + F_final(lambda),
    W_leg = sum_{h in leg} kappa_M l_h + (l_h / v_max) (g_h + mu) >= 0,

a weak-duality bound (valid for any lambda). Several lambda values are used at once (the
bound is their maximum): the maximiser of the root bound (golden section, the root bound
is concave in lambda) and the bit prices of the incumbent LPs. Leaves that survive are
filtered with the exact causality-free value of the order (:func:`relaxed_order_bound`)
before their LP is solved. Pruning uses ``bound >= incumbent (1 - rel_gap)``, so the
returned solution is optimal to ``rel_gap`` (default 1e-6) of (5.26).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .order_lp import OrderLPResult, relaxed_order_bound, solve_order_lp
from .problem import SiteVisitProblem, Trajectory, trajectory

__all__ = ["SiteVisitSolution", "solve_site_visit", "lagrangian_tables", "evaluate_order"]


@dataclasses.dataclass(frozen=True)
class SiteVisitSolution:
    """A solution of (5.26) on one trajectory.

    ``order``: visited nodes (0 first); ``final_route``/``final_pos``: chosen L_{i,j} and
    acceptable position N_k; ``trajectory``; per-sub-route ``t_tr`` (H, n_r + 1), ``t_st``;
    energies in J; ``status``, ``gap`` (proven relative gap), ``lower_bound`` (J),
    ``solve_time_s``, ``method`` and counters (``n_lp``, ``n_nodes``).
    """

    order: tuple
    final_route: int
    final_pos: int
    trajectory: Trajectory
    t_tr: np.ndarray
    t_st: np.ndarray
    energy_j: float
    comm_energy_j: float
    motion_energy_j: float
    status: str
    gap: float
    lower_bound: float
    solve_time_s: float
    method: str
    n_lp: int = 0
    n_nodes: int = 0

    @property
    def length_m(self) -> float:
        return self.trajectory.length_m

    def summary(self) -> dict:
        return {"order": list(self.order), "final_route": self.final_route, "final_pos": self.final_pos,
                "length_m": self.length_m, "poi_length_m": self.trajectory.poi_length_m,
                "final_length_m": self.trajectory.final_length_m, "energy_j": self.energy_j,
                "comm_energy_j": self.comm_energy_j, "motion_energy_j": self.motion_energy_j,
                "status": self.status, "gap": self.gap, "lower_bound_j": self.lower_bound,
                "solve_time_s": self.solve_time_s, "method": self.method, "n_lp": self.n_lp,
                "n_nodes": self.n_nodes}


def evaluate_order(p: SiteVisitProblem, order, final_route: int = 0, final_pos: int | None = None
                   ) -> tuple[Trajectory, OrderLPResult]:
    """Best (trajectory, LP result) of a fixed order; ``final_pos=None`` tries every acceptable
    index of the final route."""
    fr = p.finals[order[-1]][final_route]
    poss = range(fr.n_acpt.size) if final_pos is None else [final_pos]
    best = None
    for k in poss:
        tr = trajectory(p, order, final_route, k)
        res = solve_order_lp(p, tr)
        if best is None or res.energy_j < best[1].energy_j:
            best = (tr, res)
    return best


def _g(w: np.ndarray, lam: float, r: np.ndarray) -> np.ndarray:
    c = np.exp2(r[1:]) - 1.0
    return np.minimum(0.0, np.min(w[:, None] * c[None, :] - lam * r[1:][None, :], axis=1))


def lagrangian_tables(p: SiteVisitProblem, lam: float):
    """Leg weights W (m, m), final weights F[i][j] (per acceptable index) and the constant
    lambda Q/B - mu T of the additive Lagrangian bound (module docstring)."""
    r, v, km = p.comm.r, p.motion.v_max, p.motion.kappa_m
    gmin = 0.0
    for e in p.edges.values():
        gmin = min(gmin, float(_g(e.einv / p.comm.k, lam, r).min()))
    for fl in p.finals:
        for fr in fl:
            last = int(fr.n_acpt[-1])
            gmin = min(gmin, float(_g(fr.einv[: last + 1] / p.comm.k, lam, r).min()))
    mu = -gmin
    W = np.full((p.m, p.m), np.inf)
    for (i, j), e in p.edges.items():
        g = _g(e.einv / p.comm.k, lam, r)
        W[i, j] = float(np.sum(km * e.d_m + e.d_m / v * (g + mu)))
    F = []
    for fl in p.finals:
        row = []
        for fr in fl:
            g = _g(fr.einv / p.comm.k, lam, r)
            per = km * fr.d_m + fr.d_m / v * (g + mu)
            cum = np.concatenate([[0.0], np.cumsum(per)])
            row.append(cum[fr.n_acpt])  # motion up to (not through) N_k
        F.append(row)
    const = lam * p.q_tot_norm - mu * p.t_tot_s
    return W, F, const


def _held_karp(W: np.ndarray, f: np.ndarray) -> np.ndarray:
    """C[S, v]: min weight of a path from node v through all POIs in bit-set S (POI u = bit u-1),
    then the final weight f[last]."""
    m = W.shape[0]
    n = m - 1
    C = np.full((1 << n, m), np.inf)
    C[0, :] = f
    bits = [np.array([u for u in range(n) if (S >> u) & 1], dtype=int) for S in range(1 << n)]
    for S in range(1, 1 << n):
        b = bits[S]
        nodes = b + 1
        sub = S ^ (1 << b)
        C[S, :] = np.min(W[:, nodes] + C[sub, nodes][None, :], axis=1)
    return C


def solve_site_visit(p: SiteVisitProblem, rel_gap: float = 1e-6, max_lambdas: int = 6,
                     time_limit_s: float = 600.0) -> SiteVisitSolution:
    """Solve (5.26) exactly by branch and bound over visiting orders (module docstring)."""
    t0 = time.perf_counter()
    m = p.m
    n = m - 1
    if n > 16:
        raise ValueError(f"xy_m: {n} POIs is beyond the exact order search (<= 16)")
    L = p.length_matrix()
    fl_len = np.array([min(fr.d_m[: int(fr.n_acpt[0])].sum() for fr in fl) for fl in p.finals])
    Clen = _held_karp(np.where(np.isfinite(L), L, np.inf), np.zeros(m))
    vt = p.motion.v_max * p.t_tot_s

    tables: list = []  # (lam, W, F, fmin, C, const)

    def add_lambda(lam):
        if any(abs(lam - t[0]) <= 1e-9 * max(1.0, abs(lam)) for t in tables):
            return
        W, F, const = lagrangian_tables(p, lam)
        fmin = np.array([min(float(np.min(x)) for x in row) for row in F])
        C = _held_karp(W, fmin)
        tables.append((lam, W, F, fmin, C, const))

    def root_bound(lam):
        W, F, const = lagrangian_tables(p, lam)
        fmin = np.array([min(float(np.min(x)) for x in row) for row in F])
        return _held_karp(W, fmin)[(1 << n) - 1, 0] + const

    # lambda range: up to the largest marginal cost per bit anywhere
    a_max = float(np.max(np.diff(np.exp2(p.comm.r)) / np.diff(p.comm.r)))
    w_all = np.concatenate([e.einv for e in p.edges.values()] + [fr.einv for fl in p.finals for fr in fl]) / p.comm.k
    lo, hi = 0.0, float(w_all.min() * a_max * 4.0)
    # golden section on log-lambda (bound is concave in lambda)
    gr = (math.sqrt(5) - 1) / 2
    a_, b_ = math.log(max(hi * 1e-6, 1e-300)), math.log(hi)
    x1, x2 = b_ - gr * (b_ - a_), a_ + gr * (b_ - a_)
    f1, f2 = root_bound(math.exp(x1)), root_bound(math.exp(x2))
    for _ in range(24):
        if f1 < f2:
            a_, x1, f1 = x1, x2, f2
            x2 = a_ + gr * (b_ - a_)
            f2 = root_bound(math.exp(x2))
        else:
            b_, x2, f2 = x2, x1, f1
            x1 = b_ - gr * (b_ - a_)
            f1 = root_bound(math.exp(x1))
    add_lambda(math.exp(x1 if f1 >= f2 else x2))
    add_lambda(lo)

    best = {"energy": math.inf, "tr": None, "res": None}
    stats = {"lp": 0, "nodes": 0, "pruned_bound": math.inf}
    full = (1 << n) - 1

    def bound_at(v, S, prefix):
        return max(prefix[t] + tab[4][S, v] + tab[5] for t, tab in enumerate(tables))

    def thresh():
        return best["energy"] - rel_gap * abs(best["energy"]) if math.isfinite(best["energy"]) else math.inf

    def record_pruned(b):
        stats["pruned_bound"] = min(stats["pruned_bound"], b)

    def leaf(order, prefix):
        v = order[-1]
        cands = []
        for j, fr in enumerate(p.finals[v]):
            for k in range(fr.n_acpt.size):
                b = max(prefix[t] + tab[2][v][j][k] + tab[5] for t, tab in enumerate(tables))
                cands.append((b, j, k))
        cands.sort()
        for b, j, k in cands:
            if b >= thresh():
                record_pruned(b)
                continue
            tr = trajectory(p, order, j, k)
            rb = relaxed_order_bound(p, tr)
            if rb >= thresh():
                record_pruned(rb)
                continue
            res = solve_order_lp(p, tr)
            stats["lp"] += 1
            if res.status != "optimal" and res.status != "infeasible_time" and res.status != "Infeasible":
                raise RuntimeError(f"fixed-order LP of {order} ended with status {res.status}")
            if res.energy_j < best["energy"]:
                best.update(energy=res.energy_j, tr=tr, res=res)
                if len(tables) < max_lambdas and math.isfinite(res.bit_price):
                    add_lambda(res.bit_price)
                    prefix.extend(_prefix_for(order, len(tables) - 1))

    prefix_cache = {}

    def _prefix_for(order, t):
        W = tables[t][1]
        return [float(sum(W[order[r], order[r + 1]] for r in range(len(order) - 1)))]

    def dfs(order, S, prefix, length):
        stats["nodes"] += 1
        if time.perf_counter() - t0 > time_limit_s:
            raise TimeoutError
        v = order[-1]
        # prefix may lag behind newly added tables: extend it
        while len(prefix) < len(tables):
            prefix.extend(_prefix_for(order, len(prefix)))
        if length + Clen[S, v] + fl_len[v] * 0 > vt + 1e-9:
            return
        b = bound_at(v, S, prefix)
        if b >= thresh():
            record_pruned(b)
            return
        if S == 0:
            leaf(order, prefix)
            return
        t_main = tables[0]
        kids = [u for u in range(1, m) if (S >> (u - 1)) & 1]
        kids.sort(key=lambda u: t_main[1][v, u] + t_main[4][S ^ (1 << (u - 1)), u])
        for u in kids:
            while len(prefix) < len(tables):
                prefix.extend(_prefix_for(order, len(prefix)))
            new_prefix = [prefix[t] + tables[t][1][v, u] for t in range(len(tables))]
            dfs(order + (u,), S ^ (1 << (u - 1)), new_prefix, length + L[v, u])

    status = "optimal"
    try:
        dfs((0,), full, [0.0] * len(tables), 0.0)
    except TimeoutError:
        status = "time_limit"
    if best["tr"] is None:
        raise ValueError("t_tot_s: no visiting order fits in the time budget (or the demand is too high)")
    inc = best["energy"]
    lb = min(inc, stats["pruned_bound"]) if status == "optimal" else -math.inf
    gap = max(0.0, (inc - lb) / max(abs(inc), 1e-12)) if math.isfinite(lb) else math.inf
    res, tr = best["res"], best["tr"]
    return SiteVisitSolution(tr.order, tr.final_route, tr.final_pos, tr, res.t_tr, res.t_st, res.energy_j,
                             res.comm_energy_j, res.motion_energy_j, status, gap, lb,
                             time.perf_counter() - t0, "order_branch_and_bound", stats["lp"], stats["nodes"])
