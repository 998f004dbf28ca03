"""Compiled inner loops of the fast estimator (:func:`fast_fit.fit_fast`), by numba.

At the sizes users have (m = 50-2,000 samples per link) the fast estimator's arithmetic is small
and its cost was mostly Python and numpy call overhead: four stacked LAPACK calls per tau grid,
a dozen small numpy reductions per evaluation of the REML objective, a few hundred numpy calls per
fit.  These kernels do the same arithmetic in one compiled call each:

* :func:`tau_search` — the whole 1-D REML search over log tau of step 2 of ``fit_fast``
  (coarse grid, fine grid, two parabolic steps), each evaluation an LDL^T factorisation and
  solve of the tridiagonal (or diagonal) T + tau I with the recurrences of LAPACK dpttrf /
  dptts2, the GLS drift and the profiled objective of :meth:`spectral_reml.SpectralReml._finish`;
* :func:`link_design` — H_Q of Lemma 1, and :func:`fit_setup` — with the diameter and the OLS residuals;
* :func:`pair_lags` — every pair's distance and semivariance (scipy's pdist order);
* :func:`bin_pairs` — the equal-width lag bins of :func:`variogram.bin_pairs_numpy`;
* :func:`variogram_grid_fit` — the two-stage log-beta grid search of the variogram's 2x2
  weighted least squares (:func:`variogram.variogram_wls_sse`), :func:`variogram_fit` — with the
  Cressie reweighting, and :func:`variogram_passes` — both variogram passes of fit_fast (bins,
  fit, bins, fit) in one call,

and re-exports those of its two companion modules: :mod:`.block_kernels` (the REML blocks:
:func:`spatial_blocks`, :func:`tridiagonalize`, ...) and :mod:`.exp_kernels` (the vectorised exp,
:func:`corr_upper_from_pairs`, :func:`exp_cov`).  The predictor's linear algebra (L^-1, forward
substitution, the variance terms) is in :mod:`.linalg_kernels`; :func:`warm_up` compiles all four.

The numpy / LAPACK implementations stay in :mod:`.spectral_reml` and :mod:`.variogram`; the tests
check that both give the same numbers (to round-off: sums run in a different order).  Compiled
on first use and cached next to the modules (``cache=True``); fastmath at most as "contract" (fused
multiply-adds) and, in the tridiagonalisation and the predictor's sums, "reassoc" (sums in vector
lanes), so results are the same on every run of one machine.  :func:`warm_up` compiles them all before a timing loop.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import linalg_kernels
from .block_kernels import gather_upper, spatial_blocks, tridiagonalize, tridiagonalize_blocks
from .exp_kernels import corr_upper_from_pairs, exp_cov, exp_neg

__all__ = ["warm_up", "tau_search", "link_design", "fit_setup", "pair_lags", "corr_upper_from_pairs", "bin_pairs", "variogram_grid_fit",
           "variogram_fit", "variogram_passes", "spatial_blocks", "gather_upper", "tridiagonalize", "tridiagonalize_blocks", "exp_cov", "exp_neg", "TAU_SEARCH_STATUS"]

#: status codes of :func:`tau_search` -> the ``tau_search`` diagnostic of fit_fast.
TAU_SEARCH_STATUS = {0: "grid", 1: "bound", 2: "parabolic"}

# error_model="numpy": float division by zero gives inf / nan as in numpy (no ZeroDivisionError)
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


#: pivots multiplied before one log is taken (log|T + tau I| = sum of log pivots): each pivot lies in
#: [tau, lambda_max + tau] ⊂ [1e-6, m + 1e3] here, so a product of 16 stays far inside double range
#: (1e-96 .. 1e60 for m <= 5,000), and a scalar log per pivot cost more than the recurrences
_LOG_CHUNK = 16


@_jit
def _objectives(D, E, Z, taus, dof, out):
    """REML objective and (theta0, theta1, s2) at every tau of ``taus`` (K,), the K systems run
    side by side (the loops over tau are innermost, so the recurrences of K taus vectorise instead
    of waiting on one division chain): per tau one LDL^T of T + tau I (dpttrf), the solve
    X = (T + tau I)^-1 Z (dptts2), the 3 x 3 Gram Z^T X, then ``SpectralReml._finish``.
    Writes out[k] = (obj, th0, th1, s2); obj = inf where T + tau I is not positive definite or the
    profile is invalid (the arithmetic of each tau does not depend on the others)."""
    M = D.shape[0]
    K = taus.shape[0]
    dl = np.empty((M, K))
    el = np.empty((M, K))
    X = np.empty((M, 3, K))
    di = np.empty(K)
    ok = np.ones(K, np.bool_)
    # dpttrf: d_i = D_i + tau - e_{i-1}^2 / d_{i-1}, el_i = e_i / d_i (a non-positive pivot marks the tau)
    for k in range(K):
        di[k] = D[0] + taus[k]
    for i in range(M - 1):
        ei = E[i]
        Dn = D[i + 1]
        dli = dl[i]
        eli = el[i]
        for k in range(K):
            d = di[k]
            ok[k] = ok[k] and d > 0.0
            dli[k] = d
            li = ei / d
            eli[k] = li
            di[k] = (Dn + taus[k]) - li * ei
    for k in range(K):
        ok[k] = ok[k] and di[k] > 0.0
        dl[M - 1, k] = di[k]
    # dptts2: forward L, then D^-1 and backward L^T
    for c in range(3):
        for k in range(K):
            X[0, c, k] = Z[0, c]
    for i in range(1, M):
        elp = el[i - 1]
        for c in range(3):
            z = Z[i, c]
            xp = X[i - 1, c]
            xi = X[i, c]
            for k in range(K):
                xi[k] = z - xp[k] * elp[k]
    for c in range(3):
        for k in range(K):
            X[M - 1, c, k] = X[M - 1, c, k] / dl[M - 1, k]
    for i in range(M - 2, -1, -1):
        dli = dl[i]
        eli = el[i]
        for c in range(3):
            xn = X[i + 1, c]
            xi = X[i, c]
            for k in range(K):
                xi[k] = xi[k] / dli[k] - xn[k] * eli[k]
    g00 = np.zeros(K)
    b0 = np.zeros(K)
    b1 = np.zeros(K)
    a00 = np.zeros(K)
    a01 = np.zeros(K)
    a11 = np.zeros(K)
    logdet = np.zeros(K)
    prod = np.ones(K)
    for i in range(M):
        z0, z1, z2 = Z[i, 0], Z[i, 1], Z[i, 2]
        x0 = X[i, 0]
        x1 = X[i, 1]
        x2 = X[i, 2]
        dli = dl[i]
        for k in range(K):
            g00[k] += z0 * x0[k]
            b0[k] += z1 * x0[k]
            b1[k] += z2 * x0[k]
            a00[k] += z1 * x1[k]
            a01[k] += z1 * x2[k]
            a11[k] += z2 * x2[k]
            prod[k] *= dli[k]
        if (i + 1) % _LOG_CHUNK == 0 or i == M - 1:
            for k in range(K):
                logdet[k] += math.log(prod[k]) if ok[k] else 0.0
                prod[k] = 1.0
    for k in range(K):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = math.inf, math.nan, math.nan, math.nan
        if not ok[k]:
            continue
        det_a = a00[k] * a11[k] - a01[k] * a01[k]
        if not det_a > 0.0:
            continue
        th0 = (a11[k] * b0[k] - a01[k] * b1[k]) / det_a
        th1 = (a00[k] * b1[k] - a01[k] * b0[k]) / det_a
        S = g00[k] - b0[k] * th0 - b1[k] * th1
        if not S > 0.0:
            continue
        obj = dof * math.log(S) + logdet[k] + math.log(det_a)
        if not math.isfinite(obj):
            continue
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = obj, th0, th1, S / dof


@_jit
def _linspace(a, b, n):
    """np.linspace(a, b, n) with the same arithmetic (i * step + a, last point exactly b)."""
    out = np.empty(n)
    step = (b - a) / (n - 1)
    for i in range(n):
        out[i] = i * step + a
    out[n - 1] = b
    return out


@_jit
def _lin_unit(a, b, n):
    """``variogram._lin``: the unit grid np.linspace(0, 1, n) scaled to [a, b] (last point exactly b)."""
    out = np.empty(n)
    step = 1.0 / (n - 1)
    for i in range(n):
        out[i] = (i * step) * (b - a) + a
    out[n - 1] = b
    return out


@_jit
def tau_search(D, E, Z, dof, lb, ub, n_grid):
    """The REML search over x = log tau in [lb, ub] of ``fit_fast`` (step 2), in one call.

    ``D`` (M,), ``E`` (M,) and ``Z`` (M, 3): the stacked tridiagonal systems of every part (diagonal
    of T, off-diagonal with 0 between parts, Q^T [y, H]); the objective is the sum over the parts
    (one part: exact REML; several: the block-composite REML).  ``dof`` = m - 2.

    Search (the same as before this kernel): ``n_grid`` values of x over [lb, ub]; ``n_grid`` more
    between the neighbours of the best; if the best fine point is interior with finite neighbours
    and the parabola through them is convex, a parabolic step to x1 and the three points
    x1 - h/4, x1, x1 + h/4, then one more parabolic step through those (clipped to [lb, ub]).
    The result is the best of the fine grid and the parabolic points.

    Returns (x, obj, theta0, theta1, s2, n_evaluations, status): status 2 "parabolic", 1 "bound"
    (minimum at an end of the interval), 0 "grid", -1 no finite objective on the coarse grid.
    """
    grid = _linspace(lb, ub, n_grid)
    res0 = np.empty((n_grid, 4))
    _objectives(D, E, Z, np.exp(grid), dof, res0)
    best_j = -1
    best_v = math.inf
    for i in range(n_grid):
        v = res0[i, 0]
        if v < best_v:  # first minimum, as np.argmin
            best_v = v
            best_j = i
    if best_j < 0:
        return math.nan, math.inf, math.nan, math.nan, math.nan, n_grid, -1
    j = best_j
    grid2 = _linspace(grid[max(j - 1, 0)], grid[min(j + 1, n_grid - 1)], n_grid)
    # every evaluation of the fine grid and the parabolic steps: x, obj, theta0, theta1, s2
    xs = np.empty(n_grid + 4)
    res = np.empty((n_grid + 4, 4))
    xs[:n_grid] = grid2
    _objectives(D, E, Z, np.exp(grid2), dof, res[:n_grid])
    n = n_grid
    k = 0
    for i in range(1, n_grid):
        if res[i, 0] < res[k, 0]:
            k = i
    h = grid2[1] - grid2[0]
    at_edge = (k == 0 and j == 0) or (k == n_grid - 1 and j == n_grid - 1)
    status = 1 if (at_edge and math.isfinite(res[k, 0])) else 0
    if 0 < k < n_grid - 1 and math.isfinite(res[k - 1, 0]) and math.isfinite(res[k, 0]) and math.isfinite(res[k + 1, 0]):
        f0, f1, f2 = res[k - 1, 0], res[k, 0], res[k + 1, 0]
        den = f0 - 2.0 * f1 + f2
        if den > 0:
            status = 2
            x1 = grid2[k] + 0.5 * h * (f0 - f2) / den
            h2 = 0.25 * h
            for c in range(3):
                xs[n + c] = min(max(x1 + (c - 1) * h2, lb), ub)
            _objectives(D, E, Z, np.exp(xs[n:n + 3]), dof, res[n:n + 3])
            n += 3
            f0, f1, f2 = res[n - 3, 0], res[n - 2, 0], res[n - 1, 0]
            den = f0 - 2.0 * f1 + f2
            if math.isfinite(den) and den > 0:
                xs[n] = min(max(x1 + 0.5 * h2 * (f0 - f2) / den, lb), ub)
                _objectives(D, E, Z, np.exp(xs[n:n + 1]), dof, res[n:n + 1])
                n += 1
    jj = 0
    for i in range(1, n):
        if res[i, 0] < res[jj, 0]:
            jj = i
    return xs[jj], res[jj, 0], res[jj, 1], res[jj, 2], res[jj, 3], n_grid + n, status


@_jit
def link_design(q, q_b, d_min):
    """H = [1, -10 log10 max(||q_i - q_b||, d_min)] (m, 2): ``fit_base.design_matrix(link_distances(q,
    q_b))`` in one pass (the same libm log10 and sqrt)."""
    m, dim = q.shape
    H = np.empty((m, 2))
    for i in range(m):
        s = 0.0
        for c in range(dim):
            t = q[i, c] - q_b[c]
            s += t * t
        H[i, 0] = 1.0
        H[i, 1] = -10.0 * math.log10(max(math.sqrt(s), d_min))
    return H


@_jit
def fit_setup(q, q_b, y, d_min):
    """Step 1 of fit_fast in one pass: H = :func:`link_design`, the diameter of the bounding box of q
    (``fit_base.bbox_diameter``), the range (lo, hi) of H[:, 1] and the OLS residuals of y on H (Lemma 1's
    path loss, by the closed form on the centred regressor: slope = xc.y / xc.xc, r = y - mean(y) -
    slope xc).  Returns (H, diam, lo, hi, r)."""
    m, dim = q.shape
    H = link_design(q, q_b, d_min)
    ext = 0.0
    for c in range(dim):
        mn = q[0, c]
        mx = mn
        for i in range(1, m):
            v = q[i, c]
            if v < mn:
                mn = v
            if v > mx:
                mx = v
        ext += (mx - mn) * (mx - mn)
    lo = H[0, 1]
    hi = lo
    sx = 0.0
    sy = 0.0
    for i in range(m):
        x = H[i, 1]
        lo = min(lo, x)
        hi = max(hi, x)
        sx += x
        sy += y[i]
    mx = sx / m
    my = sy / m
    sxy = 0.0
    sxx = 0.0
    for i in range(m):
        xc = H[i, 1] - mx
        sxy += xc * y[i]
        sxx += xc * xc
    slope = sxy / sxx
    r = np.empty(m)
    for i in range(m):
        r[i] = y[i] - my - slope * (H[i, 1] - mx)
    return H, math.sqrt(ext), lo, hi, r


@_jit
def pair_lags(q, r):
    """Every unordered pair i < j (scipy's condensed pdist order): distance ||q_i - q_j|| and
    semivariance (r_i - r_j)² / 2.  The coordinates are read transposed and each row's pairs are
    written through slices (no offset arithmetic in the inner loops): the loops over j vectorise,
    2.5x faster than with indices k + j (same arithmetic, same bits)."""
    m, dim = q.shape
    n = m * (m - 1) // 2
    d = np.empty(n)
    g = np.empty(n)
    qt = np.ascontiguousarray(q.T)
    k = 0
    for i in range(m - 1):
        w = m - i - 1
        dd = d[k:k + w]
        gg = g[k:k + w]
        for j in range(w):
            dd[j] = 0.0
        for c in range(dim):
            a = qt[c, i]
            row = qt[c, i + 1:]
            for j in range(w):
                t = a - row[j]
                dd[j] += t * t
        ri = r[i]
        rr = r[i + 1:]
        for j in range(w):
            dd[j] = math.sqrt(dd[j])
            t = ri - rr[j]
            gg[j] = 0.5 * (t * t)
        k += w
    return d, g


@_jit
def bin_pairs(d, g, max_lag, n_bins, pairs_per_bin, min_bins, max_bins):
    """The lag bins of :func:`variogram.bin_pairs_numpy`: bin k = {k w <= d < (k+1) w}, w = max_lag /
    n_bins (n_bins <= 0: about ``pairs_per_bin`` pairs per bin, clipped to [min_bins, max_bins]);
    returns (lags = mean pair distance, gamma = mean semivariance, counts) of the non-empty bins.
    Branch-free over the pairs (their order is random, a branch per pair mispredicts half the time):
    the pairs at or beyond max_lag go to an overflow bin that is dropped, as in numpy's version;
    the sums run in another order than numpy's (four partial histograms), equal to round-off."""
    n = d.shape[0]
    n_in = 0
    for i in range(n):
        n_in += d[i] < max_lag
    if n_bins <= 0:
        n_bins = min(max(n_in // pairs_per_bin, min_bins), max_bins)
    w = max_lag / n_bins
    inv = 1.0 / w
    # four interleaved histograms (pair i -> copy i % 4, summed in a fixed order at the end): far pairs
    # all land in the overflow bin, and a single histogram would serialise on its accumulators
    nb1 = n_bins + 1
    ct4 = np.zeros(4 * nb1)
    sg4 = np.zeros(4 * nb1)
    sd4 = np.zeros(4 * nb1)
    if 8 * n_in < n:
        # few pairs below max_lag (a second pass over a few beta): a branch that skips the others is
        # well predicted and 4x faster; the same sums in the same order (the overflow bin is dropped)
        lim = float(n_bins)
        for i in range(n):
            x = d[i] * inv
            if x < lim:
                k = int(x) + (i & 3) * nb1
                ct4[k] += 1.0
                sg4[k] += g[i]
                sd4[k] += d[i]
    else:
        for i in range(n):
            k = min(int(d[i] * inv), n_bins) + (i & 3) * nb1
            ct4[k] += 1.0
            sg4[k] += g[i]
            sd4[k] += d[i]
    ct = np.empty(n_bins)
    sg = np.empty(n_bins)
    sd = np.empty(n_bins)
    for k in range(n_bins):
        ct[k] = (ct4[k] + ct4[nb1 + k]) + (ct4[2 * nb1 + k] + ct4[3 * nb1 + k])
        sg[k] = (sg4[k] + sg4[nb1 + k]) + (sg4[2 * nb1 + k] + sg4[3 * nb1 + k])
        sd[k] = (sd4[k] + sd4[nb1 + k]) + (sd4[2 * nb1 + k] + sd4[3 * nb1 + k])
    nk = 0
    for k in range(n_bins):
        if ct[k] > 0:
            nk += 1
    lags = np.empty(nk)
    gamma = np.empty(nk)
    counts = np.empty(nk)
    a = 0
    for k in range(n_bins):
        if ct[k] > 0:
            lags[a] = sd[k] / ct[k]
            gamma[a] = sg[k] / ct[k]
            counts[a] = ct[k]
            a += 1
    return lags, gamma, counts


@_jit
def _wls_at(lags, gamma, w, beta, sw, swg, swgg):
    """SSE and (a, b) = (rho², xi²) of the 2x2 WLS at one beta: ``variogram.variogram_wls_sse``
    and ``_variogram_wls_ab`` term by term (interior solution, else the better quadrant edge)."""
    swf = 0.0
    swff = 0.0
    swfg = 0.0
    c = -1.0 / beta
    for k in range(lags.shape[0]):
        f = 1.0 - math.exp(lags[k] * c)
        wf = w[k] * f
        swf += wf
        swff += wf * f
        swfg += wf * gamma[k]
    det = sw * swff - swf * swf
    a = (swff * swg - swf * swfg) / det
    b = (sw * swfg - swf * swg) / det
    r = swfg / swff
    b_a0 = r if (r != r or r > 0.0) else 0.0  # np.maximum(r, 0): NaN stays NaN
    if det > 0 and a >= 0 and b >= 0:
        return swgg - 2 * a * swg - 2 * b * swfg + a * a * sw + 2 * a * b * swf + b * b * swff, a, b
    sse_a0 = swgg - 2 * b_a0 * swfg + b_a0 * b_a0 * swff
    a_b0 = swg / sw
    sse_b0 = swgg - a_b0 * swg
    if sse_a0 <= sse_b0:
        return sse_a0, 0.0, b_a0
    return sse_b0, a_b0, 0.0


@_jit
def _argmin_first(v, n):
    """np.argmin of v[:n]: the first minimum, or the first NaN if there is one."""
    j = 0
    for i in range(n):
        if v[i] != v[i]:
            return i
        if v[i] < v[j]:
            j = i
    return j


@_jit
def variogram_grid_fit(lags, gamma, w, log_lo, log_hi, n_grid):
    """min over beta of the variogram's 2x2 WLS: ``n_grid`` log-spaced betas over [lo, hi], then
    ``n_grid`` between the neighbours of the best (``variogram.fit_variogram``'s search, one
    weighting).  Returns (beta, a, b, sse)."""
    sw = 0.0
    swg = 0.0
    swgg = 0.0
    for k in range(lags.shape[0]):
        wg = w[k] * gamma[k]
        sw += w[k]
        swg += wg
        swgg += wg * gamma[k]
    grid = _lin_unit(log_lo, log_hi, n_grid)
    sse = np.empty(n_grid)
    for i in range(n_grid):
        sse[i] = _wls_at(lags, gamma, w, math.exp(grid[i]), sw, swg, swgg)[0]
    j = _argmin_first(sse, n_grid)
    grid2 = _lin_unit(grid[max(j - 1, 0)], grid[min(j + 1, n_grid - 1)], n_grid)
    aa = np.empty(n_grid)
    bb = np.empty(n_grid)
    betas = np.empty(n_grid)
    for i in range(n_grid):
        betas[i] = math.exp(grid2[i])
        sse[i], aa[i], bb[i] = _wls_at(lags, gamma, w, betas[i], sw, swg, swgg)
    j2 = _argmin_first(sse, n_grid)
    return betas[j2], aa[j2], bb[j2], sse[j2]



@_jit
def variogram_fit(lags, gamma, counts, log_lo, log_hi, n_grid, cressie):
    """``variogram.fit_variogram``: the grid fit with counts weights, and with ``cressie`` one
    reweighting pass (Cressie 1985: w_k = n_k / gamma_model(l_k)², the model floored at 1e-3 of the
    largest gamma) and a second grid fit.  Returns (beta, rho2, xi2, sse)."""
    beta, a, b, sse = variogram_grid_fit(lags, gamma, counts, log_lo, log_hi, n_grid)
    if cressie:
        gmax = -math.inf
        for k in range(gamma.shape[0]):
            gmax = gamma[k] if gamma[k] > gmax else gmax
        floor = 1e-3 * (gmax if gmax > 1e-300 else 1e-300)
        w = np.empty(lags.shape[0])
        for k in range(lags.shape[0]):
            model = a + b * (1.0 - math.exp(-lags[k] / beta))
            model = model if (model != model or model > floor) else floor  # np.maximum: NaN stays NaN
            w[k] = counts[k] / model ** 2
        beta, a, b, sse = variogram_grid_fit(lags, gamma, w, log_lo, log_hi, n_grid)
    return beta, a, b, sse


@_jit
def variogram_passes(d, g, max_lag, diam, log_lo, log_hi, lag_betas, pairs_per_bin, min_bins, max_bins, n_grid, cressie):
    """Step 2 of ``fit_fast`` in one call: the lag bins up to ``max_lag`` (over the whole diameter,
    x (1 + 1e-9), if that leaves fewer than 2 bins), the variogram fit (:func:`variogram_fit`), and
    the second pass over lags up to ``lag_betas`` x beta when that is shorter and gives at least
    ``min_bins`` bins.  Returns (beta, rho2, xi2, sse, max_lag, n_pass, lags, gamma, counts);
    n_pass = 0 if fewer than 2 bins are non-empty (no fit)."""
    lags, gamma, counts = bin_pairs(d, g, max_lag, 0, pairs_per_bin, min_bins, max_bins)
    if lags.shape[0] < 2:  # tiny samples: every pair, over the whole diameter
        max_lag = diam * (1.0 + 1e-9)
        lags, gamma, counts = bin_pairs(d, g, max_lag, 0, pairs_per_bin, min_bins, max_bins)
    if lags.shape[0] < 2:
        return math.nan, math.nan, math.nan, math.nan, max_lag, 0, lags, gamma, counts
    beta, a, b, sse = variogram_fit(lags, gamma, counts, log_lo, log_hi, n_grid, cressie)
    n_pass = 1
    if lag_betas * beta < max_lag:
        # second pass: the exponential variogram is informative over a few beta only (it is at
        # 1 - e^-4 = 98 % of its sill at 4 beta); far lags only add noise and coarsen the bins
        lag2 = lag_betas * beta
        l2, g2, c2 = bin_pairs(d, g, lag2, 0, pairs_per_bin, min_bins, max_bins)
        if l2.shape[0] >= min_bins:
            max_lag = lag2
            lags, gamma, counts = l2, g2, c2
            beta, a, b, sse = variogram_fit(lags, gamma, counts, log_lo, log_hi, n_grid, cressie)
            n_pass = 2
    return beta, a, b, sse, max_lag, n_pass, lags, gamma, counts


def warm_up() -> None:
    """Compile (or load from the cache) every kernel with the argument types fit_fast and the
    predictor pass, on tiny inputs: a timing loop calls this first, so that no timed run pays the
    compilation (seconds on a fresh checkout) or the loading of the cached code.  Cheap once done."""
    rng = np.random.default_rng(0)
    q = rng.uniform(0.0, 10.0, (8, 2))
    r = rng.standard_normal(8)
    fit_setup(q, np.zeros(2), r, 1.0)
    link_design(q, np.zeros(2), 1.0)
    d, g = pair_lags(q, r)
    lags, gamma, counts = bin_pairs(d, g, 0.5 * float(d.max()), 0, 3, 3, 25)
    variogram_grid_fit(lags, gamma, counts, math.log(0.01), math.log(100.0), 8)
    for cressie in (False, True):
        variogram_passes(d, g, 0.5 * float(d.max()), float(d.max()), math.log(0.01), math.log(100.0), 4.0, 3, 3, 25, 8, cressie)
    R = corr_upper_from_pairs(d, 8, 2.0)
    D = np.ascontiguousarray(np.diag(R) + 1.0)
    tau_search(D, np.zeros(8), np.ascontiguousarray(rng.standard_normal((8, 3))), 6.0, math.log(1e-6), math.log(1e3), 8)
    exp_cov(q, q[:3].copy(), 2.0, 1.0)
    exp_neg(-d)
    perm, off = spatial_blocks(np.ascontiguousarray(q[:, :2]), 4)
    gather_upper(R, perm[off[0]:off[1]])
    tridiagonalize(R, perm[off[0]:off[1]], np.column_stack([r, q]))
    tridiagonalize(R, np.arange(8), np.column_stack([r, q]))
    tridiagonalize_blocks(R, perm, off, np.column_stack([r, q]))
    linalg_kernels.warm_up()
