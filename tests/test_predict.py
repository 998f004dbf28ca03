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


def _phi(s: LinkSamples, p: ChannelParams) -> np.ndarray:
    """Φ = ξ² exp(-D/β) + ρ² I of the samples, built directly (no library code)."""
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    return p.xi2_db * np.exp(-D / p.beta_m) + p.rho2_db * np.eye(s.m)


def _brute(s: LinkSamples, p: ChannelParams, pts: np.ndarray):
    """(2.2)-(2.3) with np.linalg.solve, no factorisation reuse."""
    Phi = _phi(s, p)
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
    Phi = _phi(s, p)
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
    Phi = _phi(s, p)
    H = design_matrix(link_distances(s.q, s.q_b))
    th = np.linalg.solve(H.T @ np.linalg.solve(Phi, H), H.T @ np.linalg.solve(Phi, s.y_db))
    return dataclasses.replace(p, alpha_db=float(th[0]), n_pl=float(th[1]))


def test_uk_variance_is_universal_kriging(link):
    from commaware.channel.predict import REFINED_PREDICTORS, small_sample_factor

    assert REFINED_PREDICTORS == ("prob_plsh_uk", "prob_plsh_ukt", "prob_plsh_cq") and len(PREDICTORS) == 4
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
    Phi = _phi(s, P)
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


def _brute_loo_scores(s: LinkSamples, p: ChannelParams) -> np.ndarray:
    """|y_i - UK prediction without i| / its UK standard deviation, refitting the GLS drift each time."""
    Phi = _phi(s, p)
    H = design_matrix(link_distances(s.q, s.q_b))
    out = []
    for i in range(s.m):
        k = np.arange(s.m) != i
        Fi = np.linalg.inv(Phi[np.ix_(k, k)])
        Hk, c = H[k], Phi[k, i]
        G = Hk.T @ Fi @ Hk
        th = np.linalg.solve(G, Hk.T @ Fi @ s.y_db[k])
        pred = H[i] @ th + c @ Fi @ (s.y_db[k] - Hk @ th)
        r = H[i] - Hk.T @ Fi @ c
        out.append(abs(s.y_db[i] - pred) / math.sqrt(Phi[i, i] - c @ Fi @ c + r @ np.linalg.solve(G, r)))
    return np.asarray(out)


def test_conformal_predictor_leave_one_out_closed_form(link):
    from commaware.channel.predict import CONFORMAL_MIN_M, small_sample_factor

    g, f, s, _ = link
    sub = s.subset(np.arange(0, s.m, 3))  # ~70 samples: brute force stays cheap
    for theta_from in ("true", "gls"):  # the scores do not depend on the drift plugged in
        params = P if theta_from == "true" else _gls_params(sub, P)
        pr = ChannelPredictor.from_samples(sub, params)
        assert np.allclose(pr.loo_scores, _brute_loo_scores(sub, params), rtol=1e-8)
    k = math.ceil(0.95 * (sub.m + 1))
    q = np.sort(pr.loo_scores)[k - 1]
    assert pr.conformal_factor == pytest.approx((q / 1.959964) ** 2, rel=1e-6)
    pts = g.points[::17]
    uk, cq = pr.predict(pts, "prob_plsh_uk"), pr.predict(pts, "prob_plsh_cq")
    assert np.array_equal(uk.mean_db, cq.mean_db)
    assert np.allclose(cq.var_db, pr.conformal_factor * uk.var_db, rtol=1e-12)
    # below CONFORMAL_MIN_M samples the order statistic does not exist: the t interval
    small = ChannelPredictor.from_samples(s.subset(np.arange(CONFORMAL_MIN_M - 1)), P)
    assert small.conformal_factor == pytest.approx(small_sample_factor(CONFORMAL_MIN_M - 1))
    assert np.allclose(small.predict(pts, "prob_plsh_cq").var_db, small.predict(pts, "prob_plsh_ukt").var_db)


def test_conformal_coverage_on_heavy_tailed_simulated_channels():
    """Multipath with Student-t (3 dof) tails in dB, 50 samples: the conformal interval of
    prob_plsh_cq covers within the issue's band [0.92, 0.97] (it assumes exchangeability, not
    Gaussian tails)."""
    from commaware.channel.predict import fit_predict_fast

    g = make_grid(0, 30, 0, 30, 1.0)
    P3 = ChannelParams(alpha_db=-25.0, n_pl=2.2, xi2_db=12.0, beta_m=3.0, rho2_db=0.0)
    cov = []
    for seed in range(25):
        rng = np.random.default_rng([13, seed])
        f = simulate_channel(P3, g, (-3.0, 15.0), rng, multipath="none")
        n = g.points.shape[0]
        y = f.total_db.ravel() + rng.standard_t(3, size=n) * math.sqrt(8.0 / 3.0)
        s, idx = sample_field(f, 50 / n, rng)
        s = LinkSamples(s.q, y[idx], s.q_b, "heavy")
        test = np.setdiff1d(np.arange(n), idx)
        _, pr = fit_predict_fast(s)
        out = pr.predict(g.points[test], "prob_plsh_cq")
        cov.append(np.mean(np.abs(y[test] - out.mean_db) <= 1.96 * np.sqrt(out.var_db)))
    assert 0.92 <= np.mean(cov) <= 0.97, np.mean(cov)


def test_fit_predict_fast_shares_the_factor(link):
    from commaware.channel.fit import fit_fast
    from commaware.channel.predict import fit_predict_fast

    g, f, s, _ = link
    fit, pr = fit_predict_fast(s)
    assert fit.params == fit_fast(s).params
    ref = ChannelPredictor.from_samples(s, fit.params)
    pts = g.points[::13]
    for name in ("prob_plsh", "prob_plsh_uk", "prob_plsh_ukt", "prob_plsh_cq", "det_plsh"):
        a, b = pr.predict(pts, name), ref.predict(pts, name)
        assert np.allclose(a.mean_db, b.mean_db, atol=1e-8) and np.allclose(a.var_db, b.var_db, atol=1e-8)
    L = ref.chol
    assert np.allclose(ChannelPredictor.from_cholesky(s, fit.params, L).predict(pts).var_db, ref.predict(pts).var_db)
    with pytest.raises(ChannelError, match="chol"):
        ChannelPredictor.from_cholesky(s, fit.params, L[:-1, :-1])
    with pytest.raises(ValueError, match="predictor"):
        pr.predict(pts, "prob_plsh_xx")


# ---------------------------------------------------------------- regression pin of fast/prob_plsh_ukt

# Outputs of fit_predict_fast + predict("prob_plsh_ukt"/"prob_plsh") recorded BEFORE the speed work on
# fit.py/predict.py (engineering only: the optimised code must reproduce them to 1e-9 relative).
# Cases (m, seed, beta_sim): m = 60 (the eigh path while FAST_EIGH_MAX_M was 80; tridiagonal since
# it is 32, same numbers), 100 (tridiagonal), 240/300/500 (> 128: composite block REML + full-data GLS).
_PINNED_FAST = {
    '60_1': {
        'params': [-31.658974983185175, 2.4163305752637267, 75.32217524675167, 1638.9730133158714, 9.195686801590917],
        'tau': 0.12208472168343927,
        'obj': 382.24113851735774,
        'blocks': 1,
        'spectral': 'tridiagonal',
        'mean': [-68.77905525790223, -68.43099790143057, -62.12289504524129, -75.36325529259292, -69.72403320130651, -65.4533919416011, -73.80946237969545, -69.99577796150533, -71.09888977262915, -64.05001482291496, -74.29045496006316, -74.65366052289345, -67.24452832678546, -70.5221057116872, -71.90183154982684, -73.78049414800776, -72.31879450621871, -74.19989479055016, -71.36669158585728, -73.51775074284174, -73.69703807749616, -64.4032790040041, -65.2536441150989, -72.89558297476715, -76.37613054558983],
        'var': [10.737191479273791, 10.738013033210489, 11.937423130685554, 11.729790022744355, 10.880281092197542, 11.28299076730764, 11.698357198544997, 10.92977378541275, 10.825984839398496, 11.220115011064454, 11.216465766355919, 11.237355539766567, 10.877299682991115, 10.791147764273282, 10.683622001192806, 11.312347162354383, 10.955438152031205, 11.128294826472896, 10.890289550581558, 10.951110445488894, 11.390663792278918, 11.050846139952705, 11.162532852740641, 11.222447885266362, 11.646006390436517],
        'var_plsh': [10.28997857277244, 10.224935846847188, 10.391456425940206, 11.10879486578122, 10.414271103788494, 10.44789093594305, 11.077877146178551, 10.476891899637465, 10.367163495416321, 10.323108270180228, 10.699060883626402, 10.707705138320975, 10.36203812248371, 10.33922918212859, 10.242327496699403, 10.764380372857573, 10.497929589312648, 10.630689653400665, 10.440024703225646, 10.481112256648458, 10.861421776621398, 10.353628004180564, 10.305328654279009, 10.728644527751797, 11.020836453303403],
    },
    '100_2': {
        'params': [-23.351384532894862, 2.8931288985156858, 542.337645868046, 1648.3258475434686, 7.309483705525575],
        'tau': 0.013477736168999074,
        'obj': 711.5317591922947,
        'blocks': 1,
        'spectral': 'tridiagonal',
        'mean': [-72.84239150542442, -60.417224700327495, -71.72896842483416, -74.36356240224222, -66.95698221771994, -73.84187891417683, -72.68992462016861, -77.22874634475326, -78.75203089871073, -73.80759340611691, -57.808432608993485, -80.48272663582526, -75.22551659579966, -59.85094394375843, -76.41660741922053, -71.63293128508671, -78.01049694203331, -75.83631733106031, -66.71687888159244, -53.873808508376804, -72.54379845477608, -66.14904868483416, -75.1400135028062, -70.67354773786082, -71.78111101507506],
        'var': [9.920652100942277, 11.953467030219107, 12.062527751826948, 12.618828481752955, 10.123993719048265, 12.351630037054214, 10.806490396347487, 12.9323047135334, 12.035465540061626, 10.62612457618875, 10.619933556455589, 16.076211014738462, 10.737427367083974, 11.538545765186798, 11.720958610784908, 11.215367741617, 10.475711523441884, 13.814648923873497, 10.952724803569952, 14.351282854211355, 12.657587968305265, 11.240857740416901, 12.395375588495508, 11.043093458227535, 12.103763984558523],
        'var_plsh': [9.677058369344309, 11.471760889301777, 11.761203819440652, 12.307328439318667, 9.875428728666634, 12.045977628080777, 10.539625162041375, 12.609589110122215, 11.730099868747857, 10.365245499041407, 10.232760688699045, 15.626992921133933, 10.471922151618855, 10.88983804004647, 11.432462946866963, 10.93889718265632, 10.218309708748848, 13.46573652535676, 10.683891373844972, 12.096542741207031, 12.343439129015337, 10.963884565480726, 12.087803585374559, 10.770982376845382, 11.806009753398143],
    },
    '240_3': {
        'params': [-34.280460290314416, 2.2151535658310375, 50.84636812956414, 1680.0916105814936, 10.235228494169544],
        'tau': 0.2012971402025933,
        'obj': 1889.991377200034,
        'blocks': 2,
        'spectral': 'tridiagonal',
        'mean': [-70.56167246149352, -66.53788793828538, -74.99467256358413, -68.1731653788257, -75.8076676433565, -61.51149637395889, -74.77928118552629, -71.89189571018701, -70.54571203339773, -69.54715295172629, -72.52176747609148, -62.35467976382161, -70.8698442365681, -73.76766098887018, -75.36403497345833, -74.44236212348379, -75.47453657078832, -70.78778931899294, -62.28366173831772, -73.6139948411339, -71.87083624849838, -74.20900172878056, -66.8636926644516, -69.39420392241432, -71.15216957614507],
        'var': [10.978096926330865, 10.916637094902535, 11.070968505010756, 10.869603266752799, 11.269038760069188, 10.913872727064213, 11.047434085594285, 11.031490349657581, 10.982139131076003, 10.894386258773244, 11.087079834723065, 10.909420721077181, 10.915438050366175, 10.966874998333006, 10.990191891679762, 11.103157248482582, 11.428451437322835, 10.971162606473266, 10.927186227058343, 11.021287785355467, 10.921724878625266, 10.96745320862809, 10.916002325354462, 10.892853690183117, 10.849029496786919],
        'var_plsh': [10.864490063926702, 10.804719930878711, 10.9527046290251, 10.759318344086452, 11.143289843199838, 10.7561962939199, 10.93057233790772, 10.914650096771943, 10.868360224526157, 10.78348517794035, 10.969643307592087, 10.766839092104398, 10.803561338335932, 10.853822842876568, 10.874883349373981, 10.984427686780286, 11.29290975699476, 10.857102590782993, 10.782883755103839, 10.905828204702672, 10.809913461865776, 10.853565452179005, 10.804664696002419, 10.78192019690114, 10.738266425854846],
    },
    '240_5': {
        'params': [-36.688181014654965, 2.121276223347053, 10.322081156896878, 12.110327768061593, 2.64136920569846],
        'tau': 0.2558950240314264,
        'obj': 1817.8906304979048,
        'blocks': 2,
        'spectral': 'tridiagonal',
        'mean': [-69.1357325501137, -75.57854508768246, -69.53351347826282, -74.06524198694173, -67.97066107458342, -72.82996608681204, -72.41912505865295, -66.05884292334592, -72.59199551416083, -66.73117334374233, -67.93410143025726, -66.88755509565391, -66.69224560294975, -70.90877470225509, -75.31996489736086, -72.28069714343428, -61.43773241166943, -62.86224041296976, -73.90104806100408, -70.52591314168961, -58.459871015858525, -69.72246157908535, -72.23998306201236, -64.17821195501054, -73.7083892716557],
        'var': [6.955855863442127, 7.722965595127364, 6.319253397738255, 6.483538459156335, 6.959529652638671, 8.081378688792679, 8.234011986527449, 7.077049570726133, 6.833404195405166, 7.432844016787139, 7.9533716314161715, 8.052698964042648, 6.507842971222961, 6.608512720782586, 7.838897247384679, 8.883390592465776, 6.473923955895947, 7.582898496684451, 6.30727868062551, 6.176395272829062, 8.362629713446626, 7.5035144733146675, 5.470837618226842, 6.874473556357578, 8.47315090737667],
        'var_plsh': [6.884432109054993, 7.643477925800419, 6.254963742717956, 6.41745404503036, 6.88449277639653, 7.999005705477008, 8.148110839005945, 6.997920345596606, 6.7634561354751, 7.354874315201897, 7.87074874733004, 7.967573816876423, 6.441383691764971, 6.541188023051259, 7.754962698854803, 8.788957388474438, 6.404498195114034, 7.504032024303292, 6.240604865467884, 6.111955860048002, 8.129593456115252, 7.426117007250104, 5.415281069715506, 6.8033986565614475, 8.385229586840715],
    },
    '300_6': {
        'params': [-23.100280650861006, 2.873331498493772, 6.550314940254885, 14.699563342836967, 4.318602214567657],
        'tau': 0.6592968817465152,
        'obj': 2326.447380573542,
        'blocks': 4,
        'spectral': 'tridiagonal',
        'mean': [-76.17958241174135, -56.363292386351425, -72.56805500207297, -67.39984772312307, -70.8549326719111, -71.61766274583309, -62.01783413062867, -71.57864520718603, -75.51495946764153, -70.17948089174092, -59.39105867216709, -73.81157843964984, -72.2845645053829, -75.71586466241823, -58.358629869247636, -81.05983726790902, -70.36744463548263, -60.93728882227445, -69.0030025990531, -71.02010710780567, -72.12962497936844, -67.92294477159912, -71.25243474042202, -71.39103887629476, -70.87713120884077],
        'var': [6.437374134551276, 6.524591638968837, 7.085255635605762, 6.7631585148991284, 5.767637570840234, 6.533650974859358, 7.603268583470856, 7.077200374474054, 6.269697050569473, 6.141568618358282, 7.3169771279083315, 6.973831435524846, 6.687119688896349, 6.895813352112068, 6.12728799158134, 7.356676402594069, 6.737361492671326, 7.399731650971829, 7.1891357527715805, 7.35814851941579, 6.875276426103872, 6.690979533780381, 7.105379858970922, 6.9491912302347885, 7.3161025105603485],
        'var_plsh': [6.381111358114811, 6.4714667012429725, 7.023856765105515, 6.707962654433589, 5.7207508525114275, 6.480295430366537, 7.53875540285427, 7.0193619346197575, 6.217767509449081, 6.089977793114039, 7.256293790106863, 6.915037911519028, 6.63258879562553, 6.839504158324435, 6.076520276781837, 7.252213897406701, 6.682478986710697, 7.338511516646393, 7.1304942699052365, 7.297681850779866, 6.819317838803488, 6.636252569083328, 7.047115522601843, 6.885768739124016, 7.256330828466163],
    },
    '500_4': {
        'params': [-23.947162718036225, 2.8616515796944513, 15.985487042642607, 16.03771399589669, 3.735578980075551],
        'tau': 0.23368565312464895,
        'obj': 4219.971963013693,
        'blocks': 4,
        'spectral': 'tridiagonal',
        'mean': [-72.15640370019247, -62.7677895443189, -61.72593906660848, -61.30601353993802, -61.76888549492424, -76.48533828709178, -73.79007863987036, -72.26605117424309, -73.29538793568156, -69.16700851340363, -78.9303994516181, -70.26488810648728, -77.91211142374134, -76.84905143681621, -63.37841084777647, -72.75801746355845, -72.99234487310454, -64.69939885446199, -72.82038177575299, -61.7613477073569, -70.35043963861791, -68.67517815910384, -66.54154398207206, -64.22288735385345, -70.74045128324828],
        'var': [7.041752198291565, 10.792371458987983, 7.886812635489132, 7.687775497893498, 8.829452157377228, 7.686675484403894, 6.61183055751292, 6.273422771675663, 8.531714934739483, 10.015721154064018, 10.1386029619939, 7.284076152684271, 10.332903614326503, 7.694288032259192, 9.563580877732294, 5.8388614219599075, 7.431596399876838, 7.51954808406644, 6.594168289093903, 8.79102188706099, 8.819276799628062, 8.10656332384996, 7.338908082998063, 8.59482733115759, 6.584454613932007],
        'var_plsh': [7.007547208844523, 10.73873558761491, 7.8484098238243245, 7.650334444372183, 8.786289681799378, 7.649345436931668, 6.578570732483808, 6.242959070269293, 8.485511534439018, 9.966685489318888, 10.080385318736575, 7.248701042318366, 10.273241354675356, 7.656926163825169, 9.516695275286377, 5.810435595398777, 7.395436582539734, 7.482993723091186, 6.562147867108784, 8.74818479813625, 8.776278841554937, 8.067135508698312, 7.303224518353867, 8.552783690838202, 6.55247423527633],
    },
}


def _pinned_case(m: int, seed: int, beta_m: float):
    """Self-contained link (no simulator dependency): exponential shadowing (xi² = 9, beta_m) +
    white noise (sd 2 dB) + path loss -30 - 25 log10 d around q_b = (60, 60); 25 test points."""
    from scipy.spatial.distance import cdist

    rng = np.random.default_rng(seed)
    q = rng.uniform(0.0, 120.0, size=(m + 25, 2))
    d = np.maximum(np.linalg.norm(q - 60.0, axis=1), 1.0)
    C = 9.0 * np.exp(-cdist(q, q) / beta_m) + 1e-9 * np.eye(m + 25)
    y = (
        -30.0 - 25.0 * np.log10(d) + np.linalg.cholesky(C) @ rng.standard_normal(m + 25)
        + 2.0 * rng.standard_normal(m + 25)
    )
    return LinkSamples(q=q[:m], y_db=y[:m], q_b=np.array([60.0, 60.0]), name="sim"), q[m:]


@pytest.mark.parametrize(
    "m,seed,beta_m", [(60, 1, 10.0), (100, 2, 6.0), (240, 3, 8.0), (240, 5, 15.0), (300, 6, 20.0), (500, 4, 6.0)]
)
def test_fit_predict_fast_pinned_outputs(m, seed, beta_m):
    """Regression pin: fitted params, tau, REML objective and the prob_plsh_ukt / prob_plsh
    predictions of fit_predict_fast are unchanged (1e-9 relative) by the speed work.  The pin is of
    the variogram beta (beta_rule="variogram", the rule the pins were taken with); the default rule
    "select" gives the same fit wherever it compared nothing, else a REML objective no higher."""
    from commaware.channel.predict import fit_predict_fast

    ref = _PINNED_FAST[f"{m}_{seed}"]
    train, test = _pinned_case(m, seed, beta_m)
    sel, _ = fit_predict_fast(train)
    fit, pred = fit_predict_fast(train, beta_rule="variogram")
    if sel.diagnostics["beta_checked"]:
        assert sel.diagnostics["objective"] <= fit.diagnostics["objective"] + 1e-9
    else:
        assert sel.params == fit.params
    p = fit.params
    got = [p.alpha_db, p.n_pl, p.xi2_db, p.beta_m, p.rho2_db]
    np.testing.assert_allclose(got, ref["params"], rtol=1e-9, atol=0)
    assert fit.diagnostics["tau"] == pytest.approx(ref["tau"], rel=1e-9)
    assert fit.diagnostics["objective"] == pytest.approx(ref["obj"], rel=1e-9)
    assert fit.diagnostics["reml_blocks"] == ref["blocks"]
    assert fit.diagnostics["spectral"] == ref["spectral"]
    ukt = pred.predict(test, "prob_plsh_ukt")
    np.testing.assert_allclose(ukt.mean_db, ref["mean"], rtol=1e-9, atol=0)
    np.testing.assert_allclose(ukt.var_db, ref["var"], rtol=1e-9, atol=0)
    plsh = pred.predict(test, "prob_plsh")
    np.testing.assert_allclose(plsh.var_db, ref["var_plsh"], rtol=1e-9, atol=0)
    # the shared factor equals a fresh factorisation at the fitted params
    fresh = ChannelPredictor.from_samples(train, p).predict(test, "prob_plsh_ukt")
    np.testing.assert_allclose(fresh.mean_db, ukt.mean_db, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fresh.var_db, ukt.var_db, rtol=1e-9, atol=1e-9)


def test_tri_solve_matches_scipy_for_both_memory_orders():
    """tri_solve (direct dtrtrs) equals scipy.linalg.solve_triangular for F- and C-ordered factors,
    and a C-ordered factor passed to from_cholesky predicts exactly like from_samples."""
    import scipy.linalg

    from commaware.channel.predict import tri_solve

    train, test = _pinned_case(90, 11, 8.0)
    p = ChannelParams(alpha_db=-30.0, n_pl=2.5, xi2_db=9.0, beta_m=8.0, rho2_db=4.0)
    ref = ChannelPredictor.from_samples(train, p)
    L = ref.chol
    B = np.random.default_rng(0).standard_normal((90, 7))
    for fac in (np.asfortranarray(L), np.ascontiguousarray(L)):
        for trans in (0, 1):
            np.testing.assert_array_equal(
                tri_solve(fac, B, trans),
                scipy.linalg.solve_triangular(fac, B, lower=True, trans=trans, check_finite=False),
            )
    c = ChannelPredictor.from_cholesky(train, p, np.ascontiguousarray(L))
    for name in ("prob_plsh", "prob_plsh_ukt"):
        a, b = ref.predict(test, name), c.predict(test, name)
        np.testing.assert_allclose(a.mean_db, b.mean_db, rtol=1e-12)
        np.testing.assert_allclose(a.var_db, b.var_db, rtol=1e-12)
    with pytest.raises(ChannelError, match="triangular solve"):
        tri_solve(np.zeros((3, 3), order="F"), np.ones((3, 1)))


@pytest.mark.parametrize("predictor", ["prob_plsh", "prob_plsh_uk", "prob_plsh_cq"])
def test_inverse_factor_path_equals_triangular_solves(monkeypatch, predictor):
    """The explicit L⁻¹ kept for m <= CHOL_INV_MAX_M (dtrmm variance, O(m²) leave-one-out scores)
    gives the same predictions as the triangular solves used above it."""
    from commaware.channel import predict as P

    train, test = _pinned_case(150, 7, 8.0)
    fit, fast = P.fit_predict_fast(train)
    assert fast.chol_inv is not None
    monkeypatch.setattr(P, "CHOL_INV_MAX_M", 0)
    slow = P.ChannelPredictor.from_samples(train, fit.params)
    assert slow.chol_inv is None
    a, b = fast.predict(test, predictor), slow.predict(test, predictor)
    np.testing.assert_allclose(a.mean_db, b.mean_db, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.var_db, b.var_db, rtol=1e-9, atol=1e-9)
    if predictor == "prob_plsh_cq":
        np.testing.assert_allclose(fast.loo_scores, slow.loo_scores, rtol=1e-9)


@pytest.mark.parametrize("m", [3, 5, 32, 33, 64, 65, 150, 241, 801])
def test_blocked_triangular_inverse_equals_dtrtri(m):
    from scipy.linalg import lapack

    from commaware.channel.predict import tri_inverse

    rng = np.random.default_rng(m)
    A = rng.standard_normal((m, m))
    L = np.asfortranarray(np.linalg.cholesky(A @ A.T + m * np.eye(m)))
    L0 = L.copy()
    X, info = tri_inverse(L)
    assert np.array_equal(L, L0)  # the factor is not overwritten
    assert X.flags.f_contiguous
    ref, info0 = lapack.dtrtri(L, lower=1)
    assert info == info0 == 0
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    assert np.array_equal(np.triu(X, 1), np.zeros((m, m)))
    np.testing.assert_allclose(X @ L, np.eye(m), atol=1e-12)
    L[m // 2 + 1, m // 2 + 1] = 0.0  # singular: info points at the zero pivot (1-based)
    assert tri_inverse(L)[1] == m // 2 + 2
