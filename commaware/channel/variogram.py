"""The variogram fit of the fast estimator (step 1 of :func:`fast_fit.fit_fast`): beta of the
exponential correlation xi² exp(-l/beta) of (2.1) from the binned empirical (Matheron)
semivariogram of the OLS residuals, gammâ_k = sum (r_i - r_j)² / (2 n_k), fitted by weighted least
squares to gamma(l) = rho² + xi² (1 - exp(-l/beta)) — linear in (rho², xi²) for fixed beta, so the
fit is a closed-form 2x2 WLS per beta on a log grid of betas.

fit_fast runs the pair, bin and fit steps compiled (:func:`kernels.variogram_passes`; one fit is
:func:`fit_variogram` with ``compiled=True``); the numpy functions here are their reference implementations
(tests/test_kernels.py checks that both agree).
"""

from __future__ import annotations

import functools
import math

import numpy as np


__all__ = ['FAST_PAIRS_PER_BIN', 'FAST_MIN_BINS', 'FAST_MAX_BINS', 'FAST_BETA_GRID', 'FAST_VARIO_WEIGHTS', 'pair_lags_numpy', 'bin_pairs_numpy', 'binned_semivariogram', 'variogram_wls_sse', 'variogram_wls', 'fit_variogram']

#: fit_fast: variogram bins: about this many pairs per bin, between FAST_MIN_BINS and FAST_MAX_BINS.
FAST_PAIRS_PER_BIN = 30

FAST_MIN_BINS = 3

FAST_MAX_BINS = 25

#: fit_fast: beta grid of the variogram fit (log-spaced over [1e-3, 10] x diameter, then a local
#: grid of the same size between the neighbours of the best point).
FAST_BETA_GRID = 40

#: variogram weightings accepted by fit_fast.
FAST_VARIO_WEIGHTS = ("cressie", "counts")


#: pair_lags_numpy: up to this many samples the pairs come from cached upper-triangle indices (numpy
#: only; scipy's pdist costs ~0.05 ms of argument handling per call, most of the whole pair
#: computation at small m; measured break-even ~50 samples); above, from pdist.  Same pairs, same
#: order, same values.
PAIR_INDEX_MAX_M = 48


@functools.lru_cache(maxsize=16)
def _triu_pairs(m: int) -> tuple[np.ndarray, np.ndarray]:
    i, j = np.triu_indices(m, 1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def pair_lags_numpy(q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every unordered pair i < j: distance d_ij and semivariance (r_i - r_j)² / 2 (condensed
    order of scipy's pdist; O(m²) memory m(m-1)/2, no Python loop)."""
    m = q.shape[0]
    if m <= PAIR_INDEX_MAX_M:
        i, j = _triu_pairs(m)
        diff = q.take(i, axis=0)
        diff -= q.take(j, axis=0)
        diff *= diff
        dr = r.take(i) - r.take(j)
        dr *= dr
        dr *= 0.5
        return np.sqrt(diff.sum(axis=1)), dr
    from scipy.spatial.distance import pdist

    return pdist(q), 0.5 * pdist(r[:, None], "sqeuclidean")


def bin_pairs_numpy(d: np.ndarray, g: np.ndarray, max_lag: float, n_bins: int | None):
    """Bin the pairs: bin k = {k w <= d < (k+1) w}, k < n_bins, w = max_lag / n_bins (so only
    d < max_lag is used); returns (lags = mean pair distance, gamma = mean semivariance, counts)
    of the non-empty bins.
    n_bins=None: about FAST_PAIRS_PER_BIN pairs per bin, clipped to [FAST_MIN_BINS, FAST_MAX_BINS]."""
    if n_bins is None:
        n_in = int(np.count_nonzero(d < max_lag))
        n_bins = int(np.clip(n_in // FAST_PAIRS_PER_BIN, FAST_MIN_BINS, FAST_MAX_BINS))
    w = max_lag / n_bins
    # bin index, d >= max_lag -> the overflow bin n_bins (dropped)
    k = np.minimum((d * (1.0 / w)).astype(np.int64), n_bins)
    ct = np.bincount(k, minlength=n_bins + 1)[:n_bins].astype(float)
    sg = np.bincount(k, weights=g, minlength=n_bins + 1)[:n_bins]
    sd = np.bincount(k, weights=d, minlength=n_bins + 1)[:n_bins]
    ok = ct > 0
    return sd[ok] / ct[ok], sg[ok] / ct[ok], ct[ok]


def binned_semivariogram(q: np.ndarray, r: np.ndarray, max_lag: float, n_bins: int | None):
    """Binned Matheron semivariogram of the residuals r over unordered pairs i < j, exactly.

    gamma_k = sum_{pairs in bin k} (r_i - r_j)² / (2 n_k), bin k = {k w <= d_ij < (k+1) w},
    k < n_bins (d_ij < max_lag), lag l_k = mean pair distance of the bin (:func:`pair_lags_numpy`,
    :func:`bin_pairs_numpy`).  Returns (lags, gamma, counts) of the non-empty bins.
    """
    d, g = pair_lags_numpy(q, r)
    return bin_pairs_numpy(d, g, max_lag, n_bins)


def variogram_wls_sse(lags, gamma, w, betas):
    """SSE of :func:`variogram_wls` at every beta, plus what :func:`_variogram_wls_ab` needs to
    recover (a, b) at one index.

    For every beta: min over a, b >= 0 of sum_k w_k (gamma_k - a - b (1 - exp(-l_k/beta)))².

    The exponential-plus-nugget semivariogram gamma(l) = rho² + xi² (1 - exp(-l/beta)) is
    linear in (a, b) = (rho², xi²) for fixed beta: closed-form 2x2 weighted normal equations,
    vectorised over the beta grid.  The LS problem is convex, so when the unconstrained
    solution has a < 0 or b < 0 the constrained optimum lies on an edge of the quadrant: the
    better of a = 0, b = max(<wFg>/<wFF>, 0) (pure exponential) and b = 0, a = <wg>/<w>
    (pure nugget).  Returns (sse (n_beta,), aux) — aux for :func:`_variogram_wls_ab`.
    """
    with np.errstate(all="ignore"):
        return _variogram_wls_sse_raw(lags, gamma, w, betas)


def _variogram_wls_sse_raw(lags, gamma, w, betas):
    """:func:`variogram_wls_sse` without its np.errstate (the caller holds one)."""
    F = 1.0 - np.exp(lags[None, :] * (-1.0 / betas[:, None]))  # (n_beta, n_bins)
    wg = w * gamma
    sw, swg, swgg = float(w.sum()), float(wg.sum()), float(wg @ gamma)
    swf = F @ w
    swff = (F * F) @ w
    swfg = F @ wg
    det = sw * swff - swf * swf
    a = (swff * swg - swf * swfg) / det
    b = (sw * swfg - swf * swg) / det
    b_a0 = np.maximum(swfg / swff, 0.0)
    interior = (det > 0) & (a >= 0) & (b >= 0)
    # the interior SSE is only kept where `interior` holds, so a and b need no zeroing first
    sse_in = swgg - 2 * a * swg - 2 * b * swfg + a * a * sw + 2 * a * b * swf + b * b * swff
    sse_a0 = swgg - 2 * b_a0 * swfg + b_a0 * b_a0 * swff  # a = 0 edge
    a_b0 = swg / sw
    sse_b0 = swgg - a_b0 * swg  # b = 0 edge (pure nugget)
    edge_a0 = sse_a0 <= sse_b0
    sse = np.where(interior, sse_in, np.where(edge_a0, sse_a0, sse_b0))
    return sse, (a, b, interior, edge_a0, b_a0, a_b0)


def _variogram_wls_ab(aux, j: int) -> tuple[float, float]:
    """(a, b) = (rho², xi²) of :func:`variogram_wls` at grid index j only (the optimum branch:
    interior, a = 0 edge or b = 0 edge), without building the whole vectors."""
    a, b, interior, edge_a0, b_a0, a_b0 = aux
    if interior[j]:
        return float(a[j]), float(b[j])
    if edge_a0[j]:
        return 0.0, float(b_a0[j])
    return float(a_b0), 0.0


def variogram_wls(lags, gamma, w, betas):
    """For every beta: min over a, b >= 0 of sum_k w_k (gamma_k - a - b (1 - exp(-l_k/beta)))².

    The exponential-plus-nugget semivariogram gamma(l) = rho² + xi² (1 - exp(-l/beta)) is
    linear in (a, b) = (rho², xi²) for fixed beta: closed-form 2x2 weighted normal equations,
    vectorised over the beta grid.  The LS problem is convex, so when the unconstrained
    solution has a < 0 or b < 0 the constrained optimum lies on an edge of the quadrant: the
    better of a = 0, b = max(<wFg>/<wFF>, 0) (pure exponential) and b = 0, a = <wg>/<w>
    (pure nugget).  Returns (sse, a, b), each (n_beta,).
    """
    sse, (a, b, interior, edge_a0, b_a0, a_b0) = variogram_wls_sse(lags, gamma, w, betas)
    a = np.where(interior, a, np.where(edge_a0, 0.0, a_b0))
    b = np.where(interior, b, np.where(edge_a0, b_a0, 0.0))
    return sse, a, b


def fit_variogram(lags, gamma, counts, lo, hi, weights, compiled: bool = False):
    """Weighted LS fit of the exponential-plus-nugget variogram: grid search over log beta.

    Returns (beta, rho2, xi2, sse).  ``weights``: "counts" (w_k = n_k) or "cressie"
    (Cressie 1985: w_k = n_k / gamma_model(l_k)², one reweighting pass from the counts fit).
    ``compiled``: the same fit by :func:`kernels.variogram_fit` (what fit_fast runs, inside
    :func:`kernels.variogram_passes`); the numpy search here is its reference.
    """
    grid = _lin(math.log(lo), math.log(hi))
    if compiled:
        from .kernels import variogram_fit

        out = variogram_fit(lags, gamma, counts, float(grid[0]), float(grid[-1]), FAST_BETA_GRID, weights == "cressie")
        return tuple(float(v) for v in out)
    betas = np.exp(grid)

    def search(w):
        s, _ = _variogram_wls_sse_raw(lags, gamma, w, betas)
        j = int(np.argmin(s))
        betas2 = np.exp(_lin(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]))
        s2, aux = _variogram_wls_sse_raw(lags, gamma, w, betas2)
        j2 = int(np.argmin(s2))
        a2, b2 = _variogram_wls_ab(aux, j2)
        return float(betas2[j2]), a2, b2, float(s2[j2])

    with np.errstate(all="ignore"):
        beta, a, b, s = search(counts)
        if weights == "cressie":
            model = a + b * (1.0 - np.exp(-lags / beta))
            floor = 1e-3 * max(float(np.max(gamma)), 1e-300)
            beta, a, b, s = search(counts / np.maximum(model, floor) ** 2)
    return beta, a, b, s


_UNIT_BETA_GRID = np.linspace(0.0, 1.0, FAST_BETA_GRID)


def _lin(a: float, b: float) -> np.ndarray:
    """FAST_BETA_GRID equally spaced values from a to b (both included): np.linspace without its overhead."""
    out = _UNIT_BETA_GRID * (b - a)
    out += a
    out[-1] = b
    return out
