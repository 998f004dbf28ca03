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
filtered with causality-aware Lagrangian bounds (:mod:`.causal_bound`: the stop budget priced
at the incumbents' stop duals, the rest solved exactly by a polymatroid greedy; first on ranges
of final positions, halved until pruned, then per position with a short bisection on the
price) and the exact causality-free value of the order (:func:`relaxed_order_bound`) before
their LP is solved. Pruning uses ``bound >= incumbent (1 - rel_gap)``, so the
returned solution is optimal to ``rel_gap`` (default 1e-6) of (5.26).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .causal_bound import best_causal_bound, prune_positions, truncate_trajectory
from .order_lp import (OrderLPResult, g_price, order_dual_bound, order_dual_bounds_all_k, relaxed_bounds_all_k,
                       relaxed_order_bound, solve_order_lp)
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
    t_mo: np.ndarray | None = None  # solver's motion times (plain MILP); None = l/v_max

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


def _suffix(nu: np.ndarray, n: int) -> np.ndarray:
    """pi_k = sum_{r >= k} nu_r for k = 0..n (pi_n = 0)."""
    nu_full = np.zeros(n)
    k = min(n, np.asarray(nu).size)
    nu_full[:k] = np.clip(np.asarray(nu, dtype=float)[:k], 0.0, None)
    return np.append(np.cumsum(nu_full[::-1])[::-1], 0.0)


class _Flat:
    """All E sub-routes of an instance concatenated (for vectorised leg weights)."""

    def __init__(self, p: SiteVisitProblem):
        self.arcs = sorted(p.edges)
        self.w = np.concatenate([p.edges[a].einv for a in self.arcs]) / p.comm.k
        self.d = np.concatenate([p.edges[a].d_m for a in self.arcs])
        sizes = np.array([p.edges[a].n for a in self.arcs])
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self.ii = np.array([a[0] for a in self.arcs])
        self.jj = np.array([a[1] for a in self.arcs])


def lagrangian_tables(p: SiteVisitProblem, lam: float, nu=(), flat: _Flat | None = None,
                      mu: float | None = None, s_max: float | None = None):
    """Leg weights W (n_legs, m, m) by leg position, final weights F[i][j] (per acceptable
    index) and the constant lambda Q/B - mu T - Q_1/B pi_0 of the additive Lagrangian bound
    (module docstring; nu are the causality prices by leg position).

    ``mu=None`` takes mu = max(-g) over every sub-route (then no stop term is needed);
    otherwise each stop-capable sub-route adds s_max * min(0, g + mu), with s_max >= the
    stop budget T - L/v_max of every order (valid because each s_h <= s_max)."""
    flat = flat or _Flat(p)
    r, v, km = p.comm.r, p.motion.v_max, p.motion.kappa_m
    n = p.m - 1
    pi = _suffix(np.asarray(nu, dtype=float), n)
    fins = [(i, j, fr) for i, fl in enumerate(p.finals) for j, fr in enumerate(fl)]
    gfin = [g_price(fr.einv / p.comm.k, lam, r) for (_, _, fr) in fins]
    g_pos = [g_price(flat.w, lam - pi[k], r) for k in range(n)]
    if mu is None:
        gmin = min(0.0, min(float(g[: int(fr.n_acpt[-1]) + 1].min()) for g, (_, _, fr) in zip(gfin, fins)))
        for g in g_pos:
            gmin = min(gmin, float(g.min()))
        mu, smax = -gmin, 0.0
    else:
        mu, smax = max(float(mu), 0.0), float(s_max)
    W = np.full((n, p.m, p.m), np.inf)
    for k in range(n):
        per = km * flat.d + flat.d / v * (g_pos[k] + mu) + smax * np.minimum(0.0, g_pos[k] + mu)
        sums = np.add.reduceat(per, flat.starts)
        W[k, flat.ii, flat.jj] = sums - p.q_norm[flat.jj] * pi[k + 1]
    F = [[None] * len(fl) for fl in p.finals]
    for g, (i, j, fr) in zip(gfin, fins):
        per = km * fr.d_m + fr.d_m / v * (g + mu)
        cum = np.concatenate([[0.0], np.cumsum(per)])
        stop_term = np.cumsum(smax * np.minimum(0.0, g[fr.n_acpt] + mu))
        F[i][j] = cum[fr.n_acpt] + stop_term  # motion up to (not through) N_k, stops at N_1..N_k
    const = lam * p.q_tot_norm - mu * p.t_tot_s - p.q_norm[0] * pi[0]
    return W, F, const


def _held_karp(W: np.ndarray, f: np.ndarray) -> np.ndarray:
    """C[S, v]: min weight of a path from node v through all POIs in bit-set S (POI u = bit u-1),
    then the final weight f[last]; the leg leaving v has position n - |S| (W[position]).

    Vectorised by layers of |S|: C[S, v] = min_{u in S} W[n - |S|][v, u] + C[S - {u}, u]."""
    m = W.shape[1]
    n = m - 1
    C = np.full((1 << n, m), np.inf)
    C[0, :] = f
    subsets = np.arange(1 << n)
    bits = (subsets[:, None] >> np.arange(n)[None, :]) & 1  # (2^n, n)
    size = bits.sum(axis=1)
    for s in range(1, n + 1):
        S = subsets[size == s]
        inS = bits[S].astype(bool)  # (k, n)
        sub = S[:, None] ^ (1 << np.arange(n))[None, :]  # (k, n): S without POI u
        rest = np.where(inS, C[sub, np.arange(1, m)[None, :]], np.inf)  # C[S - {u}, u]
        val = W[n - s][None, :, 1:] + rest[:, None, :]  # (k, m, n): W[v, u] + C[S - {u}, u]
        C[S, :] = val.min(axis=2)
    return C


def solve_site_visit(p: SiteVisitProblem, rel_gap: float = 1e-6, max_tables: int = 24,
                     time_limit_s: float = 600.0, stop_price_tables: bool = True,
                     causal_bound: bool = True) -> SiteVisitSolution:
    """Solve (5.26) exactly by branch and bound over visiting orders (module docstring)."""
    t0 = time.perf_counter()
    m = p.m
    n = m - 1
    if n > 14:
        raise ValueError(f"xy_m: {n} POIs is beyond the exact order search (<= 14)")
    L = p.length_matrix()
    full = (1 << n) - 1
    Clen = _held_karp(np.broadcast_to(L, (n, m, m)), np.zeros(m))
    vt = p.motion.v_max * p.t_tot_s
    flat = _Flat(p)

    tables: list = []  # dicts: lam, nu, W, F, C, const

    s_max = max(0.0, p.t_tot_s - Clen[full, 0] / p.motion.v_max)

    def make(lam, nu, mu=None):
        W, F, const = lagrangian_tables(p, lam, nu, flat, mu, s_max)
        fmin = np.array([min(float(np.min(x)) for x in row) for row in F])
        return {"lam": lam, "nu": np.asarray(nu, dtype=float), "W": W, "F": F, "const": const, "auto": mu is None,
                "C": _held_karp(W, fmin)}

    def root(lam):
        t = make(lam, ())
        return t["C"][full, 0] + t["const"], t

    # lambda for the root table: maximise the (concave) root bound, golden section on log(lambda)
    a_max = float(np.max(np.diff(np.exp2(p.comm.r)) / np.diff(p.comm.r)))
    w_min = min(float(flat.w.min()), min(float(fr.einv.min()) for fl in p.finals for fr in fl) / p.comm.k)
    gr = (math.sqrt(5) - 1) / 2
    a_, b_ = math.log(w_min * 1e-3), math.log(w_min * a_max * 4.0)
    x1, x2 = b_ - gr * (b_ - a_), a_ + gr * (b_ - a_)
    (f1, t1), (f2, t2) = root(math.exp(x1)), root(math.exp(x2))
    for _ in range(20):
        if f1 < f2:
            a_, x1, f1, t1 = x1, x2, f2, t2
            x2 = a_ + gr * (b_ - a_)
            f2, t2 = root(math.exp(x2))
        else:
            b_, x2, f2, t2 = x2, x1, f1, t1
            x1 = b_ - gr * (b_ - a_)
            f1, t1 = root(math.exp(x1))
    tables.append(t1 if f1 >= f2 else t2)

    best = {"energy": math.inf, "tr": None, "res": None}
    stats = {"lp": 0, "nodes": 0, "pruned": math.inf, "causal": 0}
    stop_prices: list = []  # stop-budget duals of the incumbent LPs (prices for the causal bound)

    def thresh():
        e = best["energy"]
        return e - rel_gap * abs(e) if math.isfinite(e) else math.inf

    def prune(b):
        if b >= thresh():
            stats["pruned"] = min(stats["pruned"], b)
            return True
        return False

    def prefix_of(order, t):
        W = t["W"]
        return float(sum(W[r, order[r], order[r + 1]] for r in range(len(order) - 1)))

    def sync(order, prefix):
        while len(prefix) < len(tables):
            prefix.append(prefix_of(order, tables[len(prefix)]))

    def leaf(order, prefix):
        v = order[-1]
        for j, fr in enumerate(p.finals[v]):
            nk = fr.n_acpt.size
            tb = np.max([prefix[t] + tab["F"][v][j] + tab["const"] for t, tab in enumerate(tables)], axis=0)
            live = np.flatnonzero(tb < thresh())
            if live.size < nk:
                stats["pruned"] = min(stats["pruned"], float(np.min(tb[tb >= thresh()])))
            if live.size == 0:
                continue
            tr_full = trajectory(p, order, j, int(live.max()))
            db = np.max([order_dual_bounds_all_k(p, tr_full, t["lam"], t["nu"]) for t in tables[-4:] if t["auto"]],
                        axis=0)
            b = np.maximum(tb[: db.size], db)
            live = [int(k) for k in live if not prune(float(b[k]))]
            if not live:
                continue
            if causal_bound and stop_prices:  # causal bounds on ranges of positions, halved until pruned
                stats["causal"] += 1
                live, least = prune_positions(p, tr_full, live, stop_prices[-2:], thresh())
                stats["pruned"] = min(stats["pruned"], least)
                if not live:
                    continue
            rb = relaxed_bounds_all_k(p, tr_full, live)
            for k, r_b in sorted(zip(live, rb), key=lambda x: x[1]):
                if prune(float(r_b)):
                    continue
                tr = truncate_trajectory(p, tr_full, int(k))
                if causal_bound and stop_prices:
                    stats["causal"] += 1
                    if prune(best_causal_bound(p, tr, stop_prices[-3:][::-1], thresh())):
                        continue
                res = solve_order_lp(p, tr)
                stats["lp"] += 1
                if math.isfinite(res.stop_price) and res.stop_price not in stop_prices:
                    stop_prices.append(float(res.stop_price))
                if res.status not in ("optimal", "infeasible_time", "Infeasible"):
                    raise RuntimeError(f"fixed-order LP of {order} ended with status {res.status}")
                if res.energy_j < best["energy"]:
                    best.update(energy=res.energy_j, tr=tr, res=res)
                    if len(tables) < max_tables and math.isfinite(res.bit_price):
                        tables.append(make(res.bit_price, res.causal_prices))
                        if stop_price_tables:
                            tables.append(make(res.bit_price, res.causal_prices, res.stop_price))
                        sync(order, prefix)

    def dfs(order, S, prefix, length):
        stats["nodes"] += 1
        if time.perf_counter() - t0 > time_limit_s:
            raise TimeoutError
        v = order[-1]
        sync(order, prefix)
        if length + Clen[S, v] > vt + 1e-9:
            return
        if prune(max(prefix[t] + tab["C"][S, v] + tab["const"] for t, tab in enumerate(tables))):
            return
        if S == 0:
            leaf(order, prefix)
            return
        pos = len(order) - 1
        kids = [u for u in range(1, m) if (S >> (u - 1)) & 1]
        guide = [t for t in tables if t["auto"]][-1]
        kids.sort(key=lambda u: guide["W"][pos, v, u] + guide["C"][S ^ (1 << (u - 1)), u])
        for u in kids:
            sync(order, prefix)
            dfs(order + (u,), S ^ (1 << (u - 1)),
                [prefix[t] + tab["W"][pos, v, u] for t, tab in enumerate(tables)], length + L[v, u])

    status = "optimal"
    try:
        dfs((0,), full, [0.0], 0.0)
    except TimeoutError:
        status = "time_limit"
    if best["tr"] is None:
        raise ValueError("t_tot_s: no visiting order fits in the time budget (or the demand is too high)")
    inc = best["energy"]
    lb = min(inc, stats["pruned"]) if status == "optimal" else -math.inf
    gap = max(0.0, (inc - lb) / max(abs(inc), 1e-12)) if math.isfinite(lb) else math.inf
    res, tr = best["res"], best["tr"]
    return SiteVisitSolution(tr.order, tr.final_route, tr.final_pos, tr, res.t_tr, res.t_st, res.energy_j,
                             res.comm_energy_j, res.motion_energy_j, status, gap, lb,
                             time.perf_counter() - t0, "order_branch_and_bound", stats["lp"], stats["nodes"])
