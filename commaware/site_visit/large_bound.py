"""A certified lower bound on the optimum of (5.26) in polynomial time (ch. 5.2), for many POIs.

The exact search of :mod:`.fast` bounds every visiting order at once by minimising an additive
Lagrangian weight over all orders with a Held-Karp table (2^n n entries). Beyond ~14 POIs that
table cannot be built; here the minimisation over orders is replaced by a relaxation that is
provably <= it, so the bound stays valid. Four bounds, all valid for every visiting order,
final route and final position; the reported bound is their maximum (:func:`lower_bound_5_26`):

1. **Lagrangian bound with a 1-tree** (:func:`lagrangian_path_bound`). For any bit price
   lambda >= 0, :func:`.fast.lagrangian_tables` (no causality prices) gives leg weights W_ij,
   final weights F_v (the least over v's final routes and positions) and a constant c(lambda)
   with, for every order o = (0, o_1, .., o_n) (module docstring of :mod:`.fast`)

       J_o >= c(lambda) + sum_{r < n} W[o_r, o_{r+1}] + F[o_n]              (weak duality).

   Without causality prices the weight of a leg does not depend on its position, and the leg
   i -> j runs over the sub-routes of j -> i reversed (the same channels), so W is symmetric
   up to rounding; c_ij = min(W_ij, W_ji) can only lower the right-hand side. Append a sink s
   with edge costs c_vs = F_v (v a POI; no edge 0 - s): the right-hand side is then at least
   the cost of the cheapest Hamiltonian path 0 -> .. -> s in an undirected graph. That
   minimum is bounded below by the Held-Karp 1-tree bound (Held & Karp 1970, 1971): every
   Hamiltonian path P from 0 to s is a spanning tree with degrees b (b_0 = b_s = 1, b_u = 2),
   so for any node prices p,

       c(P) = c(P) + sum_u p_u (deg_P(u) - b_u) >= MST(c_ij + p_i + p_j) - sum_u p_u b_u,

   polynomial (a minimum spanning tree of n + 2 nodes) and valid for every p; p is improved
   by subgradient steps on deg_T - b (:func:`path_one_tree_bound`). Every lambda gives a valid
   bound; the best over a golden-section search on log lambda and the incumbent's bit price
   is taken. The stop-price variant of :func:`.fast.lagrangian_tables` (``mu`` = a stop price,
   ``s_max`` >= the stop budget T - L/v_max of every order, here T - L_lb/v_max with L_lb a
   lower bound on the shortest visiting path) is bounded the same way.

2. **Time bound without causality** (:func:`time_pressure_bound`): the causality-free
   relaxation of every order at once, as the root of :mod:`.prefix_bound` with the shortest
   visiting length replaced by a lower bound L_lb on it (a 1-tree bound on the lengths, and
   at least the sum of the shortest edge into each POI). Every order moves L >= L_lb metres; the
   leg into POI u lasts at least t_u (its shortest in-edge / v_max) on channels no worse than
   w_in(u) (the best channel of an edge into u); the other L_lb / v_max - sum_u t_u seconds of
   leg time are on channels no worse than w_B (the best channel of every E sub-route); the
   remaining T - L_lb / v_max seconds (excess leg time, stops, the final phase) are on the
   staircase min(w_B, stair(tau)) of the final routes of every POI (at time tau after the last
   POI the robot is on a channel no better than stair(tau); :mod:`.prefix_bound`). Moving
   every second of a schedule to a pool of no better channel and dropping the causality rows
   only lowers the cost; the cost of q bits in t seconds on channel w is at least the convex
   time-sharing curve of the rates (Lemma 20), pieces of capacity t (R^{l+1} - R^l) at
   marginal cost w a_l, so the least cost is the greedy fill of the cheapest pieces up to
   Q_tot / B, plus kappa_M L_lb. This bound carries the time pressure of high demand, where
   the Lagrangian bound with one stop price is weak.

3. **End-phase Lagrangian bound** (:func:`end_phase_bound`). The bits of the last POI v leave only
   after v is visited: the causality row of the last leg caps what the legs (their sub-routes
   and stops) send, X <= Q_tot/B - Q_v/B, so the final route sends Y >= Q_v/B and, by the
   demand row, Y >= Q_tot/B - X. For a bit price lambda >= 0, the communication of a sub-route
   h of the legs costs at least lambda x_h + (tau_h + s_h) g_h (g of :func:`.order_lp.g_price`:
   the Lagrangian value of one second there); the legs' stops last at most T - L/v_max <= T' =
   T - L_lb/v_max seconds in all and g_h >= g_E (the least g over every E sub-route, <= 0), so
   the legs cost at least kappa_M L + lambda X + sum_h tau_h g_h + T' g_E. The final route moves
   at v_max to its final position N_k (kappa_M D_k) and stops at acceptable indices <= N_k for
   at most T' - D_k/v_max seconds; moving that stop time to N_k (the least channel of them,
   acceptable indices being prefix minima) and giving it all of T' - D_k/v_max only lowers its
   cost, to G_k(Y) (the time-sharing pieces of Lemma 20 filled cheapest first). With
   lambda X >= lambda (Q_tot/B - Y), every order o ending at v costs at least

       lambda Q_tot/B + T' g_E + sum_legs w_ij(lambda) + H_v(lambda),
       w_ij = sum_{h in E_ij} (kappa_M l_h + tau_h g_h),
       H_v = min_k [kappa_M D_k + min_{y >= Q_v/B} (G_k(y) - lambda y)]    (:func:`final_phase_value`),

   additive over the legs with an end cost, bounded by the 1-tree as bound 1 (on the least of
   w_ij and w_ji, which are equal up to rounding: the same sub-routes either way). At lambda = 0
   it is kappa_M L plus "to go or not to go" (5.1) for the last POI's bits: at low demand what
   separates the optimum from the shortest path, which may end where sending those bits is
   dear; lambda > 0 also prices the bits the legs send. lambda = 0, a golden-section search on
   log(lambda) and the incumbent's bit price are tried.

4. The length bound L_lb itself, times kappa_M (motion energy alone).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .fast import FlatRoutes, lagrangian_tables
from .order_lp import g_price
from .prefix_bound import min_stair
from .problem import SiteVisitProblem

__all__ = ["path_one_tree_bound", "shortest_path_length_bound", "lagrangian_path_bound", "time_pressure_bound",
           "root_bit_price", "final_phase_value", "end_phase_bound", "end_phase_bit_price", "LowerBound",
           "lower_bound_5_26"]

#: Subgradient iterations of the 1-tree bound: at a trial bit price, for the best ones.
ONE_TREE_ITER_TRIAL = 60
ONE_TREE_ITER_FULL = 300
#: Golden-section steps on log(lambda) of the Lagrangian bound (as the exact search's root).
LAMBDA_STEPS = 20


def _mst(c: np.ndarray) -> tuple[float, np.ndarray]:
    """Weight and node degrees of a minimum spanning tree of the dense symmetric ``c`` (Prim;
    ``inf`` = no edge; ties to the lowest index, so the result is deterministic)."""
    n = c.shape[0]
    in_tree = np.zeros(n, dtype=bool)
    in_tree[0] = True
    key = c[0].copy()
    parent = np.zeros(n, dtype=int)
    deg = np.zeros(n, dtype=int)
    total = 0.0
    for _ in range(n - 1):
        cand = np.where(in_tree, np.inf, key)
        j = int(np.argmin(cand))
        if not math.isfinite(cand[j]):
            return math.inf, deg
        total += float(cand[j])
        deg[j] += 1
        deg[parent[j]] += 1
        in_tree[j] = True
        upd = c[j] < key
        key = np.where(upd, c[j], key)
        parent = np.where(upd, j, parent)
    return total, deg


def path_one_tree_bound(c: np.ndarray, end_cost: np.ndarray, upper: float, n_iter: int = ONE_TREE_ITER_FULL,
                        deadline: float = math.inf) -> float:
    """Held-Karp 1-tree lower bound on min over Hamiltonian paths of ``c`` from node 0 through every
    node, plus ``end_cost`` of the last one (module docstring, bound 1).

    Parameters
    ----------
    c : (m, m) array
        Leg costs c[i, j] (``inf`` where no leg; the diagonal and column 0 are ignored). The
        symmetric min(c_ij, c_ji) is used, which is <= either direction.
    end_cost : (m,) array
        Cost of ending at each node (entry 0 ignored: node 0 is the start).
    upper : float
        The cost of some path (an upper bound on the minimum), for the Polyak step length; a
        loose value only slows the ascent, the bound stays valid.
    n_iter : int
        Subgradient iterations on the node prices.
    deadline : float
        ``time.perf_counter()`` value after which the ascent stops (the best bound so far is returned).

    Returns
    -------
    float
        A lower bound on the minimum (same unit as ``c``); ``inf`` if no path exists.
    """
    m = c.shape[0]
    if m == 1:
        return 0.0
    big = np.full((m + 1, m + 1), np.inf)
    sym = np.minimum(c[:m, :m], c[:m, :m].T)
    big[:m, :m] = sym
    big[1:m, m] = big[m, 1:m] = end_cost[1:]
    np.fill_diagonal(big, np.inf)
    big[0, m] = big[m, 0] = np.inf
    b = np.full(m + 1, 2.0)
    b[0] = b[m] = 1.0
    pen = np.zeros(m + 1)
    best, alpha, stall = -math.inf, 2.0, 0
    for _ in range(max(1, int(n_iter))):
        val, deg = _mst(big + pen[:, None] + pen[None, :])
        if not math.isfinite(val):
            return math.inf
        val -= float(pen @ b)
        if val > best + 1e-12 * abs(best if math.isfinite(best) else 0.0):
            best, stall = val, 0
        else:
            stall += 1
            if stall >= 10:
                alpha, stall = alpha / 2.0, 0
        sub = deg - b
        norm = float(sub @ sub)
        if norm == 0.0 or alpha < 1e-6 or time.perf_counter() > deadline:
            break  # norm 0: the tree is a Hamiltonian path, the bound is exact
        step = alpha * max(upper - val, 1e-9 * max(abs(upper), 1.0)) / norm
        pen = pen + step * sub
    return best


def shortest_path_length_bound(p: SiteVisitProblem, upper_m: float, n_iter: int = ONE_TREE_ITER_FULL) -> float:
    """L_lb (m): a lower bound on the length of every path from node 0 through all POIs: the
    larger of the 1-tree bound on the lengths (end cost 0) and the sum over POIs of the shortest
    edge into each (a path enters every POI once). ``upper_m``: the length of some path."""
    L = p.length_matrix()
    hk = path_one_tree_bound(L, np.zeros(p.m), upper_m, n_iter)
    in_sum = float(np.min(L[:, 1:], axis=0).sum())
    return max(hk, in_sum)


def _end_costs(F) -> np.ndarray:
    """Per node, the least final weight over its final routes and acceptable positions (node 0: inf)."""
    f = np.array([min(float(np.min(x)) for x in row) for row in F])
    f[0] = np.inf
    return f


def lagrangian_path_bound(p: SiteVisitProblem, lam: float, flat, orders, n_iter: int, mu: float | None = None,
                          s_max: float | None = None, deadline: float = math.inf) -> float:
    """Bound 1 of the module docstring at bit price ``lam`` (J): c(lambda) plus the 1-tree bound of
    the leg weights W and final weights F of :func:`.fast.lagrangian_tables` (no causality
    prices; ``mu``/``s_max``: its stop-price variant). ``orders``: known visiting orders, whose
    least weight is the upper value of the subgradient steps."""
    W, F, const = lagrangian_tables(p, lam, (), flat, mu, s_max)
    c, f = W[0], _end_costs(F)
    upper = min(float(sum(c[o[r], o[r + 1]] for r in range(len(o) - 1)) + f[o[-1]]) for o in orders)
    return float(const) + path_one_tree_bound(c, f, upper, n_iter, deadline)


def _stair_all(p: SiteVisitProblem) -> tuple[np.ndarray, np.ndarray]:
    """Staircase (start times s, channel w = E{1/Υ}/K) of the final phase over every POI's final
    routes (:mod:`.prefix_bound`): at time t after its last POI the robot is on a channel no
    better than w at the last start <= t."""
    v, k = p.motion.v_max, p.comm.k
    ts, ws = [], []
    for u in range(1, p.m):
        for fr in p.finals[u]:
            ts.append(np.concatenate([[0.0], np.cumsum(fr.d_m)])[fr.n_acpt] / v)
            ws.append(fr.einv[fr.n_acpt] / k)
    return min_stair(ts, ws)


def time_pressure_bound(p: SiteVisitProblem, length_lb_m: float) -> float:
    """Bound 2 of the module docstring: the causality-free greedy over the time pools of every order.

    Parameters
    ----------
    p : SiteVisitProblem
    length_lb_m : float
        L_lb, a lower bound on the visiting length of every order, m.

    Returns
    -------
    float
        The bound, J; ``inf`` if no order can send Q_tot / B in time.
    """
    r = p.comm.r
    dr = np.diff(r)
    a = np.diff(np.exp2(r)) / dr
    v, k = p.motion.v_max, p.comm.k
    L = p.length_matrix()
    e_min = np.full((p.m, p.m), np.inf)
    for (i, j), e in p.edges.items():
        e_min[i, j] = float(e.einv.min()) / k
    w_in = np.min(e_min[:, 1:], axis=0)
    t_in = np.min(L[:, 1:], axis=0) / v
    l_lb = max(float(length_lb_m), float(t_in.sum()) * v)
    t_a = p.t_tot_s - l_lb / v
    if t_a < -1e-9:
        return math.inf
    w_b = float(e_min[np.isfinite(e_min)].min())
    t_b = max(l_lb / v - float(t_in.sum()), 0.0)
    t_st, w_st = _stair_all(p)
    ends = np.append(t_st[1:], np.inf)
    dur = np.clip(np.minimum(ends, max(t_a, 0.0)) - t_st, 0.0, None)
    ch = np.minimum(w_st, w_b)
    cost = np.concatenate([(w_in[:, None] * a).ravel(), w_b * a, (ch[:, None] * a).ravel()])
    cap = np.concatenate([(t_in[:, None] * dr).ravel(), t_b * dr, (dur[:, None] * dr).ravel()])
    srt = np.argsort(cost, kind="stable")
    cum = np.cumsum(cap[srt])
    q = p.q_tot_norm
    if cum[-1] < q * (1 - 1e-12):
        return math.inf
    fill = np.minimum(cap[srt], np.clip(q - (cum - cap[srt]), 0.0, None))
    return float(fill @ cost[srt]) + p.motion.kappa_m * l_lb


def final_phase_value(p: SiteVisitProblem, route, q_norm: float, t_rem_s: float, lam: float = 0.0) -> float:
    """H(lambda) of bound 3: the least, over the acceptable indices N_k of a final route reachable in
    time, of kappa_M D_k + min_{y >= q_norm} (G_k(y) - lam y), G_k(y) the least energy of sending y
    bits/Hz while moving to N_k at v_max and stopping there for the rest of the time (exact: the
    time-sharing pieces of Lemma 20 filled cheapest first, as :func:`.go_or_not.greedy_comm`).
    At ``lam`` = 0 this is "to go or not to go" (5.1) with Q = ``q_norm`` (Theorem 4).

    Parameters
    ----------
    p : SiteVisitProblem
    route : Route
        A final route L_{v,j} of the last POI v (:class:`.problem.Route`).
    q_norm : float
        Bits that must leave on it, Q_v/B, bits/Hz.
    t_rem_s : float
        Time left for it, T' = T - L_lb/v_max, s.
    lam : float
        Bit price lambda >= 0, J per bit/Hz.

    Returns
    -------
    float
        H, J; ``inf`` if no index can send ``q_norm`` in time.
    """
    r = p.comm.r
    dr, a = np.diff(r), np.diff(np.exp2(r)) / np.diff(r)
    v, k = p.motion.v_max, p.comm.k
    cum = np.concatenate([[0.0], np.cumsum(route.d_m)])
    best = math.inf
    for nk in route.n_acpt:
        t_move = cum[nk] / v
        if t_move > t_rem_s:
            break
        dur = np.append(route.d_m[:nk] / v, t_rem_s - t_move)
        cost = ((route.einv[: nk + 1] / k)[:, None] * a[None, :]).ravel()
        cap = (dur[:, None] * dr[None, :]).ravel()
        srt = np.argsort(cost, kind="stable")
        cost, cap = cost[srt], cap[srt]
        cum_cap = np.cumsum(cap)
        if cum_cap[-1] < q_norm * (1 - 1e-12):
            continue
        fill = np.minimum(cap, np.clip(q_norm - (cum_cap - cap), 0.0, None))
        extra = np.minimum(cost - lam, 0.0) @ (cap - fill)  # more bits where they cost under lam
        best = min(best, float(fill @ cost) - lam * q_norm + float(extra) + p.motion.kappa_m * float(cum[nk]))
    return best


def end_phase_bound(p: SiteVisitProblem, lam: float, flat, length_lb_m: float, orders,
                    n_iter: int = ONE_TREE_ITER_FULL, deadline: float = math.inf) -> tuple[float, np.ndarray]:
    """Bound 3 of the module docstring at one bit price.

    Parameters
    ----------
    p : SiteVisitProblem
    lam : float
        Bit price lambda >= 0, J per bit/Hz.
    flat : FlatRoutes
        The flattened E sub-routes of :mod:`.fast`.
    length_lb_m : float
        L_lb, a lower bound on the visiting length of every order, m.
    orders : sequence of tuples
        Known visiting orders (for the subgradient step lengths only).
    n_iter : int
        Subgradient iterations of the 1-tree.
    deadline : float
        ``time.perf_counter()`` value after which the ascent stops.

    Returns
    -------
    (float, (m,) array)
        The bound, J (``inf`` if no POI's bits can leave in time), and the end costs H_v(lam), J
        (inf for node 0 and for the POIs whose bits cannot leave in time).
    """
    v, km = p.motion.v_max, p.motion.kappa_m
    t_rem = p.t_tot_s - length_lb_m / v
    end = np.full(p.m, np.inf)
    if t_rem <= 0:
        return math.inf, end
    for u in range(1, p.m):
        end[u] = min(final_phase_value(p, fr, float(p.q_norm[u]), t_rem, lam) for fr in p.finals[u])
    g = g_price(flat.w, lam, p.comm.r)
    c = np.full((p.m, p.m), np.inf)
    c[flat.ii, flat.jj] = np.add.reduceat(km * flat.d + flat.d / v * g, flat.starts)
    const = lam * p.q_tot_norm + t_rem * float(g.min())
    if not np.any(np.isfinite(end[1:])):
        return math.inf, end
    upper = min(float(sum(c[o[r], o[r + 1]] for r in range(len(o) - 1)) + end[o[-1]]) for o in orders)
    if not math.isfinite(upper):
        upper = float(np.sum(np.abs(c[np.isfinite(c)]))) + float(np.sum(np.abs(end[np.isfinite(end)])))
    return const + path_one_tree_bound(c, end, upper, n_iter, deadline), end


def _golden_max(f, lo: float, hi: float, deadline: float) -> tuple[float, float]:
    """(x, f(x)) of the best point of a golden-section search for the maximum of ``f`` on [lo, hi]
    (:data:`LAMBDA_STEPS` steps; every evaluated point counts, so a non-concave ``f`` only makes
    the result less good); (lo, -inf) if the deadline allowed no evaluation."""
    gr = (math.sqrt(5) - 1) / 2
    seen: dict = {}

    def val(x):
        if x not in seen:
            seen[x] = f(x)
        return seen[x]

    x1, x2 = hi - gr * (hi - lo), lo + gr * (hi - lo)
    for _ in range(LAMBDA_STEPS):
        if time.perf_counter() > deadline:
            break
        if val(x1) < val(x2):
            lo, x1 = x1, x2
            x2 = lo + gr * (hi - lo)
        else:
            hi, x2 = x2, x1
            x1 = hi - gr * (hi - lo)
    if not seen:
        return lo, -math.inf
    x_best = max(seen, key=lambda x: (seen[x], -x))
    return x_best, float(seen[x_best])


def root_bit_price(p: SiteVisitProblem, flat, orders, deadline: float = math.inf) -> tuple[float, float]:
    """The bit price lambda of the best bound 1 over a golden-section search on log(lambda) (the
    bracket of the exact search's root, :func:`.fast.solve_site_visit`), each trial with
    :data:`ONE_TREE_ITER_TRIAL` subgradient steps. Returns (lambda, its bound in J); every trial
    bound is valid, so the value is one."""
    a_max = float(np.max(np.diff(np.exp2(p.comm.r)) / np.diff(p.comm.r)))
    w_min = min(float(flat.w.min()), min(float(fr.einv.min()) for fl in p.finals for fr in fl) / p.comm.k)
    x, val = _golden_max(lambda x: lagrangian_path_bound(p, math.exp(x), flat, orders, ONE_TREE_ITER_TRIAL,
                                                         deadline=deadline),
                         math.log(w_min * 1e-3), math.log(w_min * a_max * 4.0), deadline)
    return math.exp(x), val


def end_phase_bit_price(p: SiteVisitProblem, flat, length_lb_m: float, orders,
                        deadline: float = math.inf) -> tuple[float, float]:
    """(lambda, bound J) of the best bound 3: lambda = 0 (the plain end phase (5.1)) and a
    golden-section search on log(lambda) over [w_min 1e-3, w_max a_max 4] (w over every E
    sub-route; the price of a bit sent on the legs), trials with :data:`ONE_TREE_ITER_TRIAL` steps."""
    a_max = float(np.max(np.diff(np.exp2(p.comm.r)) / np.diff(p.comm.r)))

    def trial(lam):
        return end_phase_bound(p, lam, flat, length_lb_m, orders, ONE_TREE_ITER_TRIAL, deadline)[0]

    zero = trial(0.0)
    x, val = _golden_max(lambda x: trial(math.exp(x)), math.log(float(flat.w.min()) * 1e-3),
                         math.log(float(flat.w.max()) * a_max * 4.0), deadline)
    return (math.exp(x), val) if val > zero else (0.0, zero)


@dataclasses.dataclass(frozen=True)
class LowerBound:
    """A certified lower bound on the optimum of (5.26) (module docstring), J.

    ``value_j``: the bound (the largest of the parts); ``lagrangian_j`` (bound 1, the best over
    the bit prices tried) at ``bit_price``; ``time_pressure_j`` (bound 2); ``end_phase_j`` (bound
    3) at ``end_phase_bit_price``; ``motion_j`` = kappa_M ``length_lb_m`` (bound 4); ``complete``:
    False when the deadline cut the ascent (the value is still a valid bound, maybe a weaker one)."""

    value_j: float
    lagrangian_j: float
    bit_price: float
    time_pressure_j: float
    end_phase_j: float
    end_phase_bit_price: float
    motion_j: float
    length_lb_m: float
    complete: bool

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def lower_bound_5_26(p: SiteVisitProblem, orders, length_lb_m: float, root: tuple[float, float], prices=(),
                     flat=None, deadline: float = math.inf) -> LowerBound:
    """The lower bound of the module docstring on the optimum of (5.26).

    Parameters
    ----------
    p : SiteVisitProblem
    orders : sequence of tuples
        Known visiting orders (for the subgradient step lengths only).
    length_lb_m : float
        L_lb, a lower bound on the visiting length (:func:`shortest_path_length_bound`), m.
    root : (float, float)
        (bit price, bound) of :func:`root_bit_price`.
    prices : sequence of (float, float)
        (bit price, stop price) pairs, e.g. the duals of incumbent fixed-order LPs (J per bit/Hz, W);
        each adds bounds 1 and 3 at that bit price, and the stop-price variant of bound 1.
    flat : optional
        The flattened sub-routes of :mod:`.fast` (built if None).
    deadline : float
        ``time.perf_counter()`` value after which no further bound is computed.

    Returns
    -------
    LowerBound
    """
    flat = flat or FlatRoutes(p)
    lam_best, lag = root
    s_max = max(0.0, p.t_tot_s - length_lb_m / p.motion.v_max)
    trials = [(lam_best, None)] + [(float(b), None) for b, _ in prices if math.isfinite(b) and b > 0] \
        + [(float(b), float(s)) for b, s in prices if math.isfinite(b) and b > 0 and math.isfinite(s)]
    complete = True
    for lam, mu in trials:
        if time.perf_counter() > deadline:
            complete = False
            break
        val = lagrangian_path_bound(p, lam, flat, orders, ONE_TREE_ITER_FULL, mu, s_max if mu is not None else None,
                                    deadline)
        if val > lag:
            lag, lam_best = val, lam
    lam_end, ep = end_phase_bit_price(p, flat, length_lb_m, orders, deadline)
    for lam in [lam_end] + [float(b) for b, _ in prices if math.isfinite(b) and b >= 0]:
        if time.perf_counter() > deadline:
            complete = False
            break
        val = end_phase_bound(p, lam, flat, length_lb_m, orders, ONE_TREE_ITER_FULL, deadline)[0]
        if val > ep:
            ep, lam_end = val, lam
    tp = time_pressure_bound(p, length_lb_m)
    motion = p.motion.kappa_m * length_lb_m
    return LowerBound(max(lag, tp, ep, motion), lag, lam_best, tp, ep, lam_end, motion, float(length_lb_m),
                      complete and time.perf_counter() <= deadline)
