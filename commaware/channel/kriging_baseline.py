"""Reference predictor: gstools universal kriging with a log-distance drift.

This is the external baseline against which the Lemma 1 / Lemma 2 predictors of
ch. 2.1 are measured (`commaware.channel.quality`). It models the same channel
(2.1) the way a geostatistician would with an off-the-shelf package:

    gamma_dB(q) = a + b * log10(||q - q_b||) + Z(q) + eps(q),

with Z a zero-mean field of exponential covariance var * exp(-r / len_scale)
(the dissertation's xi²_dB exp(-r / beta)) and eps a nugget (the multipath
variance rho²_dB). Steps, all with gstools' public API:

1. de-trend the training values by ordinary least squares on [1, log10 d]
   (the same regressors as H_Q of Lemma 1, up to the factor -10; d clipped below at
   `fit.D_MIN_M` = 1 m like everywhere in the channel package);
2. the empirical (Matheron) variogram of the residuals, `gstools.vario_estimate`
   with gstools' standard bins (Sturges' rule up to a third of the bounding-box
   diameter), empty bins dropped; if fewer than MIN_BINS = 3 bins are non-empty (a
   handful of samples), MIN_BINS + 2 equal bins over the whole diameter instead;
3. `gstools.Exponential(dim=d).fit_variogram(..., nugget=True)`; a fit that stops at gstools' own
   evaluation budget (100 x the 3 parameters) is run again with REFIT_MAX_EVAL = 10 x that budget
   (:func:`gstools_kriging_refit`; issue 14: 9 of 300 folds of the 20-sample stress campaign) — the
   same iterations up to the default's cap, so a fit that converged within it is unchanged bit for bit;
4. `gstools.krige.Universal` with the drift function log10 ||q - q_b|| (the
   constant term is the unbiasedness condition), non-exact with the nugget as
   measurement error (gstools' defaults), so that the returned kriging variance
   ``sill - k^T A^-1 k`` is the variance of a *new measurement* (incl. nugget)
   at the target point, comparable to sigma²_dB of (2.3).
"""

from __future__ import annotations

import time

import numpy as np

from .fit import D_MIN_M
from .types import ChannelError, LinkSamples

__all__ = ["gstools_universal_kriging", "gstools_kriging_refit", "VariogramBudgetError", "MAX_VARIO_PAIRS_POINTS",
           "REFIT_MAX_EVAL"]

#: above this many training points, the empirical variogram is estimated on a seeded
#: random subset of this size (gstools ``sampling_size``); kriging still uses every point.
MAX_VARIO_PAIRS_POINTS = 2000
#: fewest non-empty variogram bins accepted for the 3-parameter (var, len_scale, nugget) fit
MIN_BINS = 3
#: the evaluation budget of the second variogram fit when the first stopped at gstools' default
#: (100 x the 3 fitted parameters = 300): ten times that
REFIT_MAX_EVAL = 3000


class VariogramBudgetError(ChannelError):
    """gstools' variogram fit stopped at its evaluation budget (scipy: "maximum number of function evaluations")."""


def _log10_distance(points: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """log10 of the distance to q_b clipped at D_MIN_M, the regressor of `fit.link_distances`."""
    return np.log10(np.maximum(np.linalg.norm(points - q_b, axis=1), D_MIN_M))


def gstools_universal_kriging(
    train: LinkSamples,
    points,
    *,
    vario_seed: int = 0,
    max_eval: int | None = None,
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Universal kriging of the CNR at ``points`` from the samples ``train``.

    Parameters
    ----------
    train: the a priori samples (positions (m, d), CNR in dB, q_b).
    points: (n, d) target positions, m.
    vario_seed: seed of the variogram subsampling when m > MAX_VARIO_PAIRS_POINTS.
    max_eval: evaluation budget of the variogram fit (None: gstools' default, 100 x the parameters);
        a fit stopped by it raises :class:`VariogramBudgetError`.

    Returns
    -------
    mean_db: (n,) kriged CNR, dB.
    var_db: (n,) kriging variance of a new measurement (field + nugget), dB².
    fit_s: wall time of steps 1-3 plus building the kriging system, s.
    predict_s: wall time of evaluating the kriging system at ``points``, s.
    """
    import gstools as gs  # imported here: optional heavy dependency of the baseline only

    pts = np.atleast_2d(np.asarray(points, dtype=float))
    d = train.q.shape[1]
    if pts.shape[1] != d:
        raise ChannelError(f"points: {pts.shape[1]}-D but training positions of {train.name or 'link'} are {d}-D")
    if not np.all(np.isfinite(pts)):
        raise ChannelError("points: non-finite position")
    if train.m < 4:
        raise ChannelError(f"train: {train.name or 'link'} has {train.m} samples, universal kriging needs >= 4")
    q_b = train.q_b

    t0 = time.perf_counter()
    x_log = _log10_distance(train.q, q_b)
    design = np.column_stack([np.ones_like(x_log), x_log])
    coef, *_ = np.linalg.lstsq(design, train.y_db, rcond=None)
    resid = train.y_db - design @ coef
    pos = tuple(train.q.T)
    sampling = None
    if train.m > MAX_VARIO_PAIRS_POINTS:
        sampling = MAX_VARIO_PAIRS_POINTS
    bin_center, gamma, counts = gs.vario_estimate(
        pos, resid, sampling_size=sampling, sampling_seed=vario_seed, return_counts=True
    )
    keep = counts > 0
    if np.count_nonzero(keep) < MIN_BINS:
        # small training sets (a few samples): gstools' default bins (up to a third of the
        # bounding-box diameter) leave too few non-empty bins for the 3-parameter fit; use
        # MIN_BINS + 2 bins over the whole diameter instead, as a user would.
        diam = float(np.linalg.norm(train.q.max(axis=0) - train.q.min(axis=0)))
        edges = np.linspace(0.0, diam * (1.0 + 1e-9), MIN_BINS + 3)
        bin_center, gamma, counts = gs.vario_estimate(pos, resid, edges, return_counts=True)
        keep = counts > 0
    if np.count_nonzero(keep) < MIN_BINS:
        raise ChannelError(f"train: {train.name or 'link'}: fewer than {MIN_BINS} non-empty variogram bins")
    model = gs.Exponential(dim=d)
    try:
        model.fit_variogram(bin_center[keep], gamma[keep], nugget=True, max_eval=max_eval)
    except (RuntimeError, ValueError) as exc:  # curve_fit failure
        kind = VariogramBudgetError if "maximum number of function evaluations" in str(exc) else ChannelError
        raise kind(f"train: {train.name or 'link'}: gstools variogram fit failed: {exc}") from exc

    qb = q_b.copy()

    def log_distance_drift(*coords):
        r = np.sqrt(sum((np.asarray(c, dtype=float) - qb[i]) ** 2 for i, c in enumerate(coords)))
        return np.log10(np.maximum(r, D_MIN_M))

    krig = gs.krige.Universal(model, pos, train.y_db, drift_functions=[log_distance_drift])
    t1 = time.perf_counter()
    mean_db, var_db = krig(tuple(pts.T), return_var=True, store=False)
    t2 = time.perf_counter()
    return np.asarray(mean_db, dtype=float), np.asarray(var_db, dtype=float), t1 - t0, t2 - t1


def gstools_kriging_refit(train: LinkSamples, points, *, vario_seed: int = 0):
    """:func:`gstools_universal_kriging` with gstools' default budget, and, if the variogram fit stops at it,
    once more with ``REFIT_MAX_EVAL`` (what a user does on that error).

    Returns ``(mean_db, var_db, fit_s, predict_s, max_eval)``: the times of the call that succeeded and
    its budget (None: gstools' default).
    """
    try:
        return (*gstools_universal_kriging(train, points, vario_seed=vario_seed), None)
    except VariogramBudgetError:
        return (*gstools_universal_kriging(train, points, vario_seed=vario_seed, max_eval=REFIT_MAX_EVAL),
                REFIT_MAX_EVAL)
