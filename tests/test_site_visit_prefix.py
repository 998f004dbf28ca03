"""Bounds on partial visiting orders of the fast path of (5.26): the causality-aware prefix
bound (site_visit.prefix_bound) and the stop-price groups of the additive bound
(site_visit.fast.stop_level_tables) are <= the fixed-order LP of every completion and every
final position (brute force on small instances); the searches with and without them prove
the same optimum on seeded instances, low to high demand; the 7-POI acceptance case reports
its search counters."""

import itertools
import math

import numpy as np
import pytest

from commaware.site_visit.fast import FlatRoutes, held_karp, solve_site_visit, stop_groups, stop_level_tables
from commaware.site_visit.order_lp import solve_order_lp
from commaware.site_visit.prefix_bound import PrefixBound, coarsen, min_stair
from commaware.site_visit.problem import trajectory
from test_site_visit_milp import instance


def _all_lps(p):
    """LP value of every (order, final position) of a small instance (final route 0)."""
    n = p.m - 1
    out = {}
    for perm in itertools.permutations(range(1, n + 1)):
        order = (0,) + perm
        fr = p.finals[order[-1]][0]
        out[order] = [solve_order_lp(p, trajectory(p, order, 0, k)).energy_j for k in range(fr.n_acpt.size)]
    return out


def _rest_lengths(p):
    m, n = p.m, p.m - 1
    return held_karp(np.broadcast_to(p.length_matrix(), (n, m, m)), np.zeros(m))


# (seed, POIs, Q_i/B, alpha_dB, T): low demand, high demand, near the time limit (Q close to R_max T)
SMALL = [(0, 3, 20.0, 75.0, 150.0), (1, 3, 100.0, 75.0, 150.0), (2, 4, 250.0, 70.0, 150.0),
         (3, 3, 300.0, 70.0, 160.0), (4, 3, 380.0, 70.0, 160.0)]


@pytest.mark.parametrize("seed,n_poi,qb,alpha,t", SMALL)
def test_prefix_bound_is_below_every_completion(seed, n_poi, qb, alpha, t):
    p = instance(seed, n_poi, qb, alpha, t=t)
    res = _prefix_bounds(p, _all_lps(p))
    for pre, (b, best) in res.items():
        assert b <= best * (1 + 1e-9) + 1e-9, (pre, b, best)
    assert any(math.isfinite(best) for _, best in res.values())


def _prefix_bounds(p, lps):
    """(prefix, bound, best LP over its completions) for every prefix of every order."""
    pb = PrefixBound(p, _rest_lengths(p))
    L = p.length_matrix()
    n = p.m - 1
    out = {}
    for order in lps:
        for d in range(n + 1):
            pre = order[: d + 1]
            if pre in out:
                continue
            S = sum(1 << (u - 1) for u in order[d + 1:])
            length = sum(L[pre[r], pre[r + 1]] for r in range(d))
            w_pre = min([math.inf] + [float(p.edges[(pre[r], pre[r + 1])].einv.min()) / p.comm.k for r in range(d)])
            best = min(min(v) for o, v in lps.items() if o[: d + 1] == pre)
            out[pre] = (pb.value(pre, S, length, w_pre), best)
    return out


def test_prefix_bound_proves_infeasible_completions():
    # T = 160 s barely above the least feasible T (151.6 s): some prefixes leave too little time
    # for the bits still to gather; the bound says inf exactly on (a subset of) those
    p = instance(4, 3, 380.0, 70.0, t=160.0)
    res = _prefix_bounds(p, _all_lps(p))
    inf_pre = [pre for pre, (b, _) in res.items() if math.isinf(b)]
    assert inf_pre and any(math.isfinite(b) for b, _ in res.values())
    assert all(math.isinf(res[pre][1]) for pre in inf_pre)


@pytest.mark.parametrize("seed,n_poi,qb,alpha,t", SMALL)
def test_stop_level_tables_are_below_every_completion(seed, n_poi, qb, alpha, t):
    p = instance(seed, n_poi, qb, alpha, t=t)
    lps = _all_lps(p)
    flat = FlatRoutes(p)
    rng = np.random.default_rng(seed)
    for levels in (1, 2, 4):
        groups = stop_groups(p, levels, flat)
        assert groups[0] <= levels
        for lam in (1e-4, 1e-2, 0.3):
            nu = rng.uniform(0, 0.05, n_poi)
            tabs = stop_level_tables(p, lam, nu, groups, flat)
            for order, vals in lps.items():
                for k, lp in enumerate(vals):
                    a = int(groups[1][order[-1]][0][k])
                    _, W, F, const = tabs[a]
                    b = sum(W[r, order[r], order[r + 1]] for r in range(n_poi)) + F[order[-1]][0][k] + const
                    assert b <= lp * (1 + 1e-9) + 1e-9, (levels, lam, order, k, b, lp)
                    # the other groups exclude this position
                    assert all(math.isinf(tabs[c][2][order[-1]][0][k]) for c in range(len(tabs)) if c != a)


@pytest.mark.parametrize("seed", range(6))
def test_pruned_and_unpruned_searches_give_the_same_optimum(seed):
    rng = np.random.default_rng([11, seed])
    n_poi = int(rng.integers(3, 6))
    qb = float(rng.choice([20.0, 120.0, 300.0]))
    t = float(rng.uniform(150.0, 220.0)) if qb < 300 else 260.0
    p = instance(seed, n_poi, qb, 70.0, t=t)
    try:
        plain = solve_site_visit(p, prefix_bound=False, stop_levels=1)
    except ValueError as e:  # an infeasible draw must be infeasible for every variant
        with pytest.raises(ValueError, match="t_tot_s"):
            solve_site_visit(p)
        assert "t_tot_s" in str(e)
        return
    for kw in ({}, {"stop_levels": 3}, {"prefix_bound": True, "stop_levels": 4}):
        s = solve_site_visit(p, **kw)
        assert s.status == plain.status == "optimal" and s.gap <= 1e-6
        assert s.energy_j == pytest.approx(plain.energy_j, rel=1e-6)
        assert s.counts["n_nodes"] >= 1 and s.counts["n_tables"] >= 1


def test_stop_levels_must_be_a_positive_integer():
    p = instance(0, 3, 20.0)
    with pytest.raises(ValueError, match="stop_levels: must be an integer >= 1"):
        solve_site_visit(p, stop_levels=0)


def test_prefix_bound_prunes_the_high_demand_acceptance_case(map100):
    # counts, not time: at Q/B = 300 bits/Hz per POI the prefix bound cuts the search to few
    # leaves; the optimum is the one of the search without it
    from test_site_visit_causal import _problem
    from conftest import POIS7

    p = _problem(map100, POIS7, 300.0, 280.0, 6.0)  # coarse sub-routes: the search without it stays short
    with_pb = solve_site_visit(p)
    without = solve_site_visit(p, prefix_bound=False)
    assert with_pb.energy_j == pytest.approx(without.energy_j, rel=1e-6)
    assert with_pb.counts["n_prefix_pruned"] > 0
    assert with_pb.counts["n_leaves"] < without.counts["n_leaves"]


def test_staircases_min_and_coarsening_stay_below():
    rng = np.random.default_rng(4)
    ts, ws = [], []
    for _ in range(3):
        t = np.r_[0.0, np.cumsum(rng.uniform(0.5, 3.0, 20))]
        ts.append(t)
        ws.append(np.sort(rng.uniform(0.1, 5.0, t.size))[::-1])
    t, w = min_stair(ts, ws)
    tc, wc = coarsen(t, w, 5)
    assert tc.size <= 5 and tc[0] == 0.0
    grid = np.linspace(0.0, t[-1] + 5.0, 2000)
    at = lambda tt, ww: ww[np.searchsorted(tt, grid, side="right") - 1]  # noqa: E731
    exact = np.min([at(a, b) for a, b in zip(ts, ws)], axis=0)
    np.testing.assert_allclose(at(t, w), exact)
    assert np.all(at(tc, wc) <= exact + 1e-15)
    assert np.all(np.diff(wc) <= 0)


@pytest.mark.parametrize("seed,n_poi,qb,alpha,t", SMALL)
def test_position_bounds_are_below_each_fixed_order_lp(seed, n_poi, qb, alpha, t):
    p = instance(seed, n_poi, qb, alpha, t=t)
    lps = _all_lps(p)
    pb = PrefixBound(p, _rest_lengths(p))
    for order, vals in lps.items():
        w_pre = min(float(p.edges[(order[r], order[r + 1])].einv.min()) / p.comm.k for r in range(n_poi))
        b = pb.position_values(order, 0, list(range(len(vals))), w_pre)
        assert np.all(b <= np.asarray(vals) * (1 + 1e-9) + 1e-9), (order, b, vals)
        assert np.all(np.isinf(b) <= np.isinf(vals))  # inf only where the LP is infeasible


def test_subset_channels_match_the_loop():
    p = instance(2, 4, 100.0, 70.0)
    pb = PrefixBound(p, _rest_lengths(p))
    n = p.m - 1
    for S in range(1 << n):
        R = [u for u in range(1, n + 1) if (S >> (u - 1)) & 1]
        for v in range(p.m):
            ref = min([pb.e_min[a, b] for a in R + [v] for b in R if a != b] + [math.inf])
            assert pb.w_b[S, v] == ref, (S, v)
