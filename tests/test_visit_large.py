"""plan_visit beyond the exact order search (5.26): the local search over orders and its certified lower bound.

Claims: the lower bound never exceeds the optimum (1-tree bound against brute force, the plan's bound and
each of its parts against the exact search), the local search is never below the optimum, the result is
deterministic, the limits and the new parameters are checked with messages naming the plan and the key.
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from commaware.channel import ChannelParams
from commaware.channel.maps import ChannelMap
from commaware.site_visit import plan_visit
from commaware.site_visit.large import neighbourhood, path_local_search
from commaware.site_visit.large_bound import path_one_tree_bound
from commaware.site_visit.plan import EXACT_MAX_POIS, MAX_POIS, least_feasible_time_s

START = [38.0, 28.0]


@pytest.fixture(scope="module")
def yard():
    """A 40 m x 30 m yard (0.5 m cells) of path loss and shadowing-like ripples, station at (5, 5), in 1/W."""
    x = np.arange(0.0, 40.0 + 1e-9, 0.5)
    y = np.arange(0.0, 30.0 + 1e-9, 0.5)
    X, Y = np.meshgrid(x, y)
    prm = ChannelParams(52.0, 2.5, 16.0, 3.0, 2.0)
    mean = prm.alpha_db - 10 * prm.n_pl * np.log10(np.maximum(np.hypot(X - 5.0, Y - 5.0), 0.5))
    mean = mean + 4.0 * np.sin(X / 3.1) * np.cos(Y / 2.3)
    return ChannelMap.from_db(x, y, mean, np.full_like(mean, 4.0), (5.0, 5.0), prm, unit="1/W")


def _pois(k, seed):
    return np.random.default_rng([seed, k]).uniform([2.0, 2.0], [38.0, 28.0], (k, 2))


def test_one_tree_bound_is_below_every_path():
    """path_one_tree_bound <= the least path (brute force over all orders) for random asymmetric costs, and
    close to it for distances between points."""
    for seed in range(6):
        rng = np.random.default_rng(seed)
        m = 7
        if seed % 2:
            c = rng.uniform(1.0, 10.0, (m, m))
        else:
            xy = rng.uniform(0.0, 40.0, (m, 2))
            c = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
        c[:, 0] = np.inf
        np.fill_diagonal(c, np.inf)
        end = rng.uniform(0.0, 5.0, m)
        best = min(sum(c[o[r], o[r + 1]] for r in range(m - 1)) + end[o[-1]]
                   for o in ((0,) + q for q in itertools.permutations(range(1, m))))
        o = path_local_search(c, end)
        upper = sum(c[o[r], o[r + 1]] for r in range(m - 1)) + end[o[-1]]
        bound = path_one_tree_bound(c, end, upper)
        assert bound <= best + 1e-9 and upper >= best - 1e-9
        if seed % 2 == 0:  # distances: the 1-tree ascent gets close
            assert bound >= 0.9 * best


def test_neighbourhood_moves_are_distinct_orders_from_the_start():
    for n in (1, 2, 5):
        mv = neighbourhood(n)
        assert mv.shape[1] == n + 1
        assert np.all(mv[:, 0] == 0) and np.all(np.sort(mv, axis=1) == np.arange(n + 1))
        assert len({tuple(r) for r in mv}) == mv.shape[0] and not np.any(np.all(mv == np.arange(n + 1), axis=1))
    assert neighbourhood(1).shape[0] == 0 and neighbourhood(2).shape[0] == 1


@pytest.mark.parametrize("seed, qb", [(0, 20.0), (1, 20.0), (2, 100.0), (3, 100.0), (4, 250.0)])
def test_local_search_is_not_below_the_optimum_and_its_bound_not_above(yard, seed, qb):
    """k <= EXACT_MAX_POIS: the forced local search finds energy >= the proven optimum, and its lower bound
    (and every part of it) is <= the optimum."""
    pois = _pois(6, seed)
    exact = plan_visit(yard, START, pois, qb, 300.0, baseline=False)
    heur = plan_visit(yard, START, pois, qb, 300.0, baseline=False, order_search="local_search")
    assert exact.method == "order_branch_and_bound" and exact.status == "optimal"
    assert heur.method == "order_local_search" and heur.status == "feasible"
    opt = exact.energy_j
    assert heur.energy_j >= opt * (1 - 1e-7)
    assert heur.lower_bound_j <= opt * (1 + 1e-7) and heur.lower_bound_j > 0
    for part in ("lagrangian_j", "time_pressure_j", "motion_j"):
        assert heur.search["lower_bound"][part] <= opt * (1 + 1e-7)
    assert heur.gap == pytest.approx((heur.energy_j - heur.lower_bound_j) / heur.energy_j)
    assert exact.lower_bound_j <= opt and exact.gap <= 1e-6
    assert sorted(heur.order) == list(range(7))


def test_twenty_pois_give_a_positive_bound_below_the_plan(yard):
    pois = _pois(20, 7)
    assert 20 > EXACT_MAX_POIS
    t_min = least_feasible_time_s(np.vstack([START, pois]), np.r_[0.0, np.full(20, 20.0)], 8.0, 1.0)
    assert t_min < 300.0
    plan = plan_visit(yard, START, pois, 20.0, 300.0)
    assert plan.method == "order_local_search" and plan.status == "feasible"
    assert 0 < plan.lower_bound_j <= plan.energy_j and math.isfinite(plan.gap) and 0 <= plan.gap < 1
    assert sorted(plan.order) == list(range(21))
    assert plan.energy_j <= plan.baseline["energy_j"] + 1e-9
    d = plan.as_dict()
    assert d["lower_bound_j"] == plan.lower_bound_j and d["gap"] == plan.gap


def test_local_search_is_deterministic_and_its_time_limit_binds(yard):
    pois = _pois(8, 11)
    runs = [plan_visit(yard, START, pois, 100.0, 300.0, order_search="local_search") for _ in range(2)]
    dumps = [json.dumps({k: v for k, v in r.as_dict().items() if k != "solve_time_s"}, sort_keys=True) for r in runs]
    assert dumps[0] == dumps[1]
    cut = plan_visit(yard, START, pois, 100.0, 300.0, order_search="local_search", time_limit_s=1e-9)
    assert cut.status == "time_limit" and math.isfinite(cut.gap)
    assert cut.lower_bound_j <= runs[0].energy_j * (1 + 1e-7) <= cut.energy_j * (1 + 1e-6)


def test_more_than_thirty_pois_are_refused(yard):
    pois = _pois(MAX_POIS + 1, 0)
    with pytest.raises(ValueError, match=r"^plan 'big': pois_m has 31 POIs; plan_visit takes at most 30 "):
        plan_visit(yard, START, pois, 10.0, 900.0, what="plan 'big'")


BAD = [  # keyword arguments -> fragment of the message
    ({"order_search": "fast"}, "visit: order_search must be one of ['auto', 'exact', 'local_search'], got 'fast'"),
    ({"order_search": None}, "visit: order_search must be one of ['auto', 'exact', 'local_search'], got None"),
    ({"order_search": 1}, "visit: order_search must be one of ['auto', 'exact', 'local_search'], got 1"),
    ({"time_limit_s": 0.0}, "visit: time_limit_s must be a number > 0 (s), got 0.0"),
    ({"time_limit_s": -5}, "visit: time_limit_s must be a number > 0 (s), got -5"),
    ({"time_limit_s": float("nan")}, "visit: time_limit_s must be a number > 0 (s), got nan"),
    ({"time_limit_s": "60"}, "visit: time_limit_s must be a number > 0 (s), got '60'"),
    ({"time_limit_s": True}, "visit: time_limit_s must be a number > 0 (s), got True"),
]


@pytest.mark.parametrize("kwargs, message", BAD, ids=[repr(k) for k, _ in BAD])
def test_bad_order_search_and_time_limit_are_refused(yard, kwargs, message):
    with pytest.raises(ValueError) as info:
        plan_visit(yard, START, _pois(3, 0), 20.0, 300.0, **kwargs)
    assert message in str(info.value)


def test_exact_order_search_refuses_more_than_fourteen_pois(yard):
    with pytest.raises(ValueError, match=r"visit: pois_m has 15 POIs; order_search='exact' takes at most 14"):
        plan_visit(yard, START, _pois(15, 0), 10.0, 600.0, order_search="exact")


def test_infeasible_budget_beyond_eight_pois_names_a_lower_bound(yard):
    pois = _pois(12, 3)
    with pytest.raises(ValueError, match=r"visit: t_tot_s = 30 s is infeasible: the least feasible T is at least"):
        plan_visit(yard, START, pois, 10.0, 30.0)
