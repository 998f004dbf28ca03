"""Tests of commaware.comm (dissertation 2.2, 3.3.1)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from commaware import comm
from commaware.comm import A_DB

RNG_SEED = 20160101


def _gh_lognormal_expect(f, mean_db, sigma_db, n=160):
    """E{f(Υ)} for Υ_dB ~ N(mean_db, sigma_db²) by Gauss–Hermite (probabilists')."""
    x, w = np.polynomial.hermite_e.hermegauss(n)
    w = w / w.sum()
    return np.sum(w * f(10.0 ** ((mean_db + sigma_db * x) / 10.0)))


# ----------------------------------------------------------------------------- units
def test_unit_conversions_round_trip():
    x = np.array([-30.0, -3.0, 0.0, 3.0, 17.5, 60.0])
    np.testing.assert_allclose(comm.lin_to_db(comm.db_to_lin(x)), x, rtol=0, atol=1e-12)
    assert comm.dbm_to_w(30.0) == pytest.approx(1.0)
    assert comm.dbm_to_w(0.0) == pytest.approx(1e-3)
    np.testing.assert_allclose(comm.w_to_dbm(comm.dbm_to_w(x)), x, atol=1e-12)
    assert comm.db_to_lin(10.0) == pytest.approx(10.0)
    assert comm.lin_to_db(0.0) == -np.inf
    with pytest.raises(ValueError, match="x"):
        comm.lin_to_db(-1.0)
    with pytest.raises(ValueError, match="p_w"):
        comm.w_to_dbm(-1e-3)
    with pytest.raises(ValueError, match="x_db"):
        comm.db_to_lin(np.nan)


# ----------------------------------------------------------------------------- (2.6)–(2.8)
def test_ber_formula_values():
    # (2.6) at M = 4: 0.2 exp(-0.5 snr)
    snr = np.array([0.0, 1.0, 10.0])
    np.testing.assert_allclose(comm.ber_mqam(snr, 4), 0.2 * np.exp(-0.5 * snr))
    assert comm.c_coefficient(4) == pytest.approx(0.5)
    # monotone decreasing in SNR, increasing in M
    assert np.all(np.diff(comm.ber_mqam(np.linspace(0, 50, 20), 16)) < 0)
    assert comm.ber_mqam(10.0, 64) > comm.ber_mqam(10.0, 4)


@pytest.mark.parametrize("p_b_th", [1e-2, 1e-3, 1e-6, 0.1999])
@pytest.mark.parametrize("R", [1, 2, 3, 4, 6, 8])
def test_required_power_inverts_ber(p_b_th, R):
    cnr = np.array([1e-3, 0.5, 1.0, 37.0, 1e4])  # 1/W
    pc = comm.required_power(cnr, R, p_b_th)
    # (2.6) with the power of (2.7) gives exactly the target BER
    np.testing.assert_allclose(comm.ber_mqam(pc * cnr, 2**R), p_b_th, rtol=1e-12)
    # and K matches its definition
    assert comm.k_coefficient(p_b_th) == pytest.approx(-1.5 / np.log(5 * p_b_th), rel=1e-15)


def test_comm_energy_is_power_times_time():
    e = comm.comm_energy(2.0, 3, [0.0, 1.5, 10.0], 1e-3)
    p = comm.required_power(2.0, 3, 1e-3)
    np.testing.assert_allclose(e, p * np.array([0.0, 1.5, 10.0]))
    # R = 0: nothing sent, nothing spent
    assert comm.required_power(5.0, 0, 1e-3) == 0.0
    # small R accurate (expm1 form)
    assert comm.required_power(1.0, 1e-12, 1e-3) == pytest.approx(
        1e-12 * np.log(2) / comm.k_coefficient(1e-3), rel=1e-9
    )


# ----------------------------------------------------------------------------- (2.9), (2.12), (2.13)
@pytest.mark.parametrize("mean_db,var_db", [(0.0, 0.0), (-10.0, 4.0), (5.0, 21.67), (20.0, 64.0)])
def test_expected_inverse_cnr_monte_carlo(mean_db, var_db):
    rng = np.random.default_rng([RNG_SEED, int(mean_db + 100), int(var_db * 100)])
    n = 200_000
    y = 10.0 ** ((mean_db + np.sqrt(var_db) * rng.standard_normal(n)) / 10.0)
    inv = 1.0 / y
    mc = inv.mean()
    se = inv.std(ddof=1) / np.sqrt(n)
    ref = comm.expected_inverse_cnr(mean_db, var_db)
    assert abs(mc - ref) <= 5 * se + 1e-15 * ref
    # closed form of (2.13)
    assert ref == pytest.approx(np.exp(A_DB**2 * var_db / 2) / 10 ** (mean_db / 10), rel=1e-12)


def test_expected_inverse_cnr_properties():
    # larger variance or smaller mean = worse channel (Remark 1)
    assert comm.expected_inverse_cnr(10, 9) > comm.expected_inverse_cnr(10, 4)
    assert comm.expected_inverse_cnr(5, 4) > comm.expected_inverse_cnr(10, 4)
    # no overflow for large negative means
    assert np.isfinite(comm.expected_inverse_cnr(-3000.0, 1.0))


def test_average_power_and_adaptive_rate():
    mean_db, var_db, p_b = np.array([3.0, 12.0]), np.array([10.0, 2.0]), 1e-4
    einv = comm.expected_inverse_cnr(mean_db, var_db)
    pc = comm.average_comm_power(mean_db, var_db, 2, p_b)
    np.testing.assert_allclose(pc, 3.0 / comm.k_coefficient(p_b) * einv)
    rates = np.array([0, 1, 2, 4])
    times = np.array([[5.0, 1.0, 2.0, 0.5], [0.0, 0.0, 3.0, 0.0]])
    e = comm.adaptive_rate_energy(einv, rates, times, p_b)
    k = comm.k_coefficient(p_b)
    expected = einv * np.array([(1 * 1.0 + 3 * 2.0 + 15 * 0.5) / k, 3 * 3.0 / k])
    np.testing.assert_allclose(e, expected)
    # a single non-zero rate reduces (2.12) to (2.9) times the transmit time
    np.testing.assert_allclose(e[1], pc[1] * 3.0)
    # R^0 = 0 time costs nothing
    assert comm.adaptive_rate_energy(einv[0], rates, [100.0, 0, 0, 0], p_b) == 0.0
    with pytest.raises(ValueError, match="times_s"):
        comm.adaptive_rate_energy(einv, rates, np.ones((2, 3)), p_b)
    with pytest.raises(ValueError, match="rates"):
        comm.adaptive_rate_energy(einv, [-1, 1], [1.0, 1.0], p_b)


# ----------------------------------------------------------------------------- (3.33)–(3.35)
@pytest.mark.parametrize("sigma_db", [0.3, 1.0, 2.0, 4.66, 8.0, 12.0])
def test_gamma_match_reproduces_lognormal_moments(sigma_db):
    ybar = 7.3
    m1, m2 = comm.lognormal_moments(ybar, sigma_db)
    # (3.33)-(3.34) against quadrature of the lognormal itself
    assert m1 == pytest.approx(_gh_lognormal_expect(lambda y: y, 10 * np.log10(ybar), sigma_db, 300), rel=1e-9)
    assert m2 == pytest.approx(_gh_lognormal_expect(lambda y: y**2, 10 * np.log10(ybar), sigma_db, 300), rel=1e-7)
    phi, theta = comm.gamma_match(sigma_db)
    g = stats.gamma(a=phi, scale=theta * ybar)
    assert g.mean() == pytest.approx(m1, rel=1e-12)
    assert g.moment(2) == pytest.approx(m2, rel=1e-12)


def test_gamma_match_sigma_zero_limit():
    phi, theta = comm.gamma_match([0.0, 1e-4, 1e-2])
    assert phi[0] == np.inf and theta[0] == 0.0
    assert np.all(np.isfinite(phi[1:])) and np.all(phi[1:] > 0)
    # φ ϑ -> 1 (point mass at Ῡ)
    np.testing.assert_allclose(phi[1:] * theta[1:], np.exp(0.5 * (A_DB * np.array([1e-4, 1e-2])) ** 2))


# ----------------------------------------------------------------------------- (3.36)–(3.37)
def test_link_success_sigma_zero_is_deterministic():
    m = np.array([-5.0, 0.0, 7.0, 15.0, 30.0])
    c = 0.5
    det = 1 - 0.2 * np.exp(-c * 10 ** (m / 10))
    np.testing.assert_allclose(comm.expected_link_success(m, 0.0, c), det, rtol=0, atol=1e-15)
    # continuity as σ -> 0
    np.testing.assert_allclose(comm.expected_link_success(m, 1e-6, c), det, atol=1e-11)
    np.testing.assert_allclose(comm.expected_link_success(m, 1e-3, c), det, atol=1e-6)


def test_link_success_matches_gamma_mgf():
    # (3.36) equals E{1 - 0.2 exp(-cΥ)} under the gamma law (3.35), integrated numerically
    from scipy import integrate

    m_db, s_db, c = 6.0, 3.0, 0.3
    phi, theta = comm.gamma_match(s_db)
    ybar = 10 ** (m_db / 10)
    g = stats.gamma(a=phi, scale=theta * ybar)
    val, _ = integrate.quad(lambda y: np.exp(-c * y) * g.pdf(y), 0, np.inf, limit=200)
    assert comm.expected_link_success(m_db, s_db, c) == pytest.approx(1 - 0.2 * val, rel=1e-8)


# Tolerances on |(3.36) - E_lognormal| fixed from the quadrature values below (margin ~1.3x);
# the dissertation only says the approximation improves as σ decreases.
_APPROX_TOL = {1.0: 1.2e-4, 2.0: 2.0e-3, 3.0: 9.5e-3, 4.0: 2.7e-2}


@pytest.mark.parametrize("sigma_db", sorted(_APPROX_TOL))
def test_link_success_close_to_lognormal_monte_carlo_small_sigma(sigma_db):
    c = 0.5  # M = 4
    means = np.array([0.0, 5.0, 10.0, 15.0, 20.0])
    rng = np.random.default_rng([RNG_SEED, int(sigma_db * 10)])
    n = 100_000
    z = rng.standard_normal(n)
    for m in means:
        f = 1 - 0.2 * np.exp(-c * 10 ** ((m + sigma_db * z) / 10))
        mc, se = f.mean(), f.std(ddof=1) / np.sqrt(n)
        exact = _gh_lognormal_expect(lambda y: 1 - 0.2 * np.exp(-c * y), m, sigma_db)
        assert abs(mc - exact) <= 5 * se + 1e-10  # quadrature and MC agree (slack: rare tail)
        approx = comm.expected_link_success(m, sigma_db, c)
        assert abs(approx - mc) <= _APPROX_TOL[sigma_db] + 5 * se


def test_gamma_approximation_error_grows_with_sigma():
    """Text below (3.35): the approximation gets better as σ decreases. At σ = 8 dB it is poor."""
    c = 0.5
    sigmas = [0.5, 1.0, 2.0, 4.0, 6.0, 8.0]
    for m in (0.0, 10.0, 20.0):
        errs = [
            abs(
                comm.expected_link_success(m, s, c)
                - _gh_lognormal_expect(lambda y: 1 - 0.2 * np.exp(-c * y), m, s)
            )
            for s in sigmas
        ]
        assert np.all(np.diff(errs) > 0), errs
    # documented magnitude at 8 dB, 10 dB mean SNR: success 0.841 (gamma) vs 0.968 (lognormal)
    err8 = comm.expected_link_success(10.0, 8.0, c) - _gh_lognormal_expect(
        lambda y: 1 - 0.2 * np.exp(-c * y), 10.0, 8.0
    )
    assert -0.14 < err8 < -0.11


def test_end_to_end_product_and_log_objective():
    c = 1.5 / 7  # M = 8
    m = np.array([[12.0, 9.0, 15.0], [3.0, 20.0, 8.0]])
    s = np.array([2.0, 0.0, 4.66])
    per = comm.expected_link_success(m, s, c)
    np.testing.assert_allclose(comm.end_to_end_success(m, s, c), per.prod(axis=-1), rtol=1e-13)
    np.testing.assert_allclose(comm.log_end_to_end_success(m, s, c), np.log(per).sum(axis=-1), rtol=1e-13)
    np.testing.assert_allclose(comm.end_to_end_success(m, s, c, axis=0), per.prod(axis=0), rtol=1e-13)
    # MC over independent links under the gamma law reproduces the product (independence, 3.36)
    rng = np.random.default_rng([RNG_SEED, 36])
    phi, theta = comm.gamma_match(2.0)
    ybar = 10 ** (np.array([12.0, 9.0, 6.0]) / 10)
    y = rng.gamma(shape=phi, scale=theta * ybar, size=(200_000, 3))
    f = np.prod(1 - 0.2 * np.exp(-c * y), axis=1)
    mc, se = f.mean(), f.std(ddof=1) / np.sqrt(f.size)
    assert abs(comm.end_to_end_success([12.0, 9.0, 6.0], 2.0, c) - mc) <= 5 * se
    # log objective finite and ~0 (not -inf / NaN) for very good links
    assert comm.log_end_to_end_success([60.0, 60.0], [8.0, 8.0], c) <= 0
    assert np.isfinite(comm.log_end_to_end_success([-40.0, 60.0], [8.0, 0.0], c))


def test_log_link_success_gradient_matches_finite_differences():
    m = np.array([-3.0, 2.0, 9.0, 16.0])
    for s_db in (0.0, 1e-7, 2.0, 4.66, 8.0):
        g = comm.log_link_success_grad_db(m, s_db, 0.5)
        h = 1e-5
        fd = (comm.log_end_to_end_success((m + h)[:, None], s_db, 0.5)
              - comm.log_end_to_end_success((m - h)[:, None], s_db, 0.5)) / (2 * h)
        np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-13)
        assert np.all(g > 0)  # better mean SNR, better link


# ----------------------------------------------------------------------------- error paths
@pytest.mark.parametrize("bad", [0.0, 0.2, 0.5, -1e-3, np.nan, [1e-3, 0.25]])
def test_bad_target_ber(bad):
    with pytest.raises(ValueError, match="p_b_th"):
        comm.k_coefficient(bad)
    with pytest.raises(ValueError, match="p_b_th"):
        comm.required_power(1.0, 2, bad)
    with pytest.raises(ValueError, match="p_b_th"):
        comm.average_comm_power(0.0, 1.0, 2, bad)


def test_bad_inputs_name_the_parameter():
    with pytest.raises(ValueError, match="cnr"):
        comm.required_power(-1.0, 2, 1e-3)
    with pytest.raises(ValueError, match="cnr"):
        comm.required_power(0.0, 2, 1e-3)
    with pytest.raises(ValueError, match="R"):
        comm.required_power(1.0, -1, 1e-3)
    with pytest.raises(ValueError, match="R"):
        comm.required_power(1.0, np.nan, 1e-3)
    with pytest.raises(ValueError, match="snr"):
        comm.ber_mqam([1.0, np.nan], 4)
    with pytest.raises(ValueError, match="snr"):
        comm.ber_mqam(-1.0, 4)
    with pytest.raises(ValueError, match="M"):
        comm.ber_mqam(1.0, 1)
    with pytest.raises(ValueError, match="t_tr_s"):
        comm.comm_energy(1.0, 2, -1.0, 1e-3)
    with pytest.raises(ValueError, match="var_db"):
        comm.expected_inverse_cnr(0.0, -1.0)
    with pytest.raises(ValueError, match="mean_db"):
        comm.expected_inverse_cnr(np.nan, 1.0)
    with pytest.raises(ValueError, match="sigma_db"):
        comm.gamma_match(-2.0)
    with pytest.raises(ValueError, match="sigma_db"):
        comm.expected_link_success(10.0, np.nan, 0.5)
    with pytest.raises(ValueError, match="mean_snr_db"):
        comm.expected_link_success(np.nan, 1.0, 0.5)
    with pytest.raises(ValueError, match="c"):
        comm.expected_link_success(10.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="mean_lin"):
        comm.lognormal_moments(-1.0, 1.0)
    with pytest.raises(ValueError, match="einv"):
        comm.adaptive_rate_energy(-1.0, [0, 1], [1.0, 1.0], 1e-3)
