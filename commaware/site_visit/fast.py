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
their LP is solved. Partial orders that survive the additive bound are also bounded with the
causality-aware bound of :mod:`.prefix_bound` (the fixed legs' time and causality kept
exactly, the rest of the time on the best channels the completion can reach, the final
phase on the staircase of the final routes): at high demand the additive bound is weak (the
energy comes from the time pressure) and this one prunes before the leaves; at a leaf, its
per-position form (:meth:`.PrefixBound.position_values`) filters the final positions before
the range causal bounds. Both are skipped once they have pruned under 2 % of 100 or more
partial orders (a low-demand instance), which changes only the work, never the result. Optionally
(``stop_levels`` > 1) the stop price of the additive bound is chosen per group of final
positions (:func:`stop_level_tables`). Pruning uses ``bound >= incumbent (1 - rel_gap)``, so
the returned solution is optimal to ``rel_gap`` (default 1e-6) of (5.26).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .causal_bound import best_causal_bound, prune_positions, truncate_trajectory
from .order_lp import (OrderLPResult, g_price, order_dual_bound, order_dual_bounds_all_k, relaxed_bounds_all_k,
                       relaxed_order_bound, solve_order_lp)
from .prefix_bound import PrefixBound
from .problem import SiteVisitProblem, Trajectory, trajectory

__all__ = ["SiteVisitSolution", "solve_site_visit", "lagrangian_tables", "stop_groups", "stop_level_tables",
           "evaluate_order", "FlatRoutes", "held_karp"]


@dataclasses.dataclass(frozen=True)
class SiteVisitSolution:
    """A solution of (5.26) on one trajectory.

    Parameters
    ----------
    order : tuple of int
        Visited nodes (0 first).
    final_route, final_pos : int
        The chosen final route L_{i,j} and acceptable position N_k on it.
    trajectory : Trajectory
        The sub-routes in travel order.
    t_tr : numpy.ndarray, shape (H, n_r + 1)
        Transmission time per sub-route and rate, s.
    t_st : numpy.ndarray, shape (H,)
        Stop times, s.
    energy_j, comm_energy_j, motion_energy_j : float
        Total, communication and motion energies, J.
    status : str
        "optimal", "time_limit" or the solver's status.
    gap : float
        Proven relative gap to the optimum.
    lower_bound : float
        Proven lower bound on the optimum, J.
    solve_time_s : float
        Wall time, s.
    method : str
        The method that produced it.
    n_lp, n_nodes : int, default 0
        Search counters.
    t_mo : numpy.ndarray, optional
        The solver's motion times, s (plain MILP); None = l/v_max.
    counts : dict, optional
        Search counters of the fast path (LPs, nodes, leaves, tables, pruning by bound).

    Raises
    ------
    None
        No validation (a plain record).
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
    counts: dict | None = None  # search counters (fast path): LPs, nodes, leaves, tables, pruning by bound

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


def evaluate_order(p: SiteVisitProblem, order, final_route: int = 0, final_pos: int | None = None,
                   verbose: bool = False) -> tuple[Trajectory, OrderLPResult]:
    """Best (trajectory, LP result) of a fixed order; ``final_pos=None`` tries every acceptable
    index of the final route. ``verbose``: HiGHS' log of each LP on the console."""
    fr = p.finals[order[-1]][final_route]
    poss = range(fr.n_acpt.size) if final_pos is None else [final_pos]
    best = None
    for k in poss:
        tr = trajectory(p, order, final_route, k)
        res = solve_order_lp(p, tr, verbose)
        if best is None or res.energy_j < best[1].energy_j:
            best = (tr, res)
    return best


def _suffix(nu: np.ndarray, n: int) -> np.ndarray:
    """pi_k = sum_{r >= k} nu_r for k = 0..n (pi_n = 0)."""
    nu_full = np.zeros(n)
    k = min(n, np.asarray(nu).size)
    nu_full[:k] = np.clip(np.asarray(nu, dtype=float)[:k], 0.0, None)
    return np.append(np.cumsum(nu_full[::-1])[::-1], 0.0)


class FlatRoutes:
    """All E sub-routes of an instance concatenated (for vectorised leg weights)."""

    def __init__(self, p: SiteVisitProblem):
        self.arcs = sorted(p.edges)
        self.w = np.concatenate([p.edges[a].einv for a in self.arcs]) / p.comm.k
        self.d = np.concatenate([p.edges[a].d_m for a in self.arcs])
        sizes = np.array([p.edges[a].n for a in self.arcs])
        self.starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        self.ii = np.array([a[0] for a in self.arcs])
        self.jj = np.array([a[1] for a in self.arcs])


def lagrangian_tables(p: SiteVisitProblem, lam: float, nu=(), flat: FlatRoutes | None = None,
                      mu: float | None = None, s_max: float | None = None):
    """Leg weights W (n_legs, m, m) by leg position, final weights F[i][j] (per acceptable
    index) and the constant lambda Q/B - mu T - Q_1/B pi_0 of the additive Lagrangian bound
    (module docstring; nu are the causality prices by leg position).

    ``mu=None`` takes mu = max(-g) over every sub-route (then no stop term is needed);
    otherwise each stop-capable sub-route adds s_max * min(0, g + mu), with s_max >= the
    stop budget T - L/v_max of every order (valid because each s_h <= s_max)."""
    g = _prices(p, lam, nu, flat or FlatRoutes(p))
    if mu is None:
        mu, smax = g["mu_max"], 0.0
    else:
        mu, smax = max(float(mu), 0.0), float(s_max)
    return _tables_at(p, g, mu, smax)


def _prices(p: SiteVisitProblem, lam: float, nu, flat: FlatRoutes) -> dict:
    """g of every sub-route at bit price lambda and causality prices nu: per leg position on the
    E sub-routes (``g_pos``), on the final routes (``gfin``, price lambda: pi_n = 0), and the
    largest -g over the instance (``mu_max``)."""
    r = p.comm.r
    n = p.m - 1
    pi = _suffix(np.asarray(nu, dtype=float), n)
    fins = [(i, j, fr) for i, fl in enumerate(p.finals) for j, fr in enumerate(fl)]
    gfin = [g_price(fr.einv / p.comm.k, lam, r) for (_, _, fr) in fins]
    g_pos = [g_price(flat.w, lam - pi[k], r) for k in range(n)]
    g_edges = min([0.0] + [float(g.min()) for g in g_pos])
    gmin = min(g_edges, min(float(g[: int(fr.n_acpt[-1]) + 1].min()) for g, (_, _, fr) in zip(gfin, fins)))
    return {"lam": lam, "pi": pi, "fins": fins, "gfin": gfin, "g_pos": g_pos, "g_edges": g_edges,
            "mu_max": -gmin, "flat": flat}


def _tables_at(p: SiteVisitProblem, g: dict, mu: float, smax: float):
    """(W, F, const) of :func:`lagrangian_tables` at stop price mu from the prices ``g``."""
    flat, pi = g["flat"], g["pi"]
    v, km = p.motion.v_max, p.motion.kappa_m
    n = p.m - 1
    W = np.full((n, p.m, p.m), np.inf)
    for k in range(n):
        per = km * flat.d + flat.d / v * (g["g_pos"][k] + mu) + smax * np.minimum(0.0, g["g_pos"][k] + mu)
        sums = np.add.reduceat(per, flat.starts)
        W[k, flat.ii, flat.jj] = sums - p.q_norm[flat.jj] * pi[k + 1]
    F = [[None] * len(fl) for fl in p.finals]
    for gf, (i, j, fr) in zip(g["gfin"], g["fins"]):
        per = km * fr.d_m + fr.d_m / v * (gf + mu)
        cum = np.concatenate([[0.0], np.cumsum(per)])
        stop_term = np.cumsum(smax * np.minimum(0.0, gf[fr.n_acpt] + mu))
        F[i][j] = cum[fr.n_acpt] + stop_term  # motion up to (not through) N_k, stops at N_1..N_k
    const = g["lam"] * p.q_tot_norm - mu * p.t_tot_s - p.q_norm[0] * pi[0]
    return W, F, const


def stop_groups(p: SiteVisitProblem, n_levels: int, flat: FlatRoutes | None = None) -> tuple[int, list]:
    """Partition of the final positions (i, j, k) into at most ``n_levels`` groups by the best
    channel a stop may use: w_k = min(w_E, min_{k' <= k} w(N_k')), w = E{1/Upsilon}/K and w_E the
    least w over every E sub-route of the instance (lambda-free: g is monotone in w). Returns
    (number of groups, per final route L_{i,j} the group index of each position k); group 0
    holds the positions that reach no channel better than w_E."""
    flat = flat or FlatRoutes(p)
    w_e = float(flat.w.min())
    wk = {(i, j): np.minimum(w_e, np.minimum.accumulate(fr.einv[fr.n_acpt] / p.comm.k))
          for i, fl in enumerate(p.finals) for j, fr in enumerate(fl)}
    vals = np.unique(np.concatenate(list(wk.values())))[::-1]  # descending; vals[0] == w_e
    chunks = [vals[:1]] + [c for c in np.array_split(vals[1:], max(1, n_levels - 1)) if c.size] if n_levels > 1 \
        else [vals]
    lo = np.array([c[-1] for c in chunks])  # the least w of each group (descending)
    grp = [[None] * len(fl) for fl in p.finals]
    for (i, j), w in wk.items():
        grp[i][j] = np.minimum(np.searchsorted(-lo, -w, side="left"), len(chunks) - 1).astype(int)
    return len(chunks), grp


def stop_level_tables(p: SiteVisitProblem, lam: float, nu, groups: tuple[int, list], flat: FlatRoutes | None = None,
                      mu: float | None = None, s_max: float = 0.0, only: int | None = None) -> list:
    """The additive bound of :func:`lagrangian_tables` with the stop price chosen per group of
    final positions (:func:`stop_groups`): one (mu_g, W_g, F_g, const_g) per group, F_g finite
    only on the group's own positions (``only``: that group alone).

    Why it is valid (it never removes the optimum). For an order o stopping at final position k
    of route L_{i,j}, the fixed-order LP is bounded below by its Lagrangian dual with the stop
    budget kept as a constraint (:func:`.order_lp.order_dual_bound`):

        J_o,k >= lambda Q/B - sum_u Q_{o_u}/B pi_u + sum_h tau_h g_h + S_o,k gamma_o,k + kappa_M L_o,k,

    S_o,k = T - L_o,k / v_max >= 0 (else the LP is infeasible), gamma_o,k = min g over the
    sub-routes where (5.26) allows a stop: every E sub-route of o and the acceptable indices
    N_0..N_k of L_{i,j}. Hence gamma_o,k >= -mu_k, mu_k = -min(g_E, min_{k' <= k} g(N_k')),
    g_E the least g over every E sub-route of the instance at every leg position (independent
    of o), and for any mu >= mu_k, S_o,k gamma_o,k >= -mu S_o,k. With mu fixed, -mu S_o,k =
    -mu T + sum_h mu tau_h is additive over the legs: the bound is the table of
    :func:`lagrangian_tables` at that mu. Group g uses mu_g = max of mu_k over its positions
    (>= mu_k for each member) and keeps only its positions in F_g, so the Held-Karp minimum over
    the completions of a partial order within group g is <= the LP value of every completion
    ending at a position of g; the search takes, per group, the best of its tables (each table
    may use other prices lambda, nu) and then the least over the groups. With one group this
    is the instance-wide mu = max(-g) of :func:`lagrangian_tables`. ``mu`` given: the
    stop-price variant of :func:`lagrangian_tables` (valid for every position), restricted to
    each group."""
    g = _prices(p, lam, nu, flat or FlatRoutes(p))
    n_g, grp = groups
    out = []
    for a in range(n_g) if only is None else [only]:
        if mu is None:
            m_a = 0.0
            for gf, (i, j, fr) in zip(g["gfin"], g["fins"]):
                sel = grp[i][j] == a
                if sel.any():
                    m_a = max(m_a, -min(g["g_edges"], float(np.minimum.accumulate(gf[fr.n_acpt])[sel].min())))
            W, F, const = _tables_at(p, g, m_a, 0.0)
        else:
            m_a = max(float(mu), 0.0)
            W, F, const = _tables_at(p, g, m_a, float(s_max))
        for i, row in enumerate(F):
            for j in range(len(row)):
                F[i][j] = np.where(grp[i][j] == a, F[i][j], np.inf)
        out.append((m_a, W, F, const))
    return out


def held_karp(W: np.ndarray, f: np.ndarray) -> np.ndarray:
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
                     causal_bound: bool = True, stop_levels: int = 1,
                     prefix_bound: bool = True, verbose: bool = False) -> SiteVisitSolution:
    """Solve (5.26) exactly by branch and bound over visiting orders (module docstring).

    Parameters
    ----------
    p : SiteVisitProblem
        The (5.26) data (:func:`build_problem`). At most 14 POIs.
    rel_gap : float, default 1e-6
        A node is pruned when its bound >= incumbent (1 - rel_gap), so the result is proven
        optimal to that relative gap (``status`` "optimal", ``gap`` <= rel_gap).
    max_tables : int, default 24
        At most this many Lagrangian tables (prices from the root and from the incumbents' LP
        duals; each costs one Held-Karp table; ours).
    time_limit_s : float, default 600
        Wall-clock limit, s, after which the incumbent is returned with ``status``
        "time_limit" and an infinite gap.
    stop_price_tables : bool, default True
        Also a table at each incumbent's stop-budget dual.
    causal_bound : bool, default True
        The causality-aware leaf bounds of :mod:`.causal_bound`.
    stop_levels : int, default 1
        Number of groups of final positions with their own stop price and bit price in the
        additive bound (:func:`stop_level_tables`; 1 = one instance-wide stop price).
    prefix_bound : bool, default True
        Also prune partial orders with the causality-aware bound of :mod:`.prefix_bound`.
    verbose : bool, default False
        HiGHS' log of every fixed-order LP on the console.

    Returns
    -------
    SiteVisitSolution
        The best order found, its energies (J), ``status``, ``gap``, ``lower_bound`` (J) and
        the search counters in ``counts``.

    Raises
    ------
    ValueError
        More than 14 POIs; ``stop_levels`` not an integer >= 1; no visiting order fits in the
        time budget (or the demand is too high).
    RuntimeError
        A fixed-order LP ended with a status other than optimal or infeasible.
    """
    t0 = time.perf_counter()
    m = p.m
    n = m - 1
    if n > 14:
        raise ValueError(f"xy_m: {n} POIs is beyond the exact order search (<= 14)")
    if not (isinstance(stop_levels, (int, np.integer)) and stop_levels >= 1):
        raise ValueError(f"stop_levels: must be an integer >= 1, got {stop_levels!r}")
    L = p.length_matrix()
    full = (1 << n) - 1
    Clen = held_karp(np.broadcast_to(L, (n, m, m)), np.zeros(m))
    vt = p.motion.v_max * p.t_tot_s
    flat = FlatRoutes(p)
    groups = stop_groups(p, int(stop_levels), flat)
    n_g = groups[0]
    gk = groups[1]

    # tables: prices (lam, nu) of every table; stacked over tables t and groups a: W (t, a, n, m, m),
    # Held-Karp C (t, a, 2^n, m), const (t, a), and per final (v, j) the value F + const of every
    # final position in its own group, fk[v][j] (t, K)
    meta: list = []  # per table: lam, nu, auto
    st = {"W": None, "C": None, "const": None, "fk": None}
    s_max = max(0.0, p.t_tot_s - Clen[full, 0] / p.motion.v_max)

    def group_table(lam, nu, mu=None, only=None):
        out = []
        for (_, W, F, const) in stop_level_tables(p, lam, nu, groups, flat, mu, s_max, only):
            fmin = np.array([min(float(np.min(x)) for x in row) for row in F])
            out.append((W, held_karp(W, fmin), F, const))
        return out

    def add(lam, nu, mu=None, parts=None):
        parts = parts or group_table(lam, nu, mu)
        W = np.stack([x[0] for x in parts])[None]
        C = np.stack([x[1] for x in parts])[None]
        const = np.array([x[3] for x in parts])[None]
        fk = [[None] * len(fl) for fl in p.finals]
        for v, fl in enumerate(p.finals):
            for j in range(len(fl)):
                fk[v][j] = (np.choose(gk[v][j], [x[2][v][j] + x[3] for x in parts]))[None]
        if st["W"] is None:
            st.update(W=W, C=C, const=const, fk=fk)
        else:
            st["W"] = np.concatenate([st["W"], W])
            st["C"] = np.concatenate([st["C"], C])
            st["const"] = np.concatenate([st["const"], const])
            st["fk"] = [[np.concatenate([st["fk"][v][j], fk[v][j]]) for j in range(len(row))]
                        for v, row in enumerate(st["fk"])]
        meta.append({"lam": lam, "nu": np.asarray(nu, dtype=float), "auto": mu is None})

    # lambda of the root tables: per group, maximise the group's root bound (golden section on log(lambda))
    a_max = float(np.max(np.diff(np.exp2(p.comm.r)) / np.diff(p.comm.r)))
    w_min = min(float(flat.w.min()), min(float(fr.einv.min()) for fl in p.finals for fr in fl) / p.comm.k)
    gr = (math.sqrt(5) - 1) / 2
    root_lams = []
    for a in range(n_g):
        def root(lam):
            W, C, F, const = group_table(lam, (), only=a)[0]
            return float(C[full, 0] + const)

        a_, b_ = math.log(w_min * 1e-3), math.log(w_min * a_max * 4.0)
        x1, x2 = b_ - gr * (b_ - a_), a_ + gr * (b_ - a_)
        f1, f2 = root(math.exp(x1)), root(math.exp(x2))
        for _ in range(20):
            if f1 < f2:
                a_, x1, f1 = x1, x2, f2
                x2 = a_ + gr * (b_ - a_)
                f2 = root(math.exp(x2))
            else:
                b_, x2, f2 = x2, x1, f1
                x1 = b_ - gr * (b_ - a_)
                f1 = root(math.exp(x1))
        lam_a = math.exp(x1 if f1 >= f2 else x2)
        if lam_a not in root_lams:
            root_lams.append(lam_a)
    for lam_a in root_lams:
        add(lam_a, ())

    best = {"energy": math.inf, "tr": None, "res": None}
    stats = {"lp": 0, "nodes": 0, "pruned": math.inf, "causal": 0, "leaves": 0, "leaf_table": 0, "leaf_dual": 0,
             "leaf_range": 0, "leaf_relaxed": 0, "leaf_causal": 0, "prefix_bounds": 0, "prefix_pruned": 0,
             "table_pruned": 0, "length_pruned": 0, "leaf_prefix": 0}
    stop_prices: list = []  # stop-budget duals of the incumbent LPs (prices for the causal bound)

    def thresh():
        e = best["energy"]
        return e - rel_gap * abs(e) if math.isfinite(e) else math.inf

    def prune(b):
        if b >= thresh():
            stats["pruned"] = min(stats["pruned"], b)
            return True
        return False

    def sync(order, prefix):
        """Extend the prefix weights (t, a) of ``order`` to tables added since they were computed."""
        t_have = prefix[0].shape[0]
        if t_have < len(meta):
            W = st["W"][t_have:]
            ext = sum((W[:, :, r, order[r], order[r + 1]] for r in range(len(order) - 1)),
                      np.zeros(W.shape[:2]))
            prefix[0] = np.concatenate([prefix[0], ext])

    def leaf(order, prefix, w_pre):
        stats["leaves"] += 1
        v = order[-1]
        for j, fr in enumerate(p.finals[v]):
            nk = fr.n_acpt.size
            tb = np.max(prefix[0][:, gk[v][j]] + st["fk"][v][j], axis=0)
            live = np.flatnonzero(tb < thresh())
            if live.size < nk:
                stats["pruned"] = min(stats["pruned"], float(np.min(tb[tb >= thresh()])))
            if live.size == 0:
                stats["leaf_table"] += 1
                continue
            tr_full = trajectory(p, order, j, int(live.max()))
            db = np.max([order_dual_bounds_all_k(p, tr_full, t["lam"], t["nu"]) for t in meta[-4:] if t["auto"]],
                        axis=0)
            b = np.maximum(tb[: db.size], db)
            live = [int(k) for k in live if not prune(float(b[k]))]
            if not live:
                stats["leaf_dual"] += 1
                continue
            if pb is not None and pb_on():  # causal per-position bounds (prefix_bound.position_values)
                pv = pb.position_values(order, j, live, w_pre)
                live = [k for k, b_k in zip(live, pv) if not prune(float(b_k))]
                if not live:
                    stats["leaf_prefix"] += 1
                    continue
            if causal_bound and stop_prices:  # causal bounds on ranges of positions, halved until pruned
                stats["causal"] += 1
                live, least = prune_positions(p, tr_full, live, stop_prices[-2:], thresh())
                stats["pruned"] = min(stats["pruned"], least)
                if not live:
                    stats["leaf_range"] += 1
                    continue
            rb = relaxed_bounds_all_k(p, tr_full, live)
            for k, r_b in sorted(zip(live, rb), key=lambda x: x[1]):
                if prune(float(r_b)):
                    stats["leaf_relaxed"] += 1
                    continue
                tr = truncate_trajectory(p, tr_full, int(k))
                if causal_bound and stop_prices:
                    stats["causal"] += 1
                    if prune(best_causal_bound(p, tr, stop_prices[-3:][::-1], thresh())):
                        stats["leaf_causal"] += 1
                        continue
                res = solve_order_lp(p, tr, verbose)
                stats["lp"] += 1
                if math.isfinite(res.stop_price) and res.stop_price not in stop_prices:
                    stop_prices.append(float(res.stop_price))
                if res.status not in ("optimal", "infeasible_time", "Infeasible"):
                    raise RuntimeError(f"fixed-order LP of {order} ended with status {res.status}")
                if res.energy_j < best["energy"]:
                    best.update(energy=res.energy_j, tr=tr, res=res)
                    if len(meta) < max_tables and math.isfinite(res.bit_price):
                        add(res.bit_price, res.causal_prices)
                        if stop_price_tables:
                            add(res.bit_price, res.causal_prices, res.stop_price)
                        sync(order, prefix)

    pb = PrefixBound(p, Clen) if prefix_bound else None

    def pb_on():
        """Use the prefix bounds once there is an incumbent, unless they prune under 2 % of 100+ tries."""
        return math.isfinite(thresh()) and not (
            stats["prefix_bounds"] >= 100 and stats["prefix_pruned"] < 0.02 * stats["prefix_bounds"])

    def dfs(order, S, prefix, length, w_pre=math.inf):
        stats["nodes"] += 1
        if time.perf_counter() - t0 > time_limit_s:
            raise TimeoutError
        v = order[-1]
        sync(order, prefix)
        if length + Clen[S, v] > vt + 1e-9:
            stats["length_pruned"] += 1
            return
        pre = prefix[0]
        if prune(float(np.min(np.max(pre + st["C"][:, :, S, v] + st["const"], axis=0)))):
            stats["table_pruned"] += 1
            return
        if pb is not None and pb_on():
            stats["prefix_bounds"] += 1
            if prune(pb.value(order, S, length, w_pre)):
                stats["prefix_pruned"] += 1
                return
        if S == 0:
            leaf(order, prefix, w_pre)
            return
        pos = len(order) - 1
        kids = [u for u in range(1, m) if (S >> (u - 1)) & 1]
        ig = [t for t, x in enumerate(meta) if x["auto"]][-1]
        kids.sort(key=lambda u: float(np.min(pre[ig] + st["W"][ig, :, pos, v, u] + st["const"][ig]
                                             + st["C"][ig, :, S ^ (1 << (u - 1)), u])))
        for u in kids:
            sync(order, prefix)
            dfs(order + (u,), S ^ (1 << (u - 1)), [prefix[0] + st["W"][:, :, pos, v, u]], length + L[v, u],
                min(w_pre, float(pb.e_min[v, u]) if pb is not None else math.inf))

    status = "optimal"
    try:
        dfs((0,), full, [np.zeros((len(meta), n_g))], 0.0)
    except TimeoutError:
        status = "time_limit"
    if best["tr"] is None:
        raise ValueError("t_tot_s: no visiting order fits in the time budget (or the demand is too high)")
    inc = best["energy"]
    lb = min(inc, stats["pruned"]) if status == "optimal" else -math.inf
    gap = max(0.0, (inc - lb) / max(abs(inc), 1e-12)) if math.isfinite(lb) else math.inf
    res, tr = best["res"], best["tr"]
    counts = {"n_lp": stats["lp"], "n_nodes": stats["nodes"], "n_leaves": stats["leaves"],
              "n_tables": len(meta), "n_stop_groups": n_g, "n_prefix_bounds": stats["prefix_bounds"],
              "n_prefix_pruned": stats["prefix_pruned"],
              "n_table_pruned": stats["table_pruned"], "n_length_pruned": stats["length_pruned"],
              "n_causal_bounds": stats["causal"],
              "leaves_pruned_by": {"table": stats["leaf_table"], "dual": stats["leaf_dual"],
                                   "prefix_positions": stats["leaf_prefix"],
                                   "causal_range": stats["leaf_range"]},
              "positions_pruned_by": {"relaxed": stats["leaf_relaxed"], "causal": stats["leaf_causal"]}}
    return SiteVisitSolution(tr.order, tr.final_route, tr.final_pos, tr, res.t_tr, res.t_st, res.energy_j,
                             res.comm_energy_j, res.motion_energy_j, status, gap, lb,
                             time.perf_counter() - t0, "order_branch_and_bound", stats["lp"], stats["nodes"],
                             counts=counts)
