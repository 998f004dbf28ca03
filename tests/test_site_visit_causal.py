"""The causality-aware Lagrangian bound of the fast path of (5.26) (site_visit.causal_bound):
the chain greedy is the exact LP optimum of its relaxation, L(mu) is a lower bound on the
fixed-order LP and equals it at the LP's own stop price (strong duality), the range bounds
are valid for every final position, and the fast path keeps the brute-force optimum on the
100 x 100 cell map of the 7-POI acceptance case."""

import itertools
import math

import numpy as np
import pytest
import scipy.optimize as so

from commaware.comm import k_coefficient
from commaware.site_visit import plan as plan_mod
from commaware.site_visit.causal_bound import (causal_bound_all_k, causal_lagrangian_bound, chain_greedy,
                                               prune_positions, truncate_trajectory)
from commaware.site_visit.fast import evaluate_order, solve_site_visit
from commaware.site_visit.go_or_not import CommSetup
from commaware.site_visit.milp import solve_site_visit_milp
from commaware.site_visit.order_lp import solve_order_lp
from commaware.site_visit.problem import build_problem, trajectory
from conftest import POIS7  # the acceptance case; its map is conftest's map100 fixture
from test_site_visit_milp import instance

START = [8.9, 14.6]


def _greedy_reference(cap, g, res):
    """Plain loop: each piece as full as its capacity and the rows r >= g allow."""
    res = list(map(float, res))
    fill = np.zeros(len(cap))
    for i, (c, gi) in enumerate(zip(cap, g)):
        x = max(0.0, min(c, min(res[gi:])))
        fill[i] = x
        for j in range(gi, len(res)):
            res[j] -= x
    return fill, res[-1]


@pytest.mark.parametrize("seed", range(6))
def test_chain_greedy_equals_the_loop_and_the_lp(seed):
    rng = np.random.default_rng(seed)
    n_rows, P = int(rng.integers(1, 6)), int(rng.integers(5, 40))
    cost = np.sort(rng.uniform(0.1, 5.0, P))
    cap = rng.uniform(0.0, 3.0, P)
    g = rng.integers(0, n_rows + 1, P)
    res = np.append(np.sort(rng.uniform(0, 0.5 * cap.sum(), n_rows)), 0.4 * cap.sum())
    fill = chain_greedy(cap, g, res)
    ref, left = _greedy_reference(cap, g, res)
    if left > 1e-9:
        assert fill is None
        return
    np.testing.assert_allclose(fill, ref, atol=1e-12)
    # polymatroid greedy = LP optimum of min cost.fill, rows sum_{g <= r} fill <= res_r, total = demand
    A = np.array([(g <= r).astype(float) for r in range(n_rows)]).reshape(n_rows, P)
    lp = so.linprog(cost, A_ub=A if n_rows else None, b_ub=res[:-1] if n_rows else None,
                    A_eq=np.ones((1, P)), b_eq=[res[-1]], bounds=list(zip(np.zeros(P), cap)), method="highs")
    assert lp.status == 0
    assert float(cost @ fill) == pytest.approx(lp.fun, rel=1e-9, abs=1e-9)


def test_chain_greedy_reports_an_unmeetable_demand():
    assert chain_greedy(np.array([1.0, 1.0]), np.array([0, 1]), np.array([5.0, 3.0])) is None


@pytest.mark.parametrize("seed,qb,alpha,q1", [(6, 150.0, 70.0, 10.0), (1, 100.0, 75.0, 0.0), (3, 300.0, 70.0, 0.0),
                                              (0, 20.0, 75.0, 5.0)])
def test_lagrangian_bound_is_below_the_lp_and_tight_at_its_stop_price(seed, qb, alpha, q1):
    p = instance(seed, 4, qb, alpha, t=150.0 if qb < 300 else 260.0, q1=q1)
    rng = np.random.default_rng(seed)
    n_tight = 0
    for perm in list(itertools.permutations(range(1, 5)))[:6]:
        order = (0,) + perm
        fr = p.finals[order[-1]][0]
        tr_full = trajectory(p, order, 0, fr.n_acpt.size - 1)
        lps = []
        for k in range(fr.n_acpt.size):
            tr = trajectory(p, order, 0, k)
            res = solve_order_lp(p, tr)
            lps.append(res.energy_j)
            for mu in np.r_[0.0, rng.uniform(0, 2.0, 3)]:
                assert causal_lagrangian_bound(p, tr, mu)[0] <= res.energy_j * (1 + 1e-9) + 1e-9
            if res.status == "optimal":
                assert causal_lagrangian_bound(p, tr, res.stop_price)[0] == pytest.approx(res.energy_j, rel=1e-7)
                n_tight += 1
        # one bound for the positions k_min..K is below each of their LPs
        for k_min in range(fr.n_acpt.size):
            for mu in (0.0, 0.3):
                assert causal_bound_all_k(p, tr_full, k_min, mu) <= min(lps[k_min:]) * (1 + 1e-9) + 1e-9
    assert n_tight > 0


def test_truncated_trajectories_equal_built_ones_and_pruning_keeps_what_it_must():
    p = instance(8, 4, 150.0, 68.0, sub=3.0)
    order = (0, 2, 4, 1, 3)
    fr = p.finals[order[-1]][0]
    K = fr.n_acpt.size - 1
    tr_full = trajectory(p, order, 0, K)
    lps = []
    for k in range(K + 1):
        a, b = truncate_trajectory(p, tr_full, k), trajectory(p, order, 0, k)
        for f in ("d_m", "einv", "tau_mo_s", "starts", "ends", "edge_of", "leg_end", "stop_ok"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        assert (a.final_pos, a.poi_length_m) == (b.final_pos, b.poi_length_m)
        assert a.final_length_m == pytest.approx(b.final_length_m, rel=1e-15)
        lps.append(solve_order_lp(p, b))
    with pytest.raises(ValueError, match="final_pos"):
        truncate_trajectory(p, tr_full, K + 1)
    # at a threshold just above the best LP of the order, that position must survive
    e = np.array([r.energy_j for r in lps])
    best = int(np.argmin(e))
    mus = [r.stop_price for r in lps if math.isfinite(r.stop_price)][:2]
    keep, least = prune_positions(p, tr_full, list(range(K + 1)), mus, float(e[best]) * (1 + 1e-6))
    assert best in keep
    assert all(e[k] >= least * (1 - 1e-9) for k in range(K + 1) if k not in keep)


def test_least_feasible_time_matches_the_loop_over_orders():
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 40, (6, 2))
    q = np.r_[3.0, rng.uniform(1, 50, 5)]
    best = math.inf
    for perm in itertools.permutations(range(1, 6)):
        o = (0,) + perm
        arr = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy[list(o)], axis=0), axis=1))]
        best = min(best, float(np.max(arr / 1.5 + np.cumsum(q[list(o)][::-1])[::-1] / 8.0)))
    assert plan_mod.least_feasible_time_s(xy, q, 8.0, 1.5) == pytest.approx(best, rel=1e-12)


# ------------------------------------------------------------- the 100 x 100 cell map of the acceptance case
def _problem(m, pois, qb, t, sub):
    comm = CommSetup(plan_mod.DEFAULT_RATES, float(k_coefficient(plan_mod.DEFAULT_P_B_TH)))
    xy = np.vstack([START, pois])
    st = plan_mod.best_station_point(m, plan_mod.DEFAULT_MIN_STATION_DIST_M)
    return build_problem(xy, np.r_[0.0, np.full(len(pois), qb)], t, lambda z: m.einv_w(z), st[None, :], comm,
                         plan_mod.PIONEER_LINEAR, sub)


@pytest.mark.parametrize("qb,t", [(20.0, 300.0), (100.0, 300.0), (300.0, 300.0)])
def test_fast_path_equals_brute_force_over_orders_on_the_100_cell_map(map100, qb, t):
    # 4 of the 7 acceptance POIs (24 orders, every final position solved as an LP)
    p = _problem(map100, POIS7[1:5], qb, t, 2.0)
    fast = solve_site_visit(p)
    brute = min(evaluate_order(p, (0,) + perm)[1].energy_j for perm in itertools.permutations(range(1, 5)))
    assert fast.status == "optimal" and fast.gap <= 1e-6
    assert fast.energy_j == pytest.approx(brute, rel=1e-6)
    assert fast.energy_j <= brute * (1 + 1e-9)
    assert fast.lower_bound <= brute * (1 + 1e-9)


def test_fast_path_equals_the_plain_milp_on_the_100_cell_map(map100):
    p = _problem(map100, POIS7[:3], 300.0, 200.0, 5.0)
    fast = solve_site_visit(p)
    plain = solve_site_visit_milp(p, mip_rel_gap=1e-7)
    assert fast.status == "optimal" and plain.status == "optimal"
    assert fast.energy_j == pytest.approx(plain.energy_j, rel=2e-6)


@pytest.mark.parametrize("qb", [20.0, 100.0, 300.0])
def test_seven_pois_causal_bound_keeps_the_optimum(map100, qb):
    # the acceptance instance class (7 POIs), coarser sub-routes so that the search without the
    # causal bound stays short: both searches prove the same optimum
    p = _problem(map100, POIS7, qb, 300.0, 6.0)
    with_cb = solve_site_visit(p)
    without = solve_site_visit(p, causal_bound=False)
    assert with_cb.status == without.status == "optimal"
    assert with_cb.energy_j == pytest.approx(without.energy_j, rel=1e-6)
    assert with_cb.n_lp <= without.n_lp
