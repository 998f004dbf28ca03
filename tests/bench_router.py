"""Speed targets of the router stage (run explicitly: pytest tests/bench_router.py --benchmark-enable).

- one gradient + LP step (3.21), (3.25)-(3.27) for 10 routers: < 10 ms;
- one Monte Carlo draw of the Fig. 3.5 sweep at the default config size (the whole sweep,
  n_draws such jobs on 2 cores, must stay under 2 minutes);
- a relay plan (commaware.router.plan_relay, issue 27) with 1 and 5 routers on a 100 x 100 simulated
  map: <= 30 s each (global search: proven by the chain relaxation, and on a hotspot map where the
  multi-start search runs; the 5-router window search of 3.3.3 for comparison).
"""

import numpy as np
import pytest

from commaware import router as R

C = 0.5


@pytest.fixture(scope="module")
def ten_routers():
    env = R.Environment.from_rectangles((0, 100, -30, 30), [(30, 40, -5, 30), (60, 70, -30, 5)])
    rng = np.random.default_rng(0)
    q = np.vstack([[0.0, 0.0], np.column_stack([np.linspace(8, 92, 10), rng.uniform(-20, 20, 10)]), [100.0, 0.0]])
    # put two routers against walls so the LP has active constraints
    q[4] = [29.5, 10.0]
    q[7] = [70.4, -10.0]
    return env, q


def _one_step(env, q):
    g = R.chain_gradient(q, 2500.0, 2.0, C, 3.0)
    normals = [R.wall_normals(env, q[i], 1.0) for i in range(1, q.shape[0] - 1)]
    return R.lp_velocity(g, normals)


def test_bench_gradient_lp_step_10_routers(benchmark, ten_routers):
    env, q = ten_routers
    step = benchmark(_one_step, env, q)
    assert step.status == 0 and step.n_constraints >= 2


def test_bench_fig35_draw_default_size(benchmark):
    import yaml

    from commaware.router.pipeline import window_experiment
    from commaware.router.montecarlo import run_window_draw

    cfg = yaml.safe_load(open("config/config.yaml"))["router"]["window"]
    exp = window_experiment(cfg["experiments"]["fig3_5"], cfg["common"])
    out = benchmark.pedantic(lambda: run_window_draw(exp, np.random.default_rng([1, 0, 0])), rounds=2, iterations=1)
    assert set(out["ber_final"]) == {"det_pl", "prob_pl", "prob_plsh"}


def _relay_maps_100(bump_db: float = 0.0):
    """Two simulated 100 x 100 maps (1 m cells; path loss + shadowing of the downtown parameters of 5.3, a
    2 dB² prediction variance) between two corners, at a power where the direct link is poor; ``bump_db``
    adds a Gaussian hotspot (4 m wide) to both, which makes the chain relaxation fold the chain onto it."""
    from commaware.channel import ChannelParams
    from commaware.channel.maps import ChannelMap
    from commaware.channel.simulate import make_grid, simulate_channel

    params = ChannelParams(alpha_db=64.0, n_pl=4.4, xi2_db=6.76, beta_m=22.6, rho2_db=2.0)  # per mW
    grid = make_grid(0.0, 99.0, 0.0, 99.0, 1.0)
    X, Y = np.meshgrid(grid.x_m, grid.y_m)
    spot = bump_db * np.exp(-((X - 50.0) ** 2 + (Y - 45.0) ** 2) / 8.0)

    def one(q, seed):
        f = simulate_channel(params, grid, q, np.random.default_rng(seed), multipath="none")
        return ChannelMap.from_db(grid.x_m, grid.y_m, f.total_db + spot, np.full(grid.shape, 2.0), q, params,
                                  unit="1/mW", tx_power_dbm=0.0)

    a, b = one((5.0, 10.0), 1), one((92.0, 85.0), 2)
    assert a.shape == (100, 100)
    return a, b


@pytest.mark.parametrize("n, search, bump_db, status", [
    (1, "global", 0.0, "optimal"),
    (5, "global", 0.0, "optimal"),  # the relaxation's optimum is admissible: proven
    (5, "global", 40.0, "best found, not proven"),  # the multi-start search runs
    (5, "window", 0.0, "window optimum"),
])
def test_bench_relay_plan_100x100(benchmark, n, search, bump_db, status):
    a, b = _relay_maps_100(bump_db)
    plan = benchmark.pedantic(lambda: R.plan_relay(a, b, n, search=search), rounds=3, iterations=1)
    assert plan.routers_m.shape == (n, 2) and plan.status == status
    assert plan.ber <= plan.ber_straight and plan.ber >= plan.ber_bound
