"""Speed targets of ch. 5 (issue 5), run explicitly:

    python -m pytest tests/bench_site_visit.py --benchmark-enable -q

Targets (2-core machine, sub-routes <= 2 m, proven optimal to a relative gap <= 1e-4):
5.3 high demand < 5 s, low demand < 1 s, worst of 10 seeded 7-POI instances < 10 s, a 10-POI
instance < 60 s. The channel is the default-config workspace (config/config.yaml, site_visit).
Issue 11: plan_visit with 7 POIs on a 100 x 100 cell map at Q/B = 20, 100, 300 bits/Hz per POI solves in
<= 5 s (target <= 2 s of CPU; the CPU time and the search counters are recorded in extra_info).
Beyond the exact order search: plan_visit with 20 and 30 POIs (the local search over visiting orders with
its certified lower bound, default settings) on the same simulated 100 x 100 cell map solves in <= 60 s
wall on one core of a normal 2-core laptop (status "feasible", a finite gap; both recorded in extra_info).
"""

import os

import numpy as np
import pytest
import yaml

from commaware.site_visit.fast import solve_site_visit
from commaware.site_visit.go_or_not import CommSetup, LinearMotion, ber_k
from commaware.site_visit.problem import build_problem
from commaware.site_visit.scenario import best_point, channel_params, einv_function, simulate_workspace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def setup():
    with open(os.path.join(ROOT, "config", "config.yaml"), encoding="utf-8") as fh:
        cfg = yaml.safe_load(fh)["site_visit"]
    ch, wsc = cfg["channel"], cfg["workspace"]
    rng = np.random.default_rng([int(cfg["seed"]), 5])
    ws = simulate_workspace(channel_params(ch["alpha_db"], ch["n_pl"], ch["xi_db"], ch["beta_m"], ch["k_ric"]),
                            wsc["extent_m"], wsc["step_m"], wsc["q_b"], wsc["sample_fraction"], ch["k_ric"], rng,
                            wsc["predictor"])
    comm = CommSetup(tuple(cfg["rates"]), ber_k(cfg["p_b_th"]))
    m = cfg["motion"]
    motion = LinearMotion(m["kappa2"], m["kappa4"], m["v_max"])
    s = best_point(ws)

    def make(xy, qb, t):
        q = np.r_[0.0, np.full(len(xy) - 1, qb)]
        return build_problem(xy, q, t, einv_function(ws), s[None, :], comm, motion, 2.0)

    return cfg, make


def _run(benchmark, p):
    sol = benchmark.pedantic(solve_site_visit, args=(p,), rounds=1, iterations=1)
    assert sol.status == "optimal" and sol.gap <= 1e-4
    return sol


@pytest.mark.parametrize("case", ["low", "high"])
def test_bench_5_3(benchmark, setup, case):
    cfg, make = setup
    c = cfg["cases"][case]
    sol = _run(benchmark, make(cfg["pois_m"], c["q_bits_per_hz"], c["t_tot_s"]))
    benchmark.extra_info.update(order=list(sol.order), length_m=sol.length_m, n_lp=sol.n_lp, n_nodes=sol.n_nodes,
                                search=sol.counts)


@pytest.mark.parametrize("k", range(10))
def test_bench_random_7poi(benchmark, setup, k):
    cfg, make = setup
    rng = np.random.default_rng([int(cfg["seed"]), 52, k])
    xy = rng.uniform(3.0, 47.0, (8, 2))
    qb = [20.0, 100.0, 300.0][k % 3]
    sol = _run(benchmark, make(xy, qb, 300.0))
    benchmark.extra_info.update(q_bits_per_hz=qb, n_lp=sol.n_lp, n_nodes=sol.n_nodes, search=sol.counts)


def test_bench_10poi(benchmark, setup):
    cfg, make = setup
    rng = np.random.default_rng([int(cfg["seed"]), 52, 100])
    xy = rng.uniform(3.0, 47.0, (11, 2))
    sol = _run(benchmark, make(xy, 100.0, 300.0))
    benchmark.extra_info.update(n_lp=sol.n_lp, n_nodes=sol.n_nodes, search=sol.counts)


# ---------------------------------------------------------------- issue 11: plan_visit, 7 POIs, 100 x 100 cells
# Acceptance: "a visit plan with 7 POIs on a 100 x 100 cell map solves in <= 5 s" (proven optimal).
from conftest import POIS7  # noqa: E402  (its map is conftest's map100 fixture)


@pytest.mark.parametrize("qb", [20.0, 100.0, 300.0])
def test_bench_plan_visit_7poi_100x100(benchmark, map100, qb):
    import time

    from commaware.site_visit import plan_visit

    cpu = {}

    def run():
        t0 = time.process_time()
        plan = plan_visit(map100, [8.9, 14.6], POIS7, qb, 300.0, baseline=False)
        cpu["s"] = time.process_time() - t0
        return plan

    plan = benchmark.pedantic(run, rounds=1, iterations=1)
    assert plan.status == "optimal" and plan.gap <= 1e-6
    assert sorted(plan.order) == list(range(8))
    benchmark.extra_info.update(q_bits_per_hz=qb, cpu_s=cpu["s"], energy_j=plan.energy_j, order=list(plan.order),
                                solve_time_s=plan.solve_time_s, target_s=5.0, target_cpu_s=2.0, search=plan.search)


# ---------------------------------------------------------------- plan_visit beyond the exact search: 20 and 30 POIs
@pytest.mark.parametrize("k, t_tot_s", [(20, 300.0), (30, 400.0)])
def test_bench_plan_visit_large(benchmark, map100, k, t_tot_s):
    """Target: <= 60 s wall (one core) for 30 POIs, default settings; the time limit does not bind."""
    import math
    import time

    from commaware.site_visit import plan_visit
    from commaware.site_visit.plan import EXACT_MAX_POIS, least_feasible_time_s

    pois = np.random.default_rng([52, k]).uniform(3.0, 47.0, (k, 2))
    assert k > EXACT_MAX_POIS
    assert least_feasible_time_s(np.vstack([[8.9, 14.6], pois]), np.r_[0.0, np.full(k, 20.0)], 8.0, 1.0) < t_tot_s
    cpu = {}

    def run():
        t0 = time.process_time()
        plan = plan_visit(map100, [8.9, 14.6], pois, 20.0, t_tot_s, baseline=False)
        cpu["s"] = time.process_time() - t0
        return plan

    plan = benchmark.pedantic(run, rounds=1, iterations=1)
    assert plan.method == "order_local_search" and plan.status == "feasible"
    assert 0 < plan.lower_bound_j <= plan.energy_j and math.isfinite(plan.gap)
    benchmark.extra_info.update(n_pois=k, cpu_s=cpu["s"], energy_j=plan.energy_j, lower_bound_j=plan.lower_bound_j,
                                gap=plan.gap, solve_time_s=plan.solve_time_s, target_s=60.0,
                                search={kk: v for kk, v in plan.search.items() if kk != "lower_bound"},
                                bound=plan.search["lower_bound"])
