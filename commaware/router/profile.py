"""Expected end-to-end BER of one router along the TX–RX segment (the mechanism behind Fig. 3.5).

With one router on the segment between TX and RX at distance ``t·D`` from the TX, the
objective each predictor of 3.1 optimises is, per link, the Det PL value (3.14) (σ = 0) or the
Prob PL value (3.37)/(3.38) with σ² = ξ̂² + ρ̂² (3.4) (gamma approximation (3.36)); the exact
log-normal average (3.31)–(3.32) is the reference. How much these curves vary along the
segment bounds how much predictors that differ only in σ can differ in where they stop.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .objectives import c_of_m, end_to_end_ber, expected_end_to_end_ber, lemma7_sigma_bound_db, lognormal_link_success

__all__ = ["SegmentProfile", "segment_profile"]


@dataclasses.dataclass(frozen=True)
class SegmentProfile:
    """BER curves along the segment (``t`` = fraction of D from the TX) and their summaries.

    ``curves`` maps a name to the end-to-end BER at every ``t``; ``range_decades[name]`` is
    log10(max/min) over the interior ``t`` in [t_lo, t_hi]; ``t_best[name]`` the minimiser.
    """

    t: np.ndarray
    curves: dict
    range_decades: dict
    t_best: dict
    sigma_db: float
    lemma7_sigma_bound_db: float


def segment_profile(alpha_snr_db: float, n_pl: float, sigma_db: float, D_m: float, M: int,
                    n_points: int = 97, t_lo: float = 0.1, t_hi: float = 0.9) -> SegmentProfile:
    """Det PL (3.14), Prob PL gamma (3.37) and exact log-normal (3.31) end-to-end BER of one router
    at ``t·D_m`` on the TX–RX segment; mean SNR of a link of length d: α_SNR,PL / d^n_PL (3.2)."""
    for name, v in (("D_m", D_m), ("n_pl", n_pl)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v}")
    if not (np.isfinite(sigma_db) and sigma_db >= 0):
        raise ValueError(f"sigma_db must be finite and >= 0, got {sigma_db}")
    if not 0.0 < t_lo < t_hi < 1.0:
        raise ValueError(f"need 0 < t_lo < t_hi < 1, got {t_lo}, {t_hi}")
    if int(n_points) < 3:
        raise ValueError(f"n_points must be >= 3, got {n_points}")
    c = c_of_m(M)
    t = np.linspace(0.02, 0.98, int(n_points))
    d = np.stack([t * D_m, (1.0 - t) * D_m], axis=1)
    snr = 10.0 ** (alpha_snr_db / 10.0) / d**n_pl
    sig = np.full_like(snr, float(sigma_db))
    curves = {
        "det_pl": end_to_end_ber(snr, c),
        "prob_pl_gamma": expected_end_to_end_ber(snr, sig, c),
        "prob_pl_lognormal": -np.expm1(np.sum(np.log(lognormal_link_success(snr, sig, c)), axis=1)),
    }
    inner = (t >= t_lo) & (t <= t_hi)
    rng = {k: float(np.log10(v[inner].max() / v[inner].min())) for k, v in curves.items()}
    best = {k: float(t[int(np.argmin(v))]) for k, v in curves.items()}
    return SegmentProfile(t, curves, rng, best, float(sigma_db), lemma7_sigma_bound_db(n_pl))
