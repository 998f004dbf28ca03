"""Speed of the base models commaware.comm / commaware.motion (called inside every chapter's solvers).

Run explicitly:  python -m pytest tests/bench_motion.py -q --benchmark-enable
Targets: vectorised (2.17) / (3.37) over 1e5 points well under 50 ms; optimal_time_accel
(vectorised bisection) over 100 points under 50 ms.
"""

from __future__ import annotations

import numpy as np

from commaware import comm, motion

P = motion.MotionParams(kappa1=7.4, kappa2=0.29, kappa3=0.5, kappa4=6.1)
N = 100_000
RNG = np.random.default_rng(0)
D = RNG.uniform(0.1, 50.0, N)
T = np.exp(RNG.uniform(np.log(1e-3), np.log(1e4), N))
M_DB = RNG.uniform(-5.0, 30.0, (N // 10, 10))
S_DB = RNG.uniform(0.0, 8.0, (N // 10, 10))


def test_energy_accel_1e5(benchmark):
    e = benchmark(motion.energy_accel, D, T, P)
    assert np.all(np.isfinite(e))


def test_energy_accel_d2t_1e5(benchmark):
    e = benchmark(motion.energy_accel_d2t, D, T, P)
    assert np.all(e > 0)


def test_optimal_time_accel_100(benchmark):
    t = benchmark(motion.optimal_time_accel, D[:100], P)
    assert np.all(t > 0)


def test_log_end_to_end_success_1e5(benchmark):
    v = benchmark(comm.log_end_to_end_success, M_DB, S_DB, 0.5)
    assert np.all(v <= 0)


def test_average_comm_power_1e5(benchmark):
    v = benchmark(comm.average_comm_power, M_DB.ravel(), S_DB.ravel() ** 2, 2, 1e-4)
    assert np.all(v > 0)
