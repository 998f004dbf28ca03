"""Lemma 19-21 (ch. 5.1): closed form of J_nComm against the LP (5.2), its monotonicity, and the
fixed average-rate strategy."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from commaware.site_visit.ncomm import (
    fixed_average_rate, j_ncomm, lemma19_f, ncomm_lp, ncomm_times, rate_coefficients, validate_rates,
)

R = (0, 2, 4, 6, 8)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(1.0, 500.0))
def test_lemma20_closed_form_equals_lp(frac, t):
    q = frac * 8 * t
    j_lp, x = ncomm_lp(q, t, R)
    assert j_ncomm(q, t, R) == pytest.approx(j_lp, rel=1e-8, abs=1e-6)  # LP tolerance
    times = ncomm_times(q, t, R)
    c = np.exp2(R) - 1
    assert times @ c == pytest.approx(j_ncomm(q, t, R), rel=1e-12, abs=1e-12)
    assert times @ np.asarray(R, float) == pytest.approx(q, rel=1e-9, abs=1e-9)
    assert times.sum() == pytest.approx(t, rel=1e-9)
    used = np.flatnonzero(times > 1e-9)
    assert used.size <= 2 and (used.size < 2 or used[1] - used[0] == 1)  # two adjacent rates


def test_lemma20_coefficients_and_max_form():
    a, b = rate_coefficients(R)
    # (5.5)-(5.6) for R^0 = 0, R^1 = 2: a_0 = 3/2, b_0 = 0
    assert a[0] == pytest.approx(1.5) and b[0] == pytest.approx(0.0)
    assert np.all(np.diff(a) > 0)  # Lemma 19: slopes increase
    q, t = 700.0, 300.0  # Q/(BT) in [2, 4): l* = 1
    assert j_ncomm(q, t, R) == pytest.approx(a[1] * q - b[1] * t)


def test_lemma20_monotonicity():
    t = 100.0
    qs = np.linspace(0, 800, 200)
    j = j_ncomm(qs, np.full_like(qs, t), R)
    assert np.all(np.diff(j) > 0)  # increasing in Q
    q = 300.0
    ts = np.linspace(q / 8, 400, 300)
    jt = j_ncomm(np.full_like(ts, q), ts, R)
    assert np.all(np.diff(jt) <= 1e-9)  # non-increasing in T
    strict = ts <= q / 2  # T <= Q/(B R^1): strictly decreasing
    assert np.all(np.diff(jt[strict]) < 0)
    assert np.allclose(jt[ts > q / 2], 1.5 * q)  # (5.15): constant beyond Q/(B R^1)
    assert j_ncomm(1e-9, 10.0, R) == pytest.approx(1.5e-9)  # (5.12): -> 0 as Q -> 0


def test_infeasible_and_errors():
    assert j_ncomm(801.0, 100.0, R) == np.inf
    with pytest.raises(ValueError, match="q_norm"):
        ncomm_times(801.0, 100.0, R)
    with pytest.raises(ValueError, match="rates"):
        validate_rates([1, 2, 3])
    with pytest.raises(ValueError, match="rates"):
        validate_rates([0, 4, 2])
    with pytest.raises(ValueError, match="q_norm"):
        j_ncomm(-1.0, 1.0, R)
    with pytest.raises(ValueError, match="t > c"):
        lemma19_f(1.0, 2.0)


def test_lemma19_increasing():
    t = np.linspace(2.01, 10, 50)
    assert np.all(np.diff(lemma19_f(t, 2.0)) > 0)


def test_lemma21_fixed_average_rate():
    d = np.array([2.0, 3.0, 1.5, 2.5])
    v, q, t = 1.0, 500.0, 120.0
    t_tr, ncost = fixed_average_rate(d, v, 2, q, t, R)
    jstar = j_ncomm(q, t, R)
    assert np.allclose(ncost[:2], d[:2] / (v * t) * jstar)
    assert ncost[2] == pytest.approx((1 - d[:2].sum() / (v * t)) * jstar)
    assert t_tr @ np.asarray(R, float) == pytest.approx(np.append(d[:2], t - d[:2].sum()) * q / t)
    assert (t_tr @ np.asarray(R, float)).sum() == pytest.approx(q)
    with pytest.raises(ValueError, match="final_index"):
        fixed_average_rate(d, v, 7, q, t, R)
