"""Calibration of the two parameters 5.3 does not state: the path-loss intercept alpha_PL,dB of
the workspace channel and the minimum distance of the final point S_i from the station.

They are chosen on the dissertation's *secondary* numbers of 5.3 (Fig. 5.2): the low-demand
trajectory is the minimum-length one (80.1 m, no detour) and the high-demand trajectory is
94.9 m, i.e. a detour of 94.9 - 80.1 = 14.8 m beyond the minimum length. The headline
online saving (13.3 %) is never used here.

Changing alpha_PL,dB shifts every CNR of the simulated workspace by the same number of dB
(2.1): the Lemma 1 fit is a least-squares line in log-distance, so its intercept shifts by the
same amount and its shadowing/multipath estimates are unchanged, and the Lemma 2 prediction
(path loss plus kriged residual) shifts by the same amount too. Hence one simulated field
serves every intercept: E{1/Upsilon} (2.13) scales by 10^(-(alpha - alpha_ref)/10)
(:func:`shift_workspace`, checked against a re-simulation in the tests).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Iterable, Mapping, Sequence

from .scenario import Workspace

__all__ = ["PAPER_LOW_M", "PAPER_HIGH_M", "shift_workspace", "calibration_objective_m", "choose_calibration",
           "grid_points"]

#: Fig. 5.2 (left) and (right): trajectory lengths at low and high demand (m).
PAPER_LOW_M = 80.1
PAPER_HIGH_M = 94.9


def shift_workspace(ws: Workspace, alpha_ref_db: float, alpha_db: float) -> Workspace:
    """The workspace of intercept ``alpha_db`` from one simulated at ``alpha_ref_db`` (2.1):
    every CNR in dB, the fitted intercept and the predicted mean shift by the difference;
    E{1/Upsilon} scales by 10^(-difference/10); variances are unchanged."""
    if not (math.isfinite(alpha_ref_db) and math.isfinite(alpha_db)):
        raise ValueError(f"alpha_db: intercepts must be finite, got {alpha_ref_db!r} and {alpha_db!r}")
    d = float(alpha_db) - float(alpha_ref_db)
    fitted = dataclasses.replace(ws.fitted, alpha_db=ws.fitted.alpha_db + d)
    return dataclasses.replace(ws, true_db=ws.true_db + d, large_scale_db=ws.large_scale_db + d,
                               sample_db=ws.sample_db + d, fitted=fitted, mean_db=ws.mean_db + d,
                               einv=ws.einv * 10.0 ** (-d / 10.0))


def calibration_objective_m(low_excess_m: float, high_excess_m: float,
                            paper_low_m: float = PAPER_LOW_M, paper_high_m: float = PAPER_HIGH_M) -> float:
    """Largest length mismatch (m) of the two Fig. 5.2 trajectories, on the excess over the
    minimum POI length (our POIs are read off a figure, so their minimum length is only near
    80.1 m): the low-demand excess should be 0 (the trajectory is the minimum one) and the
    high-demand excess 94.9 - 80.1 = 14.8 m."""
    target_high = paper_high_m - paper_low_m
    return float(max(abs(low_excess_m - 0.0), abs(high_excess_m - target_high)))


def choose_calibration(rows: Sequence[Mapping], tol_m: float) -> dict:
    """Pick the calibrated grid point.

    ``rows``: one per grid point with ``alpha_db``, ``min_station_dist_m``, ``objective_m`` and
    ``solved`` (both solves proven optimal). The chosen point is the solved point of smallest
    objective (ties: the larger intercept, i.e. the cheaper communication, then the smaller
    station distance). The solved points within ``tol_m`` of that objective (the lengths are
    quantised by the sub-routes, so closer points cannot be told apart) are reported as the
    calibration's resolution: ``n_near`` and the intercept range they span.

    (Rule changed after the first CI grid was seen, before any validating number: the first rule
    took the lower-median intercept of the near points, which on that grid chose 60 dB with an
    objective of 6.64 m over the 4.84 m of 65 dB, i.e. a worse fit biased towards costlier
    communication. Recorded in the calibration artifact.)
    """
    if not tol_m >= 0:
        raise ValueError(f"tol_m: the tolerance must be >= 0, got {tol_m!r}")
    ok = [r for r in rows if r["solved"] and math.isfinite(float(r["objective_m"]))]
    if not ok:
        raise ValueError("rows: no grid point was solved to optimality at both demands; nothing to calibrate on")
    chosen = min(ok, key=lambda r: (float(r["objective_m"]), -float(r["alpha_db"]), float(r["min_station_dist_m"])))
    best = float(chosen["objective_m"])
    near = [r for r in ok if float(r["objective_m"]) <= best + tol_m]
    alphas = sorted({float(r["alpha_db"]) for r in near})
    out = dict(chosen)
    out.update({"n_near": len(near), "near_alpha_db": [alphas[0], alphas[-1]], "best_objective_m": best,
                "tol_m": float(tol_m)})
    return out


def grid_points(alphas_db: Iterable[float], dists_m: Iterable[float]) -> list[tuple[float, float]]:
    """The (alpha_db, min_station_dist_m) grid, validated."""
    a = [float(x) for x in alphas_db]
    d = [float(x) for x in dists_m]
    if not a or not d:
        raise ValueError("calibration: alpha_db and min_station_dist_m need at least one value each")
    if any(x < 0 or not math.isfinite(x) for x in d):
        raise ValueError(f"calibration.min_station_dist_m: distances must be finite and >= 0, got {d}")
    if any(not math.isfinite(x) for x in a):
        raise ValueError(f"calibration.alpha_db: intercepts must be finite, got {a}")
    return [(x, y) for x in a for y in d]

