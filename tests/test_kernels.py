"""The compiled kernels of the fast estimator (commaware.channel.kernels) against the numpy / LAPACK
implementations they replace in fit_fast (same search, same arithmetic up to summation order)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from commaware.channel import kernels as K
from commaware.channel import linalg_kernels as LK
from commaware.channel.fit_base import design_matrix, exp_corr, link_distances, pairwise_distances
from commaware.channel.spectral_reml import BlockReml, SpectralReml
from commaware.channel.variogram import (
    FAST_BETA_GRID,
    FAST_MAX_BINS,
    FAST_MIN_BINS,
    FAST_PAIRS_PER_BIN,
    bin_pairs_numpy,
    fit_variogram,
    pair_lags_numpy,
    variogram_wls_sse,
)

LB, UB = math.log(1e-6), math.log(1e3)


def _reference_search(prof, n_grid=8):
    """The numpy search fit_fast ran before the kernel (coarse grid, fine grid, two parabolic steps)."""
    grid = np.linspace(LB, UB, n_grid)
    vals = prof.grid(grid)[0]
    j = int(np.argmin(vals))
    grid2 = np.linspace(grid[max(j - 1, 0)], grid[min(j + 1, n_grid - 1)], n_grid)
    evals = [(grid2, *prof.grid(grid2))]
    vals2 = evals[0][1]
    k = int(np.argmin(vals2))
    h = grid2[1] - grid2[0]
    if 0 < k < n_grid - 1 and np.all(np.isfinite(vals2[k - 1 : k + 2])):
        f0, f1, f2 = vals2[k - 1 : k + 2]
        den = f0 - 2 * f1 + f2
        if den > 0:
            x1 = float(grid2[k]) + 0.5 * h * (f0 - f2) / den
            h2 = 0.25 * h
            x3 = np.clip(np.array([x1 - h2, x1, x1 + h2]), LB, UB)
            evals.append((x3, *prof.grid(x3)))
            f0, f1, f2 = evals[-1][1]
            den = f0 - 2 * f1 + f2
            if np.isfinite(den) and den > 0:
                x4 = np.clip(np.array([x1 + 0.5 * h2 * (f0 - f2) / den]), LB, UB)
                evals.append((x4, *prof.grid(x4)))
    xs = np.concatenate([e[0] for e in evals])
    objs = np.concatenate([e[1] for e in evals])
    jj = int(np.argmin(objs))
    theta = np.concatenate([e[2] for e in evals])[jj]
    s2 = np.concatenate([e[3] for e in evals])[jj]
    return xs[jj], objs[jj], theta, s2, grid.size + xs.size


def _link(rng, m):
    q = rng.uniform(0.0, 50.0, (m, 2))
    qb = np.array([-5.0, -5.0])
    y = 50.0 - 20.0 * np.log10(link_distances(q, qb)) + 3.0 * rng.standard_normal(m)
    return q, y, design_matrix(link_distances(q, qb))


@pytest.mark.parametrize("seed", range(6))
def test_tau_search_matches_the_numpy_search(seed):
    """Same objective (1e-11 relative), same evaluation count; the minimiser agrees to the objective's
    round-off (the parabolic steps amplify ~1e-13 differences of a flat profile)."""
    rng = np.random.default_rng(seed)
    for m in (12, 40, 100, 300):
        q, y, H = _link(rng, m)
        beta = float(rng.uniform(0.5, 20.0))
        R = exp_corr(pairwise_distances(q), beta)
        prof = SpectralReml(R.copy(), y, H, eig=m <= 32) if m <= 128 else BlockReml(q, y, H, beta, 128, R.copy())
        x0, obj0, th0, s20, n0 = _reference_search(prof)
        x, obj, t0, t1, s2, n, status = K.tau_search(*prof.stacked(), float(m - 2), LB, UB, 8)
        assert status in K.TAU_SEARCH_STATUS
        assert n == n0
        assert obj == pytest.approx(obj0, rel=1e-11)
        assert x == pytest.approx(x0, abs=1e-4)
        np.testing.assert_allclose([t0, t1, s2], [*th0, s20], rtol=1e-4)


def test_tau_search_objective_equals_the_lapack_gram():
    """At the returned tau the kernel's objective is SpectralReml.grid's (dpttrf/dpttrs) value."""
    rng = np.random.default_rng(3)
    q, y, H = _link(rng, 90)
    prof = SpectralReml(exp_corr(pairwise_distances(q), 4.0), y, H, eig=False)
    x, obj, t0, t1, s2, _, _ = K.tau_search(*prof.stacked(), 88.0, LB, UB, 8)
    o, th, s = prof.grid(np.array([x]))
    assert obj == pytest.approx(float(o[0]), rel=1e-12)
    np.testing.assert_allclose([t0, t1, s2], [*th[0], s[0]], rtol=1e-10)


def test_tau_search_not_positive_definite_everywhere():
    """A matrix that is not PD at any tau of the grid: status -1 (fit_fast raises ChannelError)."""
    D = np.full(5, -1e6)
    out = K.tau_search(D, np.zeros(5), np.ones((5, 3)), 3.0, LB, UB, 8)
    assert out[-1] == -1 and math.isinf(out[1])


@pytest.mark.parametrize("m", [3, 30, 150])
def test_pair_lags_and_bins_match_numpy(m):
    rng = np.random.default_rng(m)
    q = rng.uniform(0, 30, (m, 3 if m == 30 else 2))
    r = rng.standard_normal(m)
    d0, g0 = pair_lags_numpy(q, r)
    d1, g1 = K.pair_lags(q, r)
    np.testing.assert_allclose(d1, d0, rtol=1e-15, atol=0)
    np.testing.assert_allclose(g1, g0, rtol=1e-14, atol=0)
    for frac in (0.2, 0.5, 1.01):
        lag = frac * float(d0.max())
        a = bin_pairs_numpy(d0, g0, lag, None)
        b = K.bin_pairs(d0, g0, lag, 0, FAST_PAIRS_PER_BIN, FAST_MIN_BINS, FAST_MAX_BINS)
        for u, v in zip(a, b):
            np.testing.assert_allclose(v, u, rtol=1e-12)
    R = K.corr_upper_from_pairs(d0, m, 2.5)
    iu = np.triu_indices(m)
    np.testing.assert_allclose(R[iu], exp_corr(pairwise_distances(q), 2.5)[iu], rtol=1e-14)
    assert not np.any(np.tril(R, -1))


@pytest.mark.parametrize("weights", ["counts", "cressie"])
def test_variogram_fit_matches_numpy(weights):
    """Same SSE, and the compiled beta is a minimiser of the numpy SSE too.  Where the profile is flat
    to round-off (a pure-nugget variogram: every short beta fits alike) the grid point picked can
    differ, and at a tie between the two quadrant edges the split of the sill can; the fit cannot."""
    rng = np.random.default_rng(11)
    for _ in range(40):
        m = int(rng.integers(8, 200))
        q = rng.uniform(0, 40, (m, 2))
        r = rng.standard_normal(m) * rng.uniform(0.5, 4)
        d, g = pair_lags_numpy(q, r)
        lags, gamma, counts = bin_pairs_numpy(d, g, 0.5 * float(d.max()), None)
        if lags.size < 2:
            continue
        lo, hi = 1e-3 * float(d.max()), 10.0 * float(d.max())
        b0, a0, x0, s0 = fit_variogram(lags, gamma, counts, lo, hi, weights)
        b1, a1, x1, s1 = fit_variogram(lags, gamma, counts, lo, hi, weights, compiled=True)
        assert s1 == pytest.approx(s0, rel=1e-9, abs=1e-12)
        if weights == "counts":
            s_at = float(variogram_wls_sse(lags, gamma, counts, np.array([b1]))[0][0])
            assert s_at == pytest.approx(s0, rel=1e-9, abs=1e-12)
            model0 = a0 + x0 * (1 - np.exp(-lags / b0))
            model1 = a1 + x1 * (1 - np.exp(-lags / b1))
            np.testing.assert_allclose(model1, model0, rtol=1e-6, atol=1e-9 * float(gamma.max()))
    assert FAST_BETA_GRID >= 3


def test_vectorised_exp_is_within_about_one_ulp_of_libm():
    """exp_neg against np.exp on [-708, 0] (and the Cody-Waite interval), 0 below -708."""
    rng = np.random.default_rng(5)
    for x in (-rng.uniform(0.0, 708.0, 200_000), rng.uniform(-0.35, 0.0, 50_000), np.array([0.0, -1e-300, -708.0])):
        got, ref = K.exp_neg(x), np.exp(x)
        assert np.max(np.abs(got - ref) / ref) <= 2.5 * np.finfo(float).eps
    assert np.array_equal(K.exp_neg(np.array([-708.5, -1e4, -np.inf])), np.zeros(3))


def test_exp_cov_matches_cdist_and_exp():
    from scipy.spatial.distance import cdist

    rng = np.random.default_rng(6)
    for dim in (2, 3):
        a, b = rng.uniform(0, 500, (300, dim)), rng.uniform(0, 500, (70, dim))
        ref = 9.0 * np.exp(-cdist(a, b) / 12.0)
        got = K.exp_cov(a, b, 12.0, 9.0)
        assert got.flags.c_contiguous and got.shape == (300, 70)
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-300)


def test_warm_up_compiles_every_kernel():
    """After warm_up each kernel has a compiled signature (what a timing loop relies on)."""
    K.warm_up()
    for f in (K.tau_search, K.pair_lags, K.bin_pairs, K.variogram_grid_fit, K.corr_upper_from_pairs, K.exp_cov,
              K.exp_neg, K.spatial_blocks, K.gather_upper, LK.lower_solve,
              LK.uk_variance, LK.tri_inverse_inplace, K.tridiagonalize, K.variogram_fit, K.variogram_passes,
              K.tridiagonalize_blocks, K.fit_setup, K.link_design, LK.loo_scores):
        assert f.signatures, f.__name__


def test_spatial_blocks_kernel_equals_the_numpy_bisection():
    """Same blocks, same order, on random, tied, collinear and 1-D / 3-D positions."""
    from commaware.channel.spectral_reml import spatial_block_indices, spatial_block_indices_reference

    rng = np.random.default_rng(11)
    for trial in range(150):
        m, d = int(rng.integers(1, 700)), int(rng.integers(1, 4))
        q = rng.uniform(0, 50, (m, d))
        if trial % 3 == 0:
            q = np.round(q)  # many ties: the stable sort decides
        if trial % 5 == 0:
            q[:, 0] = 1.0  # no extent along x
        mb = int(rng.integers(1, 200))
        ref, got = spatial_block_indices_reference(q, mb), spatial_block_indices(q, mb)
        assert len(ref) == len(got)
        assert all(np.array_equal(a, b) for a, b in zip(ref, got))
        assert all(b.size <= mb for b in got) and np.array_equal(np.sort(np.concatenate(got)), np.arange(m))


def test_gather_upper_matches_numpy():
    """The gathered block's upper triangle = R[np.ix_(idx, idx)]'s, its strict lower triangle 0."""
    rng = np.random.default_rng(12)
    for n in (1, 2, 3, 17, 90, 128):
        q = rng.uniform(0, 30, (n, 2))
        R = exp_corr(pairwise_distances(q), 6.0)
        idx = np.sort(rng.choice(n, max(1, n // 2), replace=False))
        G = K.gather_upper(np.ascontiguousarray(np.triu(R)), idx)
        assert np.array_equal(G, np.triu(R[np.ix_(idx, idx)]))


def test_loo_scores_match_the_explicit_projection():
    """s_i = |[P Y]_i| / sqrt(P_ii) with P = Φ^-1 - Φ^-1 H (H^T Φ^-1 H)^-1 H^T Φ^-1 formed explicitly,
    from the kernel's one pass over L^-1 (the predictor's arguments: read-only arrays)."""
    rng = np.random.default_rng(14)
    for m in (3, 19, 64, 257):
        X = rng.standard_normal((m, m))
        A = X @ X.T + m * np.eye(m)
        H = np.column_stack([np.ones(m), rng.standard_normal(m)])
        y = rng.standard_normal(m)
        L = np.linalg.cholesky(A)
        Linv = np.tril(np.linalg.inv(L))
        Ai = np.linalg.inv(A)
        G = np.linalg.inv(H.T @ Ai @ H)
        P = Ai - Ai @ H @ G @ H.T @ Ai
        ref = np.abs(P @ y) / np.sqrt(np.diag(P))
        args = [np.ascontiguousarray(Linv.T), np.ascontiguousarray(Linv @ H), Ai @ y, H, G]
        for a in args:
            a.setflags(write=False)
        got, p_min = LK.loo_scores(*args)
        np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-10)
        assert p_min == pytest.approx(np.diag(P).min(), rel=1e-8)


def test_tridiagonalize_blocks_equals_one_call_per_block():
    """The stacked call gives, bit for bit, each block's own tridiagonalisation, with E = 0 at the
    blocks' ends (no coupling between consecutive blocks)."""
    rng = np.random.default_rng(15)
    for m, mb in ((300, 128), (129, 128), (90, 40), (7, 3)):
        q = rng.uniform(0, 30, (m, 2))
        Ru = np.ascontiguousarray(np.triu(exp_corr(pairwise_distances(q), 4.0)))
        Y = rng.standard_normal((m, 3))
        perm, off = K.spatial_blocks(q, mb)
        D, E, Z = K.tridiagonalize_blocks(Ru, perm, off, Y)
        for a, b in zip(off[:-1], off[1:]):
            d, e, z = K.tridiagonalize(Ru, perm[a:b], np.ascontiguousarray(Y[perm[a:b]]))
            assert np.array_equal(D[a:b], d) and np.array_equal(E[a:b], e) and np.array_equal(Z[a:b], z)
            assert E[b - 1] == 0.0


def test_fit_setup_and_link_design_match_numpy():
    """H_Q (design_matrix of link_distances, with the 1 m clip), the bounding-box diameter and the OLS
    residuals of Lemma 1 (lstsq), in 2-D and 3-D and with samples closer than 1 m to q_b."""
    from commaware.channel.fit_base import D_MIN_M, bbox_diameter

    rng = np.random.default_rng(16)
    for m, d in ((5, 2), (200, 2), (50, 3)):
        q = rng.uniform(0, 40, (m, d))
        qb = np.zeros(d)
        q[0] = 0.3  # inside the 1 m clip
        y = rng.standard_normal(m) + 40.0
        H0 = design_matrix(link_distances(q, qb))
        np.testing.assert_allclose(K.link_design(q, qb, D_MIN_M), H0, rtol=1e-15, atol=0)
        H, diam, lo, hi, r = K.fit_setup(q, qb, y, D_MIN_M)
        np.testing.assert_allclose(H, H0, rtol=1e-15, atol=0)
        assert diam == pytest.approx(bbox_diameter(q), rel=1e-15)
        assert (lo, hi) == (H0[:, 1].min(), H0[:, 1].max())
        theta, *_ = np.linalg.lstsq(H0, y, rcond=None)
        np.testing.assert_allclose(r, y - H0 @ theta, rtol=0, atol=1e-10)


def test_lower_solve_and_uk_variance_match_lapack_and_numpy():
    """L^-1 B against LAPACK dtrtrs; the refined predictors' variance scale * (max(chi2 -
    ||V_j||², 0) + r^T Ainv r), r = hq_j - (L^-1 H)^T V_j, against numpy (with points clipped at 0)."""
    from scipy.linalg import blas, lapack

    rng = np.random.default_rng(14)
    for m in (1, 2, 40, 333):
        X = rng.standard_normal((m, m))
        L = np.asfortranarray(np.linalg.cholesky(X @ X.T + m * np.eye(m)))
        B = rng.standard_normal((m, 3))
        got = LK.lower_solve(L, B)
        np.testing.assert_allclose(got, lapack.dtrtrs(L, np.asfortranarray(B), lower=1)[0], rtol=1e-12, atol=1e-14)
        Psi = rng.standard_normal((17, m))
        V = blas.dtrmm(1.0, L, np.asfortranarray(Psi.T), lower=1)  # Fortran-ordered (m, 17), as the predictor's
        hw = rng.standard_normal((m, 2))
        hq = rng.standard_normal((17, 2))
        G = rng.standard_normal((2, 2))
        Ainv = G @ G.T + np.eye(2)
        ss = np.einsum("ij,ij->j", V, V)
        chi2 = float(np.median(ss))  # about half the points clipped
        r = hq.T - hw.T @ V
        ref = 1.7 * (np.maximum(chi2 - ss, 0.0) + np.einsum("ic,ic->c", r, Ainv @ r))
        got = LK.uk_variance(V.T, hw, hq, Ainv, chi2, 1.7)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("n", [1, 2, 3, 17, 80, 128])
def test_tridiagonalize_equals_dsytrd_and_dormqr(n):
    """The compiled tridiagonalisation, on a block gathered from a larger upper-triangle matrix, is
    a similarity of the block: the same eigenvalues as LAPACK's dsytrd, and the same
    Z^T (T + tau I)^-1 Z and log|T + tau I| as the block itself (T's entries agree with dsytrd's only
    to the conditioning of the reduction, ~1e-10 here where subdiagonals are small); the REML path
    built on it matches the LAPACK path's objective."""
    rng = np.random.default_rng(n)
    N = n + 7
    q = rng.uniform(0, 30, (N, 2))
    R = exp_corr(pairwise_distances(q), 5.0)
    idx = np.sort(rng.choice(N, n, replace=False))
    Y = rng.standard_normal((n, 3))
    d, e, Z = K.tridiagonalize(np.ascontiguousarray(np.triu(R)), idx, Y)
    assert e[-1] == 0.0 and Z.flags.c_contiguous
    S = R[np.ix_(idx, idx)]
    T = np.diag(d) + np.diag(e[:-1], 1) + np.diag(e[:-1], -1)
    np.testing.assert_allclose(np.linalg.eigvalsh(T), np.linalg.eigvalsh(S), rtol=0, atol=1e-12 * n)
    for tau in (1e-3, 0.1, 10.0):
        G = Z.T @ np.linalg.solve(T + tau * np.eye(n), Z)
        G0 = Y.T @ np.linalg.solve(S + tau * np.eye(n), Y)
        np.testing.assert_allclose(G, G0, rtol=1e-9, atol=1e-9 * np.abs(G0).max())
        assert np.linalg.slogdet(T + tau * np.eye(n))[1] == pytest.approx(np.linalg.slogdet(S + tau * np.eye(n))[1], abs=1e-9 * n)
    if n >= 3:
        q2, y2, H2 = _link(rng, 60)
        R2 = exp_corr(pairwise_distances(q2), 6.0)
        a = SpectralReml(R2, y2, H2, eig=False)
        b = SpectralReml(R2.copy(), y2, H2, eig=False, compiled=False)
        grid = np.linspace(LB, UB, 9)
        np.testing.assert_allclose(a.grid(grid)[0], b.grid(grid)[0], rtol=1e-11)
