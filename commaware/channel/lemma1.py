"""Lemma 1 of ch. 2.1, faithfully: the least-squares estimation of the channel parameters.

theta_PL = (H^T H)^-1 H^T Y (:func:`fit_base.fit_path_loss`), total fading variance chi² = |Y_H|²/m,
the empirical correlation r̂(l) of the residuals over lag bins (:func:`empirical_correlation`), the
weighted LS fit of ln r̂(l) = ln xi² - l/beta on the acceptable lags L_Q = {l : 0 < r̂(l) < chi²},
and rho² = chi² - xi² (:func:`fit_lemma1`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .types import ChannelError, ChannelParams, LinkSamples
from .fit_base import ChannelFit, bbox_diameter, fit_path_loss, link_name

__all__ = ['LEMMA1_SOLVE_RTOL', 'MAX_LAG_BETAS', 'DEFAULT_N_BINS', 'TARGET_PAIRS_PER_BIN', 'MIN_BINS', 'FINE_PER_BIN', 'PILOT_MIN_PAIRS', 'LEMMA1_WEIGHTS', 'MIN_PAIRS_PER_BIN', 'empirical_correlation', 'fit_lemma1']


#: the closed-form solve of Lemma 1 counts as converged when its normal equations hold to this
#: relative residual (a near-singular 2x2 system is the only way the closed form can fail).
LEMMA1_SOLVE_RTOL = 1e-8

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

    Parameters
    ----------
    q : array_like, shape (m, d)
        Positions, m.
    residuals : array_like, shape (m,)
        Residuals Y_H, dB.
    bin_width_m : float, optional
        Bin width w, m (> 0, finite); default max_lag_m / DEFAULT_N_BINS (30).
    max_lag_m : float, optional
        Largest lag, m (> 0, finite); default half the diameter of the sample bounding box.

    Returns
    -------
    lags_m : numpy.ndarray, shape (n_bins,)
        Mean pair distance per non-empty bin, m.
    r_hat : numpy.ndarray, shape (n_bins,)
        r̂(l), dB².
    counts : numpy.ndarray, shape (n_bins,)
        |A(l)|, pairs per bin.

    Raises
    ------
    ValueError
        ``residuals`` not of one value per position; ``max_lag_m`` or ``bin_width_m`` not a
        positive finite distance (e.g. all positions equal with the default max_lag_m).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    r = np.asarray(residuals, dtype=float).reshape(-1)
    if q.shape[0] != r.shape[0]:
        raise ValueError(f"residuals: {r.shape[0]} values for {q.shape[0]} positions")
    if max_lag_m is None:
        max_lag_m = 0.5 * bbox_diameter(q)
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

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link: positions m, CNR Y dB, q_b m.
    bin_width_m : float, optional
        Width of the lag bins of r̂(l), m (> 0, finite); default max_lag / n_bins (above).
    max_lag_m : float, optional
        Largest lag used, m (> 0, finite); default the two-pass choice above (ours).
    weights : {"inverse_variance", "counts", "uniform"}, default "inverse_variance"
        The weight matrix W of step 3 (Lemma 1 leaves it open; the default is ours, above).

    Returns
    -------
    ChannelFit
        ``params`` (α_PL,dB dB, n_PL, ξ² dB², β m, ρ² dB²; in the unit of the samples),
        ``method`` "lemma1" and ``diagnostics`` (bins, r̂ per bin, passes, ``rho2_clipped``).

    Raises
    ------
    ChannelError
        (a ValueError) naming the link: fewer than MIN_SAMPLES samples or all at one distance
        from q_b (:func:`fit_path_loss`); χ² = 0; all samples at one position; fewer than two
        acceptable lags (0 < r̂(l) < χ², >= MIN_PAIRS_PER_BIN pairs); a fitted 1/β <= 0.
    ValueError
        ``weights`` unknown; ``bin_width_m`` or ``max_lag_m`` not a positive finite distance.
    TypeError
        ``samples`` not a LinkSamples.
    """
    t0 = time.perf_counter()
    alpha, n_pl, resid = fit_path_loss(samples)
    name = link_name(samples)
    m = samples.m
    chi2 = float(resid @ resid / m)
    if not chi2 > 0:
        raise ChannelError(f"{name}: the path loss explains the samples exactly (chi² = 0)")
    half_diam = 0.5 * bbox_diameter(samples.q)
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
