"""Graph-theoretic baseline: maximising the Fiedler eigenvalue with link weights (3.28)–(3.29).

Weights (3.29) over the complete graph of all m nodes: w = 1 for d < r̲, 0 for d > r̄,
(r̲/d)^n_PL otherwise (the dissertation uses r̲ = 1 m, r̄ = 35.4 m, α_SNR,PL = 2500 for the
cut-off SNR (3.28)). λ₂ is the second-smallest eigenvalue of the weighted Laplacian
L = diag(W1) − W; for a simple λ₂ with unit Fiedler vector u,
∂λ₂/∂q_i = Σ_j w'(d_ij) (u_i − u_j)² (q_i − q_j)/d_ij.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["FiedlerParams", "link_weights", "cutoff_snr", "laplacian", "fiedler", "fiedler_gradient"]


@dataclasses.dataclass(frozen=True)
class FiedlerParams:
    """Parameters of the cut-off SNR model (3.28) and the weights (3.29).

    Parameters
    ----------
    r_sat_m : float, default 1
        Saturation distance r̲, m (the dissertation's 1 m).
    r_cut_m : float, default 35.4
        Cut-off distance r̄, m (the dissertation's 35.4 m); > r_sat_m.
    n_pl : float, default 2
        Path-loss exponent (> 0).
    alpha_snr : float, default 2500
        α_SNR,PL, linear (> 0; the dissertation's 2500).

    Raises
    ------
    ValueError
        Not 0 < r_sat_m < r_cut_m; n_pl <= 0; alpha_snr <= 0.
    """

    r_sat_m: float = 1.0
    r_cut_m: float = 35.4
    n_pl: float = 2.0
    alpha_snr: float = 2500.0

    def __post_init__(self) -> None:
        if not (0 < self.r_sat_m < self.r_cut_m):
            raise ValueError(f"need 0 < r_sat_m < r_cut_m, got r_sat_m={self.r_sat_m}, r_cut_m={self.r_cut_m}")
        if not self.n_pl > 0:
            raise ValueError(f"n_pl must be > 0, got {self.n_pl}")
        if not self.alpha_snr > 0:
            raise ValueError(f"alpha_snr must be > 0, got {self.alpha_snr}")


def _pairwise(q):
    p = np.asarray(q, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"q must be an (m, 2) array with m >= 2, got shape {p.shape}")
    diff = p[:, None, :] - p[None, :, :]
    return diff, np.linalg.norm(diff, axis=2)


def link_weights(d_m, params: FiedlerParams) -> np.ndarray:
    """w(d) of (3.29) (elementwise): 1 for d < r̲, 0 for d > r̄, (r̲/d)^n_PL otherwise.

    Parameters
    ----------
    d_m : array_like
        Distances, m.
    params : FiedlerParams
        r̲, r̄ (m), n_PL and α_SNR,PL of (3.28).

    Returns
    -------
    numpy.ndarray
        Weights in [0, 1].

    Raises
    ------
    ValueError
        ``d_m`` not convertible to floats.
    """
    d = np.asarray(d_m, dtype=float)
    with np.errstate(divide="ignore"):
        mid = (params.r_sat_m / np.where(d > 0, d, 1.0)) ** params.n_pl
    return np.where(d < params.r_sat_m, 1.0, np.where(d > params.r_cut_m, 0.0, mid))


def _dweight(d, params: FiedlerParams):
    inside = (d >= params.r_sat_m) & (d <= params.r_cut_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        val = -params.n_pl * params.r_sat_m**params.n_pl / np.where(d > 0, d, 1.0) ** (params.n_pl + 1)
    return np.where(inside, val, 0.0)


def cutoff_snr(d_m, params: FiedlerParams) -> np.ndarray:
    """Cut-off SNR model (3.28): α/r̲^n for d < r̲, 0 for d > r̄, α/d^n otherwise.

    Parameters
    ----------
    d_m : array_like
        Distances, m.
    params : FiedlerParams
        r̲, r̄ (m), n_PL and α_SNR,PL of (3.28).

    Returns
    -------
    numpy.ndarray
        SNR, linear.

    Raises
    ------
    ValueError
        ``d_m`` not convertible to floats.
    """
    return params.alpha_snr / params.r_sat_m**params.n_pl * link_weights(d_m, params)


def laplacian(q, params: FiedlerParams) -> np.ndarray:
    """Weighted Laplacian L = diag(W1) − W of the complete graph with weights (3.29).

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Node positions, m (m >= 2).
    params : FiedlerParams
        r̲, r̄ (m), n_PL and α_SNR,PL of (3.28).

    Returns
    -------
    numpy.ndarray, shape (m, m)
        L.

    Raises
    ------
    ValueError
        ``q`` not an (m >= 2, 2) array.
    """
    _, d = _pairwise(q)
    w = link_weights(d, params)
    np.fill_diagonal(w, 0.0)
    return np.diag(w.sum(axis=1)) - w


def fiedler(q, params: FiedlerParams) -> tuple[float, np.ndarray]:
    """(λ₂, unit Fiedler vector) of :func:`laplacian`.

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Node positions, m (m >= 2).
    params : FiedlerParams
        r̲, r̄ (m), n_PL and α_SNR,PL of (3.28).

    Returns
    -------
    lambda2 : float
        The second-smallest eigenvalue of L.
    u : numpy.ndarray, shape (m,)
        A unit eigenvector of λ₂.

    Raises
    ------
    ValueError
        ``q`` not an (m >= 2, 2) array.
    """
    vals, vecs = np.linalg.eigh(laplacian(q, params))
    return float(vals[1]), vecs[:, 1]


def fiedler_gradient(q, params: FiedlerParams, movable=None) -> np.ndarray:
    """∂λ₂/∂q_i = Σ_j w'(d_ij) (u_i − u_j)² (q_i − q_j)/d_ij for the nodes ``movable``.

    Valid for a simple λ₂.

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Node positions, m (m >= 2).
    params : FiedlerParams
        r̲, r̄ (m), n_PL and α_SNR,PL of (3.28).
    movable : array_like of int, optional
        Node indices (default: all but the first and last).

    Returns
    -------
    numpy.ndarray, shape (len(movable), 2)
        The gradient, 1/m.

    Raises
    ------
    ValueError
        ``q`` not an (m >= 2, 2) array.
    IndexError
        A ``movable`` index out of range.
    """
    diff, d = _pairwise(q)
    _, u = fiedler(q, params)
    dw = _dweight(d, params)
    np.fill_diagonal(dw, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(d[..., None] > 0, diff / np.where(d > 0, d, 1.0)[..., None], 0.0)
    du2 = (u[:, None] - u[None, :]) ** 2
    grad = np.einsum("ij,ijk->ik", dw * du2, unit)
    idx = np.arange(1, q.shape[0] - 1) if movable is None else np.asarray(movable)
    return grad[idx]
