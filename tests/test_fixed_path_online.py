"""Tests of commaware.fixed_path.online: (4.11), Lemma 18 vs a brute-force DP, (4.9)."""

import math

import numpy as np
import pytest
from scipy import integrate

from commaware.fixed_path.online import (
    A_DB,
    brute_force_dp,
    discrete_nested_expectations,
    expected_min_inverse,
    expected_online_energy,
    nested_expectations,
    stop_chunk,
    stop_thresholds,
    threshold_decisions,
)


def quad_min_inverse(mean_db, var_db, c):
    s = math.sqrt(var_db)
    f = lambda z: min(10 ** (-z / 10), c) * math.exp(-0.5 * ((z - mean_db) / s) ** 2) / (s * math.sqrt(2 * math.pi))  # noqa: E731
    zc = -10 * math.log10(c)
    a = integrate.quad(f, mean_db - 12 * s, zc, limit=200)[0]
    b = integrate.quad(f, zc, mean_db + 12 * s, limit=200)[0]
    return a + b


@pytest.mark.parametrize("mean_db, var_db, c", [(0.0, 10.0, 0.5), (5.0, 30.0, 0.1), (-3.0, 2.0, 3.0), (10.0, 16.0, 1e-3)])
def test_4_11_against_quadrature(mean_db, var_db, c):
    assert float(expected_min_inverse(mean_db, var_db, c)) == pytest.approx(quad_min_inverse(mean_db, var_db, c), rel=1e-7)


def test_nested_expectations_decrease_and_start_at_2_13():
    c = nested_expectations(2.0, 15.0, 30)
    assert c[0] == pytest.approx(math.exp(0.5 * A_DB**2 * 15.0) / 10 ** 0.2)
    assert np.all(np.diff(c) < 0) and np.all(c > 0)
    # limit: the essential infimum of 1/Υ is 0, so c_k keeps decreasing slowly
    assert c[-1] < 0.5 * c[0]


def test_discretised_lognormal_converges_to_4_11():
    mean_db, var_db = 1.0, 12.0
    z = np.linspace(mean_db - 8 * math.sqrt(var_db), mean_db + 8 * math.sqrt(var_db), 20001)
    w = np.exp(-0.5 * (z - mean_db) ** 2 / var_db)
    w /= w.sum()
    cd = discrete_nested_expectations(10 ** (-z / 10), w, 8)
    cc = nested_expectations(mean_db, var_db, 8)
    assert np.allclose(cd, cc, rtol=1e-4)


@pytest.mark.parametrize("seed", range(6))
def test_lemma18_equals_brute_force_dp(seed):
    rng = np.random.default_rng(seed)
    n_vals = int(rng.integers(2, 8))
    vals = np.exp(rng.normal(0, 1, n_vals))
    probs = rng.dirichlet(np.ones(n_vals))
    n_chunks = int(rng.integers(2, 7))
    n_units = int(rng.integers(1, 9))
    dp = brute_force_dp(vals, probs, n_chunks, n_units)
    th = threshold_decisions(vals, probs, n_chunks, n_units)
    assert np.array_equal(dp.decision[~dp.tie], th[~dp.tie])
    # where the DP is indifferent, the threshold choice is one of the optimal ones:
    # compare expected costs (4.9): V_1(τ) = c_N τ
    c = discrete_nested_expectations(vals, probs, n_chunks)
    assert np.allclose(dp.value[0], c[-1] * np.arange(n_units + 1), rtol=1e-12, atol=1e-12)


def test_dp_detects_a_wrong_policy():
    vals = np.array([0.2, 1.0, 3.0])
    probs = np.array([0.3, 0.4, 0.3])
    dp = brute_force_dp(vals, probs, 4, 3)
    wrong = threshold_decisions(vals, probs, 4, 3)
    wrong[0, :, 1] = np.arange(4)  # also stop on the middle value at the first chunk
    assert not np.array_equal(dp.decision[~dp.tie], wrong[~dp.tie])


def test_policy_monte_carlo_matches_4_9():
    rng = np.random.default_rng(1)
    mean_db, var_db, n = 0.0, 20.0, 10
    thr = stop_thresholds(nested_expectations(mean_db, var_db, n - 1))
    z = rng.normal(mean_db, math.sqrt(var_db), size=(100_000, n))
    inv = 10 ** (-z / 10)
    first = np.argmax(inv <= thr[None, :], axis=1)
    cost = inv[np.arange(inv.shape[0]), first]
    c = nested_expectations(mean_db, var_db, n)
    assert cost.mean() == pytest.approx(c[-1], rel=0.02)
    assert c[-1] < c[0]  # online adaptation beats a blind stop location
    assert stop_chunk(inv[0], thr) == first[0]


def test_stop_chunk_rules():
    thr = np.array([0.1, 0.5, np.inf])
    assert stop_chunk([0.05, 0.2, 9.0], thr) == 0
    assert stop_chunk([0.2, 0.4, 9.0], thr) == 1
    assert stop_chunk([0.2, 0.6, 9.0], thr) == 2
    with pytest.raises(ValueError, match="thresholds"):
        stop_chunk([0.1, 0.2], thr)


def test_expected_online_energy_4_9():
    k1, k4 = 4.39, 14.77
    d = 10.0
    t_mo = math.sqrt(k1 / k4) * d
    e = expected_online_energy(2.0, t_mo, 50.0, d, 0.0, 10.0, 10, k1, k4, 1e-6)
    K = -1.5 / math.log(5e-6)
    c = nested_expectations(0.0, 10.0, 10)
    assert e == pytest.approx(3.0 / K * (c[0] * t_mo + c[-1] * 50.0) + 2 * math.sqrt(k1 * k4) * d)


def test_errors():
    with pytest.raises(ValueError, match="var_db"):
        nested_expectations(0.0, -1.0, 3)
    assert np.allclose(nested_expectations(10.0, 0.0, 3), 0.1)  # deterministic: c_k = 1/Ῡ
    with pytest.raises(ValueError, match="n_steps"):
        nested_expectations(0.0, 1.0, 0)
    with pytest.raises(ValueError, match="c must be > 0"):
        expected_min_inverse(0.0, 1.0, -1.0)
    with pytest.raises(ValueError, match="probs"):
        brute_force_dp([1.0, 2.0], [0.5, 0.6], 3, 2)
    with pytest.raises(ValueError, match="values"):
        discrete_nested_expectations([0.0, 1.0], [0.5, 0.5], 2)
