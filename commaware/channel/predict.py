"""Channel prediction at unvisited points: Lemma 2 and the four predictors of 3.1.

Predictors (``PREDICTORS``), dissertation (3.1)-(3.8):

=============  =====================================  ==========================================
name           mean  Ῡ_dB(q)                           variance  σ²_dB(q)
=============  =====================================  ==========================================
"det_pl"       H_q θ_PL                      (3.1)    0                                   (3.2)
"prob_pl"      H_q θ_PL                      (3.3)    χ² = ξ² + ρ²                        (3.4)
"det_plsh"     H_q θ_PL + Ψᵀ Φ⁻¹ (Y - H θ)   (3.5)    0                                   (3.6)
"prob_plsh"    H_q θ_PL + Ψᵀ Φ⁻¹ (Y - H θ)   (3.7)    ξ² + ρ² - Ψᵀ Φ⁻¹ Ψ                  (3.8)
=============  =====================================  ==========================================

with Φ = Ω_Q + ρ² I, [Ω_Q]_ij = ξ² exp(-||q_i - q_j||/β), Ψ(q) = ξ² [exp(-||q - q_i||/β)]_i
(Lemma 2, (2.2)-(2.3)).  "prob_plsh" is Lemma 2 itself; β → 0 gives (2.4)-(2.5), i.e. "prob_pl".
σ² is the variance of a new measurement at q (shadowing + multipath), which is what (2.13) and
the coverage of measured values use.

Path loss at q uses max(||q - q_b||, D_MIN_M) (see :mod:`commaware.channel.fit`).
Dimensions: prediction points may be 2-D while the samples (and q_b) are 3-D; they are then
lifted to the plane z = ``z_m`` (a required argument in that case).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg
from scipy.linalg import lapack
from scipy.spatial.distance import cdist

from .fit import design_matrix, link_distances
from .types import ChannelError, ChannelParams, LinkSamples

__all__ = ["PREDICTORS", "Prediction", "ChannelPredictor", "expected_inverse_cnr_from_db"]

PREDICTORS = ("det_pl", "prob_pl", "det_plsh", "prob_plsh")
#: default number of prediction points handled per block (memory O(chunk x m)).
DEFAULT_CHUNK = 2048

try:  # the formula (2.13) lives in commaware.comm when that module provides it
    from commaware.comm import expected_inverse_cnr as _comm_expected_inverse_cnr  # type: ignore
except Exception:  # pragma: no cover - depends on another module being present
    _comm_expected_inverse_cnr = None


def expected_inverse_cnr_from_db(mean_db, var_db) -> np.ndarray:
    """(2.13): E{1/Υ} = exp((ln10/10)² σ²_dB / 2) / Ῡ, Ῡ = 10^(Ῡ_dB/10), for Υ_dB ~ N(Ῡ_dB, σ²_dB).

    Computed in the log domain (exp((ln10/10)² σ²/2 - (ln10/10) Ῡ_dB)) so it neither
    overflows nor underflows for realistic CNRs.
    """
    mu = np.asarray(mean_db, dtype=float)
    v = np.asarray(var_db, dtype=float)
    if np.any(v < 0):
        raise ValueError("var_db: prediction variances must be >= 0")
    c = math.log(10.0) / 10.0
    return np.exp(0.5 * c * c * v - c * mu)


@dataclasses.dataclass(frozen=True, eq=False)
class Prediction:
    """Predicted CNR at a set of points: mean Ῡ_dB (dB), variance σ²_dB (dB², >= 0), predictor name."""

    mean_db: np.ndarray
    var_db: np.ndarray
    predictor: str

    @property
    def std_db(self) -> np.ndarray:
        return np.sqrt(self.var_db)


def _check_params(params: ChannelParams, name: str) -> None:
    if not isinstance(params, ChannelParams):
        raise TypeError(f"params: expected ChannelParams, got {type(params).__name__}")
    for f in ("alpha_db", "n_pl", "xi2_db", "beta_m", "rho2_db"):
        v = getattr(params, f)
        if not np.isfinite(v):
            raise ChannelError(f"{name}: params.{f} must be finite, got {v}")
    if params.xi2_db < 0 or params.rho2_db < 0:
        raise ChannelError(f"{name}: params.xi2_db and params.rho2_db must be >= 0")
    if params.beta_m <= 0:
        raise ChannelError(f"{name}: params.beta_m must be > 0, got {params.beta_m}")


@dataclasses.dataclass(frozen=True, eq=False)
class ChannelPredictor:
    """Lemma 2 for one link, with Φ = Ω_Q + ρ² I factorised once.

    Build with :meth:`from_samples`.  Fields: the sample positions ``q`` (m, d), ``q_b``,
    ``params``, the lower Cholesky factor ``chol`` of Φ (m, m), ``weights`` = Φ⁻¹ (Y - H θ_PL)
    (m,), and ``name`` (the link).  Immutable; predict() is thread-safe.
    """

    q: np.ndarray
    q_b: np.ndarray
    params: ChannelParams
    chol: np.ndarray
    weights: np.ndarray
    name: str = ""

    @classmethod
    def from_samples(cls, samples: LinkSamples, params: ChannelParams) -> "ChannelPredictor":
        """Factorise Φ = ξ² exp(-D_Q/β) + ρ² I (one Cholesky, O(m³)) and solve Φ w = Y - H_Q θ_PL.

        Raises ChannelError naming the link if Φ is not positive definite (e.g. duplicate sample
        positions with ρ² = 0) or the parameters are invalid.
        """
        if not isinstance(samples, LinkSamples):
            raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
        name = samples.name or "link"
        _check_params(params, name)
        if samples.m < 1:
            raise ChannelError(f"{name}: no samples to condition on")
        if params.xi2_db == 0 and params.rho2_db == 0:
            raise ChannelError(f"{name}: xi2_db = rho2_db = 0, Φ = 0 is singular")
        q = samples.q
        theta = np.array([params.alpha_db, params.n_pl])
        resid = samples.y_db - design_matrix(link_distances(q, samples.q_b)) @ theta
        m = samples.m
        Phi = cdist(q, q)
        np.multiply(Phi, -1.0 / params.beta_m, out=Phi)
        np.exp(Phi, out=Phi)
        Phi *= params.xi2_db
        Phi.flat[:: m + 1] += params.rho2_db
        L, info = lapack.dpotrf(Phi, lower=1, clean=1, overwrite_a=1)
        if info != 0:
            raise ChannelError(
                f"{name}: Φ = Ω + ρ² I is not positive definite (leading minor {info}); "
                "duplicate sample positions need rho2_db > 0"
            )
        z = scipy.linalg.solve_triangular(L, resid, lower=True, check_finite=False)
        w = scipy.linalg.solve_triangular(L, z, lower=True, trans="T", check_finite=False)
        L.setflags(write=False)
        w.setflags(write=False)
        return cls(q=q, q_b=samples.q_b, params=params, chol=L, weights=w, name=samples.name)

    @property
    def m(self) -> int:
        return int(self.q.shape[0])

    def _points(self, points, z_m) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        d = self.q.shape[1]
        if pts.ndim != 2:
            raise ChannelError(f"points: expected an (n, {d}) array, got shape {pts.shape}")
        if pts.shape[1] == d:
            if z_m is not None and d == 2:
                raise ChannelError("z_m: only meaningful for 2-D points with 3-D samples")
        elif pts.shape[1] == 2 and d == 3:
            if z_m is None:
                raise ChannelError(
                    f"z_m: the samples of {self.name or 'link'} are 3-D, give the height of the 2-D points"
                )
            if not np.isfinite(z_m):
                raise ChannelError(f"z_m: must be finite, got {z_m}")
            pts = np.column_stack([pts, np.full(pts.shape[0], float(z_m))])
        else:
            raise ChannelError(f"points: {pts.shape[1]}-D but the samples of {self.name or 'link'} are {d}-D")
        if not np.all(np.isfinite(pts)):
            raise ChannelError("points: non-finite position")
        return pts

    def path_loss_db(self, points, z_m: float | None = None) -> np.ndarray:
        """H_q θ_PL at the points, dB (3.1)."""
        pts = self._points(points, z_m)
        return design_matrix(link_distances(pts, self.q_b)) @ np.array([self.params.alpha_db, self.params.n_pl])

    def predict(
        self,
        points,
        predictor: str = "prob_plsh",
        z_m: float | None = None,
        chunk_size: int = DEFAULT_CHUNK,
    ) -> Prediction:
        """Predicted mean and variance of the CNR at ``points`` (n, d) by ``predictor``.

        Lemma 2 (2.2)-(2.3) for "prob_plsh"; see the module table for the others.  Vectorised
        over blocks of ``chunk_size`` points (memory O(chunk_size x m)); the variance
        χ² - ||L⁻¹Ψ||² is clipped at 0 against round-off.  2-D points with 3-D samples need
        ``z_m``.
        """
        if predictor not in PREDICTORS:
            raise ValueError(f"predictor: expected one of {PREDICTORS}, got {predictor!r}")
        if not (isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1):
            raise ValueError(f"chunk_size: must be a positive integer, got {chunk_size}")
        pts = self._points(points, z_m)
        n = pts.shape[0]
        p = self.params
        chi2 = p.xi2_db + p.rho2_db
        mean = design_matrix(link_distances(pts, self.q_b)) @ np.array([p.alpha_db, p.n_pl])
        if predictor == "det_pl":
            return Prediction(mean, np.zeros(n), predictor)
        if predictor == "prob_pl":
            return Prediction(mean, np.full(n, chi2), predictor)
        var = np.zeros(n)
        need_var = predictor == "prob_plsh"
        for a in range(0, n, chunk_size):
            b = min(n, a + chunk_size)
            Psi = cdist(pts[a:b], self.q)
            np.multiply(Psi, -1.0 / p.beta_m, out=Psi)
            np.exp(Psi, out=Psi)
            Psi *= p.xi2_db  # (c, m): rows are Ψ(q)^T
            mean[a:b] += Psi @ self.weights
            if need_var:
                V = scipy.linalg.solve_triangular(self.chol, Psi.T, lower=True, check_finite=False)
                var[a:b] = chi2 - np.einsum("ij,ij->j", V, V)
        if need_var:
            np.maximum(var, 0.0, out=var)
        return Prediction(mean, var, predictor)

    def expected_inverse_cnr(
        self,
        points,
        predictor: str = "prob_plsh",
        z_m: float | None = None,
        chunk_size: int = DEFAULT_CHUNK,
    ) -> np.ndarray:
        """E{1/Υ(q)} of (2.13) from the predictor's mean and variance (1/linear CNR units)."""
        pr = self.predict(points, predictor, z_m=z_m, chunk_size=chunk_size)
        if _comm_expected_inverse_cnr is not None:
            return np.asarray(_comm_expected_inverse_cnr(pr.mean_db, pr.var_db), dtype=float)
        return expected_inverse_cnr_from_db(pr.mean_db, pr.var_db)
