"""Ch. 3 objectives: (3.10)–(3.14), (3.36)–(3.38), gradients (3.21), Remarks 4 and 6."""

import numpy as np
import pytest

from commaware import comm
from commaware import router as R

C = 0.5  # M = 4


def _num_grad(f, q, h=1e-6):
    g = np.zeros((q.shape[0] - 2, 2))
    for i in range(1, q.shape[0] - 1):
        for k in range(2):
            qp, qm = q.copy(), q.copy()
            qp[i, k] += h
            qm[i, k] -= h
            g[i - 1, k] = (f(qp) - f(qm)) / (2 * h)
    return g


def test_chain_objective_is_log_of_product_311():
    q = np.array([[0.0, 0.0], [10.0, 1.0], [18.0, -2.0], [30.0, 0.0]])
    d = R.link_distances(q)
    snr = 2500.0 / d**2
    p_c = np.prod(1 - 0.2 * np.exp(-C * snr))
    assert R.chain_objective(q, 2500.0, 2.0, C) == pytest.approx(np.log(p_c), rel=1e-12)
    assert R.end_to_end_ber(snr, C) == pytest.approx(1 - p_c, rel=1e-12)


def test_fading_objective_reduces_to_det_at_zero_sigma_and_matches_comm():
    q = np.array([[0.0, 0.0], [7.0, 3.0], [20.0, 0.0]])
    det = R.chain_objective(q, 3320.0, 2.32, C, 0.0)
    assert R.chain_objective(q, 3320.0, 2.32, C, 1e-7) == pytest.approx(det, rel=1e-6)
    d = R.link_distances(q)
    mean_db = 10 * np.log10(3320.0 / d**2.32)
    expected = float(comm.log_end_to_end_success(mean_db, 4.0, C))
    assert R.chain_objective(q, 3320.0, 2.32, C, 4.0) == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("sigma", [0.0, 2.0, 6.0])
def test_gradient_law_matches_finite_differences_321(sigma):
    rng = np.random.default_rng(3)
    q = rng.uniform(0, 30, size=(6, 2))
    alpha = np.array([2500.0, 1800.0, 3000.0, 2500.0, 2200.0])
    g = R.chain_gradient(q, alpha, 2.0, C, sigma)
    num = _num_grad(lambda x: R.chain_objective(x, alpha, 2.0, C, sigma), q)
    np.testing.assert_allclose(g, num, rtol=1e-5, atol=1e-12 * np.abs(num).max())


def test_gradient_uses_only_neighbours():
    rng = np.random.default_rng(4)
    q = rng.uniform(0, 30, size=(7, 2))
    g0 = R.chain_gradient(q, 2500.0, 2.0, C)
    q2 = q.copy()
    q2[5] += [3.0, -2.0]  # moves router 5: routers 1..3 (not neighbours of 5) unchanged
    g1 = R.chain_gradient(q2, 2500.0, 2.0, C)
    np.testing.assert_array_equal(g0[:3], g1[:3])
    assert not np.allclose(g0[3:], g1[3:])


def test_zero_length_link_remark3():
    q = np.array([[0.0, 0.0], [0.0, 0.0], [10.0, 0.0]])
    assert np.isfinite(R.chain_objective(q, 2500.0, 2.0, C))
    g = R.chain_gradient(q, 2500.0, 2.0, C)
    assert np.all(np.isfinite(g))
    # only link 2 pulls the router towards the RX
    assert g[0, 0] > 0 and g[0, 1] == 0


def test_gamma_mgf_exact_against_gamma_monte_carlo_336():
    """The second line of (3.36) is exact for the gamma law (3.35)."""
    rng = np.random.default_rng(5)
    for sigma, snr_db in [(2.0, 8.0), (4.0, 12.0), (6.0, 15.0)]:
        phi, theta = comm.gamma_match(sigma)
        ybar = 10 ** (snr_db / 10)
        draws = rng.gamma(shape=phi, scale=theta * ybar, size=400_000)
        mc = np.mean(np.exp(-C * draws))
        formula = (1 + C * theta * ybar) ** (-phi)
        se = np.std(np.exp(-C * draws)) / np.sqrt(draws.size)
        assert abs(mc - formula) < 5 * se + 1e-12


def test_336_against_lognormal_monte_carlo():
    """(3.36) vs a Monte Carlo average over the log-normal channel (3.32).

    Small fading: the gamma approximation matches the log-normal average BER; it is
    conservative (never below the log-normal average) and the gap closes as σ → 0.
    """
    rng = np.random.default_rng(6)
    z = rng.standard_normal(400_000)
    gaps = []
    for sigma in [0.5, 1.0, 2.0, 4.0, 8.0]:
        for snr_db in [5.0, 10.0]:
            ybar = 10 ** (snr_db / 10)
            ber_mc = 0.2 * np.mean(np.exp(-C * ybar * np.exp(R.A_DB * sigma * z)))
            ber_gamma = 1 - float(comm.expected_link_success(snr_db, sigma, C))
            ber_gh = 1 - float(R.lognormal_link_success(ybar, sigma, C))
            assert ber_gh == pytest.approx(ber_mc, rel=0.02)
            assert ber_gamma >= ber_mc * 0.99
            if sigma <= 1.0 and snr_db <= 10:
                assert ber_gamma == pytest.approx(ber_mc, rel=0.05)
            gaps.append((sigma, snr_db, ber_gamma / ber_mc))
    for snr_db in [5.0, 10.0]:
        ratios = [g for s, y, g in gaps if y == snr_db]
        assert all(np.diff(ratios) >= -1e-3)  # gap grows with σ


def test_end_to_end_expected_ber_product_form():
    mean = np.array([30.0, 40.0, 25.0])
    val = R.expected_end_to_end_ber(mean, np.array([3.0, 0.0, 5.0]), C)
    per = 1 - np.array([float(comm.expected_link_success(10 * np.log10(m), s, C)) for m, s in zip(mean, [3.0, 0.0, 5.0])])
    assert val == pytest.approx(1 - np.prod(1 - per), rel=1e-12)


def test_remark4_threshold():
    assert R.remark4_threshold_db(2.32, 4) == pytest.approx(4.57, abs=0.005)


def test_lemma4_concavity_condition_holds_above_threshold():
    """Above the Remark 4 SNR, the Hessian along a link (3.18) is <= 0; below it can be > 0."""
    n = 2.32
    thr = 10 ** (R.remark4_threshold_db(n, 4) / 10)

    def second(d, alpha):
        # d²J_i/dd² of ln(1 - 0.2 exp(-c alpha d^-n)) along the link direction, numerically
        f = lambda x: float(R.log_link_success(alpha / x**n, 0.0, C))
        h = 1e-4 * d
        return (f(d + h) - 2 * f(d) + f(d - h)) / h**2

    alpha = 3320.0
    d_thr = (alpha / thr) ** (1 / n)
    for d in np.linspace(0.3 * d_thr, 0.99 * d_thr, 8):
        assert second(d, alpha) <= 1e-12
    assert max(second(d, alpha) for d in np.linspace(1.5 * d_thr, 4 * d_thr, 8)) > 0


def test_remark6_thresholds():
    t = R.remark6_thresholds_db(2.32, np.sqrt(11.68 + 9.99), 4)
    assert 4.655 < t["sigma_bound_db"] and t["sigma_bound_db"] == pytest.approx(4.757, abs=1e-3)
    assert t["lemma7_db"] == pytest.approx(13.58, abs=0.25)
    assert t["binding_db"] >= t["lemma7_db"]
    with pytest.raises(ValueError, match="sigma_db"):
        R.lemma7_threshold(2.32, 5.0, C)


def test_errors_name_parameter():
    with pytest.raises(ValueError, match="q must be"):
        R.chain_objective(np.zeros((3, 3)), 2500.0, 2.0, C)
    with pytest.raises(ValueError, match="alpha_snr"):
        R.chain_objective(np.zeros((3, 2)) + [[0, 0], [1, 0], [2, 0]], [1.0, 2.0, 3.0], 2.0, C)
    with pytest.raises(ValueError, match="sigma_db"):
        R.chain_objective(np.array([[0.0, 0], [1, 0], [2, 0]]), 2500.0, 2.0, C, -1.0)
    with pytest.raises(ValueError, match="c must"):
        R.log_link_success(10.0, 0.0, -1.0)
    with pytest.raises(ValueError, match="snr"):
        R.end_to_end_ber([-1.0], C)


def test_lemma8_exact_threshold_is_the_sign_change_and_below_the_printed_bound():
    s = np.sqrt(11.68 + 9.99)
    t = R.lemma8_exact_threshold_db(s, C)
    h = 1e-5 * s

    def dfds(y_db):
        y = 10 ** (y_db / 10)
        return (R.lemma8_f(s + h, y, C) - R.lemma8_f(s - h, y, C)) / (2 * h)

    assert dfds(t - 0.05) > 0 > dfds(t + 0.05)
    assert all(dfds(y) < 0 for y in np.linspace(t + 0.1, 40.0, 30))  # negative for every larger mean SNR
    # (3.43) is a sufficient condition from the bound (3.47): it cannot ask for less than the exact condition
    assert t < 10 * np.log10(R.lemma8_threshold(s, C))
    assert R.remark6_thresholds_db(2.32, s, 4)["lemma8_exact_db"] == pytest.approx(t)
    with pytest.raises(ValueError, match="sigma_db"):
        R.lemma8_exact_threshold_db(0.0, C)
    with pytest.raises(ValueError, match="hi_db"):
        R.lemma8_exact_threshold_db(s, C, hi_db=5.0)
