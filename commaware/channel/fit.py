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
  the binned empirical variogram of the OLS residuals (checked by the REML profile against a
  second fit on shorter lags when its sill lies beyond the lags it saw, ``beta_rule="select"``),
  then exact (or block-composite) REML for the nugget ratio rho²/xi² at that beta with one
  spectral factorisation, the drift by GLS (:func:`fit_fast_factor` also returns Lemma 2's
  Cholesky factor).

Conventions shared by the whole channel package (see :func:`link_distances`): the
regressor of the path loss is 10 log10 max(||q - q_b||, D_MIN_M) with D_MIN_M = 1 m, the
reference distance of alpha_PL (the far-field log-distance law (2.1) is not meant for
d < 1 m, and the clip keeps the point q = q_b finite).

Layout: each estimator lives in its own module, this module re-exports their public names (the
helpers are public in their own modules):

* :mod:`.fit_base` — ChannelFit, the regressors of (2.1), Lemma 1's least-squares path loss and its
  exact covariance;
* :mod:`.lemma1` — Lemma 1 (:func:`fit_lemma1`, :func:`empirical_correlation`);
* :mod:`.likelihood` — the exact and Vecchia (RE)ML estimator (:func:`fit_ml`);
* :mod:`.variogram` — the variogram fit of beta (step 1 of the fast estimator);
* :mod:`.spectral_reml` — the spectral / blocked REML of tau (step 2 of the fast estimator);
* :mod:`.fast_fit` — the fast refined estimator (:func:`fit_fast`, :func:`fit_fast_factor`).
"""

from __future__ import annotations

from .fit_base import (  # noqa: F401
    D_MIN_M,
    MIN_SAMPLES,
    link_distances,
    design_matrix,
    ChannelFit,
    fit_path_loss,
    COV_DENSE_MAX_M,
    path_loss_fit_covariance,
)
from .lemma1 import (  # noqa: F401
    LEMMA1_SOLVE_RTOL,
    MAX_LAG_BETAS,
    DEFAULT_N_BINS,
    TARGET_PAIRS_PER_BIN,
    MIN_BINS,
    FINE_PER_BIN,
    PILOT_MIN_PAIRS,
    LEMMA1_WEIGHTS,
    MIN_PAIRS_PER_BIN,
    empirical_correlation,
    fit_lemma1,
)
from .likelihood import (  # noqa: F401
    EXACT_MAX_M,
    VECCHIA_NEIGHBORS,
    SCAN_M,
    SCAN_EXACT_MAX_M,
    SCAN_BETAS,
    SCAN_TAUS,
    ML_FTOL,
    fit_ml,
)
from .variogram import (  # noqa: F401
    FAST_PAIRS_PER_BIN,
    FAST_MIN_BINS,
    FAST_MAX_BINS,
    FAST_BETA_GRID,
    FAST_VARIO_WEIGHTS,
)
from .spectral_reml import (  # noqa: F401
    FAST_EIGH_MAX_M,
)
from .fast_fit import (  # noqa: F401
    FAST_VARIO_MAX_M,
    FAST_EXACT_MAX_M,
    FAST_MAX_LAG_FRACTION,
    FAST_FULL_MAX_M,
    FAST_LAG_BETAS,
    FAST_TAU_GRID,
    FAST_REML_SUBSAMPLES,
    fit_fast,
    fit_fast_factor,
)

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
