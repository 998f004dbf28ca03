"""Power management (3.4): Lemma 9 vs cvxpy, (3.53)–(3.62), Lemma 10, (3.67)–(3.69)."""

import numpy as np
import pytest

from commaware import router as R


@pytest.mark.parametrize("n_pl", [2.0, 2.5, 3.5])
def test_lemma9_matches_convex_solve(n_pl):
    alpha = np.array([1e-3, 2e-3, 0.5e-3, 1.5e-3])
    snr_th = R.snr_threshold(np.array([1e-3, 1e-4, 1e-3, 1e-5]), 4)
    D = 80.0
    sol = R.solve_power_problem(alpha, snr_th, n_pl, D)
    assert sol.status == "optimal"
    d = R.lemma9_spacing(alpha, snr_th, n_pl, D)
    np.testing.assert_allclose(sol.d_m, d, rtol=1e-4)
    np.testing.assert_allclose(sol.power, R.lemma9_power(alpha, snr_th, n_pl, D), rtol=1e-4)
    assert sol.total == pytest.approx(R.total_power_closed_form(alpha, snr_th, n_pl, D), rel=1e-5)


def test_lemma9_equal_links_equal_spacing():
    d = R.lemma9_spacing(np.full(4, 1e-3), np.full(4, 20.0), 2.0, 40.0)
    np.testing.assert_allclose(d, 10.0)


def test_power_ratio_354_properties():
    ns = np.array([2.0, 3.0, 4.0])
    ms = np.arange(3, 9)
    r = R.power_ratio(1e-3, 4, ns[:, None], ms[None, :])
    assert np.all(r < 1)
    assert np.all(np.diff(r, axis=0) < 0)  # decreases with n_PL
    assert np.all(np.diff(r, axis=1) < 0)  # decreases with m
    # (3.54) equals (3.53)/P_DT with the per-link BER of the text
    m, n, p = 5, 2.5, 1e-3
    per = 1 - (1 - p) ** (1 / (m - 1))
    th = R.snr_threshold(per, 4)
    j = R.total_power_closed_form(np.full(m - 1, 1e-3), np.full(m - 1, th), n, 30.0)
    p_dt = R.snr_threshold(p, 4) * 30.0**n / 1e-3
    assert float(R.power_ratio(p, 4, n, m)) == pytest.approx(j / p_dt, rel=1e-10)


def test_fading_threshold_355():
    c = 0.5
    t0 = R.fading_snr_threshold(1e-3, 0.0, c)
    assert t0 == pytest.approx(R.snr_threshold(1e-3, 4), rel=1e-12)
    ts = R.fading_snr_threshold(1e-3, np.array([1.0, 3.0, 6.0]), c)
    assert np.all(np.diff(ts) > 0) and ts[0] > t0
    # meets the target average BER exactly under the gamma approximation
    from commaware import comm

    ber = 1 - comm.expected_link_success(10 * np.log10(ts), [1.0, 3.0, 6.0], c)
    np.testing.assert_allclose(ber, 1e-3, rtol=1e-9)


def test_fading_loss_362_equal_sigmas_no_loss():
    out = R.fading_loss_ber(1e-3, [4.0, 4.0], 0.5)
    assert out["ber_fd"] == pytest.approx(out["ber_aware"], rel=1e-9)
    worse = R.fading_loss_ber(1e-3, [2.0, 8.0], 0.5)
    assert worse["ber_fd"] > worse["ber_aware"]


def test_lemma10_inverse():
    C = np.array([3.0, 1.0, 2.5, 4.0, 0.7])
    Zinv = R.lemma10_inverse(C, 2.0)
    np.testing.assert_allclose(Zinv, np.linalg.inv(R.z_matrix(C, 2.0)), rtol=1e-12)


def test_fig313_ratios():
    c1 = R.comm_cost_coefficient(1e-3, 4, 1e-3) / 5e6
    c2 = R.comm_cost_coefficient(1e-6, 16, 1e-3) / 1e3
    assert c1 == pytest.approx(2.1e-3, rel=0.01)
    assert c2 == pytest.approx(122.1, rel=0.001)


def test_optimal_control_boundary_conditions_and_ode():
    C = np.array([2.0, 1.0, 3.0, 1.5])
    q_tx, q_rx = np.array([0.0, 0.0]), np.array([30.0, 0.0])
    q0 = np.array([[5.0, 10.0], [12.0, -8.0], [20.0, 6.0]])
    T, w = 10.0, 50.0
    t = np.linspace(0, T, 2001)
    q = R.optimal_control_trajectory(t, T, q_tx, q_rx, q0, C, w)
    u = R.optimal_control_velocity(t, T, q_tx, q_rx, q0, C, w)
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    np.testing.assert_allclose(u[-1], 0.0, atol=1e-10)  # λ(T) = 0 -> v(T) = 0
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(q, dt, axis=0)[1:-1], u[1:-1], rtol=1e-3, atol=1e-3)
    # Euler–Lagrange: q̈ = Z q − V
    Z = R.z_matrix(C, w)
    V = np.zeros_like(q0)
    V[0] = C[0] * q_tx / w
    V[-1] = C[-1] * q_rx / w
    acc = np.gradient(u, dt, axis=0)[5:-5]
    np.testing.assert_allclose(acc, np.einsum("ij,tjk->tik", Z, q[5:-5]) - V, rtol=1e-3, atol=1e-3)


def test_optimal_control_matches_discretised_problem():
    """(3.68) against a direct numeric solve of the time-discretised (3.64) (a least-squares QP)."""
    C = np.array([1.0, 2.0, 1.0])
    q_tx, q_rx = np.array([0.0]), np.array([10.0])
    q0 = np.array([[2.0], [9.0]])
    T, w, N = 4.0, 3.0, 200
    dt = T / N
    r = 2
    # unknowns x = q(t_1..t_N) for both routers (1-D); cost Σ w|Δq/dt|² dt + Σ C (Δ link)² dt
    nvar = N * r
    rows, rhs = [], []

    def var(k, i):
        return (k - 1) * r + i

    for k in range(1, N + 1):
        for i in range(r):
            row = np.zeros(nvar)
            row[var(k, i)] = 1.0
            b = 0.0
            if k == 1:
                b = q0[i, 0]
            else:
                row[var(k - 1, i)] = -1.0
            rows.append(row * np.sqrt(w / dt))
            rhs.append(b * np.sqrt(w / dt))
        # links at time k: tx-r1, r1-r2, r2-rx
        ends = [(None, 0), (0, 1), (1, None)]
        for cl, (a, b_) in zip(C, ends):
            row = np.zeros(nvar)
            b = 0.0
            if a is None:
                row[var(k, b_)] = 1.0
                b = q_tx[0]
            elif b_ is None:
                row[var(k, a)] = -1.0
                b = -q_rx[0]
            else:
                row[var(k, b_)] = 1.0
                row[var(k, a)] = -1.0
            rows.append(row * np.sqrt(cl * dt))
            rhs.append(b * np.sqrt(cl * dt))
    x, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    num = x.reshape(N, r)
    t = dt * np.arange(1, N + 1)
    ana = R.optimal_control_trajectory(t, T, q_tx, q_rx, q0, C, w)[:, :, 0]
    np.testing.assert_allclose(num, ana, atol=0.03)


def test_368_limit_equals_lemma9_for_npl2():
    alpha = np.array([1e-3, 2e-3, 1e-3, 0.5e-3])
    pb = np.array([1e-3, 1e-3, 1e-4, 1e-3])
    C = R.comm_cost_coefficient(pb, 4, alpha)
    q_tx, q_rx = np.array([0.0, 0.0]), np.array([40.0, 30.0])
    q0 = np.array([[0.0, 20.0], [10.0, -5.0], [35.0, 5.0]])
    q = R.optimal_control_trajectory([1.0, 10.0], 10.0, q_tx, q_rx, q0, C, varpi=1e-6)
    lim = R.limit_positions(q_tx, q_rx, C)
    np.testing.assert_allclose(q[0], lim, atol=1e-9)
    d9 = R.lemma9_spacing(alpha, R.snr_threshold(pb, 4), 2.0, 50.0)
    hops = np.linalg.norm(np.diff(np.vstack([q_tx, q[1], q_rx]), axis=0), axis=1)
    np.testing.assert_allclose(hops, d9, rtol=1e-9)
    # C/ϖ -> 0: routers stay put
    q_small = R.optimal_control_trajectory([10.0], 10.0, q_tx, q_rx, q0, C, varpi=1e12)
    np.testing.assert_allclose(q_small[0], q0, atol=1e-3)


def test_power_errors():
    with pytest.raises(ValueError, match="p_b_th"):
        R.snr_threshold(0.3, 4)
    with pytest.raises(ValueError, match="n_pl"):
        R.lemma9_spacing([1.0, 1.0], [1.0, 1.0], 1.0, 10.0)
    with pytest.raises(ValueError, match="varpi"):
        R.z_matrix([1.0, 2.0], 0.0)
    with pytest.raises(ValueError, match="q0"):
        R.optimal_control_trajectory([0.0], 1.0, [0, 0], [1, 0], np.zeros((3, 2)), [1.0, 1.0], 1.0)


from hypothesis import given, settings, strategies as st


@settings(max_examples=40, deadline=None)
@given(
    alpha=st.lists(st.floats(1e-4, 1e-2), min_size=2, max_size=7),
    n_pl=st.floats(1.5, 5.0),
    D=st.floats(5.0, 500.0),
    seed=st.integers(0, 2**16),
)
def test_lemma9_kkt_352_and_power_353(alpha, n_pl, D, seed):
    """(3.50) satisfies the KKT condition (3.52), sums to D, and gives the total power (3.53)."""
    a = np.asarray(alpha)
    th = np.random.default_rng(seed).uniform(5.0, 60.0, size=a.size)
    d = R.lemma9_spacing(a, th, n_pl, D)
    assert d.sum() == pytest.approx(D, rel=1e-12)
    lhs = (th / a) ** (1 / (n_pl - 1)) * d
    np.testing.assert_allclose(lhs, lhs[0], rtol=1e-10)
    assert R.lemma9_power(a, th, n_pl, D).sum() == pytest.approx(R.total_power_closed_form(a, th, n_pl, D), rel=1e-10)
    # any other feasible split costs more power (convexity of (3.49))
    other = d * np.random.default_rng(seed + 1).uniform(0.8, 1.2, size=a.size)
    other *= D / other.sum()
    assert np.sum(th * other**n_pl / a) >= R.total_power_closed_form(a, th, n_pl, D) * (1 - 1e-12)


@settings(max_examples=30, deadline=None)
@given(C=st.lists(st.floats(0.01, 100.0), min_size=2, max_size=9), varpi=st.floats(0.01, 1e4))
def test_lemma10_random(C, varpi):
    Z = R.z_matrix(C, varpi)
    np.testing.assert_allclose(R.lemma10_inverse(C, varpi) @ Z, np.eye(Z.shape[0]), atol=1e-8)
