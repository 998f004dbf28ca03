"""Rectangular workspaces (issue 11: a 40 m x 30 m yard), Algorithm 2 on a single stop, solver statuses."""

import math

import numpy as np
import pytest

from commaware.clustering import (
    ClusteringParams,
    Workspace,
    algorithm1,
    algorithm2,
    density_demand,
    evaluate_plan,
    exact_tour,
    generic_motion_times,
    no_clustering_cost_uniform_j,
    no_clustering_plan,
    optimal_motion_times,
    optimal_single_stop,
    optimal_tour,
    sample_sensors,
    sensor_demand,
    sf,
    sf_inverse,
    single_stop,
    uniform_density,
)
from commaware.motion import MotionParams

MP = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=5.47, kappa4=4.24)
YARD = Workspace(40.0, 0.0, 0.0, 30.0)


def params(ws=YARD, **kw):
    base = dict(workspace=ws, m_sensors=30, n_pl=4.57, chi2_db=64.0, alpha_pl_db=117.0, rate_bits=2.0,
                p_b_th=1e-6, bandwidth_hz=5e8, sensing_rate_bps=8e5, t_tot_s=3600.0, varpi=0.1, motion=MP)
    base.update(kw)
    return ClusteringParams(**base)


def test_rectangle_geometry_and_from_bounds():
    ws = Workspace.from_bounds(-5.0, 35.0, 10.0, 40.0)
    assert (ws.side_m, ws.height_m, ws.x0_m, ws.y0_m) == (40.0, 30.0, -5.0, 10.0)
    assert ws.area_m2 == 1200.0 and ws.extent_m == 40.0 and not ws.is_square
    np.testing.assert_allclose(ws.center_m, [15.0, 25.0])
    assert Workspace(7.0).height_m == 7.0 and Workspace(7.0).is_square
    with pytest.raises(ValueError, match="height_m"):
        Workspace(10.0, height_m=-1.0)
    with pytest.raises(ValueError, match="x_max > x_min"):
        Workspace.from_bounds(1.0, 1.0, 0.0, 2.0)


def test_curve_covers_the_rectangle_and_round_trips():
    rng = np.random.default_rng(0)
    pts = YARD.from_unit(rng.random((500, 2)))
    assert np.all(YARD.contains(pts))
    back = sf(sf_inverse(pts, 40, YARD), 40, YARD)
    assert np.max(np.linalg.norm(back - pts, axis=1)) <= 2.0 ** (1 - 40 / 2) * YARD.extent_m
    phi = np.linspace(0, 1, 2000, endpoint=False)
    q = sf(phi, 30, YARD)
    assert q[:, 1].max() == pytest.approx(30.0, abs=0.1) and q[:, 0].max() == pytest.approx(40.0, abs=0.1)
    with pytest.raises(ValueError, match="inside the workspace"):
        sf_inverse(np.array([[20.0, 31.0]]), 30, YARD)


def test_no_clustering_closed_form_on_rectangle_matches_quadrature():
    p = params()
    dem = density_demand(uniform_density(YARD), YARD, 240)
    assert dem.points_m.shape[0] == 240 * 180  # nearly square cells on the 40 x 30 yard
    q = no_clustering_plan(p, dem).total_j
    assert no_clustering_cost_uniform_j(p) == pytest.approx(q, rel=1e-3)
    sq = params(Workspace(40.0))
    assert no_clustering_cost_uniform_j(sq) > no_clustering_cost_uniform_j(p)  # the square holds farther points


def test_algorithm2_refines_a_single_stop():
    # issue 11: Algorithm 1 chose one stop at the centre and Algorithm 2 ran 0 iterations
    p = params()
    sensors = sample_sensors(np.random.default_rng(3), 30, YARD, [[8.0, 6.0], [30.0, 22.0]], 4.0)
    dem = sensor_demand(sensors)
    a1 = algorithm1(p, dem)
    assert a1.n_stops == 1
    np.testing.assert_allclose(a1.stops_m[0], YARD.center_m)
    a2 = algorithm2(p, dem, a1)
    assert a2.n_stops == 1 and a2.info["iterations"] >= 1
    q1 = single_stop(p, dem)
    assert q1.status == "optimal" and q1.kkt_residual < 1e-6
    np.testing.assert_allclose(a2.stops_m[0], q1.stop_m, atol=1e-3 * YARD.extent_m)
    assert a2.total_j < 0.999 * a1.total_j
    assert a2.total_j == pytest.approx(evaluate_plan(p, dem, q1.stop_m[None]).total_j, rel=1e-6)
    np.testing.assert_array_equal(optimal_single_stop(p, dem), q1.stop_m)


def test_single_stop_status_on_a_box_corner():
    # all the mass beyond a corner: the optimum sits on the corner (active bounds), still "optimal"
    p = params(Workspace(10.0))
    dem = sensor_demand(np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]]))
    s = single_stop(p, dem)
    assert s.status == "optimal"
    assert np.all(s.stop_m >= 0) and np.linalg.norm(s.stop_m - [1 / 30, 1 / 30]) < 0.05


@pytest.mark.parametrize("budget", [3000.0, 400.0])
def test_generic_motion_solver_matches_exact(budget):
    d = np.random.default_rng(1).uniform(20, 200, 12)
    a = optimal_motion_times(d, budget, MP)
    g = generic_motion_times(d, budget, MP)
    assert g.status == "optimal" and a.status == "optimal"
    assert g.total_j == pytest.approx(a.total_j, rel=1e-5)
    assert g.total_j >= a.total_j * (1 - 1e-9)  # the exact solution is the optimum
    assert g.times_s.sum() <= budget * (1 + 1e-9)


def test_algorithms_with_generic_solvers_give_the_same_plan():
    p = params(Workspace(1000.0), m_sensors=500)
    dem = density_demand(uniform_density(p.workspace), p.workspace, 24)
    fast = algorithm2(p, dem, algorithm1(p, dem, n_max=6), max_iter=3)
    slow = algorithm2(p, dem, algorithm1(p, dem, n_max=6, motion_solver="generic"), max_iter=3,
                      motion_solver="generic", stop_method="lbfgsb")
    assert slow.n_stops == fast.n_stops
    assert slow.total_j == pytest.approx(fast.total_j, rel=1e-3)
    with pytest.raises(ValueError, match="motion_solver"):
        evaluate_plan(p, dem, dem.points_m[:3], motion_solver="cvx")


@pytest.mark.parametrize("n", [5, 9, 12])
def test_optimal_tour_equals_dynamic_programming(n):
    p = np.random.default_rng(n).random((n, 2))
    order, length, info = optimal_tour(p)
    assert info["status"] == "optimal"
    assert sorted(order.tolist()) == list(range(n))
    assert length == pytest.approx(exact_tour(p)[1], rel=1e-9)
    assert info["lp_bound_m"] <= length * (1 + 1e-9)


def test_optimal_tour_not_proven_when_rounds_run_out():
    # two far clusters: the first integer solution has two subtours; with one round no tour is proven
    rng = np.random.default_rng(2)
    p = np.vstack([rng.random((6, 2)), 100 + rng.random((6, 2))])
    _, _, info = optimal_tour(p, max_rounds=1)
    assert info["status"] == "not proven"
    _, L, info = optimal_tour(p)
    assert info["status"] == "optimal" and L == pytest.approx(exact_tour(p)[1], rel=1e-9)
    with pytest.raises(ValueError, match="n = 401"):
        optimal_tour(np.random.default_rng(0).random((401, 2)))
