"""Speed of commaware's fit + predict against gstools universal kriging, same samples.

Run explicitly:  OPENBLAS_NUM_THREADS=1 python -m pytest tests/bench_quality.py -q --benchmark-enable
(single-threaded BLAS: on a shared 2-core machine multi-threaded OpenBLAS makes the small
Cholesky/SVD calls of both methods 10-30x slower and the comparison meaningless).
Target (issue): the refined method (quality.REFINED_METHOD = fast/prob_plsh_cq: fit_fast +
fit_predict_fast + prob_plsh_cq, whose leave-one-out quantile costs one triangular inverse)
fit + predict >= 10x faster than gstools/uk.
"""

from __future__ import annotations

import numpy as np
import pytest

from commaware.channel.kriging_baseline import gstools_universal_kriging
from commaware.channel.quality import REFINED_METHOD
from commaware.channel.types import LinkSamples


def _link(m, seed=1, xi2=16.0, beta=8.0, rho2=2.0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(0, 60, size=(m, 2))
    q_b = np.array([-5.0, 30.0])
    d = np.linalg.norm(q - q_b, axis=1)
    dist = np.linalg.norm(q[:, None] - q[None], axis=2)
    cov = xi2 * np.exp(-dist / beta) + rho2 * np.eye(m)
    y = 30.0 - 25.0 * np.log10(d) + np.linalg.cholesky(cov) @ rng.standard_normal(m)
    return LinkSamples(q, y, q_b, f"bench{m}")


# (n_train, n_test): danis 5 %/10 % hold-outs, a danis CV fold, powder 5 %/10 % hold-outs and CV folds
SIZES = [(6, 120), (13, 113), (100, 26), (50, 950), (100, 900), (240, 60), (500, 500)]


@pytest.mark.parametrize("n_train,n_test", SIZES)
def test_bench_gstools_uk(benchmark, n_train, n_test):
    s = _link(n_train + n_test)
    train, test = s.subset(np.arange(n_train)), s.subset(np.arange(n_train, n_train + n_test))
    benchmark(gstools_universal_kriging, train, test.q)


@pytest.mark.parametrize("n_train,n_test", SIZES)
@pytest.mark.parametrize("fitter", ["lemma1", "ml"])
def test_bench_commaware_prob_plsh(benchmark, n_train, n_test, fitter):
    from commaware.channel import fit
    from commaware.channel.predict import ChannelPredictor

    if fitter == "lemma1" and n_train < 20:
        pytest.skip("Lemma 1's binned correlation fit needs more than ~20 samples (too few lag pairs)")
    s = _link(n_train + n_test)
    train, test = s.subset(np.arange(n_train)), s.subset(np.arange(n_train, n_train + n_test))
    fitfun = fit.fit_ml if fitter == "ml" else fit.fit_lemma1

    def run():
        f = fitfun(train)
        return ChannelPredictor.from_samples(train, f.params).predict(test.q, "prob_plsh")

    benchmark(run)


@pytest.mark.parametrize("n_train,n_test", SIZES)
def test_bench_commaware_refined(benchmark, n_train, n_test):
    from commaware.channel.predict import fit_predict_fast

    s = _link(n_train + n_test)
    train, test = s.subset(np.arange(n_train)), s.subset(np.arange(n_train, n_train + n_test))

    def run():
        _, pr = fit_predict_fast(train)
        return pr.predict(test.q, REFINED_METHOD.split("/")[1])

    out = benchmark(run)
    assert np.all(out.var_db > 0)
