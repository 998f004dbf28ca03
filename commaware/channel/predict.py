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

Refined predictors (``REFINED_PREDICTORS``, not in the dissertation; opt-in, for parameters
estimated from the same samples, e.g. by ``fit_fast`` / ``fit_ml``): same mean as "prob_plsh",

* "prob_plsh_uk": the universal-kriging variance, i.e. (2.3) plus the drift-uncertainty term
  (h - Hᵀ Φ⁻¹ Ψ)ᵀ (Hᵀ Φ⁻¹ H)⁻¹ (h - Hᵀ Φ⁻¹ Ψ), h = H_qᵀ — the variance of the prediction error
  when θ_PL is the GLS estimate (H^T Φ⁻¹ H)⁻¹ Hᵀ Φ⁻¹ Y from the same samples (then the mean is
  the universal-kriging BLUP); Lemma 2 treats θ_PL as known;
* "prob_plsh_ukt": "prob_plsh_uk" × (t_{0.975, m-2} / z_{0.975})², the small-sample correction
  for the estimated scale ξ² (the ±1.96σ interval becomes the Student-t interval with m - 2
  degrees of freedom); → 1 for large m;
* "prob_plsh_cq": "prob_plsh_uk" × (q / z_{0.975})² with q the conformal quantile of the
  normalised leave-one-out residuals of the conditioning samples themselves: s_i = |e_i| / √v_i,
  e_i = [P Y]_i / P_ii, v_i = 1 / P_ii (the universal-kriging leave-one-out residual and its
  variance in closed form, P = Φ⁻¹ - Φ⁻¹ H (Hᵀ Φ⁻¹ H)⁻¹ Hᵀ Φ⁻¹; Dubrule 1983), q = the
  ⌈0.95 (m + 1)⌉-th smallest s_i (normalised-score jackknife conformal prediction; Vovk et al.
  2005, Barber et al. 2021).  The ±1.96σ interval of this predictor is then mean ± q σ_UK: its
  95 % coverage does not rely on the Gaussian tails of (2.1), only on the held-out point being
  exchangeable with the samples (random hold-outs).  Its "variance" is calibrated for the 95 %
  interval, not a variance to use in (2.13).  With m < CONFORMAL_MIN_M (19) the order statistic
  does not exist and the predictor is "prob_plsh_ukt".

Path loss at q uses max(||q - q_b||, D_MIN_M) (see :mod:`commaware.channel.fit`).
Dimensions: prediction points may be 2-D while the samples (and q_b) are 3-D; they are then
lifted to the plane z = ``z_m`` (a required argument in that case).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from scipy.linalg import blas, lapack

from . import kernels as _kernels
from . import linalg_kernels as _linalg
from .fit import D_MIN_M, design_matrix, link_distances
from .types import ChannelError, ChannelParams, LinkSamples

__all__ = [
    "PREDICTORS",
    "REFINED_PREDICTORS",
    "ALL_PREDICTORS",
    "Prediction",
    "ChannelPredictor",
    "expected_inverse_cnr_from_db",
    "small_sample_factor",
    "fit_predict_fast",
    "check_params", "exp_covariance", "lift_points", "phi_cholesky", "small_sample_factor_cached", "tri_solve", "tri_inverse",
]

PREDICTORS = ("det_pl", "prob_pl", "det_plsh", "prob_plsh")
#: refined predictors (module docstring): Lemma 2 + drift uncertainty (+ small-sample t scaling, or
#: the conformal quantile of the leave-one-out residuals).
REFINED_PREDICTORS = ("prob_plsh_uk", "prob_plsh_ukt", "prob_plsh_cq")
ALL_PREDICTORS = PREDICTORS + REFINED_PREDICTORS
#: number of path-loss parameters (alpha_PL, n_PL), the degrees of freedom lost to the drift.
N_DRIFT = 2
#: interval level of the conformal predictor "prob_plsh_cq", and the fewest samples for which its
#: order statistic ⌈level (m + 1)⌉ <= m exists.
CONFORMAL_LEVEL = 0.95
CONFORMAL_MIN_M = 19
#: default number of prediction points handled per block (memory O(chunk x m)).
DEFAULT_CHUNK = 2048
#: up to this many samples the predictor also keeps L⁻¹ (the inverse of Φ's Cholesky factor; one LAPACK
#: dtrtri, m³/3 flops, 8 m² bytes): the variance at n points is then one triangular matrix product
#: L⁻¹ Ψᵀ (BLAS dtrmm, n m² flops; several times faster than the triangular solve of the same flop
#: count) and the leave-one-out scores of "prob_plsh_cq" are O(m²).  Above, triangular solves only.
CHOL_INV_MAX_M = 4000

try:  # the formula (2.13) lives in commaware.comm when that module provides it
    from commaware.comm import expected_inverse_cnr as _comm_expected_inverse_cnr  # type: ignore
except Exception:  # pragma: no cover - depends on another module being present
    _comm_expected_inverse_cnr = None


def expected_inverse_cnr_from_db(mean_db, var_db) -> np.ndarray:
    """(2.13): E{1/Υ} = exp((ln10/10)² σ²_dB / 2) / Ῡ, Ῡ = 10^(Ῡ_dB/10), for Υ_dB ~ N(Ῡ_dB, σ²_dB).

    Computed in the log domain (exp((ln10/10)² σ²/2 - (ln10/10) Ῡ_dB)) so it neither
    overflows nor underflows for realistic CNRs.

    Parameters
    ----------
    mean_db : array_like
        Ῡ_dB, dB (re 1/W for a result in W).
    var_db : array_like
        σ²_dB, dB² (>= 0).

    Returns
    -------
    numpy.ndarray
        E{1/Υ}, in the reciprocal unit of Υ (W for Υ in 1/W).

    Raises
    ------
    ValueError
        A negative ``var_db``; shapes that do not broadcast.
    """
    mu = np.asarray(mean_db, dtype=float)
    v = np.asarray(var_db, dtype=float)
    if np.any(v < 0):
        raise ValueError("var_db: prediction variances must be >= 0")
    c = math.log(10.0) / 10.0
    return np.exp(0.5 * c * c * v - c * mu)


def small_sample_factor(m: int, level: float = 0.95) -> float:
    """(t_{(1+level)/2, m-2} / z_{(1+level)/2})², the variance scaling of "prob_plsh_ukt"."""
    from scipy import special

    dof = int(m) - N_DRIFT
    if dof < 1:
        raise ChannelError(f"m: the small-sample correction needs m > {N_DRIFT} samples, got {m}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level: must be in (0, 1), got {level}")
    pr = 0.5 * (1.0 + level)
    return float((special.stdtrit(dof, pr) / special.ndtri(pr)) ** 2)


def tri_solve(L: np.ndarray, B: np.ndarray, trans: int = 0) -> np.ndarray:
    """L⁻¹ B (trans=0) or L⁻ᵀ B (trans=1) for lower-triangular L: LAPACK dtrtrs called the way
    scipy.linalg.solve_triangular(check_finite=False) calls it (same result), without its
    per-call validation overhead."""
    if L.flags.f_contiguous:
        X, info = lapack.dtrtrs(L, B, lower=1, trans=trans)
    else:  # C-ordered factor: solve the transposed (upper) system, as scipy does
        X, info = lapack.dtrtrs(L.T, B, lower=0, trans=1 - trans)
    if info != 0:
        raise ChannelError(f"chol: triangular solve failed (info = {info}); the factor is singular")
    return X


def tri_inverse(L: np.ndarray) -> tuple[np.ndarray, int]:
    """(L⁻¹, info) for a lower-triangular L (strict upper triangle 0, as dpotrf's clean factor; info
    as LAPACK dtrtri: > 0 if L is singular): compiled 2 x 2 block recursion in one buffer
    (:func:`linalg_kernels.tri_inverse`), Fortran-ordered, strict upper triangle 0; the same values
    as dtrtri to round-off (tests/test_predict.py)."""
    return _linalg.tri_inverse(L)


@functools.lru_cache(maxsize=1)
def _conformal_z() -> float:
    """z_{(1 + CONFORMAL_LEVEL) / 2} (1.96 for 95 %)."""
    from scipy import special

    return float(special.ndtri(0.5 * (1.0 + CONFORMAL_LEVEL)))


@functools.lru_cache(maxsize=256)
def small_sample_factor_cached(m: int) -> float:
    return small_sample_factor(m)


def lift_points(points, z_m, d: int, name: str) -> np.ndarray:
    """Points as a finite (n, d) array; 2-D points with 3-D samples are lifted to the plane z = z_m."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if pts.ndim != 2:
        raise ChannelError(f"points: expected an (n, {d}) array, got shape {pts.shape}")
    if pts.shape[1] == d:
        if z_m is not None and d == 2:
            raise ChannelError("z_m: only meaningful for 2-D points with 3-D samples")
    elif pts.shape[1] == 2 and d == 3:
        if z_m is None:
            raise ChannelError(f"z_m: the samples of {name} are 3-D, give the height of the 2-D points")
        if not np.isfinite(z_m):
            raise ChannelError(f"z_m: must be finite, got {z_m}")
        pts = np.column_stack([pts, np.full(pts.shape[0], float(z_m))])
    else:
        raise ChannelError(f"points: {pts.shape[1]}-D but the samples of {name} are {d}-D")
    if not np.all(np.isfinite(pts)):
        raise ChannelError("points: non-finite position")
    return pts


def exp_covariance(a: np.ndarray, b: np.ndarray, params: ChannelParams) -> np.ndarray:
    """ξ² exp(-||a_i - b_j|| / β), shape (len(a), len(b)), C order: Ω between two point sets (Ψ of
    Lemma 2); compiled (:func:`kernels.exp_cov`: distances and a vectorised exp fused, within a few
    ulp of cdist + np.exp, ~2x faster)."""
    return _kernels.exp_cov(np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float),
                            float(params.beta_m), float(params.xi2_db))


def phi_cholesky(q: np.ndarray, params: ChannelParams, name: str, what: str = "Φ = Ω + ρ² I") -> np.ndarray:
    """Lower Cholesky factor of Φ = ξ² exp(-D_Q/β) + ρ² I on the positions q (Lemma 2); ChannelError
    naming ``what`` of link ``name`` when Φ is not positive definite."""
    m = q.shape[0]
    Phi = exp_covariance(q, q, params)
    Phi.flat[:: m + 1] += params.rho2_db
    L, info = lapack.dpotrf(Phi, lower=1, clean=1, overwrite_a=1)
    if info != 0:
        raise ChannelError(
            f"{name}: {what} is not positive definite (leading minor {info}); "
            "duplicate sample positions need rho2_db > 0"
        )
    return L


@dataclasses.dataclass(frozen=True, eq=False)
class Prediction:
    """Predicted CNR at a set of points.

    Parameters
    ----------
    mean_db : numpy.ndarray, shape (n,)
        Mean Ῡ_dB, dB.
    var_db : numpy.ndarray, shape (n,)
        Variance σ²_dB, dB² (>= 0).
    predictor : str
        Name of the predictor (``ALL_PREDICTORS``).

    Attributes
    ----------
    std_db : numpy.ndarray
        √var_db, dB.

    Raises
    ------
    None
        No validation (built by :meth:`ChannelPredictor.predict`).
    """

    mean_db: np.ndarray
    var_db: np.ndarray
    predictor: str

    @property
    def std_db(self) -> np.ndarray:
        return np.sqrt(self.var_db)


def check_params(params: ChannelParams, name: str) -> None:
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
    (m,), and ``name`` (the link); for the refined predictors ``h_white`` = L⁻¹ H_Q (m, 2) and
    ``drift_gram`` = H_Qᵀ Φ⁻¹ H_Q (2, 2) and its inverse ``drift_gram_inv`` (computed by the
    constructors; None if H_Qᵀ Φ⁻¹ H_Q is singular, e.g. all samples at one distance), and, for
    m <= CHOL_INV_MAX_M, ``chol_inv`` = L⁻¹ (m, m, lower triangular; Fortran order) and ``design`` = H_Q (m, 2).
    Immutable; predict() is thread-safe.

    Attributes
    ----------
    q : numpy.ndarray, shape (m, d)
        Sample positions, m.
    q_b : numpy.ndarray, shape (d,)
        The other end of the link, m.
    params : ChannelParams
        Parameters of (2.1).
    chol : numpy.ndarray, shape (m, m)
        Lower Cholesky factor of Φ, dB.
    weights : numpy.ndarray, shape (m,)
        Φ⁻¹ (Y - H θ_PL), 1/dB.
    name : str
        The link.
    h_white, drift_gram, drift_gram_inv, chol_inv, design : numpy.ndarray or None
        The refined predictors' pieces above.

    Raises
    ------
    TypeError, ChannelError
        From the constructors (:meth:`from_samples`, :meth:`from_cholesky`): not a
        LinkSamples/ChannelParams, invalid parameters, no samples, Φ singular or not positive
        definite, a factor of the wrong shape or with a non-positive diagonal. The bare
        dataclass constructor does not validate.
    """

    q: np.ndarray
    q_b: np.ndarray
    params: ChannelParams
    chol: np.ndarray
    weights: np.ndarray
    name: str = ""
    h_white: np.ndarray | None = None
    drift_gram: np.ndarray | None = None
    drift_gram_inv: np.ndarray | None = None
    chol_inv: np.ndarray | None = None
    design: np.ndarray | None = None

    @classmethod
    def from_samples(cls, samples: LinkSamples, params: ChannelParams) -> "ChannelPredictor":
        """Factorise Φ = ξ² exp(-D_Q/β) + ρ² I (one Cholesky, O(m³)) and solve Φ w = Y - H_Q θ_PL.

        Parameters
        ----------
        samples : LinkSamples
            The m >= 1 measurements of the link (positions m, CNR dB) to condition on.
        params : ChannelParams
            Channel parameters θ_PL = (α_PL,dB, n_PL), ξ² (dB²), β (m), ρ² (dB²) of (2.1), in
            the unit of ``samples``.

        Returns
        -------
        ChannelPredictor
            The factorised Lemma 2 predictor of the link.

        Raises
        ------
        TypeError
            ``samples`` not a LinkSamples or ``params`` not a ChannelParams.
        ChannelError
            (a ValueError) naming the link: a parameter not finite, ξ² or ρ² negative, β <= 0;
            no samples; ξ² = ρ² = 0; Φ not positive definite (e.g. duplicate sample positions
            with ρ² = 0).
        """
        if not isinstance(samples, LinkSamples):
            raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
        name = samples.name or "link"
        check_params(params, name)
        if samples.m < 1:
            raise ChannelError(f"{name}: no samples to condition on")
        if params.xi2_db == 0 and params.rho2_db == 0:
            raise ChannelError(f"{name}: xi2_db = rho2_db = 0, Φ = 0 is singular")
        return cls._from_factor(samples, params, phi_cholesky(samples.q, params, name))

    @classmethod
    def from_cholesky(cls, samples: LinkSamples, params: ChannelParams, chol: np.ndarray) -> "ChannelPredictor":
        """Like :meth:`from_samples` with the lower Cholesky factor of Φ already computed (e.g. by
        ``fit_fast_factor``): no O(m³) step.  ``chol`` must be (m, m) lower triangular with
        L Lᵀ = Φ(params) — only its shape and diagonal are checked."""
        if not isinstance(samples, LinkSamples):
            raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
        name = samples.name or "link"
        check_params(params, name)
        L = np.asarray(chol, dtype=float)
        if L.shape != (samples.m, samples.m):
            raise ChannelError(f"chol: expected shape ({samples.m}, {samples.m}) for {name}, got {L.shape}")
        if not np.all(np.diag(L) > 0):
            raise ChannelError(f"chol: {name}: the factor must have a positive diagonal")
        return cls._from_factor(samples, params, L)

    @classmethod
    def _from_factor(cls, samples: LinkSamples, params: ChannelParams, L: np.ndarray,
                     H: np.ndarray | None = None, white: np.ndarray | None = None) -> "ChannelPredictor":
        """The predictor from the factor L of Φ; ``H``: H_Q of these samples if already built;
        ``white``: L⁻¹ [Y - H_Q θ_PL, H_Q] (m, 3) at these params if already computed (fit_fast's GLS)."""
        q = samples.q
        if H is None:
            H = design_matrix(link_distances(q, samples.q_b))
        if white is not None:
            Z = white
        else:
            theta = np.array([params.alpha_db, params.n_pl])
            rhs = np.column_stack([samples.y_db - H @ theta, H])
            # L⁻¹ [Y - Hθ, H]: compiled forward substitution for a Fortran-ordered factor (dpotrf's; a
            # user's chol from from_cholesky may be C-ordered: LAPACK)
            Z = _linalg.lower_solve(L, rhs) if L.flags.f_contiguous else tri_solve(L, rhs)
        # Φ⁻¹ (Y - Hθ) = L⁻ᵀ [L⁻¹ (Y - Hθ)] by LAPACK (a compiled back substitution in vector lanes
        # is ~15 µs faster at m = 300 but sums in another order: every prediction downstream would move
        # by round-off for < 1 % of a fold)
        w = tri_solve(L, Z[:, 0], trans=1)
        Hw = np.ascontiguousarray(Z[:, 1:])
        A = Hw.T @ Hw
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        gram = A if det > 1e-12 * A[0, 0] * A[1, 1] else None
        Ainv = None
        if gram is not None:  # 2 x 2 inverse in closed form (np.linalg.inv costs ~30 µs of overhead)
            Ainv = np.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det
        Linv = None
        if samples.m <= CHOL_INV_MAX_M:
            Lf = L if L.flags.f_contiguous else np.asfortranarray(L)
            Linv, info = tri_inverse(Lf)
            if info != 0:
                Linv = None
        for arr in (L, w, Hw, A, H) + tuple(a for a in (Ainv, Linv) if a is not None):
            arr.setflags(write=False)
        return cls(
            q=q, q_b=samples.q_b, params=params, chol=L, weights=w, name=samples.name,
            h_white=Hw if gram is not None else None, drift_gram=gram, drift_gram_inv=Ainv,
            chol_inv=Linv, design=H,
        )

    @property
    def m(self) -> int:
        return int(self.q.shape[0])

    @functools.cached_property
    def loo_scores(self) -> np.ndarray:
        """Normalised universal-kriging leave-one-out residuals s_i = |e_i| / √v_i of the samples,
        e_i = [P Y]_i / P_ii, v_i = 1 / P_ii (module docstring, "prob_plsh_cq"), without refitting:
        one triangular inverse, O(m³).  ~|N(0, 1)| when Φ and the Gaussian model are right."""
        name = self.name or "link"
        if self.drift_gram is None:
            raise ChannelError(f"{name}: H_Q^T Φ^-1 H_Q is singular, no leave-one-out residuals")
        Ainv = self.drift_gram_inv if self.drift_gram_inv is not None else np.linalg.inv(self.drift_gram)
        Linv = self.chol_inv
        if Linv is None:
            Lf = self.chol if self.chol.flags.f_contiguous else np.asfortranarray(self.chol)
            Linv, info = tri_inverse(Lf)  # L⁻¹ (m³/3 flops)
            if info != 0:
                raise ChannelError(f"{name}: chol is singular (dtrtri info = {info})")
        # diag Φ⁻¹ (the column sums of squares of L⁻¹), Φ⁻¹ H = L⁻ᵀ (L⁻¹ H) (the columns of L⁻¹ against
        # L⁻¹H) and, from them, P Y = Φ⁻¹(Y - Hθ) - Φ⁻¹H A⁻¹ Hᵀ Φ⁻¹(Y - Hθ) (any θ) and diag P: one
        # compiled pass over the columns of L⁻¹
        H = self.design if self.design is not None else self.chol @ self.h_white
        out, p_min = _linalg.loo_scores(np.ascontiguousarray(Linv.T), self.h_white, self.weights, H, Ainv)
        if not p_min > 0:
            raise ChannelError(f"{name}: leave-one-out variances are not positive (Φ is ill-conditioned)")
        out.setflags(write=False)
        return out

    @functools.cached_property
    def conformal_factor(self) -> float:
        """(q / z_{0.975})² of "prob_plsh_cq": q = the ⌈0.95 (m + 1)⌉-th smallest leave-one-out
        score; the t factor of "prob_plsh_ukt" when m < CONFORMAL_MIN_M."""
        m = self.m
        if m < CONFORMAL_MIN_M:
            return small_sample_factor_cached(m)
        k = math.ceil(CONFORMAL_LEVEL * (m + 1))
        q = float(np.partition(self.loo_scores, k - 1)[k - 1])
        return float((q / _conformal_z()) ** 2)

    def _points(self, points, z_m) -> np.ndarray:
        return lift_points(points, z_m, self.q.shape[1], self.name or "link")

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

        Lemma 2 (2.2)-(2.3) for "prob_plsh"; see the module table for the others ((3.1)-(3.8))
        and the module docstring for REFINED_PREDICTORS.  Vectorised over blocks of
        ``chunk_size`` points (memory O(chunk_size x m)); the variance χ² - ||L⁻¹Ψ||² is clipped
        at 0 against round-off (before the drift term and the t scaling are added).

        Parameters
        ----------
        points : array_like, shape (n, d)
            Prediction positions, m, of the samples' dimension d (2-D points with 3-D samples
            are lifted to the plane z = ``z_m``).
        predictor : str, default "prob_plsh"
            One of ``ALL_PREDICTORS``: "det_pl" (3.1)-(3.2), "prob_pl" (3.3)-(3.4), "det_plsh"
            (3.5)-(3.6), "prob_plsh" (3.7)-(3.8) = Lemma 2, or a refined predictor
            ("prob_plsh_uk", "prob_plsh_ukt", "prob_plsh_cq"; not in the dissertation).
        z_m : float, optional
            Height of 2-D ``points``, m; required when the samples are 3-D, refused otherwise.
        chunk_size : int, default DEFAULT_CHUNK = 2048
            Points handled per block (memory O(chunk_size x m); ours).

        Returns
        -------
        Prediction
            ``mean_db`` (n,) predicted mean CNR Ῡ_dB, dB (in the unit of the samples, e.g. dB
            re 1/mW for a campaign); ``var_db`` (n,) variance σ²_dB, dB² (>= 0); ``predictor``.

        Raises
        ------
        ValueError
            ``predictor`` not in ``ALL_PREDICTORS``; ``chunk_size`` not a positive integer.
        ChannelError
            (a ValueError) ``points`` not an (n, d) array of finite positions of the samples'
            dimension, ``z_m`` missing, misplaced or not finite; for a refined predictor,
            H_Qᵀ Φ⁻¹ H_Q singular (e.g. all samples at one distance), too few samples for the
            t factor (m <= 2), or non-positive leave-one-out variances ("prob_plsh_cq").
        """
        if predictor not in ALL_PREDICTORS:
            raise ValueError(f"predictor: expected one of {ALL_PREDICTORS}, got {predictor!r}")
        if not (isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1):
            raise ValueError(f"chunk_size: must be a positive integer, got {chunk_size}")
        pts = self._points(points, z_m)
        n = pts.shape[0]
        p = self.params
        chi2 = p.xi2_db + p.rho2_db
        hmat = _kernels.link_design(pts, self.q_b, D_MIN_M)  # design_matrix(link_distances(pts, q_b)), compiled
        mean = hmat @ np.array([p.alpha_db, p.n_pl])
        if predictor == "det_pl":
            return Prediction(mean, np.zeros(n), predictor)
        if predictor == "prob_pl":
            return Prediction(mean, np.full(n, chi2), predictor)
        var = np.zeros(n)
        need_var = predictor != "det_plsh"
        uk = predictor in REFINED_PREDICTORS
        if uk:
            if self.drift_gram is None:
                raise ChannelError(f"{self.name or 'link'}: H_Q^T Φ^-1 H_Q is singular, no drift-uncertainty term")
            if predictor == "prob_plsh_ukt":
                scale = small_sample_factor_cached(self.m)
            elif predictor == "prob_plsh_cq":
                scale = self.conformal_factor
            else:
                scale = 1.0
            Ainv = self.drift_gram_inv if self.drift_gram_inv is not None else np.linalg.inv(self.drift_gram)
            hq = hmat  # (n, 2)
        for a in range(0, n, chunk_size):
            b = min(n, a + chunk_size)
            Psi = exp_covariance(pts[a:b], self.q, p)  # (c, m): rows are Ψ(q)^T
            mean[a:b] += Psi @ self.weights
            if need_var:
                if self.chol_inv is not None:
                    # L⁻¹ Ψᵀ by BLAS dtrmm, in place in Ψ (Ψᵀ is Fortran-ordered; the mean above
                    # was its last use): no copy of the (m, c) block
                    V = blas.dtrmm(1.0, self.chol_inv, Psi.T, lower=1, overwrite_b=1)
                else:
                    V = tri_solve(self.chol, Psi.T)
                if uk and V.flags.f_contiguous:
                    # ||L⁻¹Ψ||², (L⁻¹H)ᵀ(L⁻¹Ψ) and the variance from them in one compiled pass over V
                    var[a:b] = _linalg.uk_variance(V.T, self.h_white, np.ascontiguousarray(hq[a:b]), Ainv, chi2, scale)
                    continue
                vb = np.maximum(chi2 - np.einsum("ij,ij->j", V, V), 0.0)
                if uk:
                    # h - H^T Φ^-1 Ψ = h - (L^-1 H)^T (L^-1 Ψ)
                    r = hq[a:b].T - self.h_white.T @ V  # (2, c)
                    vb += np.einsum("ic,ic->c", r, Ainv @ r)
                    vb *= scale
                var[a:b] = vb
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


def fit_predict_fast(samples: LinkSamples, **fit_kwargs):
    """``fit_fast`` and the Lemma 2 predictor at its estimate, sharing one factorisation.

    Falls back to :meth:`ChannelPredictor.from_samples` when the fit did not produce the
    factor (see :func:`fit_fast_factor`).

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link.
    **fit_kwargs
        Keywords of :func:`fit_fast` (vario_weights, seed, vario_max_m, exact_max_m,
        reml_subsample, beta_rule).

    Returns
    -------
    fit : ChannelFit
        As :func:`fit_fast`.
    predictor : ChannelPredictor
        Lemma 2 at ``fit.params``.

    Raises
    ------
    ValueError, TypeError, ChannelError
        As :func:`fit_fast`; TypeError also for an unknown keyword; ChannelError if Φ is not
        positive definite in the fallback (:meth:`ChannelPredictor.from_samples`).
    """
    from .fast_fit import fit_fast_core

    fit, L, H, white = fit_fast_core(samples, want_factor=True, **fit_kwargs)  # + H_Q and L⁻¹[Y - Hθ, H], reused
    if L is None:
        return fit, ChannelPredictor.from_samples(samples, fit.params)
    return fit, ChannelPredictor._from_factor(samples, fit.params, L, H, white)
