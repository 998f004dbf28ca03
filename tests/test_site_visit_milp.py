"""Site-visiting (5.26): the exact fast path (branch and bound over orders + fixed-order LPs)
reaches the optimum of the plain Pyomo/HiGHS MILP; bounds are valid; Theorem 6 holds."""

import itertools

import numpy as np
import pytest

from commaware.site_visit.fast import evaluate_order, lagrangian_tables, solve_site_visit
from commaware.site_visit.go_or_not import CommSetup, LinearMotion, ber_k, varpi
from commaware.site_visit.milp import solve_site_visit_milp
from commaware.site_visit.order_lp import order_dual_bound, relaxed_order_bound, solve_order_lp
from commaware.site_visit.problem import build_problem, split_segment, trajectory
from commaware.site_visit.properties import min_poi_path_lengths, theorem6_violations, theorem7_low_condition

COMM = CommSetup((0, 2, 4, 6, 8), ber_k(1e-6))
PIONEER = LinearMotion(7.4, 0.29, 1.0)


def einv_fn(seed, alpha_db):
    rng = np.random.default_rng(seed)
    k = rng.normal(0, 1 / 15.0, (20, 2))
    ph = rng.uniform(0, 2 * np.pi, 20)

    def f(pts):
        d = np.maximum(np.linalg.norm(pts, axis=1), 1.0)
        sh = 2.6 * np.sqrt(2 / 20) * np.cos(pts @ k.T * 2 * np.pi + ph).sum(1)
        return np.exp(varpi * 9.0) / 10 ** ((alpha_db - 44 * np.log10(d) + sh) / 10)

    return f


def instance(seed, n_poi, qb, alpha=75.0, t=150.0, sub=5.0, q1=0.0):
    rng = np.random.default_rng(seed + 100)
    xy = np.vstack([[45.0, 45.0], rng.uniform(5, 50, (n_poi, 2))])
    q = np.r_[q1, np.full(n_poi, qb)]
    return build_problem(xy, q, t, einv_fn(seed, alpha), np.array([[1.0, 1.0]]), COMM, PIONEER, sub)


CASES = [  # (seed, POIs, Q_i/B, alpha_dB, Q_1/B): low, high, communication-heavy, bits on board
    (0, 3, 20.0, 75.0, 0.0),
    (1, 3, 100.0, 75.0, 0.0),
    (2, 4, 100.0, 70.0, 0.0),
    (3, 4, 150.0, 70.0, 50.0),
    (4, 3, 60.0, 65.0, 0.0),
]


@pytest.mark.parametrize("seed,n_poi,qb,alpha,q1", CASES)
def test_fast_path_equals_plain_milp(seed, n_poi, qb, alpha, q1):
    p = instance(seed, n_poi, qb, alpha, q1=q1)
    fast = solve_site_visit(p)
    plain = solve_site_visit_milp(p, mip_rel_gap=1e-7)
    assert fast.status == "optimal" and fast.gap <= 1e-6
    assert plain.status == "optimal"
    assert fast.energy_j == pytest.approx(plain.energy_j, rel=2e-6)
    assert fast.lower_bound <= plain.energy_j * (1 + 1e-6)
    # Theorem 6 on both solutions (6.1 checked on the MILP's own motion times)
    assert theorem6_violations(p, fast) == []
    assert theorem6_violations(p, plain, t_mo=plain.t_mo, tol=1e-5) == []
    # the MILP's trajectory re-solved as a fixed-order LP gives its objective
    tr = trajectory(p, plain.order, plain.final_route, plain.final_pos)
    assert solve_order_lp(p, tr).energy_j == pytest.approx(plain.energy_j, rel=2e-6)


def test_fast_path_is_best_over_all_orders():
    p = instance(5, 4, 120.0, 70.0)
    fast = solve_site_visit(p)
    best = min(evaluate_order(p, (0,) + perm)[1].energy_j for perm in itertools.permutations(range(1, 5)))
    assert fast.energy_j == pytest.approx(best, rel=1e-9)


def test_bounds_are_lower_bounds():
    p = instance(6, 4, 150.0, 70.0)
    rng = np.random.default_rng(0)
    opt = solve_site_visit(p).energy_j
    for perm in itertools.permutations(range(1, 5)):
        order = (0,) + perm
        fr = p.finals[order[-1]][0]
        for k in range(fr.n_acpt.size):
            tr = trajectory(p, order, 0, k)
            lp = solve_order_lp(p, tr).energy_j
            assert relaxed_order_bound(p, tr) <= lp * (1 + 1e-9)
            for _ in range(2):
                lam, nu = rng.uniform(0, 0.5), rng.uniform(0, 0.1, 4)
                assert order_dual_bound(p, tr, lam, nu) <= lp * (1 + 1e-9) + 1e-9
    for lam in (0.0, 0.01, 0.1):
        W, F, const = lagrangian_tables(p, lam, rng.uniform(0, 0.05, 4))
        vals = []
        for perm in itertools.permutations(range(1, 5)):
            order = (0,) + perm
            vals.append(sum(W[r, order[r], order[r + 1]] for r in range(4)) + float(np.min(F[order[-1]][0])) + const)
        assert min(vals) <= opt * (1 + 1e-9)


def test_low_demand_min_length_high_demand_goes_to_best_channel():
    # Theorem 7 flavour: with tiny demand the trajectory is a minimum-length one; with a huge
    # demand it ends at the point of best predicted channel (the end of the final route)
    lo = instance(7, 4, 0.5, 90.0, sub=5.0)
    s_lo = solve_site_visit(lo)
    l_min, l_other, best = min_poi_path_lengths(lo)
    e_last = lo.finals[best[-1]][0].einv[0]
    assert theorem7_low_condition(lo, e_last, l_min, l_other)  # (5.27) holds: Theorem 7.1 applies
    assert s_lo.trajectory.poi_length_m == pytest.approx(l_min)
    assert s_lo.trajectory.final_length_m == 0.0
    hi = instance(7, 4, 200.0, 60.0, sub=5.0)
    s_hi = solve_site_visit(hi)
    fr = hi.finals[s_hi.order[-1]][0]
    assert s_hi.final_pos == fr.n_acpt.size - 1


def test_split_and_errors():
    s, e = split_segment([0, 0], [10, 0], 3.0)
    assert s.shape == (4, 2) and np.allclose(np.linalg.norm(e - s, axis=1), 2.5)
    s, e = split_segment([1, 1], [1, 1], 2.0)
    assert s.shape == (1, 2) and np.allclose(e, s)
    p = instance(0, 3, 20.0)
    with pytest.raises(ValueError, match="order"):
        trajectory(p, (1, 0, 2, 3))
    with pytest.raises(ValueError, match="q_norm"):
        build_problem(np.zeros((3, 2)), [1.0, 2.0], 10.0, lambda x: np.ones(len(x)), [[0, 0]], COMM, PIONEER)
    with pytest.raises(ValueError, match="einv_fn"):
        build_problem([[0, 0], [5, 5]], [0.0, 2.0], 10.0, lambda x: -np.ones(len(x)), [[0, 0]], COMM, PIONEER)
    with pytest.raises(ValueError, match="t_tot_s"):
        solve_site_visit(instance(0, 3, 20.0, t=5.0))


def test_vectorised_leaf_bounds_match_per_position_bounds():
    from commaware.site_visit.order_lp import order_dual_bounds_all_k, relaxed_bounds_all_k

    p = instance(8, 4, 150.0, 68.0, sub=3.0)
    order = (0, 2, 4, 1, 3)
    fr = p.finals[order[-1]][0]
    K = fr.n_acpt.size - 1
    tr_full = trajectory(p, order, 0, K)
    nu = np.array([0.01, 0.02, 0.0, 0.03])
    db = order_dual_bounds_all_k(p, tr_full, 0.05, nu)
    rb = relaxed_bounds_all_k(p, tr_full, list(range(K + 1)))
    for k in range(K + 1):
        tr = trajectory(p, order, 0, k)
        assert db[k] == pytest.approx(order_dual_bound(p, tr, 0.05, nu), rel=1e-12, abs=1e-9)
        assert rb[k] == pytest.approx(relaxed_order_bound(p, tr), rel=1e-12, abs=1e-9)


def test_line_savings_never_negative():
    from commaware.site_visit.scenario import channel_params, line_savings, simulate_line

    prm = channel_params(120.0, 4.4, 2.6, 22.6, 3.9)
    line = simulate_line(prm, [400.0, 0.0], [0.0, 0.0], 10.0, 2.0, 0.05, 3.9, np.random.default_rng(1))
    lo = line_savings(line, 10.0, 100.0, COMM, PIONEER)
    hi = line_savings(line, 600.0, 100.0, COMM, PIONEER)
    assert 0.0 <= lo["saving"] <= hi["saving"] < 1.0
    assert hi["moved_m"] > 0
