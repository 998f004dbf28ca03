"""Tests of the channel-parameter estimators (Lemma 1 and the refined REML fit), ch. 2.1."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scipy.optimize

from commaware.channel.fit import (
    ChannelFit,
    design_matrix,
    empirical_correlation,
    fit_fast,
    fit_lemma1,
    fit_ml,
    fit_path_loss,
    link_distances,
)
from commaware.channel.likelihood import ExactProfile, VecchiaProfile
from commaware.channel.simulate import make_grid, sample_field, simulate_channel
from commaware.channel.types import ChannelError, ChannelParams, LinkSamples

TRUE = ChannelParams(alpha_db=-30.0, n_pl=2.5, xi2_db=9.0, beta_m=6.0, rho2_db=4.0)


@pytest.fixture(scope="module")
def campaigns():
    """6 simulated links: 200 m x 200 m, 2 m grid, 25 % samples (2,550 per link), beta = 6 m
    (3x the grid step, ~1.5x the mean sample spacing), log-normal multipath."""
    g = make_grid(0, 200, 0, 200, 2.0)
    out = []
    for seed in range(6):
        rng = np.random.default_rng([7, seed])
        f = simulate_channel(TRUE, g, (100.0, 100.0), rng, multipath="lognormal")
        s, _ = sample_field(f, 0.25, rng, name=f"sim{seed}")
        out.append(s)
    return out


def _rel_err(est: ChannelParams) -> np.ndarray:
    return np.array(
        [
            abs(est.xi2_db - TRUE.xi2_db) / TRUE.xi2_db,
            abs(est.beta_m - TRUE.beta_m) / TRUE.beta_m,
        ]
    )


def test_fit_path_loss_recovers_theta_and_residuals_orthogonal():
    rng = np.random.default_rng(0)
    q = rng.uniform(-50, 50, size=(200, 2))
    d = link_distances(q, np.zeros(2))
    y = -20.0 - 10 * 3.0 * np.log10(d) + 0.01 * rng.standard_normal(200)
    a, n, r = fit_path_loss(LinkSamples(q, y, np.zeros(2), "ls"))
    assert a == pytest.approx(-20.0, abs=0.05)
    assert n == pytest.approx(3.0, abs=0.005)
    H = design_matrix(d)
    assert np.allclose(H.T @ r, 0.0, atol=1e-8)  # Y_H = (I - H (H^T H)^-1 H^T) Y


def test_degenerate_inputs_name_the_link():
    q = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 0.0], [0.0, 4.0]])
    with pytest.raises(ChannelError, match="tiny.*at least 5"):
        fit_path_loss(LinkSamples(q, np.zeros(4), np.zeros(2), "tiny"))
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.column_stack([5 * np.cos(ang), 5 * np.sin(ang)])  # all at distance 5 from q_b
    s = LinkSamples(ring, np.arange(12.0), np.zeros(2), "ring")
    for f in (fit_path_loss, fit_lemma1, fit_ml):
        with pytest.raises(ChannelError, match="ring.*same distance"):
            f(s)
    with pytest.raises(ChannelError, match="tiny"):
        fit_lemma1(LinkSamples(q, np.zeros(4), np.zeros(2), "tiny"))


def test_empirical_correlation_matches_brute_force():
    rng = np.random.default_rng(4)
    q = rng.uniform(0, 10, size=(60, 2))
    r = rng.standard_normal(60)
    w, lmax = 0.7, 6.0
    lags, rh, cnt = empirical_correlation(q, r, bin_width_m=w, max_lag_m=lmax)
    sums, dsum, counts = {}, {}, {}
    for i in range(60):
        for j in range(i + 1, 60):
            d = float(np.linalg.norm(q[i] - q[j]))
            if d > lmax:
                continue
            k = int(d // w)
            sums[k] = sums.get(k, 0.0) + r[i] * r[j]
            dsum[k] = dsum.get(k, 0.0) + d
            counts[k] = counts.get(k, 0) + 1
    keys = sorted(counts)
    assert np.array_equal(cnt, [counts[k] for k in keys])
    assert np.allclose(rh, [sums[k] / counts[k] for k in keys])
    assert np.allclose(lags, [dsum[k] / counts[k] for k in keys])
    with pytest.raises(ValueError, match="bin_width_m"):
        empirical_correlation(q, r, bin_width_m=-1.0)


def test_lemma1_recovers_parameters(campaigns):
    fits = [fit_lemma1(s) for s in campaigns]
    n = np.array([f.params.n_pl for f in fits])
    assert abs(n.mean() - TRUE.n_pl) < 0.1
    assert np.all(np.abs(n - TRUE.n_pl) < 0.3)
    err = np.mean([_rel_err(f.params) for f in fits], axis=0)
    assert err[0] < 0.25 and err[1] < 0.25, err
    for f in fits:
        assert isinstance(f, ChannelFit) and f.method == "lemma1"
        d = f.diagnostics
        assert d["n_samples"] == 2550
        assert f.params.rho2_db == pytest.approx(max(d["chi2_db"] - f.params.xi2_db, 0.0))
        # every lag used is acceptable: 0 < r̂(l) < chi²
        used = np.array(d["lag_used"])
        r = np.array(d["r_hat_db2"])[used]
        assert np.all((r > 0) & (r < d["chi2_db"]))
        assert d["max_lag_m"] <= 2.0 * d["passes"][0]["beta_m"] + 1e-9


def test_lemma1_chi2_is_residual_variance_and_wls_closed_form(campaigns):
    s = campaigns[0]
    f = fit_lemma1(s, bin_width_m=1.0, max_lag_m=12.0, weights="uniform")
    _, _, r = fit_path_loss(s)
    assert f.diagnostics["chi2_db"] == pytest.approx(float(r @ r) / s.m)
    lags = np.array(f.diagnostics["lags_m"])
    rh = np.array(f.diagnostics["r_hat_db2"])
    used = np.array(f.diagnostics["lag_used"])
    # unweighted LS line through (l, ln r̂) on L_Q: slope -1/beta, intercept ln xi²
    slope, icpt = np.polyfit(lags[used], np.log(rh[used]), 1)
    assert f.params.beta_m == pytest.approx(-1.0 / slope, rel=1e-9)
    assert f.params.xi2_db == pytest.approx(math.exp(icpt), rel=1e-9)
    with pytest.raises(ValueError, match="weights"):
        fit_lemma1(s, weights="bogus")


def test_lemma1_clips_negative_rho2_and_flags_it():
    # no multipath at all: xi² extrapolated to l = 0 can exceed chi² -> rho² clipped at 0
    p = ChannelParams(alpha_db=-30.0, n_pl=2.0, xi2_db=9.0, beta_m=5.0, rho2_db=0.0)
    g = make_grid(0, 60, 0, 60, 1.0)
    clipped = 0
    for seed in range(4):
        rng = np.random.default_rng(seed)
        f = simulate_channel(p, g, (30.0, 30.0), rng, multipath="none")
        s, _ = sample_field(f, 0.2, rng)
        fit = fit_lemma1(s)
        d = fit.diagnostics
        if d["rho2_clipped"]:
            clipped += 1
            assert fit.params.rho2_db == 0.0 and d["rho2_unclipped_db"] < 0
        else:
            assert fit.params.rho2_db == pytest.approx(d["rho2_unclipped_db"])
    assert clipped >= 1


def test_fit_ml_recovers_parameters_at_least_as_well_as_lemma1(campaigns):
    lem = [fit_lemma1(s) for s in campaigns]
    ml = [fit_ml(s) for s in campaigns]
    n = np.array([f.params.n_pl for f in ml])
    assert abs(n.mean() - TRUE.n_pl) < 0.1
    e_ml = np.mean([_rel_err(f.params) for f in ml], axis=0)
    e_l1 = np.mean([_rel_err(f.params) for f in lem], axis=0)
    assert e_ml[0] < 0.15 and e_ml[1] < 0.15, e_ml
    assert np.all(e_ml <= e_l1 + 0.02), (e_ml, e_l1)
    rho = np.array([f.params.rho2_db for f in ml])
    assert abs(rho.mean() - TRUE.rho2_db) / TRUE.rho2_db < 0.15
    for f in ml:
        assert f.method == "reml-vecchia"  # 2,550 samples > EXACT_MAX_M
        assert f.diagnostics["converged"]
        assert not f.diagnostics["beta_at_bound"]


def _full_reml(theta3, q, y, H):
    """-2 log restricted likelihood over (log xi², log beta, log rho²), written from scratch."""
    xi2, beta, rho2 = np.exp(theta3)
    D = np.linalg.norm(q[:, None] - q[None], axis=-1)
    S = xi2 * np.exp(-D / beta) + rho2 * np.eye(len(y))
    Si = np.linalg.inv(S)
    A = H.T @ Si @ H
    th = np.linalg.solve(A, H.T @ Si @ y)
    e = y - H @ th
    return np.linalg.slogdet(S)[1] + np.linalg.slogdet(A)[1] + e @ Si @ e


def test_fit_ml_exact_is_the_full_three_parameter_reml_optimum(campaigns):
    s = campaigns[1].subset(np.arange(0, 2550, 25))  # 102 samples: exact likelihood
    f = fit_ml(s)
    assert f.method == "reml" and f.diagnostics["likelihood"] == "exact"
    p = f.params
    x = np.log([p.xi2_db, p.beta_m, p.rho2_db])
    H = design_matrix(link_distances(s.q, s.q_b))
    f0 = _full_reml(x, s.q, s.y_db, H)
    res = scipy.optimize.minimize(_full_reml, x, args=(s.q, s.y_db, H), method="Nelder-Mead",
                                  options={"xatol": 1e-6, "fatol": 1e-9})
    # no better point in the full (xi², beta, rho²) space (up to the optimiser's tolerance,
    # 2e-3 of -2 log L, i.e. 0.001 log-likelihood units)
    assert res.fun >= f0 - 2e-3
    # and the path loss is the GLS estimate at these covariance parameters
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    S = p.xi2_db * np.exp(-D / p.beta_m) + p.rho2_db * np.eye(s.m)
    th = np.linalg.solve(H.T @ np.linalg.solve(S, H), H.T @ np.linalg.solve(S, s.y_db))
    assert np.allclose(th, [p.alpha_db, p.n_pl], atol=1e-6)


@pytest.mark.parametrize("reml", [True, False])
def test_exact_profile_gradient_matches_finite_differences(campaigns, reml):
    s = campaigns[5].subset(np.arange(0, 2550, 12))
    H = design_matrix(link_distances(s.q, s.q_b))
    prof = ExactProfile(s.q, s.y_db, H, reml)
    for x in ([math.log(6.0), math.log(0.4)], [math.log(2.5), math.log(3.0)]):
        f, g = prof.value_and_grad(*x)
        assert f == pytest.approx(prof.terms(*x)[0], rel=1e-12)
        h = 1e-5
        fd = [
            (prof.terms(x[0] + h, x[1])[0] - prof.terms(x[0] - h, x[1])[0]) / (2 * h),
            (prof.terms(x[0], x[1] + h)[0] - prof.terms(x[0], x[1] - h)[0]) / (2 * h),
        ]
        assert np.allclose(g, fd, rtol=1e-5, atol=1e-5)


def test_fit_ml_plain_ml_option(campaigns):
    s = campaigns[2].subset(np.arange(0, 2550, 10))
    a = fit_ml(s, method="ml")
    b = fit_ml(s, method="reml")
    assert a.method == "ml" and b.method == "reml"
    assert a.params.xi2_db <= b.params.xi2_db * 1.05  # REML removes ML's downward bias of the variance
    with pytest.raises(ValueError, match="method"):
        fit_ml(s, method="mle")


def test_vecchia_matches_exact_likelihood(campaigns):
    s = campaigns[3].subset(np.arange(0, 2550, 6))  # 425 samples
    H = design_matrix(link_distances(s.q, s.q_b))
    ex = ExactProfile(s.q, s.y_db, H, True)
    # with k = m - 1 neighbours the Vecchia likelihood is exact
    sm = s.subset(np.arange(0, 425, 5))
    Hs = design_matrix(link_distances(sm.q, sm.q_b))
    full = VecchiaProfile(sm.q, sm.y_db, Hs, True, sm.m - 1)
    exs = ExactProfile(sm.q, sm.y_db, Hs, True)
    for lb, lt in [(math.log(6.0), math.log(0.4)), (math.log(2.0), math.log(2.0))]:
        assert full.terms(lb, lt)[0] == pytest.approx(exs.terms(lb, lt)[0], rel=1e-9)
    # with 16 neighbours, likelihood differences between parameter points are close to exact
    v = VecchiaProfile(s.q, s.y_db, H, True, 16)
    a = (math.log(6.0), math.log(0.45))
    for b in [(math.log(30.0), math.log(0.1)), (math.log(1.0), math.log(3.0))]:
        d_ex = ex.terms(*b)[0] - ex.terms(*a)[0]
        d_v = v.terms(*b)[0] - v.terms(*a)[0]
        assert d_ex > 10 and d_v == pytest.approx(d_ex, rel=0.1)
    fe = fit_ml(s)
    fv = fit_ml(s, exact_max_m=100)
    assert fv.method == "reml-vecchia"
    for name in ("xi2_db", "beta_m", "rho2_db"):
        assert getattr(fv.params, name) == pytest.approx(getattr(fe.params, name), rel=0.1), name
    assert fv.params.n_pl == pytest.approx(fe.params.n_pl, abs=0.02)


def test_diagnostics_are_json_serialisable(campaigns):
    import json

    s = campaigns[0].subset(np.arange(0, 2550, 5))
    for f in (fit_lemma1(s), fit_ml(s), fit_ml(s, exact_max_m=10)):
        json.dumps(f.diagnostics, allow_nan=False)
        json.dumps(f.params.as_dict())
    with pytest.raises(ValueError, match="vecchia_neighbors"):
        fit_ml(s, vecchia_neighbors=0)


def test_fit_ml_is_deterministic(campaigns):
    s = campaigns[4].subset(np.arange(0, 2550, 3))
    a, b = fit_ml(s), fit_ml(s)
    assert a.params == b.params


# --------------------------------------------------------------------------- fit_fast


def test_fit_fast_recovers_parameters(campaigns):
    from commaware.channel.fit import fit_fast

    fits = [fit_fast(s) for s in campaigns]  # 2,550 samples: variogram beta + block-composite REML
    n = np.array([f.params.n_pl for f in fits])
    assert abs(n.mean() - TRUE.n_pl) < 0.1
    e = np.mean([_rel_err(f.params) for f in fits], axis=0)
    # xi² as good as fit_ml's (< 0.15); beta from the variogram is less efficient than the
    # likelihood's (measured 0.17 here, Lemma 1 0.16, fit_ml < 0.15)
    assert e[0] < 0.15 and e[1] < 0.25, e
    rho = np.array([f.params.rho2_db for f in fits])
    assert abs(rho.mean() - TRUE.rho2_db) / TRUE.rho2_db < 0.2
    for f in fits:
        assert f.method == "fast" and f.diagnostics["reml_blocks"] >= 20
        # m > FAST_FULL_MAX_M: theta and xi² from the composite REML (no m x m Cholesky)
        assert not f.diagnostics["full_data_gls"] and not f.diagnostics["beta_at_bound"]


def test_fit_fast_close_to_fit_ml_on_a_simulated_link(campaigns):
    from commaware.channel.fit import fit_fast

    s = campaigns[2].subset(np.arange(0, 2550, 12))  # 213 samples
    a, b = fit_fast(s).params, fit_ml(s).params
    assert a.n_pl == pytest.approx(b.n_pl, abs=0.1)
    assert a.beta_m == pytest.approx(b.beta_m, rel=0.35)
    assert a.chi2_db == pytest.approx(b.chi2_db, rel=0.2)
    assert a.rho2_db / a.xi2_db == pytest.approx(b.rho2_db / b.xi2_db, rel=0.5)


def _reml_profile_brute(log_tau, q, y, H, beta):
    """REML objective at fixed beta, tau written from scratch (np.linalg, no reuse)."""
    D = np.linalg.norm(q[:, None] - q[None], axis=-1)
    V = np.exp(-D / beta) + math.exp(log_tau) * np.eye(len(y))
    Vi = np.linalg.inv(V)
    A = H.T @ Vi @ H
    th = np.linalg.solve(A, H.T @ Vi @ y)
    e = y - H @ th
    S = e @ Vi @ e
    return (len(y) - 2) * math.log(S) + np.linalg.slogdet(V)[1] + np.linalg.slogdet(A)[1], th, S / (len(y) - 2)


@pytest.mark.parametrize("eig", [True, False])
def test_spectral_reml_profile_matches_brute_force(campaigns, eig):
    from commaware.channel.fit_base import pairwise_distances
    from commaware.channel.spectral_reml import SpectralReml

    s = campaigns[0].subset(np.arange(0, 2550, 30))  # 85 samples
    H = design_matrix(link_distances(s.q, s.q_b))
    beta = 5.0
    prof = SpectralReml(np.exp(-pairwise_distances(s.q) / beta), s.y_db, H, eig=eig)
    grid = np.array([-6.0, -1.0, 0.3, 2.0])
    obj, theta, s2 = prof.grid(grid)
    for k, x in enumerate(grid):
        o, th, v = _reml_profile_brute(x, s.q, s.y_db, H, beta)
        assert obj[k] == pytest.approx(o, abs=1e-7)
        assert np.allclose(theta[k], th, atol=1e-8)
        assert s2[k] == pytest.approx(v, rel=1e-9)


def test_fit_fast_tau_is_the_reml_optimum_at_its_beta(campaigns):
    from commaware.channel.fit import fit_fast

    c = campaigns[3]
    s = c.subset(np.all(c.q < 42.0, axis=1))  # a dense 42 m x 42 m window, ~110 samples: exact REML
    assert 80 <= s.m <= 128
    f = fit_fast(s)
    p = f.params
    assert f.diagnostics["reml_subsample"] == s.m and not f.diagnostics["full_data_gls"]
    assert not (f.diagnostics["tau_at_lower_bound"] or f.diagnostics["tau_at_upper_bound"])
    H = design_matrix(link_distances(s.q, s.q_b))
    x = math.log(p.rho2_db / p.xi2_db)
    res = scipy.optimize.minimize_scalar(
        lambda t: _reml_profile_brute(t, s.q, s.y_db, H, p.beta_m)[0],
        bounds=(max(x - 3, math.log(1e-6)), min(x + 3, math.log(1e3))),
        method="bounded",
        options={"xatol": 1e-6},
    )
    o, th, s2 = _reml_profile_brute(x, s.q, s.y_db, H, p.beta_m)
    # no better tau (grid + parabolic step: within 2e-3 of -2 log L, as for fit_ml)
    assert o <= res.fun + 2e-3
    assert abs(x - res.x) < 0.1
    assert np.allclose([p.alpha_db, p.n_pl], th, atol=1e-6)  # GLS drift
    assert p.xi2_db == pytest.approx(s2, rel=1e-6)  # xi² = S / (m - 2)


def test_variogram_wls_closed_form_against_nnls():
    from commaware.channel.variogram import variogram_wls

    rng = np.random.default_rng(5)
    lags = np.linspace(0.5, 20, 12)
    w = rng.uniform(1, 50, 12)
    for gamma in (
        2.0 + 6.0 * (1 - np.exp(-lags / 4.0)) + rng.normal(0, 0.2, 12),  # interior
        6.0 * (1 - np.exp(-lags / 4.0)) - 0.5 + rng.normal(0, 0.05, 12),  # a < 0: a = 0 edge
        5.0 - 0.05 * lags + rng.normal(0, 0.05, 12),  # decreasing: b = 0 edge (pure nugget)
    ):
        betas = np.array([1.0, 4.0, 15.0])
        sse, a, b = variogram_wls(lags, gamma, w, betas)
        for k, beta in enumerate(betas):
            X = np.column_stack([np.ones_like(lags), 1 - np.exp(-lags / beta)]) * np.sqrt(w)[:, None]
            sol, rnorm = scipy.optimize.nnls(X, gamma * np.sqrt(w))
            assert a[k] == pytest.approx(sol[0], abs=1e-7) and b[k] == pytest.approx(sol[1], abs=1e-7)
            assert sse[k] == pytest.approx(rnorm**2, rel=1e-6, abs=1e-9)


def test_semivariogram_matches_brute_force():
    from commaware.channel.variogram import binned_semivariogram

    rng = np.random.default_rng(6)
    q = rng.uniform(0, 10, size=(40, 2))
    r = rng.standard_normal(40)
    lags, gamma, counts = binned_semivariogram(q, r, 6.0, 5)
    i, j = np.triu_indices(40, 1)
    d = np.linalg.norm(q[i] - q[j], axis=1)
    g = 0.5 * (r[i] - r[j]) ** 2
    k = np.minimum((d / 1.2).astype(int), 4)
    sel = d < 6.0
    for b, (l, gg, c) in enumerate(zip(lags, gamma, counts)):
        m = sel & (k == b)
        assert c == m.sum() and l == pytest.approx(d[m].mean()) and gg == pytest.approx(g[m].mean())


def test_fit_fast_errors_and_determinism(campaigns):
    from commaware.channel.fit import fit_fast, fit_fast_factor

    s = campaigns[0].subset(np.arange(0, 2550, 20))
    a, b = fit_fast(s), fit_fast(s)
    assert a.params == b.params
    json.dumps(a.diagnostics)
    f, L = fit_fast_factor(s)
    assert f.params == a.params and L.shape == (s.m, s.m)
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    Phi = a.params.xi2_db * np.exp(-D / a.params.beta_m) + a.params.rho2_db * np.eye(s.m)
    assert np.allclose(np.tril(L) @ np.tril(L).T, Phi, atol=1e-8)
    with pytest.raises(ValueError, match="vario_weights"):
        fit_fast(s, vario_weights="nope")
    with pytest.raises(ValueError, match="reml_subsample"):
        fit_fast(s, reml_subsample="nope")
    with pytest.raises(ValueError, match="exact_max_m"):
        fit_fast(s, exact_max_m=2)
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = LinkSamples(np.column_stack([5 * np.cos(ang), 5 * np.sin(ang)]), np.arange(12.0), np.zeros(2), "ring")
    with pytest.raises(ChannelError, match="ring.*same distance"):
        fit_fast(ring)
    tiny = LinkSamples(np.array([[1.0, 0], [0, 2], [3, 0], [0, 4]]), np.zeros(4), np.zeros(2), "tiny")
    with pytest.raises(ChannelError, match="tiny.*at least 5"):
        fit_fast(tiny)
    # m > exact_max_m: block-composite REML (or one compact subsample), then theta and xi² by
    # GLS on all samples at (beta, tau)
    g = fit_fast(s, exact_max_m=40)
    assert g.diagnostics["reml_blocks"] == 4 and g.diagnostics["full_data_gls"]  # 128 samples
    h = fit_fast(s, exact_max_m=40, reml_subsample="compact")
    assert h.diagnostics["reml_subsample"] == 40 and h.diagnostics["full_data_gls"]
    for fit in (g, h):
        p = fit.params
        D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
        V = np.exp(-D / p.beta_m) + (p.rho2_db / p.xi2_db) * np.eye(s.m)
        H = design_matrix(link_distances(s.q, s.q_b))
        th = np.linalg.solve(H.T @ np.linalg.solve(V, H), H.T @ np.linalg.solve(V, s.y_db))
        assert np.allclose([p.alpha_db, p.n_pl], th, atol=1e-6)


def test_block_reml_is_the_block_diagonal_likelihood(campaigns):
    from commaware.channel.spectral_reml import BlockReml, spatial_block_indices

    s = campaigns[4].subset(np.arange(0, 2550, 17))  # 150 samples
    H = design_matrix(link_distances(s.q, s.q_b))
    blocks = spatial_block_indices(s.q, 40)
    assert all(b.size <= 40 for b in blocks) and len(blocks) == 4
    assert np.array_equal(np.sort(np.concatenate(blocks)), np.arange(s.m))
    beta, grid = 5.0, np.array([-2.0, 0.5])
    prof = BlockReml(s.q, s.y_db, H, beta, 40)
    obj, theta, s2 = prof.grid(grid)
    D = np.linalg.norm(s.q[:, None] - s.q[None], axis=-1)
    same = np.zeros((s.m, s.m), dtype=bool)
    for b in blocks:
        same[np.ix_(b, b)] = True
    for k, x in enumerate(grid):
        V = np.where(same, np.exp(-D / beta), 0.0) + math.exp(x) * np.eye(s.m)
        Vi = np.linalg.inv(V)
        A = H.T @ Vi @ H
        th = np.linalg.solve(A, H.T @ Vi @ s.y_db)
        e = s.y_db - H @ th
        o = (s.m - 2) * math.log(e @ Vi @ e) + np.linalg.slogdet(V)[1] + np.linalg.slogdet(A)[1]
        assert obj[k] == pytest.approx(o, abs=1e-7) and np.allclose(theta[k], th, atol=1e-8)
    # one block: the exact profile
    one = BlockReml(s.q, s.y_db, H, beta, s.m).grid(grid)[0]
    for k, x in enumerate(grid):
        assert one[k] == pytest.approx(_reml_profile_brute(x, s.q, s.y_db, H, beta)[0], abs=1e-7)


# ------------------------------------------------ fast-path engineering (same numbers, less overhead)


def _rand_corr(m: int, beta: float, seed: int):
    from scipy.spatial.distance import cdist

    rng = np.random.default_rng(seed)
    q = rng.uniform(0.0, 60.0, size=(m, 2))
    return q, np.exp(-cdist(q, q) / beta), rng


def test_tridiagonal_grams_equal_per_tau_loop():
    """The stacked single-dpttrf evaluation equals one LDL^T per tau (and per block), exactly."""
    from commaware.channel.spectral_reml import SpectralReml, tridiagonal_grams

    parts = []
    for m, seed in ((90, 1), (117, 2)):
        q, R, rng = _rand_corr(m, 7.0, seed)
        H = design_matrix(link_distances(q, np.array([30.0, 30.0])))
        parts.append(SpectralReml(R, rng.standard_normal(m), H, eig=False))
    taus = np.exp(np.linspace(math.log(1e-6), math.log(1e3), 8))
    cache: dict = {}
    for _ in range(2):  # second round from the cache
        got = tridiagonal_grams(parts, taus, cache)
        for pt, (G, ld) in zip(parts, got):
            G0, ld0 = pt._gram_loop(taus)
            np.testing.assert_allclose(G, G0, rtol=1e-13, atol=0)
            np.testing.assert_array_equal(ld, ld0)
    assert 8 in cache


def test_tridiagonal_grams_not_pd_falls_back_to_loop():
    """A tau making T + tau I indefinite is marked (NaN Gram, inf log-det), the others are exact."""
    from commaware.channel.spectral_reml import SpectralReml, tridiagonal_grams

    q, R, rng = _rand_corr(100, 5.0, 3)
    H = design_matrix(link_distances(q, np.array([30.0, 30.0])))
    pt = SpectralReml(R, rng.standard_normal(100), H, eig=False)
    taus = np.array([0.5, -1e3, 2.0])  # -1e3: far below the smallest eigenvalue of R
    (G, ld), = tridiagonal_grams([pt], taus)
    assert np.all(np.isnan(G[1])) and ld[1] == np.inf
    G0, ld0 = pt._gram_loop(taus[[0, 2]])
    np.testing.assert_array_equal(G[[0, 2]], G0)
    np.testing.assert_array_equal(ld[[0, 2]], ld0)


def test_link_distances_and_design_matrix_reference_formulas():
    """The streamlined helpers reproduce max(||q - q_b||, D_MIN_M) and [1, -10 log10 d] bit for bit."""
    from commaware.channel.fit import D_MIN_M

    rng = np.random.default_rng(4)
    q = rng.uniform(-50.0, 50.0, size=(200, 3))
    q[0] = [0.1, 0.2, 0.0]  # inside the clipping radius
    qb = np.array([0.0, 0.0, 0.5])
    d = link_distances(q, qb)
    np.testing.assert_array_equal(d, np.maximum(np.linalg.norm(q - qb, axis=1), D_MIN_M))
    assert d[0] == D_MIN_M
    np.testing.assert_array_equal(design_matrix(d), np.column_stack([np.ones(200), -10.0 * np.log10(d)]))
    assert link_distances([3.0, 4.0, 0.5], qb).tolist() == [5.0]


def test_bin_pairs_of_the_pairs_below_the_lag_equal_all_pairs():
    """Binning only the pairs with d < max_lag (same order) gives the same bins exactly."""
    from commaware.channel.variogram import bin_pairs_numpy, pair_lags_numpy

    q, _, rng = _rand_corr(150, 5.0, 5)
    d, g = pair_lags_numpy(q, rng.standard_normal(150))
    for lag, nb in ((12.0, None), (30.0, 10), (5.0, 3)):
        near = np.flatnonzero(d < lag)
        a = bin_pairs_numpy(d, g, lag, nb)
        b = bin_pairs_numpy(d.take(near), g.take(near), lag, nb)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)


def test_full_corr_from_condensed_pairs_equals_cdist():
    """R_beta built by fit_fast from the variogram's condensed distances (upper triangle, row by row)
    equals exp(-cdist/beta) there, with a unit diagonal and a zero strict lower triangle."""
    from scipy.spatial.distance import pdist

    from commaware.channel.fit_base import exp_corr, pairwise_distances
    from commaware.channel.kernels import corr_upper_from_pairs

    q, _, _ = _rand_corr(130, 5.0, 6)
    Ru = corr_upper_from_pairs(pdist(q), 130, 5.0)
    ref = exp_corr(pairwise_distances(q), 5.0)
    iu = np.triu_indices(130)
    np.testing.assert_allclose(Ru[iu], ref[iu], rtol=3e-16 * 40, atol=0)
    assert np.array_equal(np.diag(Ru), np.ones(130))
    assert not np.any(np.tril(Ru, -1))


# ----------------------------------------------------------------- exact covariance of Lemma 1's theta_PL


def _lattice_sample(half_m, step, m, seed):
    g = np.arange(-half_m, half_m + 1e-9, step)
    X, Y = np.meshgrid(g, g)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    pts = pts[np.linalg.norm(pts, axis=1) >= 1.0]
    return pts[np.random.default_rng(seed).choice(len(pts), m, replace=False)]


def test_path_loss_covariance_lattice_fft_equals_dense():
    from commaware.channel.fit import path_loss_fit_covariance

    p = ChannelParams(alpha_db=35.0, n_pl=2.3, xi2_db=11.7, beta_m=1.2, rho2_db=10.0)
    q = _lattice_sample(12.0, 0.4, 900, 3)
    dense = path_loss_fit_covariance(q, (0.0, 0.0), p)
    fft = path_loss_fit_covariance(q, (0.0, 0.0), p, lattice_step_m=0.4)
    assert np.allclose(dense, fft, rtol=1e-9, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(dense) > 0)
    # no shadowing: the ordinary rho² (H^T H)^-1
    white = dataclasses.replace(p, xi2_db=0.0)
    H = design_matrix(link_distances(q, np.zeros(2)))
    assert np.allclose(path_loss_fit_covariance(q, (0.0, 0.0), white), p.rho2_db * np.linalg.inv(H.T @ H))


def test_path_loss_covariance_matches_monte_carlo_spread():
    """The closed form against the spread of the actual least-squares fits over 800 exact draws."""
    from commaware.channel.fit import path_loss_fit_covariance
    from commaware.channel.simulate import simulate_at_points

    p = ChannelParams(alpha_db=35.0, n_pl=2.3, xi2_db=11.7, beta_m=3.0, rho2_db=5.0)
    q = _lattice_sample(15.0, 0.5, 250, 4)
    V = path_loss_fit_covariance(q, (0.0, 0.0), p)
    rng = np.random.default_rng(11)
    n_hat = []
    for k in range(800):
        y = simulate_at_points(p, q, (0.0, 0.0), rng, multipath="lognormal")["total_db"]
        n_hat.append(fit_path_loss(LinkSamples(q, y, np.zeros(2), "mc"))[1])
    n_hat = np.asarray(n_hat)
    assert abs(n_hat.mean() - p.n_pl) < 4 * math.sqrt(V[1, 1] / len(n_hat))  # unbiased
    # sample variance / true variance ~ chi²_799 / 799: sd 0.05, allow 4 sd
    assert n_hat.var(ddof=1) / V[1, 1] == pytest.approx(1.0, abs=0.2)


def test_path_loss_covariance_infill_does_not_resolve_n_pl():
    """4x the samples in the same workspace barely shrink SE(n̂) (shadowing-limited); 4x the area does."""
    from commaware.channel.fit import path_loss_fit_covariance

    p = ChannelParams(alpha_db=35.21, n_pl=2.32, xi2_db=11.68, beta_m=1.2, rho2_db=9.99)
    se = lambda half, m: math.sqrt(path_loss_fit_covariance(  # noqa: E731
        _lattice_sample(half, 0.4, m, 5), (0.0, 0.0), p, lattice_step_m=0.4)[1, 1])
    small, dense, wide = se(20.0, 1000), se(20.0, 4000), se(40.0, 4000)
    assert dense > 0.85 * small  # infill: far from the 1/2 of independent samples
    assert wide < 0.65 * dense   # increasing domain


def test_path_loss_covariance_bad_input():
    from commaware.channel.fit import path_loss_fit_covariance

    p = ChannelParams(alpha_db=35.0, n_pl=2.3, xi2_db=11.7, beta_m=1.2, rho2_db=10.0)
    ring = np.column_stack([5 * np.cos(np.linspace(0, 6, 20)), 5 * np.sin(np.linspace(0, 6, 20))])
    with pytest.raises(ValueError, match="same distance"):
        path_loss_fit_covariance(ring, (0.0, 0.0), p)
    with pytest.raises(ValueError, match="not on a lattice"):
        path_loss_fit_covariance(_lattice_sample(5.0, 0.4, 50, 1) + 0.1 * np.random.default_rng(0).random((50, 2)),
                                 (0.0, 0.0), p, lattice_step_m=0.4)
    with pytest.raises(ValueError, match="finite"):
        path_loss_fit_covariance(np.array([[1.0, np.nan], [2.0, 2.0], [3.0, 1.0]]), (0.0, 0.0), p)
    with pytest.raises(ValueError, match="lattice_step_m"):
        path_loss_fit_covariance(_lattice_sample(5.0, 0.4, 50, 1), (0.0, 0.0), p, lattice_step_m=-1.0)


def test_lemma1_recovers_n_pl_within_0p1_on_increasing_domain():
    """The issue's recovery point, per seed: Fig. 3.8 parameters on the claim design of
    config/config.yaml (150 x 150 m, 10 % of a 0.4 m grid, ~14,000 samples), where the exact SE of
    n̂_PL is ~0.035, so ±0.1 is a ~3-sigma statement; xi² and beta within 25 % on average."""
    from commaware.channel.fit import path_loss_fit_covariance

    p = ChannelParams(alpha_db=35.21, n_pl=2.32, xi2_db=11.68, beta_m=1.2, rho2_db=9.99)
    g = make_grid(-75.0, 75.0, -75.0, 75.0, 0.4)
    errs, xi_rel, beta_rel = [], [], []
    for seed in range(3):
        rng = np.random.default_rng([2016, seed])
        f = simulate_channel(p, g, (0.0, 0.0), rng, multipath="lognormal")
        s, _ = sample_field(f, 0.1, rng)
        se = math.sqrt(path_loss_fit_covariance(s.q, s.q_b, p, lattice_step_m=0.4)[1, 1])
        assert se < 0.04
        est = fit_lemma1(s).params
        errs.append(abs(est.n_pl - p.n_pl))
        xi_rel.append(abs(est.xi2_db / p.xi2_db - 1))
        beta_rel.append(abs(est.beta_m / p.beta_m - 1))
    assert max(errs) <= 0.1, errs
    assert np.mean(xi_rel) <= 0.25 and np.mean(beta_rel) <= 0.25, (xi_rel, beta_rel)


def test_convergence_is_reported_not_typed_in(campaigns):
    """issue 12 point 9: ``converged`` is the solver's own outcome, for Lemma 1 and the fast fit."""
    s = campaigns[0]
    lem = fit_lemma1(s).diagnostics
    assert lem["normal_equations_rel_residual"] < 1e-10
    assert lem["converged"] is (lem["normal_equations_rel_residual"] < 1e-8)
    for sub in (s.subset(np.arange(60)), s.subset(np.arange(400))):
        d = fit_fast(sub).diagnostics
        assert d["tau_search"] in ("parabolic", "bound", "grid")
        assert d["converged"] is (d["tau_search"] in ("parabolic", "bound") and math.isfinite(d["objective"]))
        if d["tau_search"] == "bound":
            assert d["tau_at_lower_bound"] or d["tau_at_upper_bound"]


def test_fast_fit_at_the_tau_bound_is_labelled_bound():
    """A field without any nugget (no multipath, smooth shadowing): the REML optimum of tau sits at
    the lower end of the search interval, and the fit says so instead of claiming an interior optimum."""
    rng = np.random.default_rng(3)
    q = rng.uniform(0, 40, size=(80, 2))
    d = np.linalg.norm(q[:, None] - q[None], axis=-1)
    L = np.linalg.cholesky(9.0 * np.exp(-d / 15.0) + 1e-10 * np.eye(80))
    y = 40.0 - 20.0 * np.log10(np.maximum(np.linalg.norm(q - [-5.0, 20.0], axis=1), 1.0)) + L @ rng.standard_normal(80)
    diag = fit_fast(LinkSamples(q=q, y_db=y, q_b=np.array([-5.0, 20.0]))).diagnostics
    assert diag["tau_search"] == "bound" and diag["tau_at_lower_bound"], diag["tau"]
    assert diag["converged"]
