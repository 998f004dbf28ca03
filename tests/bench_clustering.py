"""Speed targets of ch. 6 (run explicitly: python -m pytest tests/bench_clustering.py --benchmark-enable -q).

Targets: each 6.6 example under 5 s (dissertation's MATLAB: 83.9 s uniform, 73.2 s non-uniform);
Algorithm 1 + 2 for 100,000 sensors under 60 s; ``plan_collect`` (Algorithms 1-2 and both baselines, as the
plans stage runs it) for 10,000 sensors under 60 s on one core with its default settings.
"""

import numpy as np
import pytest

from commaware.clustering import (
    ClusteringParams,
    Workspace,
    algorithm1,
    algorithm2,
    algorithm3,
    density_demand,
    gaussian_mixture_density,
    sample_sensors,
    sensor_demand,
    sf_inverse,
    uniform_density,
)
from commaware.channel.maps import ChannelMap
from commaware.channel.types import ChannelParams
from commaware.clustering.plan import plan_collect, sensor_layout
from commaware.motion import MotionParams

MP = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=5.47, kappa4=4.24)
WS = Workspace(1000.0)


def params(m=500, rate=8e5):
    return ClusteringParams(WS, m, 4.57, 64.0, 117.0, 2.0, 1e-6, 5e8, rate, 3600.0, 0.1, MP)


def _once(benchmark, fn):
    return benchmark.pedantic(fn, rounds=1, iterations=1)


def test_bench_uniform_66(benchmark):
    p = params()
    dem = density_demand(uniform_density(WS), WS, 80)
    plan = _once(benchmark, lambda: algorithm2(p, dem, algorithm1(p, dem)))
    assert plan.n_stops > 1


def test_bench_nonuniform_66(benchmark):
    p = params(rate=8e4)
    dem = density_demand(gaussian_mixture_density([[250, 250], [750, 250], [250, 750]], 125.0), WS, 80)
    plan = _once(benchmark, lambda: algorithm2(p, dem, algorithm3(p, dem)))
    assert plan.n_stops > 1


def test_bench_100k_sensors_alg1_alg2(benchmark):
    m = 100_000
    p = params(m=m, rate=4e3)  # m rho = 4e8 bit/s as in 6.6 (B R = 1e9 must exceed m rho)
    sensors = sample_sensors(np.random.default_rng(0), m, WS)
    dem = sensor_demand(sensors)
    plan = _once(benchmark, lambda: algorithm2(p, dem, algorithm1(p, dem)))
    assert plan.n_stops > 1


def _map_66(side_m=1000.0):
    """A map whose fitted channel is 6.6's (alpha_PL,dB = 117 in 1/W, n_PL = 4.57, chi^2 = 64 dB^2) over the
    1 km square."""
    x = np.linspace(0.0, side_m, 21)
    mean = np.zeros((x.size, x.size))
    prm = ChannelParams(alpha_db=117.0, n_pl=4.57, xi2_db=60.0, beta_m=10.0, rho2_db=4.0)
    return ChannelMap.from_db(x, x, mean, np.zeros_like(mean), (0.0, 0.0), prm, unit="1/W")


@pytest.mark.parametrize("layout", ["uniform", "nonuniform"])
def test_bench_plan_collect_10k_sensors(benchmark, layout):
    """Target: under 60 s for m = 10,000 on one core (default settings except rho, which keeps m rho = 4e8 bit/s
    of 6.6: the default rho = 8e5 bit/s admits at most 1,249 sensors, B R = 1e9 bit/s)."""
    m = 10_000
    ext = (0.0, 1000.0, 0.0, 1000.0)
    sensors = sensor_layout(ext, m, seed=0, layout=layout, means_m=[[250, 250], [750, 250], [250, 750]], sigma_m=125.0)
    plan = _once(benchmark, lambda: plan_collect(_map_66(), sensors, extent_m=ext, sensing_rate_bps=4e8 / m))
    assert plan.plan.n_stops > 1 and plan.visit_all.n_stops == m
    assert plan.plan.total_j <= plan.initial.total_j


@pytest.mark.parametrize("n", [10**6])
def test_bench_sf_inverse(benchmark, n):
    x = np.random.default_rng(1).random((n, 2))
    phi = _once(benchmark, lambda: sf_inverse(x, 40))
    assert phi.shape == (n,)
