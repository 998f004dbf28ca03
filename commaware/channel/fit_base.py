"""Shared pieces of the channel estimators of ch. 2.1: the fit result, the path-loss regressors of
(2.1) and Lemma 1's least-squares path loss.

* :class:`ChannelFit` — what every estimator returns (parameters of (2.1) + diagnostics);
* :func:`link_distances` / :func:`design_matrix` — the regressor 10 log10 max(||q - q_b||, D_MIN_M)
  and H_Q = [1, -10 log10 d] of Lemma 1 (D_MIN_M = 1 m, the reference distance of alpha_PL: the
  far-field log-distance law (2.1) is not meant for d < 1 m, and the clip keeps q = q_b finite);
* :func:`fit_path_loss` — theta_PL = (H^T H)^-1 H^T Y of Lemma 1 and the residuals Y_H;
* :func:`path_loss_fit_covariance` — the exact covariance of that LS estimate under (2.1).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg
import scipy.optimize

from .types import ChannelError, ChannelParams, LinkSamples

__all__ = ['D_MIN_M', 'MIN_SAMPLES', 'link_distances', 'design_matrix', 'ChannelFit', 'fit_path_loss', 'COV_DENSE_MAX_M', 'path_loss_fit_covariance', 'link_name', 'check_count', 'spatial_setup', 'bbox_diameter', 'pairwise_distances', 'exp_corr']

#: distances below this are clipped in the path-loss regressor (m): PL(d < D_MIN_M) = PL(D_MIN_M).
D_MIN_M = 1.0

#: fewest samples any estimator accepts (2 path-loss + 3 covariance parameters).
MIN_SAMPLES = 5


def link_name(samples: LinkSamples) -> str:
    return samples.name or "link"


def link_distances(q: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """||q - q_b|| clipped below at D_MIN_M (1 m), the distance used in H_Q and H_q of (2.1)-(2.2).

    Parameters
    ----------
    q : array_like, shape (m, d)
        Positions, m.
    q_b : array_like, shape (d,)
        The other end of the link, m.

    Returns
    -------
    numpy.ndarray, shape (m,)
        Distances, m (>= 1).

    Raises
    ------
    ValueError
        Inputs not convertible to floats or of dimensions that do not broadcast.
    """
    x = np.atleast_2d(np.asarray(q, dtype=float)) - np.asarray(q_b, dtype=float)
    x *= x  # sqrt(sum x²) along rows: what np.linalg.norm(axis=1) computes, without its overhead
    return np.maximum(np.sqrt(np.add.reduce(x, axis=1)), D_MIN_M)


def design_matrix(distances_m: np.ndarray) -> np.ndarray:
    """H = [1, -10 log10 d] of Lemma 1 / Lemma 2 for the given (already clipped) distances.

    Parameters
    ----------
    distances_m : array_like, shape (m,)
        Distances, m (> 0; see :func:`link_distances`).

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        The design matrix (H θ_PL in dB with θ_PL = (α_PL,dB, n_PL)).

    Raises
    ------
    ValueError
        ``distances_m`` not convertible to floats (a non-positive distance gives -inf/NaN, not an error).
    """
    d = np.asarray(distances_m, dtype=float).reshape(-1)
    out = np.empty((d.size, 2))
    out[:, 0] = 1.0
    np.log10(d, out=out[:, 1])
    out[:, 1] *= -10.0
    return out


def check_count(samples: LinkSamples, what: str) -> None:
    """TypeError unless ``samples`` is a LinkSamples; ChannelError naming the link below MIN_SAMPLES."""
    if not isinstance(samples, LinkSamples):
        raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
    if samples.m < MIN_SAMPLES:
        raise ChannelError(
            f"{link_name(samples)}: {what} needs at least {MIN_SAMPLES} samples, got {samples.m}"
        )


def _check_samples(samples: LinkSamples, what: str, H: np.ndarray | None = None,
                   h_range: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(H_Q, Y) of a link with enough samples at more than one distance from q_b; ``H`` (and the range
    ``h_range`` of its second column) if the caller already computed them."""
    check_count(samples, what)
    if H is None:
        H = design_matrix(link_distances(samples.q, samples.q_b))
    if h_range is None:
        dcol = H[:, 1]
        h_range = (float(dcol.min()), float(dcol.max()))
    lo, hi = h_range
    if hi - lo <= 1e-9 * max(1.0, abs(lo), abs(hi)):  # ptp <= 1e-9 max(1, max |d|)
        raise ChannelError(
            f"{link_name(samples)}: all samples are at the same distance from q_b "
            f"(H_Q = [1, -D_Q] is singular, the path loss (alpha_PL, n_PL) is not identifiable)"
        )
    return H, samples.y_db


def spatial_setup(samples: LinkSamples, what: str, H: np.ndarray | None = None,
                   h_range: tuple[float, float] | None = None, diam: float | None = None):
    """Design matrix, CNR, name, m, positions and diameter of a link, refusing a single position;
    ``H``, ``h_range``, ``diam``: as computed by the caller (``kernels.fit_setup``), else computed here."""
    H, y = _check_samples(samples, what, H, h_range)
    name = link_name(samples)
    if diam is None:
        diam = bbox_diameter(samples.q)
    if not diam > 0:
        raise ChannelError(f"{name}: all samples at one position, no spatial correlation to fit")
    return H, y, name, samples.m, samples.q, diam


def bbox_diameter(q: np.ndarray) -> float:
    """Diagonal of the bounding box, ||ptp(q, axis=0)|| (sqrt of the dot product, as np.linalg.norm)."""
    v = q.max(axis=0) - q.min(axis=0)
    return math.sqrt(float(v @ v))


@dataclasses.dataclass(frozen=True)
class ChannelFit:
    """Result of a channel-parameter estimator.

    Parameters
    ----------
    params : ChannelParams
        The estimated parameters (α dB, n_PL, ξ² dB², β m, ρ² dB²).
    method : str
        "lemma1", "fast", "reml", "ml", "reml-vecchia" or "ml-vecchia".
    diagnostics : dict
        JSON-serialisable details (numbers, lists, bools, strings): n samples, bins used, r̂ per
        bin, residual statistics, convergence, flags.

    Raises
    ------
    None
        No validation (a plain record).
    """

    params: ChannelParams
    method: str
    diagnostics: dict


def fit_path_loss(samples: LinkSamples) -> tuple[float, float, np.ndarray]:
    """Least-squares path loss of Lemma 1: theta_PL = (H^T H)^-1 H^T Y.

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link (positions m, CNR Y dB).

    Returns
    -------
    alpha_db : float
        α_PL,dB, dB (in the unit of the samples).
    n_pl : float
        Path-loss exponent n_PL.
    residuals : numpy.ndarray, shape (m,)
        Y_H = (I - H (H^T H)^-1 H^T) Y, dB.

    Raises
    ------
    TypeError
        ``samples`` not a LinkSamples.
    ChannelError
        (a ValueError) naming the link: fewer than MIN_SAMPLES samples, or every sample at the
        same distance from q_b (H_Q singular).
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
            S += xi2 * exp_corr(pairwise_distances(q), beta)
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
            kern = xi2 * exp_corr(np.sqrt(sum(m * m for m in mesh)), beta)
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


def pairwise_distances(q: np.ndarray) -> np.ndarray:
    from scipy.spatial.distance import cdist

    return cdist(q, q)  # exact differences (no |a|² + |b|² - 2ab cancellation for large coordinates)


def exp_corr(D: np.ndarray, beta: float) -> np.ndarray:
    """exp(-D / beta) computed in place in D (returned)."""
    np.multiply(D, -1.0 / beta, out=D)
    return np.exp(D, out=D)
