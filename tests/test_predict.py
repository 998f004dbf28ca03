"""Tests of Lemma 2 and the predictors of 3.1 (commaware.channel.predict)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from commaware.channel.fit import design_matrix, link_distances
from commaware.channel.predict import (
    PREDICTORS,
    ChannelPredictor,
    Prediction,
    expected_inverse_cnr_from_db,
)
from commaware.channel.simulate import make_grid, sample_field, simulate_channel
from commaware.channel.types import ChannelError, ChannelParams, LinkSamples

P = ChannelParams(alpha_db=-25.0, n_pl=2.2, xi2_db=16.0, beta_m=5.0, rho2_db=3.0)


@pytest.fixture(scope="module")
def link():
    g = make_grid(0, 49, 0, 49, 1.0)
    rng = np.random.default_rng(21)
    f = simulate_channel(P, g, (10.0, 20.0), rng, multipath="lognormal")
    s, idx = sample_field(f, 0.08, rng, name="lnk")
    return g, f, s, idx


def _brute(s: LinkSamples, p: ChannelParams, pts: np.ndarray):
    """(2.2)-(2.3) with np.linalg.solve, no factorisation reuse."""
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    Phi = p.xi2_db * np.exp(-D / p.beta_m) + p.rho2_db * np.eye(s.m)
    Psi = p.xi2_db * np.exp(-np.linalg.norm(pts[:, None] - s.q[None], axis=-1) / p.beta_m)  # (n, m)
    th = np.array([p.alpha_db, p.n_pl])
    H = design_matrix(link_distances(s.q, s.q_b))
    Hq = design_matrix(link_distances(pts, s.q_b))
    mean = Hq @ th + Psi @ np.linalg.solve(Phi, s.y_db - H @ th)
    var = p.xi2_db + p.rho2_db - np.einsum("ij,ji->i", Psi, np.linalg.solve(Phi, Psi.T))
    return mean, var


def test_lemma2_matches_brute_force_solve(link):
    g, f, s, _ = link
    pts = g.points[::7]
    pr = ChannelPredictor.from_samples(s, P)
    mean, var = _brute(s, P, pts)
    out = pr.predict(pts)
    assert isinstance(out, Prediction) and out.predictor == "prob_plsh"
    assert np.allclose(out.mean_db, mean, atol=1e-9)
    assert np.allclose(out.var_db, var, atol=1e-9)
    # chunking does not change anything
    out7 = pr.predict(pts, chunk_size=7)
    assert np.array_equal(out7.mean_db, out.mean_db) or np.allclose(out7.mean_db, out.mean_db, atol=1e-12)
    assert np.allclose(out7.var_db, out.var_db, atol=1e-12)


def test_the_four_predictors(link):
    g, f, s, _ = link
    pts = g.points[::11]
    pr = ChannelPredictor.from_samples(s, P)
    pl = design_matrix(link_distances(pts, s.q_b)) @ np.array([P.alpha_db, P.n_pl])
    out = {name: pr.predict(pts, name) for name in PREDICTORS}
    # (3.1)-(3.2), (3.3)-(3.4)
    assert np.allclose(out["det_pl"].mean_db, pl) and np.all(out["det_pl"].var_db == 0)
    assert np.allclose(out["prob_pl"].mean_db, pl) and np.allclose(out["prob_pl"].var_db, P.chi2_db)
    # (3.5)-(3.6) and (3.7)-(3.8): same mean, variances 0 and Lemma 2
    assert np.allclose(out["det_plsh"].mean_db, out["prob_plsh"].mean_db)
    assert np.all(out["det_plsh"].var_db == 0)
    v = out["prob_plsh"].var_db
    assert np.all(v >= 0) and np.all(v <= P.chi2_db + 1e-12)  # conditioning never adds variance
    assert np.all(v >= P.rho2_db - 1e-9)  # multipath is never predicted (Φ includes ρ² I)
    with pytest.raises(ValueError, match="predictor"):
        pr.predict(pts, "kriging")


def test_reproduces_sample_when_multipath_vanishes(link):
    g, f, s, _ = link
    p0 = dataclasses.replace(P, rho2_db=1e-9)
    pr = ChannelPredictor.from_samples(s, p0)
    out = pr.predict(s.q[:25])
    assert np.allclose(out.mean_db, s.y_db[:25], atol=1e-5)
    assert np.all(out.var_db < 1e-6)


def test_uncorrelated_limit_is_2_4_and_2_5(link):
    # beta -> 0: Ψ(q) -> 0 away from the samples, so (2.2)-(2.3) -> (2.4)-(2.5)
    g, f, s, idx = link
    far = np.setdiff1d(np.arange(g.points.shape[0]), idx)[::13]
    pts = g.points[far] + 0.25  # off the sample positions
    p = dataclasses.replace(P, beta_m=1e-4)
    out = ChannelPredictor.from_samples(s, p).predict(pts)
    pl = ChannelPredictor.from_samples(s, p).predict(pts, "prob_pl")
    assert np.allclose(out.mean_db, pl.mean_db, atol=1e-9)
    assert np.allclose(out.var_db, P.chi2_db, atol=1e-9)


def test_variance_decreases_towards_samples(link):
    g, f, s, _ = link
    pr = ChannelPredictor.from_samples(s, P)
    q0 = s.q[0]
    offs = np.array([[0.0, 0.0], [0.5, 0.0], [2.0, 0.0], [8.0, 0.0]])
    out = pr.predict(q0 + offs)
    _, var = _brute(s, P, q0 + offs)
    assert np.allclose(out.var_db, var, atol=1e-9)
    assert out.var_db[0] < out.var_db[-1]


def test_coverage_of_the_95_interval_with_true_parameters():
    g = make_grid(0, 59, 0, 59, 1.0)
    cov = []
    for seed in range(4):
        rng = np.random.default_rng([3, seed])
        f = simulate_channel(P, g, (30.0, 30.0), rng, multipath="lognormal")
        s, idx = sample_field(f, 0.06, rng)
        test = np.setdiff1d(np.arange(g.points.shape[0]), idx)
        out = ChannelPredictor.from_samples(s, P).predict(g.points[test])
        z = (f.total_db.ravel()[test] - out.mean_db) / np.sqrt(out.var_db)
        cov.append(np.mean(np.abs(z) <= 1.96))
        assert abs(np.mean(z)) < 0.2
    assert 0.93 <= np.mean(cov) <= 0.97, cov


def test_2d_points_with_3d_samples_use_z_m():
    rng = np.random.default_rng(8)
    q = np.column_stack([rng.uniform(0, 20, 40), rng.uniform(0, 20, 40), np.full(40, 1.5)])
    s = LinkSamples(q, rng.normal(-50, 3, 40), np.array([5.0, 5.0, 3.0]), "ble")
    pr = ChannelPredictor.from_samples(s, P)
    pts2 = rng.uniform(0, 20, size=(9, 2))
    a = pr.predict(pts2, z_m=1.5)
    b = pr.predict(np.column_stack([pts2, np.full(9, 1.5)]))
    assert np.allclose(a.mean_db, b.mean_db) and np.allclose(a.var_db, b.var_db)
    with pytest.raises(ChannelError, match="z_m"):
        pr.predict(pts2)
    with pytest.raises(ChannelError, match="1-D|4-D"):
        pr.predict(np.zeros((3, 4)))


def test_expected_inverse_cnr_is_2_13(link):
    g, f, s, _ = link
    pr = ChannelPredictor.from_samples(s, P)
    pts = g.points[::97]
    out = pr.predict(pts)
    e = pr.expected_inverse_cnr(pts)
    want = np.exp((math.log(10) / 10) ** 2 * out.var_db / 2) / 10 ** (out.mean_db / 10)
    assert np.allclose(e, want, rtol=1e-12)
    assert np.allclose(expected_inverse_cnr_from_db(out.mean_db, out.var_db), want, rtol=1e-12)
    # lognormal Monte Carlo check of (2.13) at one point
    rng = np.random.default_rng(0)
    x = rng.normal(out.mean_db[0], math.sqrt(out.var_db[0]), 400_000)
    assert np.mean(10 ** (-x / 10)) == pytest.approx(e[0], rel=0.02)
    # det predictors: E{1/Υ} = 1/Ῡ
    d = pr.expected_inverse_cnr(pts, "det_pl")
    assert np.allclose(d, 10 ** (-pr.predict(pts, "det_pl").mean_db / 10))


def test_errors_and_immutability(link):
    g, f, s, _ = link
    dup = LinkSamples(np.vstack([s.q[:5], s.q[:1]]), np.r_[s.y_db[:5], 0.0], s.q_b, "dups")
    with pytest.raises(ChannelError, match="dups.*positive definite"):
        ChannelPredictor.from_samples(dup, dataclasses.replace(P, rho2_db=0.0))
    ChannelPredictor.from_samples(dup, P)  # fine with rho² > 0
    with pytest.raises(ChannelError, match="beta_m"):
        ChannelPredictor.from_samples(s, dataclasses.replace(P, beta_m=0.0))
    pr = ChannelPredictor.from_samples(s, P)
    with pytest.raises(dataclasses.FrozenInstanceError):
        pr.params = P  # type: ignore[misc]
    with pytest.raises(ValueError):
        pr.weights[0] = 1.0
    with pytest.raises(ValueError, match="chunk_size"):
        pr.predict(g.points[:3], chunk_size=0)


def test_prediction_at_q_b_is_finite(link):
    g, f, s, _ = link
    out = ChannelPredictor.from_samples(s, P).predict(s.q_b[None, :])
    assert np.all(np.isfinite(out.mean_db)) and np.all(np.isfinite(out.var_db))


# --------------------------------------------------------------------------- refined predictors


def _brute_uk(s: LinkSamples, p: ChannelParams, pts: np.ndarray):
    """Universal kriging from its (m + 2) x (m + 2) system, np.linalg.solve: the BLUP weights
    lambda and the Lagrange multipliers mu of [[Phi, H], [H^T, 0]] [lambda; mu] = [Psi; h];
    variance of a new measurement chi² - lambda^T Psi - mu^T h."""
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    Phi = p.xi2_db * np.exp(-D / p.beta_m) + p.rho2_db * np.eye(s.m)
    Psi = p.xi2_db * np.exp(-np.linalg.norm(pts[:, None] - s.q[None], axis=-1) / p.beta_m)  # (n, m)
    H = design_matrix(link_distances(s.q, s.q_b))
    h = design_matrix(link_distances(pts, s.q_b))  # (n, 2)
    K = np.block([[Phi, H], [H.T, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.vstack([Psi.T, h.T]))  # (m + 2, n)
    lam, mu = sol[: s.m], sol[s.m :]
    mean = lam.T @ s.y_db
    var = p.xi2_db + p.rho2_db - np.einsum("mi,im->i", lam, Psi) - np.einsum("ki,ik->i", mu, h)
    return mean, var


def _gls_params(s: LinkSamples, p: ChannelParams) -> ChannelParams:
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    Phi = p.xi2_db * np.exp(-D / p.beta_m) + p.rho2_db * np.eye(s.m)
    H = design_matrix(link_distances(s.q, s.q_b))
    th = np.linalg.solve(H.T @ np.linalg.solve(Phi, H), H.T @ np.linalg.solve(Phi, s.y_db))
    return dataclasses.replace(p, alpha_db=float(th[0]), n_pl=float(th[1]))


def test_uk_variance_is_universal_kriging(link):
    from commaware.channel.predict import REFINED_PREDICTORS, small_sample_factor

    assert REFINED_PREDICTORS == ("prob_plsh_uk", "prob_plsh_ukt") and len(PREDICTORS) == 4
    g, f, s, _ = link
    pts = g.points[::11]
    pg = _gls_params(s, P)  # with the GLS drift, Lemma 2's mean is the universal-kriging BLUP
    pr = ChannelPredictor.from_samples(s, pg)
    mean, var = _brute_uk(s, pg, pts)
    uk = pr.predict(pts, "prob_plsh_uk")
    assert np.allclose(uk.mean_db, mean, atol=1e-8)
    assert np.allclose(uk.var_db, var, atol=1e-8)
    # the drift term is >= 0: uk variance >= plug-in (2.3), equal means
    plug = pr.predict(pts, "prob_plsh")
    assert np.array_equal(plug.mean_db, uk.mean_db)
    assert np.all(uk.var_db >= plug.var_db - 1e-12)
    assert np.mean(uk.var_db - plug.var_db) > 1e-4
    # t scaling: (t_{0.975, m-2} / z_{0.975})², m = 200 here
    ukt = pr.predict(pts, "prob_plsh_ukt", chunk_size=5)
    fac = small_sample_factor(s.m)
    assert fac == pytest.approx((1.9720 / 1.959964) ** 2, rel=1e-4)
    assert np.allclose(ukt.var_db, fac * uk.var_db, rtol=1e-12)
    assert small_sample_factor(7) == pytest.approx((2.5706 / 1.959964) ** 2, rel=1e-4)
    with pytest.raises(ChannelError, match="m > 2"):
        small_sample_factor(2)


def test_drift_term_grows_away_from_the_samples(link):
    g, f, s, _ = link
    pr = ChannelPredictor.from_samples(s, P)
    far = np.array([[300.0, 300.0]])  # far outside: Psi ~ 0, term = h^T (H^T Phi^-1 H)^-1 h
    uk = pr.predict(far, "prob_plsh_uk").var_db[0]
    plug = pr.predict(far, "prob_plsh").var_db[0]
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    Phi = P.xi2_db * np.exp(-D / P.beta_m) + P.rho2_db * np.eye(s.m)
    H = design_matrix(link_distances(s.q, s.q_b))
    h = design_matrix(link_distances(far, s.q_b))[0]
    assert plug == pytest.approx(P.chi2_db, abs=1e-9)
    assert uk - plug == pytest.approx(h @ np.linalg.solve(H.T @ np.linalg.solve(Phi, H), h), rel=1e-8)


def test_refined_coverage_on_simulated_small_samples():
    """fast fit + prob_plsh_ukt from 10-14 samples: the plug-in (2.3) under-covers, the refined
    interval is calibrated (the issue's band [0.92, 0.97])."""
    from commaware.channel.predict import fit_predict_fast

    g = make_grid(0, 19, 0, 19, 1.0)
    P2 = ChannelParams(alpha_db=-25.0, n_pl=2.2, xi2_db=16.0, beta_m=4.0, rho2_db=3.0)
    cov = {"prob_plsh": [], "prob_plsh_ukt": []}
    for seed in range(30):
        rng = np.random.default_rng([11, seed])
        f = simulate_channel(P2, g, (-3.0, 10.0), rng, multipath="lognormal")
        s, idx = sample_field(f, 0.025 if seed % 2 else 0.035, rng)  # 10 or 14 samples
        test = np.setdiff1d(np.arange(g.points.shape[0]), idx)
        fit, pr = fit_predict_fast(s)
        for name in cov:
            out = pr.predict(g.points[test], name)
            z = np.abs(f.total_db.ravel()[test] - out.mean_db) / np.sqrt(out.var_db)
            cov[name].append(np.mean(z <= 1.96))
    c_plug, c_ref = np.mean(cov["prob_plsh"]), np.mean(cov["prob_plsh_ukt"])
    assert 0.92 <= c_ref <= 0.97, (c_plug, c_ref)
    assert c_plug < c_ref - 0.02


def test_fit_predict_fast_shares_the_factor(link):
    from commaware.channel.fit import fit_fast
    from commaware.channel.predict import fit_predict_fast

    g, f, s, _ = link
    fit, pr = fit_predict_fast(s)
    assert fit.params == fit_fast(s).params
    ref = ChannelPredictor.from_samples(s, fit.params)
    pts = g.points[::13]
    for name in ("prob_plsh", "prob_plsh_uk", "prob_plsh_ukt", "det_plsh"):
        a, b = pr.predict(pts, name), ref.predict(pts, name)
        assert np.allclose(a.mean_db, b.mean_db, atol=1e-8) and np.allclose(a.var_db, b.var_db, atol=1e-8)
    L = ref.chol
    assert np.allclose(ChannelPredictor.from_cholesky(s, fit.params, L).predict(pts).var_db, ref.predict(pts).var_db)
    with pytest.raises(ChannelError, match="chol"):
        ChannelPredictor.from_cholesky(s, fit.params, L[:-1, :-1])
    with pytest.raises(ValueError, match="predictor"):
        pr.predict(pts, "prob_plsh_xx")
