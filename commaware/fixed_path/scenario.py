"""The simulation set-up of 4.3: a straight 240 m path, a simulated channel along it, a priori
samples, per-sub-trajectory prediction of E{1/Υ_i}, and energies on the true channel.

The dissertation's measured San Francisco waveform is not public; the channel along the path
is simulated with the downtown parameters of 5.3 (n_PL 4.4, ξ 2.6 dB, β 22.6 m, Rician
K 3.9) by :func:`commaware.channel.simulate.simulate_at_points`. The path is sampled at
``step_m``; each sample is one chunk T_i,j of constant CNR for the online adaptation of 4.2
(N_MP = segment_m / step_m chunks per sub-trajectory).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..channel.types import ChannelParams, LinkSamples
from ..comm import expected_inverse_cnr, k_coefficient
from .coopt import FixedPathProblem, FixedPathSolution
from .online import nested_expectations, stop_chunk, stop_thresholds

FITS = ("reml", "ml", "lemma1", "true")

__all__ = [
    "FITS",
    "PathSetup",
    "PathChannel",
    "simulate_path_channel",
    "predict_segments",
    "realized_energy",
    "online_stop_chunks",
]


@dataclasses.dataclass(frozen=True)
class PathSetup:
    """Geometry and channel of the fixed-path experiment.

    length_m: D (path from (0, 0) along +x); segment_m: d_i; step_m: resolution of the
    true channel = chunk length of 4.2; station_xy_m: remote station q_b; channel: the
    simulated channel's parameters (CNR in dB, 1/W: alpha_db is the CNR at 1 m);
    k_ric: Rician factor of the multipath; noise_dbm: receiver noise (only to express the
    CNR as received power for 1 W transmit power, Fig. 4.2 (a)); sample_fraction: share of
    the path points measured a priori; predictor: one of commaware.channel.predict.PREDICTORS;
    fit: how the predictor's parameters are estimated from the a priori samples — "reml"/"ml"
    (likelihood fit, :func:`commaware.channel.fit.fit_ml`), "lemma1" (LS fit of Lemma 1) — or
    "true" (use ``channel``, an oracle).
    """

    channel: ChannelParams
    length_m: float = 240.0
    segment_m: float = 10.0
    step_m: float = 0.5
    station_xy_m: tuple = (120.0, -200.0)
    k_ric: float = 3.9
    noise_dbm: float = -80.0
    sample_fraction: float = 0.1
    predictor: str = "prob_plsh"
    fit: str = "reml"

    def __post_init__(self) -> None:
        for name in ("length_m", "segment_m", "step_m"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"PathSetup.{name} must be finite and > 0, got {getattr(self, name)!r}")
        n_seg = self.length_m / self.segment_m
        n_mp = self.segment_m / self.step_m
        if abs(n_seg - round(n_seg)) > 1e-9 or abs(n_mp - round(n_mp)) > 1e-9:
            raise ValueError(
                f"PathSetup: length_m/segment_m ({n_seg}) and segment_m/step_m ({n_mp}) must be integers"
            )
        if not (0 < float(self.sample_fraction) <= 1):
            raise ValueError(f"PathSetup.sample_fraction must be in (0, 1], got {self.sample_fraction!r}")
        if len(tuple(self.station_xy_m)) != 2:
            raise ValueError(f"PathSetup.station_xy_m must be (x, y), got {self.station_xy_m!r}")
        if self.fit not in FITS:
            raise ValueError(f"PathSetup.fit must be one of {FITS}, got {self.fit!r}")
        object.__setattr__(self, "station_xy_m", tuple(float(v) for v in self.station_xy_m))

    @property
    def n_segments(self) -> int:
        return int(round(self.length_m / self.segment_m))

    @property
    def n_chunks(self) -> int:
        """N_MP,i: chunks per sub-trajectory."""
        return int(round(self.segment_m / self.step_m))

    @property
    def points(self) -> np.ndarray:
        """(n_segments·n_chunks, 2) chunk centres along the path, m."""
        n = self.n_segments * self.n_chunks
        x = (np.arange(n) + 0.5) * self.step_m
        return np.column_stack([x, np.zeros(n)])

    @property
    def segment_centres(self) -> np.ndarray:
        """(n_segments, 2) the point q_i ∈ T_i at which Υ_i is predicted (the centre), m."""
        x = (np.arange(self.n_segments) + 0.5) * self.segment_m
        return np.column_stack([x, np.zeros(self.n_segments)])

    @property
    def d_m(self) -> np.ndarray:
        return np.full(self.n_segments, float(self.segment_m))


@dataclasses.dataclass(frozen=True)
class PathChannel:
    """One channel draw along the path and its prediction per sub-trajectory.

    true_db: (n_seg, n_mp) true CNR per chunk (dB); path_loss_db, shadowing_db: same shape;
    sample_idx: flat indices of the a priori samples; fitted: the parameters used by the
    predictor (fitted or true); fit_info: method and diagnostics flags; mean_db, var_db: (n_seg,) predicted Ῡ_dB, σ²_dB at the
    segment centres; einv_w: (n_seg,) E{1/Υ_i} (2.13), W.
    """

    true_db: np.ndarray
    path_loss_db: np.ndarray
    shadowing_db: np.ndarray
    sample_idx: np.ndarray
    fitted: ChannelParams
    fit_info: dict
    mean_db: np.ndarray
    var_db: np.ndarray
    einv_w: np.ndarray

    @property
    def inv_gamma_w(self) -> np.ndarray:
        """True 1/γ_i,j per chunk, W."""
        return 10.0 ** (-self.true_db / 10.0)


def simulate_path_channel(setup: PathSetup, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """One draw of the CNR along the path (path loss + shadowing + Rician multipath)."""
    from ..channel.simulate import simulate_at_points

    return simulate_at_points(
        setup.channel, setup.points, np.asarray(setup.station_xy_m), rng, multipath="rician", k_ric=setup.k_ric
    )


def predict_segments(setup: PathSetup, sim: dict[str, np.ndarray], rng: np.random.Generator) -> PathChannel:
    """Take the a priori samples (a ``sample_fraction`` of the path points, without
    replacement), estimate the channel parameters (``setup.fit``), and predict Ῡ_dB, σ²_dB
    (Lemma 2, ``setup.predictor``) and E{1/Υ_i} at each sub-trajectory centre.

    Whether Lemma 1 itself succeeds on the samples is recorded in ``fit_info["lemma1_ok"]``
    whatever ``setup.fit`` is (on samples along one line it often cannot fit the correlation).
    """
    from ..channel.fit import fit_lemma1, fit_ml
    from ..channel.types import ChannelError

    from ..channel import predict as _predict

    pts = setup.points
    total = np.asarray(sim["total_db"], dtype=float)
    n = pts.shape[0]
    m = max(3, int(round(setup.sample_fraction * n)))
    idx = np.sort(rng.choice(n, size=m, replace=False))
    samples = LinkSamples(pts[idx], total[idx], np.asarray(setup.station_xy_m), name="fixed_path a priori samples")
    try:
        lemma1 = fit_lemma1(samples)
        info = {"lemma1_ok": True, "lemma1_error": ""}
    except ChannelError as exc:
        lemma1 = None
        info = {"lemma1_ok": False, "lemma1_error": str(exc)}
    if setup.fit == "lemma1":
        if lemma1 is None:
            raise ChannelError(f"fit 'lemma1' failed: {info['lemma1_error']}")
        params = lemma1.params
    elif setup.fit in ("reml", "ml"):
        fit = fit_ml(samples, method=setup.fit)
        params = fit.params
        info["ml_converged"] = bool(fit.diagnostics.get("converged", True))
    else:
        params = setup.channel
    info["method"] = setup.fit
    predictor = _predict.ChannelPredictor.from_samples(samples, params)
    pred = predictor.predict(setup.segment_centres, setup.predictor)
    mean_db = np.asarray(pred.mean_db, dtype=float).reshape(-1)
    var_db = np.asarray(pred.var_db, dtype=float).reshape(-1)
    shape = (setup.n_segments, setup.n_chunks)
    return PathChannel(
        true_db=total.reshape(shape),
        path_loss_db=np.asarray(sim["path_loss_db"], dtype=float).reshape(shape),
        shadowing_db=np.asarray(sim["shadowing_db"], dtype=float).reshape(shape),
        sample_idx=idx,
        fitted=params,
        fit_info=info,
        mean_db=mean_db,
        var_db=var_db,
        einv_w=np.asarray(expected_inverse_cnr(mean_db, var_db), dtype=float).reshape(-1),
    )


def online_stop_chunks(
    sol: FixedPathSolution, inv_gamma_w: np.ndarray, mean_db, var_db, stop_tol_s: float = 1e-6
) -> np.ndarray:
    """Chunk chosen by Lemma 18 in every sub-trajectory with a stop (−1 where there is none).

    Thresholds from the segment's predicted law (Ῡ_dB,i, σ²_dB,i), nested by (4.11)."""
    inv = np.asarray(inv_gamma_w, dtype=float)
    n_seg, n_mp = inv.shape
    out = np.full(n_seg, -1, dtype=int)
    for i in np.flatnonzero(sol.t_st_s > stop_tol_s):
        thr = stop_thresholds(nested_expectations(float(mean_db[i]), float(var_db[i]), max(n_mp - 1, 1))[: n_mp - 1])
        out[i] = stop_chunk(inv[i], thr)
    return out


def realized_energy(
    problem: FixedPathProblem,
    sol: FixedPathSolution,
    inv_gamma_w: np.ndarray,
    stop_chunks: np.ndarray | None = None,
) -> dict[str, Any]:
    """Energy of a strategy on the true channel (required power (2.7) chunk by chunk), J.

    Along T_i the robot spends t_mo,i/N_MP in each chunk at rate R_i; the stop time t_st,i is
    spent at chunk ``stop_chunks[i]`` or, when ``stop_chunks`` is None, at a uniformly random
    chunk (the expectation over the location: the mean of 1/γ_i,j), which is what the
    offline plan of 4.1 alone implies. Motion energy by (2.22), including κ2 d_i.
    """
    inv = np.asarray(inv_gamma_w, dtype=float)
    if inv.ndim != 2 or inv.shape[0] != problem.n:
        raise ValueError(f"inv_gamma_w must have shape ({problem.n}, n_chunks), got {inv.shape}")
    k = float(k_coefficient(problem.p_b_th))
    p = np.expm1(sol.rate * math.log(2.0)) / k  # W per unit 1/γ
    moving = p * inv.mean(axis=1) * sol.t_mo_s
    if stop_chunks is None:
        at_stop = inv.mean(axis=1)
    else:
        sc = np.asarray(stop_chunks, dtype=int)
        at_stop = np.where(sc >= 0, inv[np.arange(problem.n), np.clip(sc, 0, inv.shape[1] - 1)], inv.mean(axis=1))
    stop = p * at_stop * sol.t_st_s
    m = problem.motion
    motion = m.kappa1 * problem.d_m**2 / sol.t_mo_s + m.kappa4 * sol.t_mo_s + m.kappa2 * problem.d_m
    comm = moving + stop
    return {
        "comm_j": float(comm.sum()),
        "stop_comm_j": float(stop.sum()),
        "motion_j": float(motion.sum()),
        "total_j": float(comm.sum() + motion.sum()),
        "total_wo_kappa2_j": float(comm.sum() + motion.sum() - m.kappa2 * problem.length_m),
    }
