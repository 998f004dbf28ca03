"""(5.26) beyond the exact order search: a local search over visiting orders (ch. 5.2).

The exact search of :mod:`.fast` needs Held-Karp tables of 2^n n entries and stops at 14 POIs.
For more, :func:`solve_site_visit_large` returns the best visiting order a deterministic local
search finds, each order valued exactly by its fixed-order LP (:mod:`.order_lp`, Theorem 6.1:
tau = l/v_max; the best final route and position), together with the certified lower bound of
:mod:`.large_bound` on the optimum of (5.26), so the result states how far from optimal it can be.

Search (every step is deterministic; the wall clock only stops it when ``time_limit_s`` binds):

1. Constructions, each valued exactly: paths from node 0 through every POI, each a good order
   (:func:`path_local_search`: 2-opt and or-opt descents with double-bridge kicks) for an
   additive weight: the length (the optimum at low demand, Theorem 7.1); kappa_M times the
   length plus the end cost E_v of :func:`.large_bound.end_phase_bound` at lambda = 0 (the
   least energy of sending the last POI's bits from there, (5.1)); the Lagrangian leg and final
   weights of :func:`.fast.lagrangian_tables` at the bit price of the best bound 1 of
   :mod:`.large_bound` (the channel met along each leg priced); and, for the
   :data:`DEFAULT_N_ENDS` POIs v of least kappa_M L_v + E_v, the shortest path found that ends
   at v (ending near a good channel, Theorem 7.2).
2. Improvement from the best construction, by the same moves over orders. A neighbour is
   screened with the weak-duality bound of its fixed-order LP (stop budget kept:
   :func:`.order_lp.order_dual_bound`, vectorised over all neighbours by :class:`_DualProxy`) at
   the duals (bit price lambda, causality prices nu) of the incumbent's LPs at its best final
   positions (up to :data:`MAX_PRICE_SETS`), the largest per final position, the least over the
   positions. It is a valid lower bound, so a neighbour whose bound is not below the incumbent
   cannot improve and is dropped; the others are valued exactly in increasing order of their
   bound, at most ``n_eval`` per round, and the first that improves the incumbent by more than
   a relative 1e-9 replaces it (then the screening is rebuilt at its duals). The search stops
   when a round improves nothing: the incumbent is then a local optimum over every neighbour
   whose bound is below it, up to the ``n_eval`` most promising.
3. Exact value of an order (:class:`_Evaluator`): its final positions (every acceptable index
   of every final route) in increasing order of max(the dual bound at the incumbent's prices,
   the causality-free exact value :func:`.order_lp.relaxed_bounds_all_k`), an LP each, until
   the next bound is not below the best value found (or the value to beat): exact over the
   positions, with fewer LPs than all of them.
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from .causal_bound import truncate_trajectory
from .fast import FlatRoutes, SiteVisitSolution, lagrangian_tables
from .large_bound import end_phase_bound, lower_bound_5_26, root_bit_price, shortest_path_length_bound
from .order_lp import g_price, order_dual_bounds_all_k, relaxed_bounds_all_k, solve_order_lp
from .problem import SiteVisitProblem, trajectory

__all__ = ["solve_site_visit_large", "path_local_search", "neighbourhood", "LARGE_MAX_POIS", "DEFAULT_N_EVAL"]

#: The most POIs :func:`solve_site_visit_large` takes (the neighbourhood has O(n^2) orders).
LARGE_MAX_POIS = 30
#: Neighbours valued exactly per improvement round (the most promising by their dual bound).
DEFAULT_N_EVAL = 24
#: Double-bridge kicks of the iterated local search of the constructions (:func:`path_local_search`).
DEFAULT_N_KICKS = 100
#: Shortest paths ending at a given POI valued exactly among the constructions (the best by end-phase weight).
DEFAULT_N_ENDS = 6
#: Price sets (duals of the incumbent's LPs at its best final positions) whose dual bounds screen its neighbours.
MAX_PRICE_SETS = 4
#: Relative improvement an order must make to replace the incumbent (LP tolerances are ~1e-9).
IMPROVE_RTOL = 1e-9


@functools.lru_cache(maxsize=8)
def neighbourhood(n: int) -> np.ndarray:
    """Position permutations (N, n + 1) of the moves from an order of n POIs (position 0, the start,
    fixed): every 2-opt reversal of positions i..j (j = n: the tail), and every or-opt move of a
    segment of 1-3 consecutive POIs to another place, forward or reversed; duplicates and the
    identity removed, rows sorted (so the result is deterministic)."""
    base = np.arange(n + 1)
    rows = []
    for i in range(1, n + 1):
        for j in range(i + 1, n + 1):
            o = base.copy()
            o[i: j + 1] = o[i: j + 1][::-1]
            rows.append(o)
    for s in (1, 2, 3):
        for i in range(1, n - s + 2):
            seg, rest = base[i: i + s], np.r_[base[:i], base[i + s:]]
            for q in range(1, rest.size + 1):
                if q != i:
                    rows += [np.r_[rest[:q], sg, rest[q:]] for sg in ((seg, seg[::-1]) if s > 1 else (seg,))]
    if not rows:
        return np.zeros((0, n + 1), dtype=int)
    out = np.unique(np.array(rows, dtype=int), axis=0)
    return out[np.any(out != base, axis=1)]


def _path_cost(c: np.ndarray, end: np.ndarray, orders: np.ndarray) -> np.ndarray:
    return c[orders[:, :-1], orders[:, 1:]].sum(axis=1) + end[orders[:, -1]]


@functools.lru_cache(maxsize=8)
def _pair_index(n: int) -> np.ndarray:
    """Flat (position i, position j) index of every leg of every move of :func:`neighbourhood`."""
    mv = neighbourhood(n)
    return mv[:, :-1] * (n + 1) + mv[:, 1:]


def _descend(c: np.ndarray, end: np.ndarray, o: np.ndarray, max_rounds: int):
    """Best-improvement descent of :func:`path_local_search` from ``o``: (order, weight). The legs of
    all moves are read from c permuted to the positions of ``o`` (one gather per round)."""
    moves = neighbourhood(c.shape[0] - 1)
    pairs, last = _pair_index(c.shape[0] - 1), moves[:, -1]
    cur = float(_path_cost(c, end, o[None, :])[0])
    for _ in range(max_rounds):
        if not moves.shape[0]:
            break
        val = np.take(c[o[:, None], o[None, :]].ravel(), pairs).sum(axis=1) + end[o[last]]
        t = int(np.argmin(val))
        if not val[t] < cur - 1e-12 * max(abs(cur), 1.0):
            break
        o, cur = o[moves[t]], float(val[t])
    return o, cur


def path_local_search(c: np.ndarray, end: np.ndarray, order=None, n_kicks: int = DEFAULT_N_KICKS, seed: int = 0,
                      max_rounds: int = 10_000, deadline: float = math.inf) -> tuple:
    """A good order for min sum_r c[o_r, o_{r+1}] + end[o_n] over orders o from node 0 through every
    node: an iterated local search. Descent: best improvement over the moves of
    :func:`neighbourhood` until none improves. Kicks: a double bridge (the order cut into four
    pieces A B C D, A fixed at node 0, rejoined A C B D) of the best order, then a descent,
    kept when it improves; the cut points are drawn from ``seed`` (deterministic).

    Parameters
    ----------
    c : (m, m) array
        Leg weights (``inf`` where no leg).
    end : (m,) array
        Weight of ending at each node.
    order : sequence of int, optional
        Start order (node 0 first); default: nearest neighbour on ``c`` from node 0 (ties to
        the lower index).
    n_kicks : int
        Double-bridge kicks (none below 3 POIs).
    seed : int
        Seed of the kicks' cut points.
    max_rounds : int
        Most improvement rounds per descent.
    deadline : float
        ``time.perf_counter()`` value after which no further kick is made.

    Returns
    -------
    tuple of int
        The order.
    """
    m = c.shape[0]
    if order is None:
        order, left = [0], list(range(1, m))
        while left:
            nxt = left[int(np.argmin(c[order[-1], left]))]
            order.append(nxt)
            left.remove(nxt)
    best, cur = _descend(c, end, np.asarray(order, dtype=int), max_rounds)
    rng = np.random.default_rng(seed)
    for _ in range(int(n_kicks) if m - 1 >= 3 else 0):
        if time.perf_counter() > deadline:
            break
        a, b, d = np.sort(rng.choice(np.arange(1, m), 3, replace=False))
        o, val = _descend(c, end, np.concatenate([best[:a], best[b:d], best[a:b], best[d:]]), max_rounds)
        if val < cur - 1e-12 * max(abs(cur), 1.0):
            best, cur = o, val
    return tuple(int(x) for x in best)


class _DualProxy:
    """Weak-duality bound (:func:`.order_lp.order_dual_bounds_all_k`, least over the final routes and
    positions) of the fixed-order LP of many orders at once, at one bit price ``lam`` and
    causality prices ``nu`` (by leg position): J >= lam Q/B - sum_u Q_{o_u}/B pi_u +
    sum_legs A[r, o_r, o_{r+1}] + final part, A = sum_h tau_h g_h + kappa_M l (module docstring of
    :mod:`.order_lp`)."""

    def __init__(self, p: SiteVisitProblem, flat, lam: float, nu):
        n, m = p.m - 1, p.m
        nu_full = np.zeros(n)
        k = min(n, np.asarray(nu).size)
        nu_full[:k] = np.clip(np.asarray(nu, dtype=float)[:k], 0.0, None)
        self.pi = np.append(np.cumsum(nu_full[::-1])[::-1], 0.0)
        v, km = p.motion.v_max, p.motion.kappa_m
        self.A = np.full((n, m, m), np.inf)
        self.G = np.full((n, m, m), np.inf)
        length = np.add.reduceat(flat.d, flat.starts)
        for r in range(n):
            g = g_price(flat.w, lam - self.pi[r], p.comm.r)
            self.A[r, flat.ii, flat.jj] = np.add.reduceat(flat.d / v * g, flat.starts) + km * length
            self.G[r, flat.ii, flat.jj] = np.minimum.reduceat(g, flat.starts)
        per_node = []
        for u in range(m):
            ctg, cd, ga = [], [], []
            for fr in p.finals[u]:
                gf = g_price(fr.einv / p.comm.k, lam, p.comm.r)
                ctg.append(np.concatenate([[0.0], np.cumsum(fr.d_m / v * gf)])[fr.n_acpt])
                cd.append(np.concatenate([[0.0], np.cumsum(fr.d_m)])[fr.n_acpt])
                ga.append(np.minimum.accumulate(gf[fr.n_acpt]))
            per_node.append([np.concatenate(x) for x in (ctg, cd, ga)])
        width = max(x[0].size for x in per_node)
        pad = lambda x, fill: np.pad(x, (0, width - x.size), constant_values=fill)  # noqa: E731
        self.ctg = np.array([pad(x[0], np.inf) for x in per_node])
        self.cd = np.array([pad(x[1], 0.0) for x in per_node])
        self.ga = np.array([pad(x[2], 0.0) for x in per_node])
        self.p, self.lam, self.L = p, float(lam), p.length_matrix()

    def __call__(self, orders: np.ndarray) -> np.ndarray:
        """Bounds (N, P) of the orders (N, m) at each final route and position of their last node
        (padded with inf), J (inf where the position does not fit in T)."""
        p, n = self.p, self.p.m - 1
        r = np.arange(n)[None, :]
        a, b = orders[:, :-1], orders[:, 1:]
        base = self.lam * p.q_tot_norm - p.q_norm[a] @ self.pi[:n] + self.A[r, a, b].sum(axis=1)
        l_poi = self.L[a, b].sum(axis=1)
        g_leg = self.G[r, a, b].min(axis=1)
        last = orders[:, -1]
        cd = self.cd[last]
        slack = p.t_tot_s - (l_poi[:, None] + cd) / p.motion.v_max
        val = (base[:, None] + self.ctg[last] + p.motion.kappa_m * cd
               + np.maximum(slack, 0.0) * np.minimum(g_leg[:, None], self.ga[last]))
        return np.where(slack < -1e-9, np.inf, val)


class _Evaluator:
    """Exact value of visiting orders (module docstring, step 3); counts the LPs solved."""

    def __init__(self, p: SiteVisitProblem, verbose: bool = False):
        self.p, self.verbose = p, verbose
        self.prices: tuple | None = None  # (lam, nu) of the incumbent: its dual bound screens positions
        self.duals: dict = {}  # order -> (lam, nu) of its LPs solved, best first (at most MAX_PRICE_SETS)
        self.n_lp = 0
        self.n_orders = 0

    def __call__(self, order: tuple, beat: float = math.inf):
        """(energy J, trajectory, LP result) of ``order`` at its best final route and position, or
        (inf, None, None) when no position fits or none can come below ``beat``."""
        p = self.p
        self.n_orders += 1
        cand, fulls = [], {}
        for j, fr in enumerate(p.finals[order[-1]]):
            tr_full = trajectory(p, order, j, fr.n_acpt.size - 1)
            fulls[j] = tr_full
            ks = list(range(fr.n_acpt.size))
            b = relaxed_bounds_all_k(p, tr_full, ks)
            if self.prices is not None:
                b = np.maximum(b, order_dual_bounds_all_k(p, tr_full, *self.prices))
            cand += [(float(b[k]), j, k) for k in ks]
        best = (math.inf, None, None)
        duals = []
        for b, j, k in sorted(cand):
            lim = min(best[0], beat)
            if not math.isfinite(b) or (math.isfinite(lim) and b >= lim - 1e-12 * abs(lim)):
                break  # every later position has a bound at least as high: none can do better
            tr = truncate_trajectory(p, fulls[j], k)
            res = solve_order_lp(p, tr, self.verbose)
            self.n_lp += 1
            if res.status not in ("optimal", "infeasible_time", "Infeasible"):
                raise RuntimeError(f"fixed-order LP of {order} ended with status {res.status}")
            if res.status == "optimal":
                duals.append((res.energy_j, res.bit_price, res.causal_prices))
            if res.energy_j < best[0]:
                best = (res.energy_j, tr, res)
        if duals:
            self.duals[order] = [(b_, nu) for _, b_, nu in sorted(duals, key=lambda x: x[0])[:MAX_PRICE_SETS]]
        return best


def _constructions(p: SiteVisitProblem, flat, lam: float, end_costs: np.ndarray, deadline: float) -> list:
    """The three start orders of the module docstring (step 1), duplicates removed; ``end_costs``:
    E_v of :func:`.large_bound.end_phase_bound`, J."""
    L = p.length_matrix()
    W, F, _ = lagrangian_tables(p, lam, (), flat)
    f = np.array([min(float(np.min(x)) for x in row) for row in F])
    e = np.where(np.isfinite(end_costs), end_costs, 1e3 * float(np.max(np.where(np.isfinite(L), L, 0.0))) *
                 p.motion.kappa_m)
    out = []
    for c, end in ((L, np.zeros(p.m)), (p.motion.kappa_m * L, e), (np.minimum(W[0], W[0].T), f)):
        o = path_local_search(c, end, deadline=deadline)
        if o not in out:
            out.append(o)
    return out


def _end_constructions(p: SiteVisitProblem, o_len: tuple, end_costs: np.ndarray, n_ends: int,
                       deadline: float) -> list:
    """Per last POI v, a short path that ends at v: ``o_len`` (the shortest path found) with v moved
    to the end, improved with every other end forbidden (one descent of :func:`path_local_search`);
    the ``n_ends`` of least kappa_M L + E_v (E_v: the end cost of :func:`.large_bound.end_phase_bound`
    at lambda = 0), each then improved by kicks, in that order."""
    L = p.length_matrix()
    scored = []
    for v in range(1, p.m):
        if not math.isfinite(end_costs[v]) or time.perf_counter() > deadline:
            continue
        end = np.full(p.m, np.inf)
        end[v] = 0.0
        o = path_local_search(L, end, [u for u in o_len if u != v] + [v], n_kicks=0)
        scored.append((p.motion.kappa_m * float(_path_cost(L, end, np.asarray([o]))[0]) + end_costs[v], v, o))
    out = []
    for _, v, o in sorted(scored)[:n_ends]:
        end = np.full(p.m, np.inf)
        end[v] = 0.0
        out.append(path_local_search(L, end, o, n_kicks=DEFAULT_N_KICKS // 5, seed=v, deadline=deadline))
    return out


def _improve(p, flat, ev: _Evaluator, inc: list, n_eval: int, deadline: float, stats: dict) -> bool:
    """Step 2 of the module docstring from the incumbent ``inc`` = [energy, trajectory, LP result]
    (updated in place). Returns False when the deadline stopped it."""
    moves = neighbourhood(p.m - 1)
    while moves.shape[0]:
        e_cur, tr, res = inc
        ev.prices = (res.bit_price, res.causal_prices)
        cand = np.asarray(tr.order, dtype=int)[moves]
        sets = ev.duals.get(tuple(tr.order)) or [(res.bit_price, res.causal_prices)]
        bound = np.max([_DualProxy(p, flat, lam, nu)(cand) for lam, nu in sets], axis=0).min(axis=1)
        beat = e_cur - IMPROVE_RTOL * abs(e_cur)
        live = np.flatnonzero(bound < beat)
        live = live[np.argsort(bound[live], kind="stable")][:n_eval]
        stats["rounds"] += 1
        stats["screened"] += int(cand.shape[0])
        for t in live:
            if time.perf_counter() > deadline:
                return False
            e, tr_new, res_new = ev(tuple(int(x) for x in cand[t]), beat)
            if e < beat:
                inc[:] = [e, tr_new, res_new]
                stats["improvements"] += 1
                break
        else:
            return True
    return True


def solve_site_visit_large(p: SiteVisitProblem, time_limit_s: float = 600.0, n_eval: int = DEFAULT_N_EVAL,
                           verbose: bool = False) -> SiteVisitSolution:
    """A good solution of (5.26) and a certified lower bound on its optimum (module docstring).

    Parameters
    ----------
    p : SiteVisitProblem
        The instance, 1 to :data:`LARGE_MAX_POIS` POIs.
    time_limit_s : float
        Wall-clock limit, s: the search stops at the first check after it with the best order
        found so far (``status`` "time_limit"); the lower bound computed by then stays valid.
    n_eval : int
        Neighbours valued exactly per improvement round (the most promising by their dual bound).
    verbose : bool
        HiGHS' log of every fixed-order LP on the console.

    Returns
    -------
    SiteVisitSolution
        ``status`` "feasible" (search finished) or "time_limit"; ``lower_bound`` (J) the bound of
        :mod:`.large_bound` (at most ``energy_j``); ``gap`` = (energy - bound) / energy;
        ``method`` "order_local_search"; search and bound counters in ``counts``.

    Raises
    ------
    ValueError
        More than :data:`LARGE_MAX_POIS` POIs, bad ``time_limit_s`` / ``n_eval``, or no order
        found that fits in the time budget and meets the demand.
    """
    t0 = time.perf_counter()
    n = p.m - 1
    if not 1 <= n <= LARGE_MAX_POIS:
        raise ValueError(f"xy_m: the local search takes 1 to {LARGE_MAX_POIS} POIs, got {n}")
    if isinstance(time_limit_s, bool) or not (isinstance(time_limit_s, (int, float, np.integer, np.floating))
                                              and time_limit_s > 0):
        raise ValueError(f"time_limit_s: must be a number > 0 (s), got {time_limit_s!r}")
    if not (isinstance(n_eval, (int, np.integer)) and not isinstance(n_eval, bool) and n_eval >= 1):
        raise ValueError(f"n_eval: must be an integer >= 1, got {n_eval!r}")
    deadline = t0 + float(time_limit_s)
    flat = FlatRoutes(p)
    L = p.length_matrix()
    o_len = path_local_search(L, np.zeros(p.m), deadline=deadline)
    upper_m = float(sum(L[o_len[r], o_len[r + 1]] for r in range(n)))
    l_lb = shortest_path_length_bound(p, upper_m)
    root = root_bit_price(p, flat, [o_len], deadline)
    end_costs = end_phase_bound(p, 0.0, flat, l_lb, [o_len], n_iter=1)[1]
    ev = _Evaluator(p, verbose)
    starts = _constructions(p, flat, root[0], end_costs, deadline)
    starts += [o for o in _end_constructions(p, o_len, end_costs, DEFAULT_N_ENDS, deadline) if o not in starts]
    stats = {"rounds": 0, "screened": 0, "improvements": 0}
    inc = [math.inf, None, None]
    for o in starts:
        if inc[1] is not None and time.perf_counter() > deadline:
            break
        e, tr, res = ev(o)
        if e < inc[0]:
            inc = [e, tr, res]
    if inc[1] is None:
        raise ValueError("t_tot_s: no visiting order found that fits in the time budget and sends every bit "
                         f"(the shortest path found is {upper_m:.4g} m, at least {l_lb:.4g} m for any order)")
    finished = time.perf_counter() <= deadline and _improve(p, flat, ev, inc, int(n_eval), deadline, stats)
    e, tr, res = inc
    lb = lower_bound_5_26(p, [o_len, tr.order], l_lb, root, [(float(res.bit_price), float(res.stop_price))], flat,
                          deadline)
    finished = finished and lb.complete
    bound = min(lb.value_j, e)
    counts = {"n_lp": ev.n_lp, "n_orders": ev.n_orders, "n_rounds": stats["rounds"],
              "n_improvements": stats["improvements"], "n_screened": stats["screened"], "n_starts": len(starts),
              "lower_bound": lb.as_dict()}
    return SiteVisitSolution(tr.order, tr.final_route, tr.final_pos, tr, res.t_tr, res.t_st, e, res.comm_energy_j,
                             res.motion_energy_j, "feasible" if finished else "time_limit",
                             max(0.0, (e - bound) / max(abs(e), 1e-12)), bound, time.perf_counter() - t0,
                             "order_local_search", ev.n_lp, ev.n_orders, counts=counts)
