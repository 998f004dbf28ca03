"""'To go or not to go' (5.1): full MILP = Theorem-4 reduced MILP = exact enumeration;
Theorem 4 properties; Theorem 5 and Lemma 22 conditions against the decisions."""

import numpy as np
import pytest
from scipy.optimize import linprog

from commaware.site_visit.go_or_not import (
    CommSetup, FinalRouteProblem, LinearMotion, acceptable_indices, ber_k, cost_stay, greedy_comm,
    lemma22_move_closer, lemma22_threshold, pathloss_einv, solve_final_route, solve_final_route_milp,
    theorem5_move, theorem5_stay, varpi,
)
from commaware.site_visit.ncomm import fixed_average_rate, j_ncomm
from commaware.site_visit.properties import theorem4_violations

COMM = CommSetup((0, 2, 4, 6, 8), ber_k(1e-6))
PIONEER = LinearMotion(7.4, 0.29, 1.0)


def route(seed, n=12, d=4.0, alpha=75.0, start=60.0, q=300.0, t=100.0):
    rng = np.random.default_rng(seed)
    dist = start - np.arange(n) * d
    e = pathloss_einv(dist, alpha, 4.4, 10.0) * np.exp(rng.normal(0, 0.6, n))
    return FinalRouteProblem(np.full(n, d), e, q, t, COMM, PIONEER)


def test_acceptable_indices():
    assert acceptable_indices([5, 6, 4, 4, 3, 7, 1]).tolist() == [0, 2, 4, 6]


@pytest.mark.parametrize("seed,q", [(0, 300.0), (1, 20.0), (2, 600.0), (3, 100.0)])
def test_full_reduced_enumeration_agree_and_theorem4(seed, q):
    p = route(seed, q=q)
    exact = solve_final_route(p)
    full = solve_final_route_milp(p, reduced=False)
    red = solve_final_route_milp(p, reduced=True)
    assert full.status == "optimal" and red.status == "optimal"
    assert full.energy_j == pytest.approx(exact.energy_j, rel=1e-6)
    assert red.energy_j == pytest.approx(exact.energy_j, rel=1e-6)
    assert theorem4_violations(p, exact) == []
    assert theorem4_violations(p, full, tol=1e-5) == []


def test_greedy_matches_lp():
    rng = np.random.default_rng(5)
    w = rng.uniform(0.5, 3.0, 6)
    tau = rng.uniform(1, 10, 6)
    q = 0.6 * 8 * tau.sum()
    cost, t_tr = greedy_comm(w, tau, q, COMM.rates)
    r = COMM.r
    c = np.exp2(r[1:]) - 1
    n, nr = 6, 4
    A_ub = np.kron(np.eye(n), np.ones((1, nr)))
    res = linprog((w[:, None] * c[None, :]).ravel(), A_ub=A_ub, b_ub=tau,
                  A_eq=np.tile(r[1:], n)[None, :], b_eq=[q], method="highs")
    assert cost == pytest.approx(res.fun, rel=1e-9)
    assert (t_tr @ r).sum() == pytest.approx(q)
    assert np.all(t_tr.sum(axis=1) <= tau + 1e-9)
    assert float(np.sum(t_tr @ (np.exp2(r) - 1) * w)) == pytest.approx(res.fun, rel=1e-9)


def test_theorem5_stay_condition_implies_stay():
    p = route(7, q=2.0, t=100.0, alpha=95.0)
    assert theorem5_stay(p)  # the condition holds (non-vacuous test)
    s = solve_final_route(p)
    assert s.final_index == 0 and s.energy_j == pytest.approx(cost_stay(p))


def test_theorem5_move_condition_implies_move():
    hits = 0
    for seed in range(6):
        p = route(seed, q=500.0, t=100.0, alpha=70.0)
        s = solve_final_route(p)
        n_acpt = acceptable_indices(p.einv)
        for j in theorem5_move(p):
            hits += 1
            assert s.final_index >= n_acpt[j]
        if theorem5_stay(p):
            assert s.final_index == 0
    assert hits > 0


def test_lemma22_against_fixed_rate_costs():
    # uncorrelated channel, route towards the station (5.1.3)
    n, d = 20, 5.0
    dist = np.arange(n, 0, -1) * d  # distance of the start of T_j to the station
    checked = {True: 0, False: 0}
    for alpha, q in [(60.0, 400.0), (90.0, 50.0), (72.0, 300.0)]:
        e = pathloss_einv(dist, alpha, 4.4, 10.0)
        p = FinalRouteProblem(np.full(n, d), e, q, 150.0, COMM, PIONEER)
        for j in range(n - 1):
            _, c_j = fixed_average_rate(p.d_m, 1.0, j, q, 150.0, COMM.rates)
            _, c_j1 = fixed_average_rate(p.d_m, 1.0, j + 1, q, 150.0, COMM.rates)
            cost_j = float(c_j @ e[: j + 1]) / COMM.k + PIONEER.kappa_m * p.d_m[:j].sum()
            cost_j1 = float(c_j1 @ e[: j + 2]) / COMM.k + PIONEER.kappa_m * p.d_m[: j + 1].sum()
            move = lemma22_move_closer(p, j)
            assert move == (cost_j1 < cost_j)
            checked[move] += 1
            # (5.24) in the path-loss form of the dissertation
            eta1 = (1 - p.d_m[: j + 1].sum() / 150.0) * j_ncomm(q, 150.0, COMM.rates) / COMM.k
            rhs = (dist[j] ** 4.4 - dist[j + 1] ** 4.4) / (10 ** (alpha / 10) * np.exp(-varpi * 10.0) * d) * eta1
            assert lemma22_threshold(p, j) == pytest.approx(rhs, rel=1e-9)
    assert checked[True] > 0 and checked[False] > 0


def test_errors():
    with pytest.raises(ValueError, match="d_m/einv"):
        FinalRouteProblem(np.ones(3), np.ones(2), 1.0, 1.0, COMM, PIONEER)
    with pytest.raises(ValueError, match="einv"):
        FinalRouteProblem(np.ones(2), np.array([1.0, -1.0]), 1.0, 1.0, COMM, PIONEER)
    with pytest.raises(ValueError, match="v_max"):
        LinearMotion(7.4, 0.29, 0.0)
    with pytest.raises(ValueError, match="p_b_th"):
        ber_k(0.5)
    with pytest.raises(ValueError, match="q_tot_norm"):
        solve_final_route(FinalRouteProblem(np.ones(2), np.ones(2), 1e6, 1.0, COMM, PIONEER))
