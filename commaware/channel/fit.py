"""Estimation of the channel parameters of (2.1) from a priori samples (ch. 2.1).

Two estimators, same input (:class:`LinkSamples`), same output (:class:`ChannelFit`):

* :func:`fit_lemma1` — the dissertation's Lemma 1, faithfully: least-squares path loss
  theta_PL = (H^T H)^-1 H^T Y, total fading variance chi² = |Y_H|²/m, weighted LS fit of
  ln r̂(l) = ln xi² - l/beta on the acceptable lags L_Q = {l : 0 < r̂(l) < chi²}, and
  rho² = chi² - xi².
* :func:`fit_ml` — a refined estimator of the *same* Gaussian model
  Y = H theta + omega_SH + omega_MP, Cov = xi² exp(-D/beta) + rho² I: restricted (or plain)
  maximum likelihood with the path-loss drift profiled out by generalised least squares,
  started from Lemma 1.
* :func:`fit_fast` — a faster refined estimator of the same model: beta from a weighted LS fit of
  the binned empirical variogram of the OLS residuals, then exact (or block-composite) REML for
  the nugget ratio rho²/xi² at that beta with one spectral factorisation, the drift by GLS
  (:func:`fit_fast_factor` also returns Lemma 2's Cholesky factor).

Conventions shared by the whole channel package (see :func:`link_distances`): the
regressor of the path loss is 10 log10 max(||q - q_b||, D_MIN_M) with D_MIN_M = 1 m, the
reference distance of alpha_PL (the far-field log-distance law (2.1) is not meant for
d < 1 m, and the clip keeps the point q = q_b finite).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import scipy.linalg
import scipy.optimize
from scipy.linalg import lapack
from scipy.spatial.distance import squareform

from .types import ChannelError, ChannelParams, LinkSamples

__all__ = [
    "D_MIN_M",
    "MIN_SAMPLES",
    "ChannelFit",
    "link_distances",
    "design_matrix",
    "fit_path_loss",
    "path_loss_fit_covariance",
    "empirical_correlation",
    "fit_lemma1",
    "fit_ml",
    "fit_fast",
    "fit_fast_factor",
]

#: the closed-form solve of Lemma 1 counts as converged when its normal equations hold to this
#: relative residual (a near-singular 2x2 system is the only way the closed form can fail).
LEMMA1_SOLVE_RTOL = 1e-8
#: distances below this are clipped in the path-loss regressor (m): PL(d < D_MIN_M) = PL(D_MIN_M).
D_MIN_M = 1.0
#: fewest samples any estimator accepts (2 path-loss + 3 covariance parameters).
MIN_SAMPLES = 5
#: default largest lag of the Lemma 1 correlation fit, in units of a first-pass beta estimate.
MAX_LAG_BETAS = 2.0
#: default number of lag bins over [0, max_lag] (bin width = max_lag / DEFAULT_N_BINS).
DEFAULT_N_BINS = 30
#: fit_lemma1's default bins: DEFAULT_N_BINS, fewer for small samples so that a bin holds about
#: TARGET_PAIRS_PER_BIN pairs on average, but never fewer than MIN_BINS.
TARGET_PAIRS_PER_BIN = 20
MIN_BINS = 4
#: sub-bins per default bin of the fine pair histogram used by fit_lemma1's two passes.
FINE_PER_BIN = 64
#: lag bins with fewer pairs than this are ignored by the pilot (e-folding) pass of fit_lemma1.
PILOT_MIN_PAIRS = 30
#: weightings W of the Lemma 1 correlation fit.
LEMMA1_WEIGHTS = ("counts", "inverse_variance", "uniform")
#: lag bins with fewer pairs than this are not used by the Lemma 1 fit.
MIN_PAIRS_PER_BIN = 5
#: above this many samples fit_ml uses the Vecchia likelihood (exact likelihood below).
EXACT_MAX_M = 800
#: default number of conditioning neighbours of the Vecchia likelihood.
VECCHIA_NEIGHBORS = 16
#: size of the deterministic subsample on which fit_ml scans for its start point.
SCAN_M = 600
#: the start scan uses the exact likelihood up to this many samples, Vecchia above.
SCAN_EXACT_MAX_M = 400
#: start-scan grid: number of beta values and the tau = rho²/xi² values.
SCAN_BETAS = 4
SCAN_TAUS = (0.15, 1.0)
#: fit_ml: L-BFGS-B relative objective tolerance (the objective is -2 log L, O(m); 1e-8 of it is
#: far below the 0.01-unit changes that move the estimates).
ML_FTOL = 1e-9


# --------------------------------------------------------------------------- helpers


def _name(samples: LinkSamples) -> str:
    return samples.name or "link"


def link_distances(q: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """||q - q_b|| clipped below at D_MIN_M (m), the distance used in H_Q and H_q of (2.1)-(2.2)."""
    x = np.atleast_2d(np.asarray(q, dtype=float)) - np.asarray(q_b, dtype=float)
    x *= x  # sqrt(sum x²) along rows: what np.linalg.norm(axis=1) computes, without its overhead
    return np.maximum(np.sqrt(np.add.reduce(x, axis=1)), D_MIN_M)


def design_matrix(distances_m: np.ndarray) -> np.ndarray:
    """H = [1, -10 log10 d] of Lemma 1 / Lemma 2 for the given (already clipped) distances, shape (m, 2)."""
    d = np.asarray(distances_m, dtype=float).reshape(-1)
    out = np.empty((d.size, 2))
    out[:, 0] = 1.0
    np.log10(d, out=out[:, 1])
    out[:, 1] *= -10.0
    return out


def _check_samples(samples: LinkSamples, what: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(samples, LinkSamples):
        raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
    if samples.m < MIN_SAMPLES:
        raise ChannelError(
            f"{_name(samples)}: {what} needs at least {MIN_SAMPLES} samples, got {samples.m}"
        )
    H = design_matrix(link_distances(samples.q, samples.q_b))
    dcol = H[:, 1]
    if np.ptp(dcol) <= 1e-9 * max(1.0, float(np.max(np.abs(dcol)))):
        raise ChannelError(
            f"{_name(samples)}: all samples are at the same distance from q_b "
            f"(H_Q = [1, -D_Q] is singular, the path loss (alpha_PL, n_PL) is not identifiable)"
        )
    return H, samples.y_db


def _spatial_setup(samples: LinkSamples, what: str):
    """Design matrix, CNR, name, m, positions and diameter of a link, refusing a single position."""
    H, y = _check_samples(samples, what)
    name = _name(samples)
    diam = _diameter(samples.q)
    if not diam > 0:
        raise ChannelError(f"{name}: all samples at one position, no spatial correlation to fit")
    return H, y, name, samples.m, samples.q, diam


def _diameter(q: np.ndarray) -> float:
    return float(np.linalg.norm(np.ptp(q, axis=0)))


@dataclasses.dataclass(frozen=True)
class ChannelFit:
    """Result of a channel-parameter estimator.

    params: the estimated :class:`ChannelParams`.
    method: "lemma1", "reml", "ml", "reml-vecchia" or "ml-vecchia".
    diagnostics: JSON-serialisable details (numbers, lists, bools, strings): n samples,
        bins used, r̂ per bin, residual statistics, convergence, flags.
    """

    params: ChannelParams
    method: str
    diagnostics: dict


# --------------------------------------------------------------------------- Lemma 1


def fit_path_loss(samples: LinkSamples) -> tuple[float, float, np.ndarray]:
    """Least-squares path loss of Lemma 1: theta_PL = (H^T H)^-1 H^T Y.

    Returns (alpha_db, n_pl, residuals) with residuals Y_H = (I - H (H^T H)^-1 H^T) Y (dB).
    Raises ChannelError (naming the link) for fewer than MIN_SAMPLES samples or when every
    sample is at the same distance from q_b (H_Q singular).
    """
    H, y = _check_samples(samples, "the path-loss fit")
    theta, *_ = np.linalg.lstsq(H, y, rcond=None)
    resid = y - H @ theta
    return float(theta[0]), float(theta[1]), resid


#: largest number of points path_loss_fit_covariance handles with a dense covariance matrix.
COV_DENSE_MAX_M = 6000


def path_loss_fit_covariance(q, q_b, params: ChannelParams, lattice_step_m: float | None = None) -> np.ndarray:
    """Exact 2x2 covariance of Lemma 1's least-squares theta_PL = (H^T H)^-1 H^T Y under (2.1).

    With Y = H theta + omega_SH + omega_MP, Cov(Y) = Sigma = xi² exp(-D/beta) + rho² I, the
    estimate is unbiased and Cov(theta_hat) = (H^T H)^-1 H^T Sigma H (H^T H)^-1 (dB², row/column
    order [alpha_PL,dB, n_PL]); sqrt of entry [1, 1] is the standard error of n̂_PL.  It does not
    shrink like 1/m when samples are added inside a fixed workspace: the shadowing term is set
    by how many decorrelation distances the workspace spans (infill vs increasing domain).

    q: (m, 2) sample positions (m); q_b: transmitter position.  ``lattice_step_m``: when the
    samples are cells of a regular grid of that step (as from :func:`simulate.sample_field`),
    H^T Sigma H is computed exactly by FFT convolution on the grid (any m); otherwise with a dense
    Sigma (m <= COV_DENSE_MAX_M).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[0] < 3 or not np.all(np.isfinite(q)):
        raise ValueError(f"q: expected a finite (m >= 3, dim) array of positions, got shape {q.shape}")
    H = design_matrix(link_distances(q, q_b))
    G = H.T @ H
    if abs(np.linalg.det(G)) < 1e-12 * max(1.0, float(np.trace(G))) ** 2:
        raise ValueError("q: every sample is at the same distance from q_b; n_PL is not identifiable")
    xi2, beta, rho2 = float(params.xi2_db), float(params.beta_m), float(params.rho2_db)
    if lattice_step_m is None:
        if q.shape[0] > COV_DENSE_MAX_M:
            raise ValueError(
                f"q: {q.shape[0]} points exceed COV_DENSE_MAX_M = {COV_DENSE_MAX_M}; pass lattice_step_m "
                "for samples on a regular grid"
            )
        S = rho2 * np.eye(q.shape[0])
        if xi2 > 0 and beta > 0:
            S += xi2 * _exp_corr(_pairwise_distances(q), beta)
        M = H.T @ S @ H
    else:
        import scipy.signal

        step = float(lattice_step_m)
        if not (np.isfinite(step) and step > 0):
            raise ValueError(f"lattice_step_m: must be > 0, got {lattice_step_m}")
        ij = (q - q.min(axis=0)) / step
        idx = np.rint(ij).astype(np.int64)
        if np.max(np.abs(ij - idx)) > 1e-6:
            raise ValueError(f"q: the positions are not on a lattice of step {step} m")
        shape = tuple(int(v) + 1 for v in idx.max(axis=0))
        M = rho2 * G
        if xi2 > 0 and beta > 0:
            # kernel over every lattice offset, then sum_ij h_a,i h_b,j k(q_i - q_j) by convolution
            offs = [np.arange(-(n - 1), n) * step for n in shape]
            mesh = np.meshgrid(*offs, indexing="ij")
            kern = xi2 * _exp_corr(np.sqrt(sum(m * m for m in mesh)), beta)
            cols = []
            for c in range(2):
                a = np.zeros(shape)
                np.add.at(a, tuple(idx.T), H[:, c])
                cols.append(a)
            for r in range(2):
                # (K * a)_i = sum_j a_j k(q_i - q_j): entry i + (n - 1) of the "full" convolution
                full = scipy.signal.fftconvolve(cols[r], kern, mode="full")
                conv = full[tuple(slice(n - 1, 2 * n - 1) for n in shape)]
                for c in range(2):
                    M[r, c] += float(np.sum(conv * cols[c]))
    Gi = np.linalg.inv(G)
    V = Gi @ M @ Gi
    return 0.5 * (V + V.T)


def _pair_sums(q: np.ndarray, r: np.ndarray, width: float, n_bins: int, max_lag: float):
    """Per lag bin k (k w <= d < (k+1) w, d <= max_lag) over unordered pairs i < j: the sums of
    r_i r_j and of d, and the pair count.  Blockwise (memory O(block x m)), no m² arrays."""
    from scipy.spatial.distance import cdist

    m = q.shape[0]
    sp = np.zeros(n_bins + 1)
    sd = np.zeros(n_bins + 1)
    ct = np.zeros(n_bins + 1)
    inv_w = 1.0 / width

    def acc(dd, pp):
        k = (dd * inv_w).astype(np.int64)
        k[(dd > max_lag) | (k > n_bins)] = n_bins
        np.minimum(k, n_bins, out=k)
        sp[:] += np.bincount(k, weights=pp, minlength=n_bins + 1)
        sd[:] += np.bincount(k, weights=dd, minlength=n_bins + 1)
        ct[:] += np.bincount(k, minlength=n_bins + 1)

    block = max(16, min(1024, 1_000_000 // max(m, 1)))
    for a in range(0, m, block):
        b = min(m, a + block)
        if b - a > 1:
            iu = np.triu_indices(b - a, 1)
            acc(cdist(q[a:b], q[a:b])[iu], np.multiply.outer(r[a:b], r[a:b])[iu])
        if b < m:
            acc(cdist(q[a:b], q[b:]).ravel(), np.multiply.outer(r[a:b], r[b:]).ravel())
    return sp[:n_bins], sd[:n_bins], ct[:n_bins]


def _finish(sp, sd, ct):
    keep = ct > 0
    return sd[keep] / ct[keep], sp[keep] / ct[keep], ct[keep].astype(np.int64)


def empirical_correlation(
    q,
    residuals,
    bin_width_m: float | None = None,
    max_lag_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Binned empirical spatial correlation r̂(l) of Lemma 1.

    r̂(l) = sum_{(i,j) in A(l)} [Y_H]_i [Y_H]_j / |A(l)|, over unordered pairs i < j.  The
    dissertation's A(l) collects pairs at exactly distance l (grid data); with continuous
    positions the pairs are binned: bin k holds the pairs with k w <= ||q_i - q_j|| < (k+1) w
    and ||q_i - q_j|| <= max_lag_m, and its lag is the mean pair distance in the bin (exact
    distances, not the bin centre).  Empty bins are dropped.

    Defaults: max_lag_m = half the diameter of the sample bounding box; bin_width_m =
    max_lag_m / DEFAULT_N_BINS.

    Returns (lags_m, r_hat, counts), each (n_bins,).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    r = np.asarray(residuals, dtype=float).reshape(-1)
    if q.shape[0] != r.shape[0]:
        raise ValueError(f"residuals: {r.shape[0]} values for {q.shape[0]} positions")
    if max_lag_m is None:
        max_lag_m = 0.5 * _diameter(q)
    if not (np.isfinite(max_lag_m) and max_lag_m > 0):
        raise ValueError(f"max_lag_m: must be a positive finite distance, got {max_lag_m}")
    if bin_width_m is None:
        bin_width_m = max_lag_m / DEFAULT_N_BINS
    if not (np.isfinite(bin_width_m) and bin_width_m > 0):
        raise ValueError(f"bin_width_m: must be a positive finite distance, got {bin_width_m}")
    n_bins = max(1, int(math.ceil(max_lag_m / bin_width_m - 1e-9)))
    return _finish(*_pair_sums(q, r, float(bin_width_m), n_bins, float(max_lag_m)))


def _lemma1_shadowing(lags, r_hat, counts, chi2, weights, name, prefix=False):
    """WLS of ln r̂(l) on l over L_Q (Lemma 1). Returns (xi2, beta, used_mask, normal-equation residual).

    prefix=True (pilot pass) also drops every lag beyond the first bin with r̂ <= 0.
    """
    acceptable = (r_hat > 0) & (r_hat < chi2) & (lags > 0) & (counts >= MIN_PAIRS_PER_BIN)
    if prefix:
        nonpos = np.flatnonzero(r_hat <= 0)
        if nonpos.size:
            acceptable[nonpos[0]:] = False
    if np.count_nonzero(acceptable) < 2:
        raise ChannelError(
            f"{name}: Lemma 1 needs at least 2 acceptable lags (0 < r̂(l) < chi², >= "
            f"{MIN_PAIRS_PER_BIN} pairs), found {int(np.count_nonzero(acceptable))}: "
            "no measurable spatial correlation"
        )
    l = lags[acceptable]
    s = np.log(r_hat[acceptable])
    if weights == "counts":
        w = counts[acceptable].astype(float)
    elif weights == "uniform":
        w = np.ones_like(l)
    elif weights == "inverse_variance":
        # delta method: Var[ln r̂] ~ Var[r̂] / r² with Var[r̂] ~ (chi⁴ + r²) / |A(l)|
        ra = r_hat[acceptable]
        w = counts[acceptable] * ra**2 / (chi2**2 + ra**2)
    else:
        raise ValueError(f"weights: expected one of {LEMMA1_WEIGHTS}, got {weights!r}")
    J = np.column_stack([np.ones_like(l), -l])
    JW = J * w[:, None]
    A, rhs = J.T @ JW, JW.T @ s
    theta = np.linalg.solve(A, rhs)
    # the closed form has no iterations: what can go wrong is the 2x2 solve itself (near-singular
    # normal equations); its relative residual is the solve's convergence check
    ne_residual = float(np.linalg.norm(A @ theta - rhs) / max(np.linalg.norm(rhs), np.finfo(float).tiny))
    ln_xi2, inv_beta = float(theta[0]), float(theta[1])
    if not inv_beta > 0:
        raise ChannelError(
            f"{name}: Lemma 1 correlation fit gives 1/beta = {inv_beta:.3g} <= 0 "
            "(the empirical correlation does not decay over the lags used)"
        )
    return math.exp(ln_xi2), 1.0 / inv_beta, acceptable, ne_residual


def _efolding_distance(lags, r_hat, counts) -> float | None:
    """Pilot decorrelation distance: the lag where r̂ first falls below r̂(first bin)/e (linear
    interpolation between bins), using bins with >= PILOT_MIN_PAIRS pairs (a pilot must not
    hinge on a noisy near-empty first bin); None if r̂ never falls that low or the first bin is
    not positive."""
    ok = (counts >= PILOT_MIN_PAIRS) & (lags > 0)
    l, r = lags[ok], r_hat[ok]
    if l.size < 2 or not r[0] > 0:
        return None
    target = r[0] / math.e
    below = np.flatnonzero(r <= target)
    if below.size == 0:
        return None
    j = int(below[0])
    if j == 0:
        return float(l[0])
    l0, l1, r0, r1 = l[j - 1], l[j], r[j - 1], r[j]
    return float(l0 + (r0 - target) * (l1 - l0) / (r0 - r1))


def fit_lemma1(
    samples: LinkSamples,
    bin_width_m: float | None = None,
    max_lag_m: float | None = None,
    weights: str = "inverse_variance",
) -> ChannelFit:
    """Lemma 1 (LS estimation of the channel parameters), faithfully.

    1. theta_PL = (H^T H)^-1 H^T Y (:func:`fit_path_loss`), residuals Y_H;
    2. chi² = Y_H^T Y_H / m;
    3. r̂(l) from :func:`empirical_correlation`; L_Q = {l : 0 < r̂(l) < chi²} (bins with fewer
       than MIN_PAIRS_PER_BIN pairs are also left out); theta_SH = [ln xi², 1/beta] =
       (J^T W J)^-1 J^T W ς with J = [1, -l], ς = ln r̂(l) and W "chosen based on the
       assessment of the accuracy of r̂(l)" (Lemma 1): by default (``"inverse_variance"``) the
       delta-method inverse variance of ln r̂, W_ll = |A(l)| r̂(l)² / (chi⁴ + r̂(l)²)
       (Var r̂ ~ (chi⁴ + r²)/|A(l)| for products of Gaussians); ``"counts"`` (W = |A(l)|) and
       ``"uniform"`` (W = I) are available.  With counts alone the many pairs at far lags,
       where ln r̂ is noisiest, dominate the fit (on simulated data: errors of xi² and beta
       2-4x larger), hence the default;
    4. rho² = chi² - xi², clipped at 0 (``diagnostics["rho2_clipped"]``).

    Lag defaults (``max_lag_m=None``): the correlation of the exponential model is informative
    over a few beta, and far lags only add noise (and the positive-r̂ selection of L_Q biases
    them upward), so a pilot pass over half the sample diameter gives beta_1 = the e-folding
    distance of r̂ (first lag where r̂ <= r̂(first bin)/e, interpolated; half the diameter /
    MAX_LAG_BETAS if r̂ never falls that low), and the reported fit uses lags up to
    min(MAX_LAG_BETAS * beta_1, half the diameter) (MAX_LAG_BETAS = 2).  ``bin_width_m=None``
    means max_lag / n_bins in each pass, n_bins = DEFAULT_N_BINS (30), reduced for small samples
    to about one bin per TARGET_PAIRS_PER_BIN (20) pairs in range, at least MIN_BINS (4).
    Both passes are recorded in diagnostics["passes"].  With an explicit ``max_lag_m`` a single pass is made.

    Known bias (inherent to Lemma 1, kept): the LS residuals are orthogonal to the drift, so r̂
    is biased low by roughly the average shadowing covariance over the sampled area; beta and
    xi² come out somewhat small when beta is not small compared with the area.  fit_ml does
    not have this bias.
    """
    t0 = time.perf_counter()
    alpha, n_pl, resid = fit_path_loss(samples)
    name = _name(samples)
    m = samples.m
    chi2 = float(resid @ resid / m)
    if not chi2 > 0:
        raise ChannelError(f"{name}: the path loss explains the samples exactly (chi² = 0)")
    half_diam = 0.5 * _diameter(samples.q)
    if not half_diam > 0:
        raise ChannelError(f"{name}: all samples at one position, no spatial correlation to fit")
    passes = []
    if max_lag_m is None:
        # one pass over the pairs into a fine histogram (FINE_PER_BIN sub-bins per default
        # bin); both passes aggregate whole sub-bins, so their bin edges are multiples of the
        # sub-bin width (half diameter / (DEFAULT_N_BINS * FINE_PER_BIN)).
        n_fine = DEFAULT_N_BINS * FINE_PER_BIN
        w_f = half_diam / n_fine
        sp, sd, ct = _pair_sums(samples.q, resid, w_f, n_fine, half_diam)
        csp = np.concatenate([[0.0], np.cumsum(sp)])
        csd = np.concatenate([[0.0], np.cumsum(sd)])
        cct = np.concatenate([[0.0], np.cumsum(ct)])

        def coarse(width, lag_max):
            g = max(1, int(round(width / w_f)))
            n_use = min(n_fine, int(math.ceil(lag_max / w_f - 1e-9)))
            edges = np.unique(np.concatenate([np.arange(0, n_use, g), [n_use]]))
            return _finish(np.diff(csp[edges]), np.diff(csd[edges]), np.diff(cct[edges])), g * w_f

        def default_width(lag_max):
            n_use = min(n_fine, int(math.ceil(lag_max / w_f - 1e-9)))
            nb = int(np.clip(cct[n_use] // TARGET_PAIRS_PER_BIN, MIN_BINS, DEFAULT_N_BINS))
            return lag_max / nb

        width1 = bin_width_m if bin_width_m is not None else default_width(half_diam)
        (lags, r_hat, counts), w1 = coarse(width1, half_diam)
        beta_1 = _efolding_distance(lags, r_hat, counts)
        if beta_1 is None:
            beta_1 = half_diam / MAX_LAG_BETAS
        passes.append({"max_lag_m": half_diam, "bin_width_m": w1, "beta_m": beta_1, "rule": "e-folding"})
        lag_max = min(MAX_LAG_BETAS * beta_1, half_diam)
        width2 = bin_width_m if bin_width_m is not None else default_width(lag_max)
        (lags, r_hat, counts), bin_w = coarse(width2, lag_max)
        try:
            xi2, beta, used, ne_residual = _lemma1_shadowing(lags, r_hat, counts, chi2, weights, name)
        except ChannelError:
            if lag_max >= half_diam:
                raise
            # too few acceptable lags within 2 beta_1: use the pilot's whole range (recorded)
            passes[-1]["fallback"] = "fewer than 2 acceptable lags within the pilot range; used half the diameter"
            lag_max = half_diam
            (lags, r_hat, counts), bin_w = coarse(width1, lag_max)
            xi2, beta, used, ne_residual = _lemma1_shadowing(lags, r_hat, counts, chi2, weights, name)
    else:
        lag_max = float(max_lag_m)
        bin_w = float(bin_width_m) if bin_width_m is not None else lag_max / DEFAULT_N_BINS
        lags, r_hat, counts = empirical_correlation(samples.q, resid, bin_w, lag_max)
        xi2, beta, used, ne_residual = _lemma1_shadowing(lags, r_hat, counts, chi2, weights, name)
    passes.append({"max_lag_m": lag_max, "bin_width_m": bin_w, "xi2_db": xi2, "beta_m": beta})
    rho2 = chi2 - xi2
    clipped = rho2 < 0
    if clipped:
        rho2 = 0.0
    params = ChannelParams(alpha_db=alpha, n_pl=n_pl, xi2_db=xi2, beta_m=beta, rho2_db=rho2)
    diag = {
        "n_samples": m,
        "chi2_db": chi2,
        "rho2_clipped": bool(clipped),
        "rho2_unclipped_db": float(chi2 - xi2),
        "weights": weights,
        "bin_width_m": float(bin_w),
        "max_lag_m": float(lag_max),
        "passes": passes,
        "lags_m": lags.tolist(),
        "r_hat_db2": r_hat.tolist(),
        "pair_counts": counts.tolist(),
        "lag_used": used.tolist(),
        "n_lags_used": int(np.count_nonzero(used)),
        "residual_mean_db": float(np.mean(resid)),
        "residual_std_db": float(np.std(resid)),
        "residual_max_abs_db": float(np.max(np.abs(resid))),
        "solver": "closed form (least squares + weighted least squares, no iterations)",
        "normal_equations_rel_residual": ne_residual,
        "converged": bool(math.isfinite(ne_residual) and ne_residual < LEMMA1_SOLVE_RTOL),
        "time_s": time.perf_counter() - t0,
    }
    return ChannelFit(params=params, method="lemma1", diagnostics=diag)


# --------------------------------------------------------------------------- likelihood


def _pairwise_distances(q: np.ndarray) -> np.ndarray:
    from scipy.spatial.distance import cdist

    return cdist(q, q)  # exact differences (no |a|² + |b|² - 2ab cancellation for large coordinates)


class _ExactProfile:
    """Profiled (RE)ML objective of Y ~ N(H theta, s² (R_beta + tau I)), exact (one Cholesky).

    s² (= xi²) and theta are profiled out in closed form (GLS), so the objective is a function
    of (log beta, log tau) only, tau = rho²/xi²; its minimiser is that of the full likelihood
    over (log xi², log beta, log rho²).
    """

    def __init__(self, q, y, H, reml):
        self.D = _pairwise_distances(q)
        self.y, self.H, self.reml = y, H, reml
        self.m, self.p = H.shape
        self.R = np.empty_like(self.D)
        self.buf = np.empty_like(self.D)
        self.rhs = np.asfortranarray(np.column_stack([y, H]))

    def solve(self, log_beta, log_tau):
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        R, V = self.R, self.buf
        np.multiply(self.D, -1.0 / beta, out=R)
        np.exp(R, out=R)
        np.copyto(V, R)
        V.flat[:: self.m + 1] += tau
        # V is symmetric: its transpose is the Fortran-ordered array LAPACK factorises in place
        L, info = lapack.dpotrf(V.T, lower=1, overwrite_a=1, clean=0)
        if info != 0:
            return None
        Z, info = lapack.dtrtrs(L, self.rhs, lower=1)
        logdet = 2.0 * float(np.sum(np.log(np.diag(L))))
        return Z, logdet, L

    def terms(self, log_beta, log_tau):
        out = self.solve(log_beta, log_tau)
        if out is None:
            return None
        Z, logdet, _ = out
        return _gls_terms(Z[:, 0], Z[:, 1:], logdet, self.m, self.p, self.reml)

    def value_and_grad(self, log_beta, log_tau):
        """Objective and its exact gradient w.r.t. (log beta, log tau), or None.

        d obj = tr(P dV) - dof/S * ẽ^T dV ẽ (envelope theorem for theta and s²), with
        P = V^-1 - G A^-1 G^T (REML) or V^-1 (ML), G = V^-1 H, A = H^T V^-1 H, ẽ = V^-1 e;
        dV/dlog beta = R o D / beta, dV/dlog tau = tau I.  One extra O(m³) step (V^-1 from the
        Cholesky factor) instead of two more objective evaluations for a finite difference.
        """
        out = self.solve(log_beta, log_tau)
        if out is None:
            return None
        Z, logdet, L = out
        terms = _gls_terms(Z[:, 0], Z[:, 1:], logdet, self.m, self.p, self.reml)
        if terms is None:
            return None
        obj, theta, s2 = terms
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        dof = self.m - self.p if self.reml else self.m
        e_w = Z[:, 0] - Z[:, 1:] @ theta
        S = float(e_w @ e_w)
        et, info = lapack.dtrtrs(L, e_w, lower=1, trans=1)  # ẽ = V^-1 e
        G, info = lapack.dtrtrs(L, np.asfortranarray(Z[:, 1:]), lower=1, trans=1)  # V^-1 H
        Vinv, info = lapack.dpotri(L, lower=1)  # V^-1 in the lower triangle
        if info != 0:
            return None
        K = self.R
        K *= self.D
        K *= 1.0 / beta  # dV/dlog beta, symmetric with zero diagonal (R is recomputed next call)
        # tr(V^-1 K) = 2 sum_{i > j} [V^-1]_ij K_ij  (K_ii = 0); np.tril zeroes the stale upper part
        g_beta = 2.0 * float(np.einsum("ij,ij->", np.tril(Vinv, -1), K)) - dof / S * float(et @ (K @ et))
        g_tau = tau * float(np.sum(np.diag(Vinv))) - dof / S * tau * float(et @ et)
        if self.reml:
            A = Z[:, 1:].T @ Z[:, 1:]
            Ainv = np.linalg.inv(A)
            g_beta -= float(np.sum(Ainv * (G.T @ (K @ G))))
            g_tau -= tau * float(np.sum(Ainv * (G.T @ G)))
        return obj, np.array([g_beta, g_tau])


def _gls_terms(z, Zh, logdet, m, p, reml):
    """GLS on whitened data: returns (objective, theta, s2).

    p = 2 (the path-loss design [1, -10 log10 d]): closed-form 2x2 normal equations
    A theta = Zh^T z, A = Zh^T Zh, log|A| = log(A00 A11 - A01²), S = ||z - Zh theta||²
    (residual formed explicitly, no cancellation); other p: QR.
    """
    if p == 2:
        A00 = float(Zh[:, 0] @ Zh[:, 0])
        A01 = float(Zh[:, 0] @ Zh[:, 1])
        A11 = float(Zh[:, 1] @ Zh[:, 1])
        b0 = float(Zh[:, 0] @ z)
        b1 = float(Zh[:, 1] @ z)
        det = A00 * A11 - A01 * A01
        if not det > 0:
            return None
        theta = np.array([(A11 * b0 - A01 * b1) / det, (A00 * b1 - A01 * b0) / det])
        e = z - Zh @ theta
        log_det_a = math.log(det)
    else:
        Qm, Rm = np.linalg.qr(Zh)
        theta = scipy.linalg.solve_triangular(Rm, Qm.T @ z)
        e = z - Zh @ theta
        log_det_a = 2.0 * float(np.sum(np.log(np.abs(np.diag(Rm)))))
    S = float(e @ e)
    if not S > 0:
        return None
    dof = m - p if reml else m
    obj = dof * math.log(S) + logdet
    if reml:
        obj += log_det_a
    return obj, theta, S / dof


def _batched_cholesky(P: np.ndarray, K: int, L: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factors of a batch of SPD K x K matrices, batch last.

    P holds the lower triangles packed column by column, shape (K(K+1)/2, m): column j
    (rows j..K-1) is P[s_j : s_j + K - j], s_j = j K - j(j-1)/2.  Cholesky-Banachiewicz,
    every step vectorised over the batch; the factor is written into L (K, K, m), whose strict
    upper triangle is never read.  Returns None if a matrix is not positive definite.
    """
    for j in range(K):
        sj = j * K - (j * (j - 1)) // 2
        col = P[sj : sj + K - j]
        if j:
            Lj = L[j, :j]
            s = col[0] - np.einsum("pm,pm->m", Lj, Lj)
        else:
            s = col[0]
        if not np.all(s > 0):
            return None
        dj = np.sqrt(s)
        L[j, j] = dj
        if j + 1 < K:
            if j:
                L[j + 1 :, j] = (col[1:] - np.einsum("ipm,pm->im", L[j + 1 :, :j], Lj)) / dj
            else:
                L[j + 1 :, j] = col[1:] / dj
    return L


def _batched_forward_last(L: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Last row of L^-1 rhs for a batch: L (K, K, m), rhs (K, c, m) -> (c, m)."""
    K = L.shape[0]
    w = np.empty_like(rhs)
    for j in range(K):
        if j:
            w[j] = (rhs[j] - np.einsum("pm,pcm->cm", L[j, :j], w[:j])) / L[j, j]
        else:
            w[j] = rhs[j] / L[j, j]
    return w[K - 1]


def _predecessor_neighbors(qo: np.ndarray, k: int) -> np.ndarray:
    """For each i, the indices of its k nearest points among qo[:i] (-1 padded), exactly.

    Doubling blocks: the points i in [2^j, 2^(j+1)) query a KD-tree of qo[:2^(j+1)] for
    their kq = 3k + 1 nearest points and keep the first k with index < i (exact whenever
    at least k of the kq are predecessors); the rare rows with too few are redone by brute
    force over their predecessors.
    """
    from scipy.spatial import cKDTree

    m = qo.shape[0]
    nbr = np.full((m, k), -1, dtype=np.int64)
    small = min(m, 2 * k + 2)
    for i in range(1, small):  # the first points: all predecessors (at most k)
        d = np.sum((qo[:i] - qo[i]) ** 2, axis=1)
        sel = np.argsort(d, kind="stable")[:k]
        nbr[i, : sel.size] = sel
    lo = small
    while lo < m:
        hi = min(m, 2 * lo)
        tree = cKDTree(qo[:hi])
        kq = min(hi, 3 * k + 1)
        _, idx = tree.query(qo[lo:hi], k=kq)
        idx = np.asarray(idx).reshape(hi - lo, kq)
        rows = np.arange(lo, hi)
        ok = idx < rows[:, None]
        rank = np.cumsum(ok, axis=1)
        take = ok & (rank <= k)
        full = rank[:, -1] >= k
        r_i, c_i = np.nonzero(take & full[:, None])
        nbr[lo + r_i, rank[r_i, c_i] - 1] = idx[r_i, c_i]
        for r in np.flatnonzero(~full):  # fallback: brute force over the predecessors
            i = lo + r
            d = np.sum((qo[:i] - qo[i]) ** 2, axis=1)
            nbr[i] = np.argsort(d, kind="stable")[:k]
        lo = hi
    return nbr


class _VecchiaProfile:
    """Profiled (RE)ML objective with the Vecchia approximation of the likelihood.

    The samples are put in a fixed pseudo-random order (seed 0, deterministic) and each
    sample is conditioned on its k nearest predecessors: p(y) ~ prod_i p(y_i | y_N(i))
    (Vecchia 1988; random orderings are much better than coordinate orderings, Guinness 2018).
    For sample i the (k+1) x (k+1) correlation matrix of [y_N(i), y_i] (plus tau I) is
    factorised, L_i; the last row of L_i^-1 [y_N(i), y_i] is (y_i - b_i^T y_N(i)) / sqrt(d_i),
    i.e. the i-th entry of U y for the sparse inverse Cholesky factor U (U^T U ~ V^-1), and
    [L_i]_{kk}² = d_i is the conditional variance, so log|V| ~ sum log d_i.  The drift and the
    scale are profiled exactly as in the exact case, with H whitened by the same U.  Cost per
    evaluation O(m k³) vectorised over the samples (no m x m matrix); the approximation is exact
    for k >= m - 1.  Padded slots (the first samples have fewer than k predecessors) are
    independent dummies with value 0 and do not change the result.
    """

    def __init__(self, q, y, H, reml, k):
        m = q.shape[0]
        order = np.random.default_rng(0).permutation(m)
        qo = q[order]
        k = int(max(1, min(k, m - 1)))
        nbr = _predecessor_neighbors(qo, k)
        mask = np.concatenate([nbr >= 0, np.ones((m, 1), dtype=bool)], axis=1)  # (m, K), self last
        full = np.concatenate([np.where(nbr >= 0, nbr, 0), np.arange(m)[:, None]], axis=1)
        qn = qo[full]  # (m, K, d)
        K = k + 1
        ii, jj = [], []
        for j in range(K):  # packed lower triangle, column by column
            ii.extend(range(j, K))
            jj.extend([j] * (K - j))
        ii, jj = np.array(ii), np.array(jj)
        D = np.linalg.norm(qn[:, ii, :] - qn[:, jj, :], axis=-1)  # (m, n_tri)
        D = np.where(mask[:, ii] & mask[:, jj], D, np.inf)  # padded slots uncoupled
        D[:, ii == jj] = 0.0
        self.D = np.ascontiguousarray(D.T)  # (n_tri, m)
        self.diag_rows = np.flatnonzero(ii == jj)
        self.K = K
        self.L = np.zeros((K, K, m))
        yo, Ho = y[order], H[order]
        rhs = np.concatenate([yo[:, None], Ho], axis=1)[full]  # (m, K, 1 + p)
        rhs = np.where(mask[:, :, None], rhs, 0.0)
        self.rhs = np.ascontiguousarray(rhs.transpose(1, 2, 0))  # (K, 1 + p, m)
        self.m, self.p = H.shape
        self.k = k
        self.reml = reml

    def terms(self, log_beta, log_tau):
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        C = np.exp(self.D * (-1.0 / beta))
        C[self.diag_rows] += tau
        L = _batched_cholesky(C, self.K, self.L)
        if L is None:
            return None
        w = _batched_forward_last(L, self.rhs)
        dsd = L[-1, -1]
        logdet = 2.0 * float(np.sum(np.log(dsd)))
        return _gls_terms(w[0], w[1:].T, logdet, self.m, self.p, self.reml)


def _make_profile(q, y, H, reml, exact_max_m, k):
    if q.shape[0] > exact_max_m:
        return _VecchiaProfile(q, y, H, reml, k), True
    return _ExactProfile(q, y, H, reml), False


def fit_ml(
    samples: LinkSamples,
    method: str = "reml",
    init: ChannelParams | None = None,
    exact_max_m: int = EXACT_MAX_M,
    vecchia_neighbors: int = VECCHIA_NEIGHBORS,
    maxiter: int = 200,
) -> ChannelFit:
    """Refined estimator: (restricted) maximum likelihood of the Gaussian model of 2.1.

    Model: Y_Q = H_Q theta_PL + omega_SH + omega_MP ~ N(H_Q theta_PL, xi² R_beta + rho² I),
    [R_beta]_ij = exp(-||q_i - q_j||/beta) — exactly the model under which Lemma 2 predicts.

    * theta_PL is profiled out by GLS, theta(beta, tau) = (H^T V^-1 H)^-1 H^T V^-1 Y
      (the LS path loss of Lemma 1 ignores the correlation of the residuals);
    * the scale xi² is profiled out in closed form, xi² = S / (m - 2) (REML) or S / m (ML) with
      S = e^T V^-1 e, V = R_beta + tau I, tau = rho²/xi²; so the search is over
      (log beta, log tau) — the concentrated likelihood, whose optimum is the optimum over
      (log xi², log beta, log rho²);
    * method "reml" (default) adds log|H^T V^-1 H| (restricted likelihood: removes the
      downward bias of xi² caused by estimating the drift); "ml" is the plain likelihood;
    * start: the likelihood can have a spurious local optimum (short beta, no nugget), so
      the start is the best, on a deterministic subsample of at most SCAN_M samples, of the
      Lemma 1 estimate of that subsample, ``init`` (if given) and a SCAN_BETAS x SCAN_TAUS grid
      (beta log-spaced from half the median nearest-neighbour spacing to half the diameter,
      tau in SCAN_TAUS); recorded in diagnostics["start"];
    * optimiser: scipy L-BFGS-B on (log beta, log tau), bounds beta in [1e-3, 10] x sample
      diameter, tau in [1e-6, 1e3]; for m <= exact_max_m the exact likelihood, one Cholesky per
      evaluation, with its analytic gradient (``_ExactProfile.value_and_grad``: V^-1 from the
      same factor; typically ~10 evaluations);
    * for m > exact_max_m the Vecchia approximation (``_VecchiaProfile``: each sample
      conditioned on its ``vecchia_neighbors`` nearest predecessors in a fixed random order)
      replaces the exact likelihood (finite-difference gradient): O(m k³) per evaluation, so a
      3,000-sample link fits in well under a second.  ``method`` is then reported as
      "reml-vecchia" / "ml-vecchia".

    Speed note: the exact path is dense LAPACK; on a shared machine run with
    OPENBLAS_NUM_THREADS=1 (multi-threaded OpenBLAS is 10-100x slower there).

    Diagnostics: start point, optimiser status/iterations/evaluations, objective (-2 log
    profile likelihood up to a constant), whether a bound is active (tau at 1e-6 means
    rho² ~ 0), n samples, time.
    """
    if method not in ("reml", "ml"):
        raise ValueError(f"method: expected 'reml' or 'ml', got {method!r}")
    if not (isinstance(exact_max_m, (int, np.integer)) and exact_max_m >= 0):
        raise ValueError(f"exact_max_m: must be an integer >= 0, got {exact_max_m!r}")
    if not (isinstance(vecchia_neighbors, (int, np.integer)) and vecchia_neighbors >= 1):
        raise ValueError(f"vecchia_neighbors: must be an integer >= 1, got {vecchia_neighbors!r}")
    if init is not None and not isinstance(init, ChannelParams):
        raise TypeError(f"init: expected ChannelParams or None, got {type(init).__name__}")
    t0 = time.perf_counter()
    H, y, name, m, q, diam = _spatial_setup(samples, "the likelihood fit")
    reml = method == "reml"
    lb_beta, ub_beta = math.log(1e-3 * diam), math.log(10.0 * diam)
    lb_tau, ub_tau = math.log(1e-6), math.log(1e3)

    def clip(x):
        return np.array([min(max(x[0], lb_beta), ub_beta), min(max(x[1], lb_tau), ub_tau)])

    # ---- start point: scan on a deterministic subsample
    if m > SCAN_M:
        sub = np.sort(np.random.default_rng(0).permutation(m)[:SCAN_M])
    else:
        sub = np.arange(m)
    sub_samples = samples.subset(sub)
    sprof, _ = _make_profile(q[sub], y[sub], H[sub], reml, SCAN_EXACT_MAX_M, vecchia_neighbors)
    from scipy.spatial import cKDTree

    dnn, _ = cKDTree(q[sub]).query(q[sub], k=2)
    h = float(np.median(dnn[:, 1]))
    h = h if h > 0 else 1e-3 * diam
    cands: list[tuple[str, np.ndarray]] = []
    if init is not None:
        tau_i = init.rho2_db / init.xi2_db if init.xi2_db > 0 else 1.0
        cands.append(("init", clip([math.log(max(init.beta_m, 1e-300)), math.log(max(tau_i, 1e-6))])))
    try:
        lem = fit_lemma1(sub_samples).params
        tau_l = lem.rho2_db / lem.xi2_db
        cands.append(("lemma1", clip([math.log(lem.beta_m), math.log(max(tau_l, 0.02))])))
    except ChannelError as exc:
        lem = None
        lem_error = str(exc)
    for b in np.geomspace(0.5 * h, 0.5 * diam, SCAN_BETAS):
        for t in SCAN_TAUS:
            cands.append(("scan", clip([math.log(b), math.log(t)])))
    best, best_f = None, math.inf
    for label, x in cands:
        out = sprof.terms(float(x[0]), float(x[1]))
        if out is not None and out[0] < best_f:
            best, best_f = (label, x), out[0]
    if best is None:
        raise ChannelError(f"{name}: likelihood not finite at any start point")
    x0 = best[1]
    start_info = {
        "start": best[0],
        "start_beta_m": math.exp(x0[0]),
        "start_tau": math.exp(x0[1]),
        "scan_subsample": int(sub.size),
        "lemma1_start": None if lem is None else lem.as_dict(),
    }
    if lem is None:
        start_info["lemma1_error"] = lem_error

    # ---- full optimisation
    prof, use_vecchia = _make_profile(q, y, H, reml, exact_max_m, vecchia_neighbors)
    n_eval = [0]

    def f(x):
        n_eval[0] += 1
        out = prof.terms(float(x[0]), float(x[1]))
        if out is None:
            return 1e300
        return out[0]

    def fg(x):
        n_eval[0] += 1
        out = prof.value_and_grad(float(x[0]), float(x[1]))
        if out is None:
            return 1e300, np.zeros(2)
        return out

    x0 = clip([min(max(x0[0], lb_beta + 1e-6), ub_beta - 1e-6), min(max(x0[1], lb_tau + 1e-6), ub_tau - 1e-6)])
    res = scipy.optimize.minimize(
        f if use_vecchia else fg,
        x0,
        jac=not use_vecchia,
        method="L-BFGS-B",
        bounds=[(lb_beta, ub_beta), (lb_tau, ub_tau)],
        options={"maxiter": maxiter, "ftol": ML_FTOL, "gtol": 1e-2, "eps": 1e-6},
    )
    out = prof.terms(float(res.x[0]), float(res.x[1]))
    if out is None:
        raise ChannelError(f"{name}: likelihood fit failed (covariance not positive definite at the optimum)")
    obj, theta, s2 = out
    beta = math.exp(res.x[0])
    tau = math.exp(res.x[1])
    params = ChannelParams(
        alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=beta, rho2_db=float(s2 * tau)
    )
    tol = 1e-4
    diag = {
        "n_samples": m,
        "likelihood": "vecchia" if use_vecchia else "exact",
        "vecchia_neighbors": int(prof.k) if use_vecchia else None,
        **start_info,
        "objective": float(obj),
        "converged": bool(res.success),
        "optimizer_message": str(res.message),
        "n_iterations": int(res.nit),
        "n_evaluations": int(n_eval[0]),
        "beta_at_bound": bool(res.x[0] - lb_beta < tol or ub_beta - res.x[0] < tol),
        "tau_at_lower_bound": bool(res.x[1] - lb_tau < tol),
        "tau_at_upper_bound": bool(ub_tau - res.x[1] < tol),
        "tau": tau,
        "time_s": time.perf_counter() - t0,
    }
    label = method + ("-vecchia" if use_vecchia else "")
    return ChannelFit(params=params, method=label, diagnostics=diag)


# --------------------------------------------------------------------------- fast refined fit

#: fit_fast: at most this many samples enter the variogram step (seeded subsample above; m²/2 pairs).
FAST_VARIO_MAX_M = 3000
#: fit_fast: up to this many samples the REML step for tau is exact on all of them; above, a
#: composite REML over spatial blocks of at most this many samples (or one compact subsample).
FAST_EXACT_MAX_M = 128
#: fit_fast: largest variogram lag, as a fraction of the sample diameter.
FAST_MAX_LAG_FRACTION = 0.5
#: fit_fast: when the REML step ran on a subsample, theta_PL and xi² are re-estimated by GLS on all
#: samples (one Cholesky) up to this many samples.
FAST_FULL_MAX_M = 1000
#: fit_fast: second variogram pass over lags up to this many first-pass betas (if shorter).
FAST_LAG_BETAS = 4.0
#: fit_fast: variogram bins: about this many pairs per bin, between FAST_MIN_BINS and FAST_MAX_BINS.
FAST_PAIRS_PER_BIN = 30
FAST_MIN_BINS = 3
FAST_MAX_BINS = 25
#: fit_fast: beta grid of the variogram fit (log-spaced over [1e-3, 10] x diameter, then a local
#: grid of the same size between the neighbours of the best point).
FAST_BETA_GRID = 40
#: fit_fast: coarse log-tau grid of the REML step over [1e-6, 1e3], refined by bounded Brent.
FAST_TAU_GRID = 8
#: variogram weightings accepted by fit_fast.
FAST_VARIO_WEIGHTS = ("cressie", "counts")
#: how fit_fast picks the REML subsample when m > exact_max_m.
FAST_REML_SUBSAMPLES = ("blocks", "compact")


def _pair_lags(q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every unordered pair i < j: distance d_ij and semivariance (r_i - r_j)² / 2 (condensed
    order of scipy's pdist; O(m²) memory m(m-1)/2, no Python loop)."""
    from scipy.spatial.distance import pdist

    return pdist(q), 0.5 * pdist(r[:, None], "sqeuclidean")


def _bin_pairs(d: np.ndarray, g: np.ndarray, max_lag: float, n_bins: int | None):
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


def _semivariogram(q: np.ndarray, r: np.ndarray, max_lag: float, n_bins: int | None):
    """Binned Matheron semivariogram of the residuals r over unordered pairs i < j, exactly.

    gamma_k = sum_{pairs in bin k} (r_i - r_j)² / (2 n_k), bin k = {k w <= d_ij < (k+1) w},
    k < n_bins (d_ij < max_lag), lag l_k = mean pair distance of the bin (:func:`_pair_lags`,
    :func:`_bin_pairs`).  Returns (lags, gamma, counts) of the non-empty bins.
    """
    d, g = _pair_lags(q, r)
    return _bin_pairs(d, g, max_lag, n_bins)


def _variogram_wls_sse(lags, gamma, w, betas):
    """SSE of :func:`_variogram_wls` at every beta, plus what :func:`_variogram_wls_ab` needs to
    recover (a, b) at one index.

    For every beta: min over a, b >= 0 of sum_k w_k (gamma_k - a - b (1 - exp(-l_k/beta)))².

    The exponential-plus-nugget semivariogram gamma(l) = rho² + xi² (1 - exp(-l/beta)) is
    linear in (a, b) = (rho², xi²) for fixed beta: closed-form 2x2 weighted normal equations,
    vectorised over the beta grid.  The LS problem is convex, so when the unconstrained
    solution has a < 0 or b < 0 the constrained optimum lies on an edge of the quadrant: the
    better of a = 0, b = max(<wFg>/<wFF>, 0) (pure exponential) and b = 0, a = <wg>/<w>
    (pure nugget).  Returns (sse (n_beta,), aux) — aux for :func:`_variogram_wls_ab`.
    """
    F = 1.0 - np.exp(lags[None, :] * (-1.0 / betas[:, None]))  # (n_beta, n_bins)
    wg = w * gamma
    sw, swg, swgg = float(w.sum()), float(wg.sum()), float(wg @ gamma)
    swf = F @ w
    swff = (F * F) @ w
    swfg = F @ wg
    det = sw * swff - swf * swf
    with np.errstate(all="ignore"):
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
    """(a, b) = (rho², xi²) of :func:`_variogram_wls` at grid index j only (the optimum branch:
    interior, a = 0 edge or b = 0 edge), without building the whole vectors."""
    a, b, interior, edge_a0, b_a0, a_b0 = aux
    if interior[j]:
        return float(a[j]), float(b[j])
    if edge_a0[j]:
        return 0.0, float(b_a0[j])
    return float(a_b0), 0.0


def _variogram_wls(lags, gamma, w, betas):
    """For every beta: min over a, b >= 0 of sum_k w_k (gamma_k - a - b (1 - exp(-l_k/beta)))².

    The exponential-plus-nugget semivariogram gamma(l) = rho² + xi² (1 - exp(-l/beta)) is
    linear in (a, b) = (rho², xi²) for fixed beta: closed-form 2x2 weighted normal equations,
    vectorised over the beta grid.  The LS problem is convex, so when the unconstrained
    solution has a < 0 or b < 0 the constrained optimum lies on an edge of the quadrant: the
    better of a = 0, b = max(<wFg>/<wFF>, 0) (pure exponential) and b = 0, a = <wg>/<w>
    (pure nugget).  Returns (sse, a, b), each (n_beta,).
    """
    sse, (a, b, interior, edge_a0, b_a0, a_b0) = _variogram_wls_sse(lags, gamma, w, betas)
    a = np.where(interior, a, np.where(edge_a0, 0.0, a_b0))
    b = np.where(interior, b, np.where(edge_a0, b_a0, 0.0))
    return sse, a, b


def _fit_variogram(lags, gamma, counts, lo, hi, weights):
    """Weighted LS fit of the exponential-plus-nugget variogram: grid search over log beta.

    Returns (beta, rho2, xi2, sse).  ``weights``: "counts" (w_k = n_k) or "cressie"
    (Cressie 1985: w_k = n_k / gamma_model(l_k)², one reweighting pass from the counts fit).
    """
    grid = np.linspace(math.log(lo), math.log(hi), FAST_BETA_GRID)
    betas = np.exp(grid)

    def search(w):
        s, _ = _variogram_wls_sse(lags, gamma, w, betas)
        j = int(np.argmin(s))
        betas2 = np.exp(np.linspace(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)], FAST_BETA_GRID))
        s2, aux = _variogram_wls_sse(lags, gamma, w, betas2)
        j2 = int(np.argmin(s2))
        a2, b2 = _variogram_wls_ab(aux, j2)
        return float(betas2[j2]), a2, b2, float(s2[j2])

    beta, a, b, s = search(counts)
    if weights == "cressie":
        model = a + b * (1.0 - np.exp(-lags / beta))
        floor = 1e-3 * max(float(np.max(gamma)), 1e-300)
        beta, a, b, s = search(counts / np.maximum(model, floor) ** 2)
    return beta, a, b, s


def _exp_corr(D: np.ndarray, beta: float) -> np.ndarray:
    """exp(-D / beta) computed in place in D (returned)."""
    np.multiply(D, -1.0 / beta, out=D)
    return np.exp(D, out=D)


def _householder_apply_t(c: np.ndarray, tau: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Q^T X for the Q = H_0 ... H_{m-2} of LAPACK dsytrd(lower) (reflector i: v = e_{i+1} +
    c[i+2:, i], H_i = I - tau_i v v^T).  Q = diag(1, Q') where Q' is the Q of a QR
    factorisation with reflectors below the diagonal of c[1:, :m-1], so this is LAPACK dormqr on
    X[1:] — what dormtr does (not wrapped by scipy).  Returns a new array."""
    m = c.shape[0]
    out = np.array(X, dtype=float, order="F", copy=True)
    if m > 1:
        k = out.shape[1]
        cq, _, info = lapack.dormqr("L", "T", c[1:, : m - 1], tau, out[1:], max(1, 64 * k))
        if info != 0:  # pragma: no cover - LAPACK argument error
            raise ChannelError(f"dormqr failed (info = {info})")
        out[1:] = cq
    return out


class _SpectralReml:
    """Exact REML profile over tau = rho²/xi² at fixed beta, O(m) per tau.

    R_beta = Q T Q^T with T tridiagonal (Householder tridiagonalisation, LAPACK dsytrd — about a
    third of the cost of a full eigendecomposition) or, for m <= FAST_EIGH_MAX_M, diagonal
    (eigendecomposition, cheaper than dsytrd + reflectors there).  Then V = R + tau I =
    Q (T + tau I) Q^T with the same Q for every tau: with Z = Q^T [y, H], log|V| and
    Z^T V^-1 Z come from the LDL^T of T + tau I (LAPACK dpttrf/dpttrs, O(m); closed form and
    vectorised over the tau grid when T is diagonal).  The GLS drift, S = e^T V^-1 e and
    log|H^T V^-1 H| follow from the 3 x 3 Gram G = Z^T (T + tau I)^-1 Z:
    A = G[1:, 1:], theta = A^-1 G[1:, 0], S = G[0, 0] - G[0, 1:] theta.
    A grid of taus (and, in :class:`_BlockReml`, every block) is evaluated by one stacked
    dpttrf/dpttrs call (:func:`_tridiagonal_grams`), identical to one factorisation per tau.
    """

    def __init__(self, R, y, H, eig: bool, overwrite: bool = False):
        self.m, self.p = H.shape
        Y = np.column_stack([y, H])
        if eig:
            lam, U = np.linalg.eigh(R)
            self.d = np.maximum(lam, 0.0)  # R is PSD; clip round-off
            self.e = None
            self.Z = U.T @ Y
            self.ZZ = (self.Z[:, :, None] * self.Z[:, None, :]).reshape(self.m, 9)
        else:
            # R is exactly symmetric (built from symmetric distances), so its transpose is the same
            # matrix: hand LAPACK the Fortran-ordered view instead of a transposing copy; with
            # overwrite (the caller's scratch block) no copy at all
            Rf = R.T if R.flags.c_contiguous else R
            c, d, e, tq, info = lapack.dsytrd(Rf, lower=1, overwrite_a=int(bool(overwrite) and Rf.flags.f_contiguous))
            if info != 0:  # pragma: no cover - LAPACK argument error
                raise ChannelError(f"dsytrd failed (info = {info})")
            self.d, self.e = d, e
            self.Z = _householder_apply_t(c, tq, Y)

    def _finish(self, G, logdet):
        """objective, theta, s2 from Grams G (n, 3, 3) and log|T + tau I| (n,); inf where invalid."""
        A00, A01, A11 = G[:, 1, 1], G[:, 1, 2], G[:, 2, 2]
        b0, b1 = G[:, 1, 0], G[:, 2, 0]
        det_a = A00 * A11 - A01 * A01
        with np.errstate(divide="ignore", invalid="ignore"):
            th0 = (A11 * b0 - A01 * b1) / det_a
            th1 = (A00 * b1 - A01 * b0) / det_a
            S = G[:, 0, 0] - b0 * th0 - b1 * th1
            dof = self.m - self.p
            obj = dof * np.log(S) + logdet + np.log(det_a)
        obj = np.where((det_a > 0) & (S > 0) & np.isfinite(obj), obj, np.inf)
        return obj, np.column_stack([th0, th1]), S / dof

    def grid(self, log_taus: np.ndarray):
        """(objective, theta (n, 2), s2) at every log tau of the grid."""
        return self._finish(*self.gram(log_taus))

    def gram(self, log_taus: np.ndarray):
        """Z^T V^-1 Z (n, 3, 3) and log|V| (n,) at every log tau of the grid (NaN/inf if not PD)."""
        taus = np.exp(np.asarray(log_taus, dtype=float))
        if self.e is None:  # diagonal: vectorised over the grid
            DT = self.d[None, :] + taus[:, None]  # (n, m)
            G = ((1.0 / DT) @ self.ZZ).reshape(-1, 3, 3)
            return G, np.sum(np.log(DT), axis=1)
        return _tridiagonal_grams([self], taus, self.__dict__.setdefault("_stack_cache", {}))[0]

    def _gram_loop(self, taus: np.ndarray):
        """One LDL^T (dpttrf/dpttrs) per tau; NaN/inf where T + tau I is not PD."""
        n = taus.size
        G = np.full((n, 3, 3), np.nan)
        logdet = np.full(n, np.inf)
        for k in range(n):
            dl, el, info = lapack.dpttrf(self.d + taus[k], self.e)
            if info != 0:
                continue
            X, info = lapack.dpttrs(dl, el, self.Z)
            G[k] = self.Z.T @ X
            logdet[k] = float(np.sum(np.log(dl)))
        return G, logdet


def _tridiagonal_grams(parts, taus: np.ndarray, cache: dict | None = None):
    """(G (n, 3, 3), log|T + tau I| (n,)) of every tridiagonal part at every tau, in one LAPACK call.

    The n_parts x n tridiagonal systems T_p + tau_k I are stacked into one block-diagonal
    tridiagonal matrix (zero off-diagonal between consecutive systems) and factorised by a single
    dpttrf / solved by a single dpttrs: a zero coupling leaves the LDL^T recurrences of every
    system unchanged (e/d = 0 and d - 0·0 = d exactly), so this is the per-tau loop
    (:meth:`_SpectralReml._gram_loop`) without its Python overhead.  If any system is not PD
    (dpttrf stops there) the per-tau loop is used instead, which marks the failing taus.
    ``cache`` (a dict owned by the caller) keeps the stacked off-diagonals and right-hand sides
    per grid size n (they do not depend on tau).
    """
    n = taus.size
    sizes = [pt.d.size for pt in parts]
    hit = cache.get(n) if cache is not None else None
    if hit is None:
        ee, zz = [], []
        for pt, mp in zip(parts, sizes):
            e2 = np.zeros((n, mp))
            e2[:, : mp - 1] = pt.e
            ee.append(e2.reshape(-1))
            zz.append(np.tile(pt.Z, (n, 1)))
        hit = (np.concatenate(ee)[:-1], np.asfortranarray(np.concatenate(zz)))
        if cache is not None:
            cache[n] = hit
    ee, zs = hit
    dd = np.concatenate([(pt.d[None, :] + taus[:, None]).reshape(-1) for pt in parts])
    dl, el, info = lapack.dpttrf(dd, ee)
    if info != 0:
        return [pt._gram_loop(taus) for pt in parts]
    X, info = lapack.dpttrs(dl, el, zs)
    if info != 0:  # pragma: no cover - LAPACK argument error
        return [pt._gram_loop(taus) for pt in parts]
    logd = np.log(dl)
    out, a = [], 0
    for pt, mp in zip(parts, sizes):
        b = a + n * mp
        Xp = X[a:b].reshape(n, mp, 3)
        G = np.matmul(pt.Z.T[None, :, :], Xp)
        out.append((G, np.sum(logd[a:b].reshape(n, mp), axis=1)))
        a = b
    return out


class _BlockReml(_SpectralReml):
    """Composite REML over spatial blocks (independent-block approximation of V).

    The samples are split into blocks of at most ``max_block`` samples by recursive median
    bisection along the longer horizontal side (:func:`_spatial_blocks`); each block gets its own
    eigendecomposition (O(m_b³), so the cost is linear in m), and V is approximated by its
    block diagonal: log|V| and Z^T V^-1 Z are sums over the blocks, with the drift theta and
    xi² shared (GLS / REML on the summed Gram).  Exact when there is a single block.
    """

    def __init__(self, q, y, H, beta, max_block, R_full=None):
        self.m, self.p = H.shape
        self.blocks = _spatial_blocks(q, max_block)
        self.parts = []
        for idx in self.blocks:
            if R_full is not None:  # slice the full correlation matrix (computed once by the caller)
                R = R_full.take(idx, 0)[:, idx]  # = R_full[np.ix_(idx, idx)], cheaper
            else:
                R = _exp_corr(_pairwise_distances(q[idx]), beta)
            # R is a scratch copy here: the spectral step may overwrite it
            self.parts.append(_SpectralReml(R, y[idx], H[idx], eig=idx.size <= FAST_EIGH_MAX_M, overwrite=True))

    def gram(self, log_taus):
        taus = np.exp(np.asarray(log_taus, dtype=float))
        tri = [pt for pt in self.parts if pt.e is not None]
        res = dict(zip(map(id, tri), _tridiagonal_grams(tri, taus, self.__dict__.setdefault("_stack_cache", {})))) if tri else {}
        G = logdet = None
        for part in self.parts:
            g, l = res[id(part)] if part.e is not None else part.gram(log_taus)
            if G is None:
                G, logdet = g.copy(), l.copy()
            else:
                G += g
                logdet += l
        return G, logdet


def _spatial_blocks(q: np.ndarray, max_block: int) -> list[np.ndarray]:
    """Index blocks of at most max_block samples: recursive median bisection of the horizontal
    plane (split the block along its longer side at the median; deterministic)."""
    xy = q[:, : min(2, q.shape[1])]
    out, stack = [], [np.arange(q.shape[0])]
    while stack:
        idx = stack.pop()
        if idx.size <= max_block:
            out.append(np.sort(idx))
            continue
        pts = xy[idx]
        ax = int(np.argmax(np.ptp(pts, axis=0)))
        order = idx[np.argsort(pts[:, ax], kind="stable")]
        h = idx.size // 2
        stack.extend([order[h:], order[:h]])
    return out


#: fit_fast uses the eigendecomposition instead of the tridiagonalisation up to this many samples.
FAST_EIGH_MAX_M = 80


def _fit_fast_core(samples, vario_weights, seed, vario_max_m, exact_max_m, want_factor, reml_subsample):
    if reml_subsample not in FAST_REML_SUBSAMPLES:
        raise ValueError(f"reml_subsample: expected one of {FAST_REML_SUBSAMPLES}, got {reml_subsample!r}")
    if vario_weights not in FAST_VARIO_WEIGHTS:
        raise ValueError(f"vario_weights: expected one of {FAST_VARIO_WEIGHTS}, got {vario_weights!r}")
    for nm, v in (("vario_max_m", vario_max_m), ("exact_max_m", exact_max_m)):
        if not (isinstance(v, (int, np.integer)) and v >= MIN_SAMPLES):
            raise ValueError(f"{nm}: must be an integer >= {MIN_SAMPLES}, got {v!r}")
    t0 = time.perf_counter()
    H, y, name, m, q, diam = _spatial_setup(samples, "the fast fit")
    # ---- 1. OLS residuals (Lemma 1's path loss)
    theta_ols, *_ = np.linalg.lstsq(H, y, rcond=None)
    resid = y - H @ theta_ols
    if not float(resid @ resid) > 0:
        raise ChannelError(f"{name}: the path loss explains the samples exactly (chi² = 0)")
    # ---- 2. variogram beta (seeded subsample of the pairs for large m)
    rng = None  # seeded generator, created on first use (only for subsampling)
    if m > vario_max_m:
        rng = np.random.default_rng(seed)
        vsub = np.sort(rng.permutation(m)[:vario_max_m])
    else:
        vsub = slice(None)
    qv, rv = q[vsub], resid[vsub]
    d_pairs, g_pairs = _pair_lags(qv, rv)
    lo_beta, hi_beta = 1e-3 * diam, 10.0 * diam
    diam_v = diam if qv.shape[0] == m else _diameter(qv)
    half = FAST_MAX_LAG_FRACTION * diam_v
    max_lag = half
    lags, gamma, counts = _bin_pairs(d_pairs, g_pairs, max_lag, None)
    if lags.size < 2:  # tiny samples: every pair, over the whole diameter
        max_lag = diam_v * (1.0 + 1e-9)
        lags, gamma, counts = _bin_pairs(d_pairs, g_pairs, max_lag, None)
    if lags.size < 2:
        raise ChannelError(f"{name}: fewer than 2 non-empty variogram bins, no spatial correlation to fit")
    beta, v_rho2, v_xi2, v_sse = _fit_variogram(lags, gamma, counts, lo_beta, hi_beta, vario_weights)
    n_pass = 1
    if FAST_LAG_BETAS * beta < max_lag:
        # second pass: the exponential variogram is informative over a few beta only (it is at
        # 1 - e^-4 = 98 % of its sill at 4 beta); far lags only add noise and coarsen the bins
        lag2 = FAST_LAG_BETAS * beta
        # only the pairs below lag2 can enter its bins (the rest fall in the dropped overflow
        # bin): binning them alone, in the same order, gives the same sums and counts
        near = np.flatnonzero(d_pairs < lag2)
        out2 = _bin_pairs(d_pairs.take(near), g_pairs.take(near), lag2, None)
        if out2[0].size >= FAST_MIN_BINS:
            max_lag = lag2
            lags, gamma, counts = out2
            beta, v_rho2, v_xi2, v_sse = _fit_variogram(lags, gamma, counts, lo_beta, hi_beta, vario_weights)
            n_pass = 2
    # ---- 3. REML for tau at that beta: exact up to exact_max_m, block-composite (or compact) above
    def full_corr():
        # R_beta on all samples; from the variogram's condensed pair distances when they cover
        # every sample (same distances as cdist, half the exponentials, no second distance pass)
        if qv.shape[0] == m:
            Rc = squareform(_exp_corr(d_pairs.copy(), beta))
            Rc.flat[:: m + 1] = 1.0  # exp(-0 / beta)
            return Rc
        return _exp_corr(_pairwise_distances(q), beta)

    if m <= exact_max_m:
        esub = np.arange(m)
        R = full_corr()
        prof = _SpectralReml(R, y, H, eig=m <= FAST_EIGH_MAX_M)
        n_blocks = 1
    elif reml_subsample == "blocks":
        esub = np.arange(m)
        R = full_corr() if m <= FAST_FULL_MAX_M else None
        prof = _BlockReml(q, y, H, beta, exact_max_m, R)
        n_blocks = len(prof.blocks)
    else:  # "compact": the exact_max_m samples nearest to a seeded random sample
        if rng is None:
            rng = np.random.default_rng(seed)
        c0 = q[int(rng.integers(m))]
        esub = np.sort(np.argsort(np.sum((q - c0) ** 2, axis=1), kind="stable")[:exact_max_m])
        R = _exp_corr(_pairwise_distances(q[esub]), beta)
        prof = _SpectralReml(R, y[esub], H[esub], eig=esub.size <= FAST_EIGH_MAX_M)
        n_blocks = 1
    lb, ub = math.log(1e-6), math.log(1e3)
    grid = np.linspace(lb, ub, FAST_TAU_GRID)
    vals = prof.grid(grid)[0]
    if not np.any(np.isfinite(vals)):
        raise ChannelError(f"{name}: REML profile not finite at any tau (beta = {beta:.4g} m)")
    j = int(np.argmin(vals))
    grid2 = np.linspace(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)], FAST_TAU_GRID)
    evals = [(grid2, *prof.grid(grid2))]  # (log tau, objective, theta, s2) of every evaluation
    vals2 = evals[0][1]
    k = int(np.argmin(vals2))
    h = float(grid2[1] - grid2[0])
    # how the 1-D search ended: "parabolic" (an interior minimum bracketed by finite neighbours and
    # refined), "bound" (the minimum lies at an end of the search interval, the profile decreasing
    # towards it) or "grid" (neither: the search stopped at a fine-grid point it could not refine)
    at_edge = (k == 0 and j == 0) or (k == grid2.size - 1 and j == grid.size - 1)
    tau_search = "bound" if at_edge and np.isfinite(vals2[k]) else "grid"
    if 0 < k < grid2.size - 1 and np.all(np.isfinite(vals2[k - 1 : k + 2])):
        # two parabolic steps: through the best fine-grid point and its neighbours (spacing h),
        # then through the new point and +- h/4 around it
        f0, f1, f2 = vals2[k - 1 : k + 2]
        den = f0 - 2.0 * f1 + f2
        if den > 0:
            tau_search = "parabolic"
            x1 = float(grid2[k]) + 0.5 * h * (f0 - f2) / den
            h2 = 0.25 * h
            x3 = np.clip(np.array([x1 - h2, x1, x1 + h2]), lb, ub)
            evals.append((x3, *prof.grid(x3)))
            f0, f1, f2 = evals[-1][1]
            den = f0 - 2.0 * f1 + f2
            if np.isfinite(den) and den > 0:
                x4 = np.clip(np.array([x1 + 0.5 * h2 * (f0 - f2) / den]), lb, ub)
                evals.append((x4, *prof.grid(x4)))
    xs = np.concatenate([e[0] for e in evals])
    objs = np.concatenate([e[1] for e in evals])
    jj = int(np.argmin(objs))
    x_t = float(xs[jj])
    obj = float(objs[jj])
    theta = np.concatenate([e[2] for e in evals])[jj]
    s2 = float(np.concatenate([e[3] for e in evals])[jj])
    n_tau_eval = int(grid.size + xs.size)
    tau = math.exp(x_t)
    params = ChannelParams(
        alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=float(beta), rho2_db=float(s2 * tau)
    )
    factor = None
    full_gls = m > exact_max_m and m <= FAST_FULL_MAX_M
    if full_gls:
        # tau from the subsample; theta_PL (GLS) and xi² = S / (m - 2) from every sample at
        # (beta, tau): one Cholesky of V = R + tau I, which is also Lemma 2's factor (scaled)
        Rf = R if (R is not None and R.shape[0] == m) else full_corr()
        Rf.flat[:: m + 1] += tau
        # Rf is exactly symmetric: factor its Fortran-ordered transpose in place (no copy)
        Lv, info = lapack.dpotrf(Rf.T if Rf.flags.c_contiguous else Rf, lower=1, clean=1, overwrite_a=1)
        if info == 0:
            Zw, _ = lapack.dtrtrs(Lv, np.asfortranarray(np.column_stack([y, H])), lower=1)
            G = Zw.T @ Zw
            A = G[1:, 1:]
            theta = np.linalg.solve(A, G[1:, 0])
            S = float(G[0, 0] - G[0, 1:] @ theta)
            if S > 0:
                s2 = S / (m - H.shape[1])
                params = ChannelParams(
                    alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=float(beta),
                    rho2_db=float(s2 * tau),
                )
                factor = Lv * math.sqrt(s2)
            else:
                full_gls = False
        else:
            full_gls = False
    elif want_factor and m <= exact_max_m:
        # Phi = xi² (R + tau I) at the estimate, for Lemma 2 (reuses the distance matrix)
        Phi = R
        Phi *= s2
        Phi.flat[:: m + 1] += s2 * tau
        L, info = lapack.dpotrf(Phi.T if Phi.flags.c_contiguous else Phi, lower=1, clean=1, overwrite_a=1)
        factor = L if info == 0 else None
    diag = {
        "n_samples": m,
        "vario_subsample": int(qv.shape[0]),
        "vario_weights": vario_weights,
        "vario_max_lag_m": float(max_lag),
        "vario_passes": n_pass,
        "vario_lags_m": lags.tolist(),
        "vario_gamma_db2": gamma.tolist(),
        "vario_counts": counts.astype(int).tolist(),
        "vario_rho2_db": v_rho2,
        "vario_xi2_db": v_xi2,
        "vario_sse": v_sse,
        "beta_at_bound": bool(beta <= lo_beta * 1.0001 or beta >= hi_beta / 1.0001),
        "reml_subsample": int(esub.size),
        "reml_blocks": int(n_blocks),
        "full_data_gls": bool(full_gls),
        "objective": float(obj),
        "tau": tau,
        "tau_at_lower_bound": bool(x_t - lb < 1e-3),
        "tau_at_upper_bound": bool(ub - x_t < 1e-3),
        "n_tau_evaluations": n_tau_eval,
        "spectral": "+".join(
            sorted({"eigh" if pt.e is None else "tridiagonal" for pt in getattr(prof, "parts", [prof])})
        ),
        "tau_search": tau_search,
        "converged": bool(math.isfinite(obj) and tau_search in ("parabolic", "bound")),
        "time_s": time.perf_counter() - t0,
    }
    return ChannelFit(params=params, method="fast", diagnostics=diag), factor


def fit_fast(
    samples: LinkSamples,
    vario_weights: str = "counts",
    seed: int = 0,
    vario_max_m: int = FAST_VARIO_MAX_M,
    exact_max_m: int = FAST_EXACT_MAX_M,
    reml_subsample: str = "blocks",
) -> ChannelFit:
    """Fast refined estimator (method "fast"): variogram beta, then exact REML for the nugget ratio.

    Same Gaussian model as :func:`fit_ml`: Y = H theta_PL + omega_SH + omega_MP,
    Cov = xi² R_beta + rho² I, [R_beta]_ij = exp(-||q_i - q_j||/beta).  Two steps:

    1. beta from the empirical (Matheron) semivariogram of the OLS residuals r = Y_H (Lemma 1's
       path loss): gammâ_k = sum (r_i - r_j)² / (2 n_k) over the unordered pairs of lag bin k,
       lag l_k = the bin's mean pair distance (exact pairwise distances from scipy's pdist,
       binned with np.bincount; no Python loop over pairs; a seeded subsample of
       ``vario_max_m`` = 3000 samples only for this step when m is larger).  Bins: equal width
       up to FAST_MAX_LAG_FRACTION = 1/2 of the sample diameter (the whole diameter if fewer
       than 2 bins are non-empty), about FAST_PAIRS_PER_BIN = 30 pairs per bin, 3..25 bins.
       The model gamma(l) = rho² + xi² (1 - exp(-l/beta)) is linear in (rho², xi²) for fixed
       beta, so min_beta min_{rho², xi² >= 0} sum_k w_k (gammâ_k - gamma(l_k))² is a closed-form
       2x2 weighted LS per beta (edges of the quadrant handled exactly, ``_variogram_wls``),
       vectorised over a log grid of FAST_BETA_GRID = 40 betas in [1e-3, 10] x diameter (the
       fit_ml bounds), then a second grid of 40 between the neighbours of the best.  Second
       pass: if FAST_LAG_BETAS (4) x beta is below the first max lag, the bins are redone over
       [0, 4 beta] and beta refitted (the exponential variogram is at 98 % of its sill at
       4 beta; far lags only add noise and make the bins too coarse for a short beta — found on
       the simulated 200 m x 200 m campaigns of tests/test_fit.py, beta = 6 m).  Weights
       (``vario_weights``): "counts" (default, w_k = n_k) or "cressie" (w_k = n_k / gamma(l_k)²,
       Cressie 1985, one reweighting pass); on simulated campaigns of the dissertation's cases
       (m = 7-168) both give the same RMSE and coverage to ~0.01 dB / 0.005, "counts" is cheaper.
    2. At that beta, REML for tau = rho²/xi² with the drift and xi² profiled out, as in
       fit_ml: obj(tau) = (m - 2) log S + log|V| + log|H^T V^-1 H|, V = R_beta + tau I,
       theta = (H^T V^-1 H)^-1 H^T V^-1 Y (GLS), S = e^T V^-1 e, xi² = S / (m - 2),
       rho² = tau xi².  One spectral factorisation of R_beta makes every tau O(m)
       (``_SpectralReml``): the eigendecomposition R = U diag(lambda) U^T for m <=
       FAST_EIGH_MAX_M = 80, else the Householder tridiagonalisation R = Q T Q^T (LAPACK dsytrd
       + dormqr; cheaper than eigh above ~80 samples) with the tridiagonal LDL^T of T + tau I.
       Search: FAST_TAU_GRID = 8 log-tau values over [1e-6, 1e3], 8 more between the
       neighbours of the best, two parabolic steps — the global optimum of the 1-D profile to
       ~1e-4 in -2 log L.
       * m <= ``exact_max_m`` (128): exact REML on all samples.
       * m > exact_max_m, ``reml_subsample="blocks"`` (default): composite REML over spatial
         blocks of <= exact_max_m samples (recursive median bisection, ``_BlockReml``: V
         approximated by its block diagonal, theta and xi² shared) — cost linear in m; then
         theta_PL (GLS) and xi² = S/(m - 2) are recomputed on all samples at (beta, tau) with
         one Cholesky of R + tau I, which is also Lemma 2's factor (:func:`fit_fast_factor`),
         when m <= FAST_FULL_MAX_M = 1000 (above: from the composite REML).  ``"compact"``: REML on the exact_max_m samples
         nearest to a seeded random sample instead (cheaper, noisier: a single small window).
       exact_max_m = 128 and the blocks were chosen on simulated campaigns (dissertation cases,
       m = 84-260): RMSE within 0.02 dB of exact REML on all samples; blocks of 64 lost up to
       0.08 dB, a random subsample of 128 up to 0.03 dB.

    Choices: beta is the parameter the likelihood pins down worst and most expensively (flat
    profile, 10-20 factorisations in fit_ml); the variogram gives it in O(m²) without any
    factorisation.  tau and xi² — which set the Lemma 2 weights and the predicted variance —
    come from the (composite) REML, the drift from GLS.  Cost: O(m²) + one O(m³) spectral step
    on at most 128-sample blocks + (for large m) one Cholesky, shared with Lemma 2.

    Diagnostics: the variogram (lags, gamma, counts, passes, its own rho²/xi²/sse),
    beta_at_bound, tau, tau_at_{lower,upper}_bound, REML objective, reml_blocks,
    reml_subsample, full_data_gls, spectral ("eigh"/"tridiagonal"), time, and the search's real
    outcome: ``tau_search`` ("parabolic": interior minimum bracketed and refined; "bound": minimum at
    an end of the log-tau interval; "grid": stopped at a grid point it could not refine) and
    ``converged`` (finite objective and tau_search "parabolic" or "bound").
    """
    return _fit_fast_core(samples, vario_weights, seed, vario_max_m, exact_max_m, False, reml_subsample)[0]


def fit_fast_factor(
    samples: LinkSamples,
    vario_weights: str = "counts",
    seed: int = 0,
    vario_max_m: int = FAST_VARIO_MAX_M,
    exact_max_m: int = FAST_EXACT_MAX_M,
    reml_subsample: str = "blocks",
) -> tuple[ChannelFit, np.ndarray | None]:
    """:func:`fit_fast` plus the lower Cholesky factor of Phi = xi² R_beta + rho² I at the estimate.

    The factor (m, m) is what Lemma 2 needs (``ChannelPredictor.from_cholesky``); the fit's
    distance matrix is reused.  None if m > exact_max_m (the REML ran on a subsample) or Phi is
    not numerically positive definite; build the predictor with ``from_samples`` then.
    """
    return _fit_fast_core(samples, vario_weights, seed, vario_max_m, exact_max_m, True, reml_subsample)
