"""Speed of the channel core: Lemma 2 factorisation + prediction, Lemma 1 and REML fits.

Run explicitly:
    OPENBLAS_NUM_THREADS=1 python -m pytest tests/bench_channel.py -q --benchmark-enable
(single-threaded BLAS: on the shared 2-core machine multi-threaded OpenBLAS makes the dense
Cholesky calls 10-100x slower).  Targets: 100 x 100 grid from 500 samples, factorisation +
predict (prob_plsh) under 1 s; fit_ml on 3,000 samples well under 1 s; fit_fast several times
faster than fit_ml at every size.  fast/prob_plsh_ukt and fast/prob_plsh_cq (fit_predict_fast +
predict, what quality.evaluate_methods times against gstools; cq adds the leave-one-out
quantile): <= 4 ms for 240 training / 60 test points on a free core.
"""

from __future__ import annotations

import numpy as np
import pytest

from commaware.channel.fit import fit_fast, fit_lemma1, fit_ml
from commaware.channel.predict import ChannelPredictor, fit_predict_fast
from commaware.channel.simulate import make_grid, sample_field, simulate_channel
from commaware.channel.types import ChannelParams

P = ChannelParams(alpha_db=-30.0, n_pl=2.5, xi2_db=9.0, beta_m=6.0, rho2_db=4.0)


def _campaign(n_samples: int, seed: int = 0):
    g = make_grid(0, 200, 0, 200, 2.0)  # 101 x 101 cells
    rng = np.random.default_rng(seed)
    f = simulate_channel(P, g, (100.0, 100.0), rng, multipath="lognormal")
    s, _ = sample_field(f, n_samples / g.points.shape[0], rng)
    return g, s


@pytest.fixture(scope="module")
def grid100_500():
    g = make_grid(0, 99, 0, 99, 1.0)  # 100 x 100 = 10,000 points
    rng = np.random.default_rng(1)
    f = simulate_channel(P, g, (50.0, 50.0), rng, multipath="lognormal")
    s, _ = sample_field(f, 0.05, rng)  # 500 samples
    assert s.m == 500
    return g, s


def test_bench_predict_grid_100x100_from_500(benchmark, grid100_500):
    g, s = grid100_500
    pts = g.points

    def run():
        return ChannelPredictor.from_samples(s, P).predict(pts, "prob_plsh")

    out = benchmark(run)
    assert out.mean_db.shape == (10_000,)


def test_bench_factorise_500(benchmark, grid100_500):
    _, s = grid100_500
    benchmark(ChannelPredictor.from_samples, s, P)


@pytest.mark.parametrize("m", [500, 3000])
def test_bench_fit_lemma1(benchmark, m):
    _, s = _campaign(m)
    fit = benchmark(fit_lemma1, s)
    assert fit.params.beta_m > 0


@pytest.mark.parametrize("m", [500, 3000])
def test_bench_fit_ml(benchmark, m):
    _, s = _campaign(m)
    fit = benchmark(fit_ml, s)
    assert fit.diagnostics["converged"]


@pytest.mark.parametrize("m", [100, 240, 500, 3000])
def test_bench_fit_fast(benchmark, m):
    _, s = _campaign(m)
    fit = benchmark(fit_fast, s)
    assert fit.params.beta_m > 0


@pytest.mark.parametrize("m", [100, 240])
def test_bench_fit_ml_small(benchmark, m):
    _, s = _campaign(m)
    fit = benchmark(fit_ml, s)
    assert fit.diagnostics["converged"]


@pytest.mark.parametrize("m,n_test", [(100, 26), (240, 60), (500, 500)])
@pytest.mark.parametrize("predictor", ["prob_plsh_ukt", "prob_plsh_cq"])
def test_bench_fit_predict_fast_refined(benchmark, m, n_test, predictor):
    """The refined methods fast/prob_plsh_ukt and fast/prob_plsh_cq (quality.REFINED_METHOD) as
    quality.evaluate_methods times them: fit (variogram beta + (composite) REML tau, shared
    Cholesky factor) + prediction at the held-out points (+ the leave-one-out quantile for cq)."""
    _, s = _campaign(m)
    pts = np.random.default_rng(7).uniform(0.0, 200.0, size=(n_test, 2))

    def run():
        fit, pred = fit_predict_fast(s)
        return pred.predict(pts, predictor)

    out = benchmark(run)
    assert out.var_db.shape == (n_test,) and np.all(out.var_db > 0)
