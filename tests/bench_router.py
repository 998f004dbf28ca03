"""Speed targets of the router stage (run explicitly: pytest tests/bench_router.py --benchmark-enable).

- one gradient + LP step (3.21), (3.25)-(3.27) for 10 routers: < 10 ms;
- one Monte Carlo draw of the Fig. 3.5 sweep at the default config size (the whole sweep,
  n_draws such jobs on 2 cores, must stay under 2 minutes).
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

    from commaware.router.pipeline import _experiment
    from commaware.router.montecarlo import run_window_draw

    cfg = yaml.safe_load(open("config/config.yaml"))["router"]["window"]
    exp = _experiment(cfg["experiments"]["fig3_5"], cfg["common"])
    out = benchmark.pedantic(lambda: run_window_draw(exp, np.random.default_rng([1, 0, 0])), rounds=2, iterations=1)
    assert set(out["ber_final"]) == {"det_pl", "prob_pl", "prob_plsh"}
