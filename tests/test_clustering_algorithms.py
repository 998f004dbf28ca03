"""Motion times (6.11)/(6.22), Lemma 25 (6.9)-(6.10), costs (6.2)-(6.4), Algorithms 1-3, Theorem 8."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from commaware.clustering import (
    ClusteringParams,
    Workspace,
    algorithm1,
    algorithm2,
    algorithm3,
    assign_cells,
    c1_constant,
    comm_cost_j,
    comm_upper_j,
    density_demand,
    energy_accel_j,
    energy_accel_upper_j,
    evaluate_plan,
    gaussian_mixture_density,
    lemma25_optimal_value_j,
    motion_upper_j,
    n_c_star,
    n_star_upper,
    no_clustering_cost_uniform_j,
    no_clustering_plan,
    optimal_motion_times,
    optimal_single_stop,
    sample_sensors,
    sensor_demand,
    theorem8,
    total_upper_j,
    uniform_density,
    upper_bound_times,
    visit_all_plan,
)
from commaware.motion import MotionParams, energy_accel

MP = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=5.47, kappa4=4.24)
WS = Workspace(1000.0)


def params(**kw):
    base = dict(workspace=WS, m_sensors=500, n_pl=4.57, chi2_db=64.0, alpha_pl_db=117.0, rate_bits=2.0,
                p_b_th=1e-6, bandwidth_hz=5e8, sensing_rate_bps=8e5, t_tot_s=3600.0, varpi=0.1, motion=MP)
    base.update(kw)
    return ClusteringParams(**base)


# ---------------------------------------------------------------- motion times

def _generic(d, budget, mp, upper=False):
    f = (lambda t: energy_accel_upper_j(d, t, mp).sum()) if upper else (lambda t: energy_accel_j(d, t, mp).sum())
    lo = 2 * math.sqrt(mp.kappa3 / mp.kappa1) + 1e-6 if upper else 1e-6
    x0 = np.full(d.size, budget / d.size) if upper else np.maximum(d * 0.4, 1.0) * min(1.0, budget / (np.maximum(d * 0.4, 1.0).sum()))
    res = minimize(f, x0, method="SLSQP", bounds=[(lo, None)] * d.size,
                   constraints=[{"type": "ineq", "fun": lambda t: budget - t.sum()}],
                   options={"maxiter": 1000, "ftol": 1e-14})
    return res.fun


@pytest.mark.parametrize("budget", [1e5, 200.0, 60.0])
def test_motion_times_match_generic_solver(budget):
    rng = np.random.default_rng(0)
    d = rng.uniform(5, 150, 8)
    sol = optimal_motion_times(d, budget, MP)
    assert sol.status == "optimal"
    assert sol.times_s.sum() <= budget * (1 + 1e-12)
    assert sol.total_j <= _generic(d, budget, MP) * (1 + 1e-7)
    assert sol.total_j == pytest.approx(float(np.sum(energy_accel(d, sol.times_s, MP))), rel=1e-12)
    free = optimal_motion_times(d, 1e9, MP)
    assert not free.active and free.multiplier == 0.0
    assert sol.active == (budget < free.times_s.sum())
    # the multiplier is the common marginal value -dE/dt on every leg
    eps = 1e-5
    marg = -(energy_accel_j(d, sol.times_s + eps, MP) - energy_accel_j(d, sol.times_s - eps, MP)) / (2 * eps)
    np.testing.assert_allclose(marg, sol.multiplier, rtol=1e-4, atol=1e-6)


def test_motion_times_kappa3_zero_closed_form():
    mp = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=0.0, kappa4=4.24)
    d = np.array([10.0, 20.0, 30.0])
    free = optimal_motion_times(d, 1e6, mp)
    np.testing.assert_allclose(free.times_s, d * math.sqrt(0.77 / 4.24), rtol=1e-12)
    tight = optimal_motion_times(d, 12.0, mp)
    np.testing.assert_allclose(tight.times_s, d / d.sum() * 12.0, rtol=1e-10)


def test_zero_legs_and_errors():
    sol = optimal_motion_times(np.array([0.0, 10.0, 0.0]), 100.0, MP)
    assert sol.times_s[0] == 0 and sol.times_s[2] == 0 and sol.energy_j[0] == 0
    with pytest.raises(ValueError, match="budget_s"):
        optimal_motion_times(np.array([1.0]), 0.0, MP)
    with pytest.raises(ValueError, match="d_m"):
        optimal_motion_times(np.array([-1.0]), 10.0, MP)
    with pytest.raises(ValueError, match="MotionParams"):
        optimal_motion_times(np.array([1.0]), 10.0, object())


def test_upper_bound_67_dominates_217():
    t = np.linspace(2 * math.sqrt(MP.kappa3 / MP.kappa1) + 0.01, 200, 300)
    for d in (1.0, 50.0, 400.0):
        assert np.all(energy_accel_upper_j(d, t, MP) >= energy_accel_j(d, t, MP))
    # tight for large t
    assert energy_accel_upper_j(100.0, 1e4, MP) == pytest.approx(float(energy_accel_j(100.0, 1e4, MP)), rel=1e-6)


@pytest.mark.parametrize("budget", [5000.0, 300.0])
def test_lemma25_closed_forms_vs_numeric(budget):
    rng = np.random.default_rng(1)
    d = rng.uniform(10, 120, 6)
    times, value = upper_bound_times(d, budget, MP)
    assert times.sum() <= budget * (1 + 1e-12)
    assert float(energy_accel_upper_j(d, times, MP).sum()) == pytest.approx(float(value), rel=1e-10)
    assert float(value) <= _generic(d, budget, MP, upper=True) * (1 + 1e-7)


def test_lemma25_monotone_in_tour_length():
    d_tot = np.linspace(10, 5000, 500)
    v = lemma25_optimal_value_j(d_tot, 20, 2000.0, MP)
    assert np.all(np.diff(v) > 0)
    with pytest.raises(ValueError, match="budget_s"):
        lemma25_optimal_value_j(d_tot, 1000, 10.0, MP)


# ---------------------------------------------------------------- costs

def test_c1_and_no_clustering_closed_form():
    # n = 2: C1 = 1/6 exactly
    assert c1_constant(2.0) == pytest.approx(1.0 / 6.0, rel=1e-12)
    p = params()
    dem = density_demand(uniform_density(WS), WS, 200)
    assert comm_cost_j(p, dem, WS.center_m[None]) == pytest.approx(no_clustering_cost_uniform_j(p), rel=2e-3)


def test_comm_coefficient_uses_62():
    p = params()
    a = math.exp((math.log(10) / 10) ** 2 * 64 / 2) / 10 ** (117 / 10)
    k = -1.5 / math.log(5e-6)
    assert p.power_at_1m_w == pytest.approx(a * 3 / k, rel=1e-12)
    assert p.motion_budget_s == pytest.approx(3600 * (1 - 500 * 8e5 / 1e9))


def test_voronoi_is_optimal_assignment_lemma23():
    rng = np.random.default_rng(2)
    p = params()
    dem = sensor_demand(sample_sensors(rng, 300, WS))
    stops = WS.from_unit(rng.random((6, 2)))
    vor = comm_cost_j(p, dem, stops)
    for _ in range(5):
        other = rng.integers(0, 6, 300)
        assert comm_cost_j(p, dem, stops, cells=other) >= vor
    cells, dist = assign_cells(dem, stops)
    assert comm_cost_j(p, dem, stops, cells=cells) == pytest.approx(vor)


def test_params_errors():
    with pytest.raises(ValueError, match="infeasible"):
        params(sensing_rate_bps=3e6)
    with pytest.raises(ValueError, match="p_b_th"):
        params(p_b_th=0.5)
    with pytest.raises(ValueError, match="m_sensors"):
        params(m_sensors=0)
    with pytest.raises(ValueError, match="n_grid"):
        density_demand(uniform_density(WS), WS, 1)


# ---------------------------------------------------------------- algorithms and bounds

@pytest.fixture(scope="module")
def uniform_case():
    p = params()
    dem = density_demand(uniform_density(WS), WS, 60)
    a1 = algorithm1(p, dem)
    a2 = algorithm2(p, dem, a1, max_iter=6)
    return p, dem, a1, a2


def test_algorithm1_picks_best_n(uniform_case):
    p, dem, a1, _ = uniform_case
    hist = np.array(a1.history)
    assert hist[0, 0] == 1 and hist[-1, 0] == math.ceil(n_c_star(p))
    assert a1.total_j == pytest.approx(hist[:, 1].min())
    assert a1.n_stops == int(hist[np.argmin(hist[:, 1]), 0]) > 1
    assert a1.total_j < no_clustering_plan(p, dem).total_j


def test_algorithm2_monotone_and_not_worse(uniform_case):
    p, dem, a1, a2 = uniform_case
    h = np.array(a2.history)
    assert np.all(np.diff(h) <= 1e-9 * h[0])
    assert a2.total_j <= a1.total_j
    assert a2.n_stops == a1.n_stops
    again = evaluate_plan(p, dem, a2.stops_m)
    assert again.total_j == pytest.approx(a2.total_j, rel=1e-9)


def test_theorem8_and_upper_bounds_hold(uniform_case):
    p, dem, a1, a2 = uniform_case
    th = theorem8(p)
    assert th.cond_617
    assert a2.total_j < th.bound_619_j and a1.total_j < th.bound_619_j
    assert a1.total_j / th.no_clustering_j < th.ratio_bound_620
    # (6.13) per N, where its time condition holds
    for n, tot, comm, mot in a1.history[1:]:
        need = math.sqrt(MP.kappa1 / MP.kappa4) * 2 * WS.side_m * math.sqrt(n) + 2 * math.sqrt(MP.kappa3 / MP.kappa1) * n
        assert comm <= comm_upper_j(p, n) * 1.01
        if p.motion_budget_s >= need:
            # (6.12) is attained at N = 2 (two opposite corners), hence the float tolerance
            assert mot <= motion_upper_j(p, n) * (1 + 1e-9)
            assert tot <= total_upper_j(p, n) * (1 + 1e-9)


def test_nc_star_is_the_minimiser_of_614():
    p = params()
    nc = n_c_star(p)
    grid = np.linspace(2, 4 * nc, 20001)
    assert grid[np.argmin(total_upper_j(p, grid))] == pytest.approx(nc, rel=1e-3)
    ns = n_star_upper(p)
    assert ns in (math.floor(nc), math.ceil(nc))
    # little communication -> N_c* = 2
    assert n_c_star(params(sensing_rate_bps=10.0, alpha_pl_db=160.0)) == 2.0


def test_algorithm3_nonuniform():
    p = params(sensing_rate_bps=8e4)
    means = [[250, 250], [750, 250], [250, 750]]
    pdf = gaussian_mixture_density(means, 125.0)
    dem = density_demand(pdf, WS, 50)
    q1 = optimal_single_stop(p, dem)
    # (6.21) optimum: no better point on a local grid
    base = comm_cost_j(p, dem, q1[None])
    for dx in (-5, 5):
        for dy in (-5, 5):
            assert comm_cost_j(p, dem, (q1 + [dx, dy])[None]) >= base
    a3 = algorithm3(p, dem)
    assert np.all(np.diff(a3.history) <= 0)
    assert a3.total_j <= a3.info["no_clustering_j"]
    a2 = algorithm2(p, dem, a3, max_iter=5)
    assert a2.total_j <= a3.total_j
    # more stops where the density is high
    dens = pdf(a2.stops_m)
    grid = pdf(dem.points_m)
    assert np.mean(dens >= np.median(grid)) > 0.5


def test_visit_all_baseline():
    rng = np.random.default_rng(5)
    p = params(m_sensors=50, sensing_rate_bps=8e5)
    s = sample_sensors(rng, 50, WS)
    plan = visit_all_plan(p, s)
    assert plan.comm_j == 0 and plan.n_stops == 50
    assert plan.total_j == pytest.approx(0.1 * plan.motion_j)
    assert plan.motion.times_s.sum() <= p.motion_budget_s * (1 + 1e-12)


def test_sample_sensors_in_workspace_and_seeded():
    a = sample_sensors(np.random.default_rng(7), 400, WS, [[250, 250], [750, 250]], 125.0)
    b = sample_sensors(np.random.default_rng(7), 400, WS, [[250, 250], [750, 250]], 125.0)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (400, 2) and np.all(WS.contains(a))
    with pytest.raises(ValueError, match="Generator"):
        sample_sensors(1, 10, WS)


def test_stop_step_newton_matches_generic_solver_and_descends():
    from commaware.clustering import optimize_stops

    p = params(sensing_rate_bps=8e4)
    dem = density_demand(gaussian_mixture_density([[250, 250], [750, 250]], 125.0), WS, 40)
    rng = np.random.default_rng(9)
    stops = WS.from_unit(rng.random((7, 2)))
    times = optimal_motion_times(np.linalg.norm(np.roll(stops, -1, 0) - stops, axis=1), p.motion_budget_s, MP).times_s
    cells, _ = assign_cells(dem, stops)
    qn, sn = optimize_stops(p, dem, stops, cells, times, maxiter=200, method="newton")
    ql, sl = optimize_stops(p, dem, stops, cells, times, method="lbfgsb")
    assert sn["objective_j"] <= sn["start_objective_j"]
    assert sn["objective_j"] == pytest.approx(sl["objective_j"], rel=1e-6)
    assert np.all(WS.contains(qn))
    with pytest.raises(ValueError, match="method"):
        optimize_stops(p, dem, stops, cells, times, method="bogus")
