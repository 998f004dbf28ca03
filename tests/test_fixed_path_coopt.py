"""Tests of commaware.fixed_path.coopt: (4.1)/(4.2), Lemma 12, Theorem 2, Corollaries 1–2,
Lemmas 14–17 and the baselines of 4.3."""

import math

import numpy as np
import pytest

from commaware.fixed_path.checks import check_corollary1, check_corollary2, check_theorem2
from commaware.fixed_path.coopt import (
    FixedPathProblem,
    heavy_load_solution,
    heavy_load_threshold,
    no_planning,
    separate_optimization,
    solution_from_times,
    solve_coopt,
    solve_coopt_general,
    water_filling_rates,
)
from commaware.fixed_path.kkt import solve_coopt_kkt
from commaware.motion import MotionParams

MOTION = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=6.0)  # 4.3
V_OPT = math.sqrt(14.77 / 4.39)


def make(seed=0, n=24, q=250.0, t=120.0, motion=MOTION, spread=0.3, d=10.0):
    rng = np.random.default_rng(seed)
    e = 10 ** rng.normal(1.3, spread, n)
    d_m = np.full(n, d) if np.isscalar(d) else np.asarray(d)
    return FixedPathProblem(d_m, e, q, t, motion, 1e-6)


CASES = [
    dict(seed=1),
    dict(seed=2, q=1000.0, t=200.0),
    dict(seed=3, q=10.0, t=200.0),
    dict(seed=4, n=12, spread=1.0, q=40.0, t=80.0),  # wide spread: some R_i = 0
    dict(seed=5, n=8, d=[5, 10, 20, 7, 3, 12, 9, 15], q=100.0, t=60.0),
]


@pytest.mark.parametrize("case", CASES)
def test_conic_matches_kkt(case):
    p = make(**case)
    a = solve_coopt(p)
    b = solve_coopt_kkt(p)
    assert a.status == "optimal" and b.status == "optimal"
    assert abs(a.objective_j - b.objective_j) <= 1e-6 * b.objective_j
    assert b.objective_j <= a.objective_j * (1 + 1e-9)
    assert np.allclose(a.speed_mps, b.speed_mps, rtol=2e-3)
    assert np.allclose(a.t_st_s, b.t_st_s, atol=0.05)
    assert np.allclose(a.rate, b.rate, atol=5e-3)
    for s in (a, b):  # feasibility of (4.2)
        assert s.time_s.sum() <= p.t_tot_s * (1 + 1e-6)
        assert abs(s.bits_per_hz.sum() - p.q_bits_per_hz) <= 1e-6 * p.q_bits_per_hz
        assert np.all(s.t_mo_s >= p.t_mo_min_s * (1 - 1e-9)) and np.all(s.rate >= 0)


@pytest.mark.parametrize("case", CASES)
def test_theorem2_and_corollaries(case):
    p = make(**case)
    for s, rtol in ((solve_coopt_kkt(p), 1e-6), (solve_coopt(p), 1e-3)):
        t2 = check_theorem2(p, s, rtol=rtol)
        assert t2["monotone"] and t2["threshold"] and t2["single_stop"], t2
        assert t2["n_stops"] <= 1
        assert check_corollary1(p, s, rtol=rtol)["holds"]
        assert check_corollary2(p, s, rtol=rtol)["holds"]


def test_threshold_case_has_silent_subtrajectories():
    p = make(**CASES[3])
    s = solve_coopt_kkt(p)
    silent = s.rate <= 1e-9
    assert silent.any() and (~silent).any()
    assert p.einv_w[silent].min() > p.einv_w[~silent].max()  # "no transmission above the threshold"


def test_checks_detect_violations():
    p = make(seed=1)
    s = solve_coopt_kkt(p)
    order = np.argsort(p.einv_w)
    bad_rate = s.rate.copy()
    bad_rate[order[0]], bad_rate[order[-1]] = s.rate[order[-1]], s.rate[order[0]] + 1.0
    bad = solution_from_times(p, bad_rate, s.t_mo_s, s.t_st_s)
    assert not check_theorem2(p, bad)["monotone_rate"]
    st = np.zeros(p.n)
    st[order[-1]] = 5.0
    bad2 = solution_from_times(p, s.rate, s.t_mo_s, st)
    assert not check_theorem2(p, bad2)["single_stop"]
    slow = solution_from_times(p, s.rate, p.d_m / (0.5 * V_OPT), s.t_st_s)
    assert not check_corollary1(p, slow)["holds"]


def test_lemma12_general_problem_equals_42():
    for seed in range(3):
        p = make(seed=seed, n=6, q=60.0, t=40.0)
        s42 = solve_coopt(p)
        s41 = solve_coopt_general(p)
        assert s41.status == "optimal"
        assert abs(s41.objective_j - s42.objective_j) <= 1e-5 * s42.objective_j
        # (4.1) optimum uses the whole time for transmission where it transmits
        tx = s41.bits_per_hz > 1e-6
        assert np.allclose(s41.t_tr_s[tx], s41.time_s[tx], rtol=1e-2)


def test_lemma12_random_feasible_points_of_41_never_beat_42():
    rng = np.random.default_rng(7)
    p = make(seed=11, n=5, q=40.0, t=30.0)
    best = solve_coopt_kkt(p).objective_j
    for _ in range(2000):
        t_mo = p.t_mo_min_s * (1 + rng.exponential(1.0, p.n))
        slack = p.t_tot_s - t_mo.sum()
        if slack < 0:
            continue
        t_st = rng.dirichlet(np.ones(p.n)) * slack * rng.uniform()
        t_tr = (t_mo + t_st) * rng.uniform(0.05, 1.0, p.n)
        bits = rng.dirichlet(np.ones(p.n)) * p.q_bits_per_hz
        s = solution_from_times(p, bits / t_tr, t_mo, t_st, t_tr_s=t_tr)
        assert s.objective_j >= best * (1 - 1e-9)


def test_corollary1_slow_vmax():
    m = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=1.5)  # v_max < √(κ4/κ1)
    p = make(seed=3, n=10, q=80.0, t=100.0, motion=m)
    s = solve_coopt_kkt(p)
    assert np.allclose(s.speed_mps, 1.5)
    kb = int(np.argmin(p.einv_w))
    assert s.t_st_s[kb] == pytest.approx(100.0 - 100.0 / 1.5, rel=1e-9)
    assert check_corollary1(p, s)["holds"] and check_corollary1(p, s)["case"] == "v_max <= v_opt"
    assert check_corollary1(p, solve_coopt(p), rtol=1e-3)["holds"]


def test_lemma14_kappa1_zero():
    m = MotionParams(kappa1=0.0, kappa2=24.67, kappa4=14.77, v_max=6.0)
    p = make(seed=8, n=10, q=100.0, t=60.0, motion=m)
    for s in (solve_coopt_kkt(p), solve_coopt(p)):
        assert np.allclose(s.speed_mps, 6.0, rtol=1e-4)
        kb = int(np.argmin(p.einv_w))
        assert s.t_st_s[kb] == pytest.approx(60.0 - 100.0 / 6.0, rel=1e-4)
        t2 = check_theorem2(p, s, rtol=1e-3)
        assert t2["monotone_rate"] and t2["threshold"] and t2["single_stop"]


def test_lemma15_kappa4_zero():
    m = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=0.0, v_max=6.0)
    p = make(seed=9, n=10, q=100.0, t=200.0, motion=m)
    for s in (solve_coopt_kkt(p), solve_coopt(p)):
        assert np.all(s.t_st_s <= 1e-3)
        assert s.time_s.sum() == pytest.approx(200.0, rel=1e-5)
        assert check_theorem2(p, s, rtol=1e-3)["monotone"]


def test_lemma16_heavy_load_closed_form():
    p = make(seed=2, q=1000.0, t=200.0)
    h = heavy_load_solution(p)
    assert p.q_bits_per_hz / p.t_tot_s > heavy_load_threshold(p)
    assert h["applies"]
    s = solve_coopt_kkt(p)
    assert np.allclose(s.speed_mps, h["speed_mps"], rtol=1e-6)
    assert np.allclose(s.t_st_s, h["t_st_s"], atol=1e-6)
    kb = h["k_best"]
    assert s.time_s[kb] == pytest.approx(200.0 - 230.0 / 6.0, rel=1e-9)
    c = solve_coopt(p)
    assert c.time_s[kb] == pytest.approx(h["t_best_s"], rel=1e-4)


def test_lemma16_does_not_apply_for_light_load():
    p = make(seed=2, q=10.0, t=200.0)
    assert not heavy_load_solution(p)["applies"]


def test_lemma17_light_load():
    p = make(seed=3, q=1e-3, t=200.0)  # T_tot >= √(κ1/κ4) D
    s = solve_coopt_kkt(p)
    kb = int(np.argmin(p.einv_w))
    others = np.arange(p.n) != kb
    assert np.all(s.rate[others] == 0) and s.rate[kb] > 0
    assert np.allclose(s.speed_mps, V_OPT, rtol=1e-3)
    assert s.t_st_s[kb] == pytest.approx(200.0 - math.sqrt(4.39 / 14.77) * 240.0, rel=1e-3)
    assert s.bits_per_hz[kb] == pytest.approx(1e-3, rel=1e-9)
    p2 = make(seed=3, q=1e-3, t=100.0)  # T_tot < √(κ1/κ4) D = 130.8 s
    s2 = solve_coopt_kkt(p2)
    assert np.allclose(s2.speed_mps, 240.0 / 100.0, rtol=1e-3)
    assert np.all(s2.t_st_s <= 1e-9)


def test_water_filling_against_numeric():
    from scipy.optimize import minimize

    rng = np.random.default_rng(5)
    e = 10 ** rng.normal(0, 0.5, 7)
    t = rng.uniform(1, 10, 7)
    q = 20.0
    r = water_filling_rates(e, t, q)
    assert np.sum(r * t) == pytest.approx(q)
    f = lambda x: np.sum(np.expm1(x * np.log(2)) * e * t)  # noqa: E731
    res = minimize(f, np.full(7, q / t.sum()), constraints=[{"type": "eq", "fun": lambda x: x @ t - q}],
                   bounds=[(0, None)] * 7, method="SLSQP", options={"ftol": 1e-12, "maxiter": 500})
    assert f(r) <= res.fun * (1 + 1e-7)
    assert np.allclose(r, res.x, atol=1e-3)
    assert np.all(water_filling_rates(e, t, 0.0) == 0)


def test_baselines_ordering():
    for case in CASES[:3]:
        p = make(**case)
        nop, sep, co = no_planning(p), separate_optimization(p), solve_coopt_kkt(p)
        assert np.allclose(nop.speed_mps, p.length_m / p.t_tot_s)
        assert np.allclose(nop.rate, p.q_bits_per_hz / p.t_tot_s)
        assert sep.bits_per_hz.sum() == pytest.approx(p.q_bits_per_hz)
        assert co.objective_j <= sep.objective_j <= nop.objective_j
        assert co.total_energy_j - co.objective_j == pytest.approx(24.67 * p.length_m)


@pytest.mark.parametrize(
    "kwargs, msg",
    [
        (dict(einv_w=np.ones(3)), "einv_w has 3"),
        (dict(einv_w=-np.ones(4)), "einv_w must be > 0"),
        (dict(d_m=np.array([1.0, 0.0, 1.0, 1.0])), "d_m must be > 0"),
        (dict(q_bits_per_hz=0.0), "q_bits_per_hz"),
        (dict(t_tot_s=1.0), "below D/v_max"),
        (dict(t_tot_s=float("nan")), "t_tot_s"),
        (dict(p_b_th=0.5), "p_b_th"),
        (dict(motion=MotionParams(kappa1=0.0, kappa2=1.0, kappa4=1.0)), "v_max must be finite"),
        (dict(motion="fast"), "MotionParams"),
    ],
)
def test_problem_errors(kwargs, msg):
    base = dict(d_m=np.full(4, 10.0), einv_w=np.ones(4), q_bits_per_hz=10.0, t_tot_s=20.0, motion=MOTION)
    base.update(kwargs)
    with pytest.raises(ValueError, match=msg):
        FixedPathProblem(**base)


def test_water_filling_errors():
    with pytest.raises(ValueError, match="times_s has"):
        water_filling_rates([1, 2], [1], 1.0)
    with pytest.raises(ValueError, match="q_bits_per_hz"):
        water_filling_rates([1, 2], [1, 1], -1.0)


# ------------------------------------------------- the KKT solver's certificate (issue 12 point 9)
@pytest.mark.parametrize("case", CASES)
def test_kkt_certificate_small_and_labelled_optimal(case):
    s = solve_coopt_kkt(make(**case))
    assert s.status == "optimal" and 0.0 <= s.kkt_residual <= 1e-9


def test_kkt_residual_detects_wrong_multiplier_and_infeasible_point():
    from commaware.fixed_path.kkt import kkt_primal, kkt_residual

    p = make(seed=1)
    s = solve_coopt_kkt(p)
    # recover the multipliers of the returned point from a transmitting sub-trajectory
    i = int(np.argmax(s.rate))
    lam = float(np.log(2) * 2 ** s.rate[i] * p.einv_w[i] / p.k)  # λ = ln2 2^R_i E_i/K where R_i > 0 (4.3)
    rate, tm, st, nu, g = kkt_primal(p, lam)
    good = kkt_residual(p, s, lam, nu, g)
    assert good["max"] <= 1e-6
    rate2, tm2, st2, nu2, g2 = kkt_primal(p, 2.0 * lam)
    assert kkt_residual(p, s, 2.0 * lam, nu2, g2)["duality_gap"] > 1e-3  # a wrong λ: a certified gap
    bad = solution_from_times(p, s.rate * 1.01, s.t_mo_s, s.t_st_s)  # sends 1 % too many bits
    assert kkt_residual(p, bad, lam, nu, g)["bits"] == pytest.approx(0.01, rel=1e-6)


def test_kkt_solver_labels_an_unconverged_result_inaccurate(monkeypatch):
    import commaware.fixed_path.kkt as kkt

    real = kkt.bisect_increasing
    monkeypatch.setattr(kkt, "bisect_increasing", lambda f, lo, hi, n_iter=200: real(f, lo, hi, 3))  # stop bisection early
    s = kkt.solve_coopt_kkt(make(seed=1))
    assert s.status.startswith("inaccurate (KKT residual") and s.kkt_residual > kkt.KKT_TOL
    assert not s.optimal
