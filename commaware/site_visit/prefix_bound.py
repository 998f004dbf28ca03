"""A causality-aware lower bound on every completion of a partial visiting order of (5.26).

The additive Lagrangian bound of :mod:`.fast` prices the causality rows and the stop budget
once per table; at high demand (Q close to R_max T) it is weak: the root bound of the 7-POI
acceptance case at Q/B = 300 bits/Hz per POI is ~0.6 kJ for an optimum of ~23.5 kJ, because
the energy then comes from the time pressure (bits that must leave far from the station,
as soon as they are gathered) and no fixed price sees it. This bound keeps the time and the
causality of the fixed part exactly.

Partial order o_0..o_d (legs 0..d-1 fixed, arrival at v = o_d after the length l_P), remaining
POIs R. Every completion (the legs through R, the final route, the stops) and its fixed-order
LP (:mod:`.order_lp`, Theorem 6.1: tau = l/v_max) satisfy:

- the prefix legs keep their sub-routes, motion times and causality rows
  sum_{h in legs 0..r} q_h <= Qcum_r (r < d: these right-hand sides are known);
- everything else happens in the remaining time T_rem = T - l_P / v_max: the completion legs
  (length L_c >= L_R = the shortest path from v through R, so at least L_R / v_max seconds, on
  sub-routes whose channel is no better than w_B, the best over the E sub-routes among R and v),
  the stops (on channels >= w_s = min(best channel of the prefix, w_B)) and the final phase
  after the last POI u: moving at v_max along a final route of u, or stopped at one of its
  acceptable indices already reached, the robot is at time t after leaving u on a channel >=
  stair_u(t) = w(N_k) for D_k / v_max <= t < D_{k+1} / v_max (D_k: distance to N_k; acceptable
  indices are the prefix minima of the route, so every sub-route before N_{k+1} has a channel
  >= w(N_k)). stair_R = the pointwise min over the possible last nodes (R, or v at a leaf) and
  their final routes, coarsened to a few segments by giving each merged run its last (least)
  value.

Relaxation (each step can only lower the optimum): drop the causality rows r >= d (the
completion's and the unknown right-hand sides); give the completion, for each u in R, t_u =
(the shortest edge into u from R and v) / v_max seconds at channel w_in(u) (the best channel
of those edges), L_R / v_max - sum_u t_u seconds at channel w_B (pool B) and T_rem - L_R /
v_max seconds on the profile min(w_s, stair_R(tau)), tau in [0, T_rem - L_R / v_max) (pool
A). A completion enters each u of R by exactly one leg, of length >= t_u v_max and on
channels >= w_in(u); the rest of its leg time, L_c / v_max - sum_u t_u >= L_R / v_max -
sum_u t_u, is on channels >= w_B (sum_u t_u <= L_R / v_max: a path through R has one in-edge
per u). Map its first L_R / v_max - sum_u t_u seconds to pool B; its final phase (T_f
seconds) to tau in [0, T_f) of pool A (stair_R(tau) <= its channel at tau); its excess leg
time and its stops (T_rem - L_R / v_max - T_f seconds in all, on channels >= w_s) to the
rest of pool A (where the profile is <= w_s). Each second keeps or lowers its channel, so
the cost only decreases. The cost of sending q bits/Hz in t seconds on channel w is at least
the convex piecewise-linear min over time sharing of the rates (Lemma 20): pieces of
capacity t (R^{l+1} - R^l) and marginal cost w a_l, a_l = (2^{R^{l+1}} - 2^{R^l}) /
(R^{l+1} - R^l). What is left is a linear cost over pieces with capacities, a chain of nested
prefix rows and the demand: a truncated polymatroid, minimised exactly by the greedy
(:func:`.causal_bound.chain_greedy`, Edmonds 1970). Adding the motion energy kappa_M (l_P +
L_R) (a lower bound on kappa_M L) gives a lower bound on the LP value of every completion and
every final position; if the greedy cannot meet the demand, no completion is feasible.
"""

from __future__ import annotations

import math

import numpy as np

from .causal_bound import chain_greedy
from .problem import SiteVisitProblem

__all__ = ["PrefixBound", "min_stair", "coarsen"]


class PrefixBound:
    """Precomputed pieces of every E sub-route and the channels w_A, w_B by (R, v) of one
    instance; :meth:`value` is the bound of the module docstring for a partial order."""

    def __init__(self, p: SiteVisitProblem, shortest_rest_m: np.ndarray, n_seg: int = 12):
        self.p = p
        r = p.comm.r
        self.dr = np.diff(r)
        self.a = np.diff(np.exp2(r)) / self.dr
        self.v = p.motion.v_max
        self.rest_m = shortest_rest_m  # (2^n, m): shortest path from v through the POIs of R
        m, n = p.m, p.m - 1
        k = p.comm.k
        self.cost, self.cap = {}, {}
        e_min = np.full((m, m), np.inf)
        for (i, j), e in p.edges.items():
            w = e.einv / k
            self.cost[(i, j)] = (w[:, None] * self.a[None, :]).ravel()
            self.cap[(i, j)] = ((e.d_m / self.v)[:, None] * self.dr[None, :]).ravel()
            e_min[i, j] = float(w.min())
        self.e_min = e_min
        self.len_m = p.length_matrix()
        # by subset R (POI u = bit u-1), built bit by bit (R = R' + {u}, R' < 2^(u-1)):
        # into[R, v] = best channel of an edge v -> R, outof[R, v] = of an edge R -> v,
        # inside[R] = of an edge with both ends in R
        into = np.full((1 << n, m), np.inf)
        outof = np.full((1 << n, m), np.inf)
        inside = np.full(1 << n, np.inf)
        for b in range(n):
            u, lo, hi = b + 1, 0, 1 << b
            into[hi: 2 * hi] = np.minimum(into[lo:hi], e_min[:, u][None, :])
            outof[hi: 2 * hi] = np.minimum(outof[lo:hi], e_min[u, :][None, :])
            inside[hi: 2 * hi] = np.minimum(inside[lo:hi], np.minimum(into[lo:hi, u], outof[lo:hi, u]))
        self.w_b = np.minimum(inside[:, None], into)  # (2^n, m); inf for R empty
        # final phase staircases: per node u, the least channel a robot on one of u's final routes can
        # be on at time t after leaving u (moving at v_max or stopped at an earlier acceptable index)
        self.n_seg = n_seg
        self.stairs = [None] + [self._stair(u, n_seg) for u in range(1, m)]
        self.stair_of_set = {}  # POI bit-set of possible last nodes -> pointwise-min staircase (t_s, w)
        self._rest: dict = {}  # (R, v) -> pool pieces independent of the prefix
        self._path: dict = {}  # depth -> (order, prefix pieces, Qcum) of the current search path
        self._fin: dict = {}  # (node, final route) -> final-route pieces

    def _stair(self, u: int, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
        """(start times (s), channel) of the staircase of node u: segment k starts when N_k is
        reached at v_max (D_k / v_max) and has channel w(N_k) (acceptable indices are the prefix
        minima, so every sub-route before N_{k+1} has a channel >= w(N_k)); pointwise min over u's
        final routes, coarsened to at most ``n_seg`` segments (each merged segment takes its
        least, i.e. last, channel: a lower staircase, still valid)."""
        k = self.p.comm.k
        ts, ws = [], []
        for fr in self.p.finals[u]:
            dk = np.concatenate([[0.0], np.cumsum(fr.d_m)])[fr.n_acpt] / self.v
            ts.append(dk)
            ws.append(fr.einv[fr.n_acpt] / k)
        return coarsen(*min_stair(ts, ws), n_seg)

    def _stair_set(self, mask: int) -> tuple[np.ndarray, np.ndarray]:
        st = self.stair_of_set.get(mask)
        if st is None:
            nodes = np.flatnonzero((mask >> np.arange(self.p.m - 1)) & 1) + 1
            st = coarsen(*min_stair([self.stairs[u][0] for u in nodes], [self.stairs[u][1] for u in nodes]),
                          self.n_seg)
            self.stair_of_set[mask] = st
        return st

    def _prefix_pieces(self, order: tuple):
        """Pieces (cost, capacity, causality row) of the prefix legs, built on the parent's (the
        search extends one leg at a time); also the prefix's Qcum rows."""
        d = len(order) - 1
        if d == 0:
            return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
        hit = self._path.get(d - 1)
        if hit is None or hit[0] != order:
            par = self._prefix_pieces(order[:-1]) if d > 1 else (np.zeros(0), np.zeros(0), np.zeros(0, dtype=int))
            e = (order[-2], order[-1])
            c = self.cost[e]
            qcum = np.cumsum(self.p.q_norm[list(order[:-1])])
            hit = (order, np.concatenate([par[0], c]), np.concatenate([par[1], self.cap[e]]),
                   np.concatenate([par[2], np.full(c.size, d - 1)]), qcum)
            self._path[d - 1] = hit
        return hit[1], hit[2], hit[3]

    def _rest_pieces(self, S: int, v: int):
        """Staircase of pool A (start, channel, end) and the pieces of pool B for (R, v) (cached)."""
        key = (S, v)
        got = self._rest.get(key)
        if got is None:
            t_st, w_st = self._stair_set(S if S else 1 << (v - 1))
            ends = np.append(t_st[1:], np.inf)
            t_b = float(self.rest_m[S, v]) / self.v
            if S and t_b > 0:
                # the leg into each u of R: at least t_u = min in-edge length / v_max seconds on
                # channels >= w_in(u) (in-edges from R and v); the rest of L_R / v_max on channels >= w_B
                rem = np.flatnonzero((S >> np.arange(self.p.m - 1)) & 1) + 1
                src = np.append(rem, v)
                w_in = self.e_min[np.ix_(src, rem)].min(axis=0)
                t_in = self.len_m[np.ix_(src, rem)].min(axis=0) / self.v
                t_extra = max(t_b - float(t_in.sum()), 0.0)
                b_cost = np.concatenate([(w_in[:, None] * self.a[None, :]).ravel(), float(self.w_b[S, v]) * self.a])
                b_cap = np.concatenate([(t_in[:, None] * self.dr[None, :]).ravel(), t_extra * self.dr])
            else:
                b_cost = b_cap = np.zeros(0)
            got = (t_st, w_st, ends, b_cost, b_cap)
            self._rest[key] = got
        return got

    def value(self, order: tuple, S: int, length_m: float, w_prefix_min: float) -> float:
        """Lower bound (J) on every completion of ``order`` (remaining POI bit-set ``S``, prefix
        length ``length_m``, best channel on the prefix ``w_prefix_min``); ``inf`` if none is
        feasible."""
        p = self.p
        v = order[-1]
        d = len(order) - 1
        t_rem = p.t_tot_s - length_m / self.v
        t_b = float(self.rest_m[S, v]) / self.v
        t_a = t_rem - t_b
        if t_a < -1e-9:
            return math.inf
        t_a = max(t_a, 0.0)
        pc, pcap, prow = self._prefix_pieces(order)
        # pool A, the time after L_R / v_max: the final phase (staircase of the possible last nodes,
        # from its start) and the stops and excess leg time (channel >= w_s)
        t_st, w_st, ends, b_cost, b_cap = self._rest_pieces(S, v)
        w_s = min(w_prefix_min, float(self.w_b[S, v])) if S else w_prefix_min
        dur = np.clip(np.minimum(ends, t_a) - t_st, 0.0, None)
        ch = np.minimum(w_st, w_s)
        costs = [pc, (ch[:, None] * self.a[None, :]).ravel(), b_cost]
        caps = [pcap, (dur[:, None] * self.dr[None, :]).ravel(), b_cap]
        rows = [prow, np.full(ch.size * self.a.size + b_cost.size, d)]
        cost, cap, row = np.concatenate(costs), np.concatenate(caps), np.concatenate(rows)
        srt = np.argsort(cost, kind="stable")
        qcum = self._path[d - 1][4] if d else np.zeros(0)
        fill = chain_greedy(cap[srt], row[srt], np.append(qcum, p.q_tot_norm))
        if fill is None:
            return math.inf
        rest = float(self.rest_m[S, v])
        return float(fill @ cost[srt]) + p.motion.kappa_m * (length_m + rest)


    def position_values(self, order: tuple, final_route: int, ks, w_prefix_min: float) -> np.ndarray:
        """Lower bounds (J) on the fixed-order LP of a complete ``order`` ending on
        ``final_route`` at each final position k of ``ks``: the legs' pieces and causality rows
        exactly, the final route's motion up to N_k exactly (after the last POI: no causality
        row), and the stop budget S_k = T - L_k / v_max as one pool on the best channel a stop
        may use (min of the legs' best and w(N_0..N_k)), in the demand row. Valid: every stop of
        the LP is on a channel >= that one and within S_k; moving it there and dropping its
        causality row only lowers the cost. ``inf`` where S_k < 0 or the demand cannot be met."""
        p = self.p
        v = order[-1]
        fr = p.finals[v][final_route]
        key = (v, final_route)
        fin = self._fin.get(key)
        if fin is None:
            w = fr.einv / p.comm.k
            fin = ((w[:, None] * self.a[None, :]).ravel(), ((fr.d_m / self.v)[:, None] * self.dr[None, :]).ravel(),
                   np.concatenate([[0.0], np.cumsum(fr.d_m)]), np.minimum.accumulate(w[fr.n_acpt]))
            self._fin[key] = fin
        f_cost, f_cap, cum_d, w_acc = fin
        pc, pcap, prow = self._prefix_pieces(order)
        n = len(order) - 1
        res = np.append(self._path[n - 1][4], p.q_tot_norm)
        l_poi = float(sum(self.len_m[order[r], order[r + 1]] for r in range(n)))
        out = np.full(len(ks), math.inf)
        na = self.a.size
        for i, k in enumerate(ks):
            nk = int(fr.n_acpt[k])
            length = l_poi + float(cum_d[nk])
            slack = p.t_tot_s - length / self.v
            if slack < -1e-9:
                continue
            w_stop = min(w_prefix_min, float(w_acc[k]))
            cost = np.concatenate([pc, f_cost[: nk * na], w_stop * self.a])
            cap = np.concatenate([pcap, f_cap[: nk * na], max(slack, 0.0) * self.dr])
            row = np.concatenate([prow, np.full(nk * na + na, n)])
            srt = np.argsort(cost, kind="stable")
            fill = chain_greedy(cap[srt], row[srt], res)
            if fill is not None:
                out[i] = float(fill @ cost[srt]) + p.motion.kappa_m * length
        return out

def min_stair(ts: list, ws: list) -> tuple[np.ndarray, np.ndarray]:
    """Pointwise minimum of nonincreasing staircases (start times, values), each starting at 0."""
    t = np.unique(np.concatenate(ts))
    w = np.full(t.size, np.inf)
    for ti, wi in zip(ts, ws):
        idx = np.searchsorted(ti, t, side="right") - 1
        w = np.minimum(w, wi[idx])
    w = np.minimum.accumulate(w)
    return t, w


def coarsen(t: np.ndarray, w: np.ndarray, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``n_seg`` segments: merge runs of segments, each run taking its last (least) value."""
    if t.size <= n_seg:
        return t, w
    cut = np.unique(np.round(np.linspace(0, t.size, n_seg + 1)).astype(int))[:-1]
    last = np.append(cut[1:], t.size) - 1
    return t[cut], w[last]
