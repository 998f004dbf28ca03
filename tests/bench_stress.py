"""Speed of the declared method (claims.ch2.METHOD) and gstools on the stress set (issue 14, point 1).

Run explicitly (one BLAS thread; the machine must be quiet for the numbers to mean anything):

    OPENBLAS_NUM_THREADS=1 python -m pytest tests/bench_stress.py -q --benchmark-enable

Both methods are timed the same way on the same samples (fit + prediction at the held-out points).
No threshold is asserted: the numbers are measurements, not tests.
"""

from __future__ import annotations

import pytest

from commaware.channel.kriging_baseline import gstools_universal_kriging
from commaware.channel.predict import fit_predict_fast
from commaware.channel.stress import STRESS_NAMES, stress_campaigns
from commaware.claims.ch2 import METHOD

PREDICTOR = METHOD.split("/")[1]


@pytest.fixture(scope="module")
def stress():
    return stress_campaigns(seed=0)


def _declared(c):
    _, pred = fit_predict_fast(c.samples)
    return pred.predict(c.test_q, PREDICTOR)


@pytest.mark.parametrize("name", STRESS_NAMES)
def test_bench_declared_method(benchmark, stress, name):
    c = stress[name]
    p = benchmark(_declared, c)
    assert p.mean_db.shape == (c.test_q.shape[0],)


@pytest.mark.parametrize("name", STRESS_NAMES)
def test_bench_gstools(benchmark, stress, name):
    c = stress[name]
    mean, var, _, _ = benchmark(gstools_universal_kriging, c.samples, c.test_q)
    assert mean.shape == (c.test_q.shape[0],)
