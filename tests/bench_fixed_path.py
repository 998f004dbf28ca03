"""Speed targets of ch. 4 (run explicitly: pytest tests/bench_fixed_path.py --benchmark-enable).

(4.2) with 24 sub-trajectories must solve in under 0.5 s, with 1,000 in under 10 s (build +
solve). Both the exponential-cone program (cvxpy/Clarabel) and the KKT solver are timed.
"""

import numpy as np
import pytest

from commaware.fixed_path.coopt import FixedPathProblem, solve_coopt
from commaware.fixed_path.kkt import solve_coopt_kkt
from commaware.motion import MotionParams

MOTION = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=6.0)


def instance(n):
    rng = np.random.default_rng(0)
    e = 10 ** rng.normal(1.3, 0.3, n)
    # the 4.3 set-up scaled with n: d_i = 10 m, Q/B = 250 bits/Hz and T = 120 s per 240 m
    return FixedPathProblem(np.full(n, 10.0), e, 250.0 * n / 24, 120.0 * n / 24, MOTION, 1e-6)


@pytest.mark.parametrize("n", [24, 1000])
def test_bench_conic(benchmark, n):
    p = instance(n)
    sol = benchmark.pedantic(solve_coopt, args=(p,), rounds=3, iterations=1, warmup_rounds=1)
    assert sol.status == "optimal"


@pytest.mark.parametrize("n", [24, 1000])
def test_bench_kkt(benchmark, n):
    p = instance(n)
    sol = benchmark.pedantic(solve_coopt_kkt, args=(p,), rounds=3, iterations=1, warmup_rounds=1)
    assert sol.status == "optimal"
