"""Scores of a channel prediction against held-out or true values (ch. 2.1 / 3.1).

`interval_metrics`: RMSE, MAE, bias, the empirical coverage of the interval mean ± z·σ of the
Gaussian predictive law of Lemma 2 ((2.2) mean, (2.3) variance; z = 1.96: nominal 95 %), the
mean squared standardised error and the tail fraction beyond ±3.29σ (1 and 0.001 for a calibrated
Gaussian predictor).
"""

from __future__ import annotations

import math

import numpy as np


__all__ = ['TAIL_Z', 'TAIL_NOMINAL', 'interval_metrics', 'FIT_FAILURES']


#: tail threshold of interval_metrics' ``beyond_3p29`` (two-sided 99.9 % Gaussian quantile).
TAIL_Z = 3.2905

#: the Gaussian value of ``beyond_3p29``.
TAIL_NOMINAL = 0.001


def interval_metrics(mean_db, var_db, truth_db, z: float = 1.96) -> dict:
    """Accuracy and interval coverage of a Gaussian prediction.

    Parameters
    ----------
    mean_db: predicted mean (2.2)/(2.4), dB.
    var_db: predicted variance (2.3)/(2.5), dB² (0 for the deterministic predictors);
        broadcast against ``mean_db``.
    truth_db: the values actually measured / simulated, dB.
    z: half-width of the interval in standard deviations (1.96: nominal 95 %).

    Returns
    -------
    dict with ``rmse_db``, ``mae_db``, ``bias_db`` (mean of mean_db − truth_db),
    ``coverage95`` (fraction of |truth − mean| <= z·sqrt(var); for var = 0 this is the
    fraction of exact hits, ~0 on continuous data — reported as is), ``msse`` (mean squared
    standardised error mean((truth − mean)² / var): 1 for a calibrated Gaussian predictor; NaN
    when some var = 0), ``beyond_3p29`` (fraction with |truth − mean| > 3.29·σ: 0.001 for a
    Gaussian predictor — far above it means heavier tails than the model, which no rescaling
    of the variance fixes without over-covering the rest), ``mean_sd_db`` (mean predicted σ)
    and ``n``.
    """
    mean = np.asarray(mean_db, dtype=float)
    truth = np.asarray(truth_db, dtype=float)
    if mean.shape != truth.shape:
        raise ValueError(f"mean_db has shape {mean.shape} but truth_db has shape {truth.shape}")
    try:
        var = np.broadcast_to(np.asarray(var_db, dtype=float), mean.shape)
    except ValueError as exc:
        raise ValueError(f"var_db of shape {np.shape(var_db)} does not broadcast to {mean.shape}") from exc
    if mean.size == 0:
        raise ValueError("mean_db: no predictions (empty array)")
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(truth)) and np.all(np.isfinite(var))):
        raise ValueError("mean_db/var_db/truth_db: non-finite value")
    if np.any(var < 0):
        raise ValueError("var_db: negative variance")
    if not (z > 0 and math.isfinite(z)):
        raise ValueError(f"z must be positive and finite, got {z}")
    err = mean - truth
    sd = np.sqrt(var)
    return {
        "rmse_db": float(np.sqrt(np.mean(err**2))),
        "mae_db": float(np.mean(np.abs(err))),
        "bias_db": float(np.mean(err)),
        "coverage95": float(np.mean(np.abs(err) <= z * sd)),
        "msse": float(np.mean(err**2 / var)) if np.all(var > 0) else float("nan"),
        "beyond_3p29": float(np.mean(np.abs(err) > TAIL_Z * sd)),
        "mean_sd_db": float(np.mean(sd)),
        "n": int(mean.size),
    }


FIT_FAILURES = (ValueError, ArithmeticError, np.linalg.LinAlgError, RuntimeError)
