"""Tests of the channel simulator (commaware.channel.simulate), model (2.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from commaware.channel.simulate import (
    RAYLEIGH_DB_VAR,
    Grid,
    embedding_sqrt_eigs,
    make_grid,
    path_loss_db,
    rician_db_moments,
    rician_k_for_variance,
    sample_field,
    shadowing_on_grid,
    simulate_at_points,
    simulate_channel,
)
from commaware.channel.types import ChannelError, ChannelParams

P = ChannelParams(alpha_db=-30.0, n_pl=2.0, xi2_db=4.0, beta_m=3.0, rho2_db=2.0)


def test_make_grid_axes_and_point_order():
    g = make_grid(0.0, 4.0, -1.0, 1.0, 0.5)
    assert g.shape == (5, 9)
    pts = g.points
    assert pts.shape == (45, 2)
    # C order of the (ny, nx) maps: k -> (x[k % nx], y[k // nx])
    k = 13
    assert np.allclose(pts[k], [g.x_m[k % 9], g.y_m[k // 9]])
    assert g.step_m == (0.5, 0.5)


def test_grid_rejects_irregular_axis_and_bad_step():
    with pytest.raises(ValueError, match="x_m"):
        Grid(np.array([0.0, 1.0, 3.0]), np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="step_m"):
        make_grid(0, 1, 0, 1, 0.0)
    with pytest.raises(ValueError, match="x_max"):
        make_grid(2, 1, 0, 1, 0.1)


def test_circulant_embedding_is_exact_covariance():
    # the covariance implied by the (clipped) eigenvalues equals xi² exp(-d/beta) on every grid lag
    nx, ny, dx, dy, beta = 17, 11, 1.0, 0.5, 4.0
    s, pad, rel = embedding_sqrt_eigs(nx, ny, dx, dy, beta)
    lam = s**2 * s.size  # eigenvalues
    implied = np.fft.ifft2(lam).real  # covariance of the real part on the torus
    ly = np.arange(ny)[:, None] * dy
    lx = np.arange(nx)[None, :] * dx
    assert np.allclose(implied[:ny, :nx], np.exp(-np.hypot(ly, lx) / beta), atol=1e-10)


def test_circulant_embedding_pads_when_beta_is_large():
    s, pad, rel = embedding_sqrt_eigs(30, 30, 1.0, 1.0, 30.0)
    assert pad > 0  # the minimal torus had negative eigenvalues: padding was increased
    assert rel >= -1e-10
    implied = np.fft.ifft2(s**2 * s.size).real
    lag = np.hypot(np.arange(30)[:, None], np.arange(30)[None, :])
    assert np.allclose(implied[:30, :30], np.exp(-lag / 30.0), atol=1e-8)


def test_shadowing_dense_fallback_when_padding_is_not_enough():
    # beta >> grid: even 16x padding leaves negative eigenvalues -> exact dense draw (small grid)
    _, _, rel = embedding_sqrt_eigs(8, 8, 1.0, 1.0, 200.0)
    assert rel < -1e-10
    g = make_grid(0, 7, 0, 7, 1.0)
    rng = np.random.default_rng(0)
    f = np.stack([shadowing_on_grid(g, 1.0, 200.0, rng) for _ in range(3000)]).reshape(3000, -1)
    C = np.cov(f.T)
    D = np.linalg.norm(g.points[:, None] - g.points[None], axis=-1)
    assert np.allclose(C, np.exp(-D / 200.0), atol=0.08)


def test_shadowing_empirical_covariance_matches_exponential():
    g = make_grid(0, 23, 0, 19, 1.0)
    xi2, beta = 2.5, 3.0
    rng = np.random.default_rng(42)
    fields = np.stack([shadowing_on_grid(g, xi2, beta, rng) for _ in range(400)])
    assert fields.shape == (400, 20, 24)
    assert abs(fields.mean()) < 0.05
    for (sy, sx) in [(0, 0), (0, 1), (1, 0), (3, 4), (0, 6), (5, 5)]:
        a = fields[:, : 20 - sy, : 24 - sx]
        b = fields[:, sy:, sx:]
        emp = float(np.mean(a * b))
        want = xi2 * math.exp(-math.hypot(sx, sy) / beta)
        assert emp == pytest.approx(want, abs=0.06 * xi2), (sy, sx)


def test_shadowing_zero_variance_and_errors():
    g = make_grid(0, 3, 0, 3, 1.0)
    assert np.all(shadowing_on_grid(g, 0.0, 2.0, np.random.default_rng(0)) == 0)
    with pytest.raises(ChannelError, match="beta_m"):
        shadowing_on_grid(g, 1.0, 0.0, np.random.default_rng(0))
    with pytest.raises(ChannelError, match="xi2_db"):
        shadowing_on_grid(g, -1.0, 2.0, np.random.default_rng(0))


def test_rician_db_moments_against_monte_carlo():
    rng = np.random.default_rng(1)
    for k in (0.0, 2.0, 5.0):
        n = 400_000
        h = math.sqrt(k / (k + 1)) + math.sqrt(1 / (2 * (k + 1))) * (
            rng.standard_normal(n) + 1j * rng.standard_normal(n)
        )
        x = 10 * np.log10(np.abs(h) ** 2)
        mean, var = rician_db_moments(k)
        assert np.mean(np.abs(h) ** 2) == pytest.approx(1.0, abs=0.01)  # power normalised
        assert mean == pytest.approx(x.mean(), abs=0.03)
        assert var == pytest.approx(x.var(), rel=0.02)
    assert rician_db_moments(0.0)[1] == pytest.approx(RAYLEIGH_DB_VAR)
    assert RAYLEIGH_DB_VAR == pytest.approx((10 / math.log(10)) ** 2 * math.pi**2 / 6)


def test_rician_k_for_variance_inverts_moments():
    for k in (0.5, 3.9, 5.0, 50.0):
        v = rician_db_moments(k)[1]
        assert rician_k_for_variance(v) == pytest.approx(k, rel=1e-6)
    assert math.isinf(rician_k_for_variance(0.0))
    with pytest.raises(ChannelError, match="Rayleigh"):
        rician_k_for_variance(40.0)


def test_simulate_channel_components_and_qb_finite():
    g = make_grid(0, 20, 0, 20, 1.0)
    f = simulate_channel(P, g, (10.0, 10.0), np.random.default_rng(3), multipath="lognormal")
    assert f.total_db.shape == g.shape
    assert np.allclose(f.total_db, f.path_loss_db + f.shadowing_db + f.multipath_db)
    assert np.all(np.isfinite(f.total_db))
    # q_b is a grid cell: its path loss is PL(D_MIN_M = 1 m) = alpha
    assert f.path_loss_db[10, 10] == pytest.approx(P.alpha_db)
    assert np.allclose(f.path_loss_db.ravel(), path_loss_db(P, g.points, (10.0, 10.0)))
    assert f.k_ric is None


def test_simulate_channel_multipath_models():
    g = make_grid(0, 59, 0, 59, 1.0)
    rng = np.random.default_rng(5)
    ln = simulate_channel(P, g, (0.0, 0.0), rng, multipath="lognormal")
    assert np.var(ln.multipath_db) == pytest.approx(P.rho2_db, rel=0.06)
    none = simulate_channel(P, g, (0.0, 0.0), rng, multipath="none")
    assert np.all(none.multipath_db == 0)
    ric = simulate_channel(P, g, (0.0, 0.0), rng, multipath="rician", k_ric=5.0)
    mean, var = rician_db_moments(5.0)
    assert ric.k_ric == 5.0
    assert np.mean(ric.multipath_db) == pytest.approx(mean, abs=0.1)
    assert np.var(ric.multipath_db) == pytest.approx(var, rel=0.06)
    # k_ric=None: K chosen so that the dB variance is rho2_db
    auto = simulate_channel(P, g, (0.0, 0.0), rng, multipath="rician")
    assert auto.k_ric == pytest.approx(rician_k_for_variance(P.rho2_db))
    assert np.var(auto.multipath_db) == pytest.approx(P.rho2_db, rel=0.08)
    with pytest.raises(ValueError, match="multipath"):
        simulate_channel(P, g, (0.0, 0.0), rng, multipath="rayleigh")


def test_simulate_channel_is_seeded():
    g = make_grid(0, 10, 0, 10, 1.0)
    a = simulate_channel(P, g, (0.0, 0.0), np.random.default_rng(9))
    b = simulate_channel(P, g, (0.0, 0.0), np.random.default_rng(9))
    assert np.array_equal(a.total_db, b.total_db)


def test_simulate_at_points_covariance_and_3d():
    pts = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, 6.0], [0.0, 6.0]])  # includes a duplicate
    rng = np.random.default_rng(11)
    sh = np.stack([simulate_at_points(P, pts, (20.0, 0.0), rng, multipath="none")["shadowing_db"] for _ in range(4000)])
    C = np.cov(sh.T)
    D = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    assert np.allclose(C, P.xi2_db * np.exp(-D / P.beta_m), atol=0.25)
    out = simulate_at_points(P, np.array([[0.0, 0.0, 1.0], [3.0, 4.0, 1.0]]), (0.0, 0.0, 1.0), rng)
    assert out["distance_m"][1] == pytest.approx(5.0)
    assert np.allclose(out["total_db"], out["path_loss_db"] + out["shadowing_db"] + out["multipath_db"])
    with pytest.raises(ChannelError, match="q_b"):
        simulate_at_points(P, pts, (0.0, 0.0, 0.0), rng)


def test_sample_field_fraction_exclusion_and_values():
    g = make_grid(0, 39, 0, 39, 1.0)
    f = simulate_channel(P, g, (20.0, 20.0), np.random.default_rng(2))
    s, idx = sample_field(f, 0.05, np.random.default_rng(3), exclude_radius_m=3.0, name="sim")
    assert s.m == round(0.05 * 1600) == idx.size
    assert np.unique(idx).size == idx.size
    assert np.all(np.linalg.norm(s.q - f.q_b, axis=1) >= 3.0)
    assert np.array_equal(s.y_db, f.total_db.ravel()[idx])
    assert np.array_equal(s.q, g.points[idx])
    assert s.name == "sim"
    with pytest.raises(ValueError, match="fraction"):
        sample_field(f, 0.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="fraction"):
        sample_field(f, 1.0, np.random.default_rng(0), exclude_radius_m=5.0)


def test_invalid_params_rejected():
    g = make_grid(0, 3, 0, 3, 1.0)
    bad = ChannelParams(alpha_db=0.0, n_pl=2.0, xi2_db=1.0, beta_m=-1.0, rho2_db=1.0)
    with pytest.raises(ChannelError, match="beta_m"):
        simulate_channel(bad, g, (0.0, 0.0), np.random.default_rng(0))
