"""Plan a drive on a measured map (ch. 4): speed and rate per sub-trajectory along a given polyline.

The polyline is cut into sub-trajectories T_i of at most ``segment_m``; the predicted channel
quality of T_i is the mean of E{1/Υ} (2.13) over points one map cell apart along it (mean and
variance from the map, CNR in 1/W, so E{1/Υ} is in W). Problem (4.2) is solved exactly as an
exponential-cone program (:func:`solve_coopt`) and cross-checked by its KKT conditions (4.3)
(:func:`solve_coopt_kkt`): ``gap`` is the relative difference of the two optimal values. The
two baselines of 4.3 (no planning; separate optimisation) are evaluated on the same problem.

Two tables: :meth:`DrivePlan.schedule` is the solver's, one row per sub-trajectory T_i (its motion
and stop times together); :meth:`DrivePlan.table` is what the robot executes, one leg per row (a
stop, or a drive along T_i), with the columns of :data:`DRIVE_COLUMNS`. (4.2) fixes how long the
robot stops on T_i, not where (section 4.2 adapts the point online from measurements,
:mod:`.online`); the table stops at the start of T_i, before driving it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pandas as pd

from ..channel.maps import ChannelMap
from ..legs import LEG_GEOMETRY_COLUMNS
from ..motion import MotionParams
from .coopt import FixedPathProblem, FixedPathSolution, no_planning, separate_optimization, solve_coopt
from .kkt import solve_coopt_kkt

__all__ = ["DrivePlan", "plan_drive", "split_polyline", "chunk_points", "solve_coopt_checked", "PIONEER_MOTION", "DEFAULT_P_B_TH", "DEFAULT_SEGMENT_M",
           "DRIVE_COLUMNS"]

#: Pioneer 3DX, linear motion model (2.25): κ2 = 7.4 W s/m, κ4 = 0.29 W, v_max = 1 m/s
#: (the "real motion parameters of the Pioneer 3DX robot" of 5.3, after [86]); κ1 = 0.
PIONEER_MOTION = MotionParams(kappa1=0.0, kappa2=7.4, kappa4=0.29, v_max=1.0)
#: Target BER p_b,th (not given in 4.3; 1e-6 as the chapter-4 configuration of this project).
DEFAULT_P_B_TH = 1e-6
#: Sub-trajectory length, m (4.3 uses 10 m pieces of the 240 m path).
DEFAULT_SEGMENT_M = 10.0

#: Columns of :meth:`DrivePlan.table` (``plan.csv`` of a drive plan), in order: name -> meaning (unit).
#: Rows are legs in execution order; consecutive legs join (each starts where the previous ended).
DRIVE_COLUMNS = {
    "leg": "order of execution, 1-based",
    "action": "'stop' (stand at (x0, y0) = (x1, y1)) or 'move' (drive from (x0, y0) to (x1, y1) at speed_mps)",
    "sub_trajectory": "the sub-trajectory T_i (1-based row of plan.json's plan_result.schedule) of the leg",
    **LEG_GEOMETRY_COLUMNS,
    "duration_s": "time the leg takes, s (t_mo,i for a move, t_st,i for a stop)",
    "speed_mps": "speed, m/s (0 for a stop)",
    "rate_bits_per_s_hz": "spectral efficiency R_i, bits/s/Hz, sent throughout the leg (0: silent)",
    "bits_per_hz": "data sent during the leg, R_i duration_s, bits/Hz",
    "einv_w": "predicted E{1/Υ} (2.13) of T_i (mean over T_i), W",
    "e_comm_j": "predicted communication energy of the leg (2.9), J",
    "e_motion_j": "motion energy of the leg ((2.22): all of T_i's for its move, 0 for a stop), J",
}


def split_polyline(path_m, segment_m: float, what: str = "path_m") -> tuple[np.ndarray, np.ndarray]:
    """Cut a polyline (k >= 2 vertices) into pieces of at most ``segment_m`` within each edge.

    Returns (starts (N, 2), ends (N, 2)); zero-length edges are skipped.
    """
    p = np.asarray(path_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"{what}: a polyline needs at least two (x, y) points, got {np.asarray(path_m).tolist()}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{what}: positions must be finite")
    if not (segment_m > 0 and np.isfinite(segment_m)):
        raise ValueError(f"segment_m: must be a positive length, got {segment_m!r}")
    starts, ends = [], []
    for a, b in zip(p[:-1], p[1:]):
        length = float(np.linalg.norm(b - a))
        if length <= 0:
            continue
        k = max(1, int(np.ceil(length / segment_m - 1e-9)))
        f = np.linspace(0.0, 1.0, k + 1)[:, None]
        pts = a + f * (b - a)
        starts.append(pts[:-1])
        ends.append(pts[1:])
    if not starts:
        raise ValueError(f"{what}: the polyline has zero length")
    return np.vstack(starts), np.vstack(ends)


@dataclasses.dataclass(frozen=True)
class DrivePlan:
    """The schedule of (4.2) on a map, with the two baselines of 4.3 (built by :func:`plan_drive`).

    Parameters
    ----------
    starts_m, ends_m : numpy.ndarray, shape (N, 2)
        Sub-trajectory end points, m.
    einv_w : numpy.ndarray, shape (N,)
        Predicted E{1/Υ_i} (2.13), W.
    problem : FixedPathProblem
        The (4.2) instance.
    solution : FixedPathSolution
        Its optimal solution (:func:`solve_coopt_checked`).
    no_planning, separate : FixedPathSolution
        The 4.3 baselines (:func:`no_planning`, :func:`separate_optimization`).
    status : str
        Solver status.
    gap : float or None
        Relative gap to the KKT solution (None if the KKT solver failed).
    defaults : dict
        The named defaults used (motion, p_b_th, segment_m).

    Raises
    ------
    None
        No validation (a plain record).
    """

    starts_m: np.ndarray
    ends_m: np.ndarray
    einv_w: np.ndarray
    problem: FixedPathProblem
    solution: FixedPathSolution
    no_planning: FixedPathSolution
    separate: FixedPathSolution
    status: str
    gap: float | None
    defaults: dict

    def energies(self, sol: FixedPathSolution | None = None) -> dict[str, float]:
        s = self.solution if sol is None else sol
        return {"comm_j": float(s.e_comm_j.sum()), "motion_j": float(s.e_motion_j.sum()),
                "total_j": s.total_energy_j}

    def schedule(self) -> dict[str, np.ndarray]:
        """Columns of the executable schedule: one row per sub-trajectory."""
        s = self.solution
        return {"x0_m": self.starts_m[:, 0], "y0_m": self.starts_m[:, 1], "x1_m": self.ends_m[:, 0],
                "y1_m": self.ends_m[:, 1], "length_m": self.problem.d_m, "einv_w": self.einv_w,
                "speed_mps": s.speed_mps, "t_move_s": s.t_mo_s, "t_stop_s": s.t_st_s,
                "rate_bits_per_s_hz": s.rate, "bits_per_hz": s.bits_per_hz, "e_comm_j": s.e_comm_j,
                "e_motion_j": s.e_motion_j}

    def table(self, tol_s: float = 1e-9) -> pd.DataFrame:
        """The legs the robot executes (columns :data:`DRIVE_COLUMNS`): per sub-trajectory T_i, a stop
        at its start when t_st,i exceeds ``tol_s``, then the drive along it. Rate R_i holds over the
        whole of t_mo,i + t_st,i ((4.2)), so T_i's bits and communication energy are split between its
        stop and its drive in proportion to time; totals are the solution's."""
        s = self.solution
        rows, t = [], 0.0
        for i in range(self.problem.n):
            a = (float(self.starts_m[i, 0]), float(self.starts_m[i, 1]))
            b = (float(self.ends_m[i, 0]), float(self.ends_m[i, 1]))
            t_mo, t_st = float(s.t_mo_s[i]), float(s.t_st_s[i])
            t_st = t_st if t_st > tol_s else 0.0
            span = t_mo + t_st
            for action, dur, p1, length, speed, e_mo in (
                    ("stop", t_st, a, 0.0, 0.0, 0.0),
                    ("move", t_mo, b, float(self.problem.d_m[i]), float(s.speed_mps[i]), float(s.e_motion_j[i]))):
                if action == "stop" and dur <= 0:
                    continue
                share = dur / span if span > 0 else 0.0
                rows.append({"leg": len(rows) + 1, "action": action, "sub_trajectory": i + 1, "x0_m": a[0],
                             "y0_m": a[1], "x1_m": p1[0], "y1_m": p1[1], "length_m": length, "t_start_s": t,
                             "duration_s": dur, "speed_mps": speed, "rate_bits_per_s_hz": float(s.rate[i]),
                             "bits_per_hz": float(s.bits_per_hz[i]) * share, "einv_w": float(self.einv_w[i]),
                             "e_comm_j": float(s.e_comm_j[i]) * share, "e_motion_j": e_mo})
                t += dur
        return pd.DataFrame(rows, columns=list(DRIVE_COLUMNS))


def chunk_points(starts_m, ends_m, step_m: float) -> list[np.ndarray]:
    """The points at which the channel of each sub-trajectory is read, m: per T_i, k_i = max(2,
    ceil(d_i / step_m) + 1) points at the centres of k_i equal chunks (the chunks T_i,j of 4.2, over
    which the channel is taken as constant). Returns one (k_i, 2) array per sub-trajectory."""
    out = []
    for a, b in zip(np.asarray(starts_m, dtype=float), np.asarray(ends_m, dtype=float)):
        k = max(2, int(np.ceil(np.linalg.norm(b - a) / step_m)) + 1)
        f = (np.arange(k) + 0.5)[:, None] / k
        out.append(a + f * (b - a))
    return out


def _einv_along(channel_map: ChannelMap, starts, ends, what) -> np.ndarray:
    return np.array([float(np.mean(channel_map.einv_w(p, what)))
                     for p in chunk_points(starts, ends, channel_map.step_m)])


def solve_coopt_checked(problem: FixedPathProblem, verbose: bool = False) -> tuple[FixedPathSolution, float | None]:
    """(4.2) by the exponential-cone program (:func:`solve_coopt`), cross-checked by its KKT conditions
    (4.3) (:func:`solve_coopt_kkt`). Returns (the better of the two solutions, the relative difference of
    their optimal values, None if the KKT solver fails); the conic status is kept when the KKT solution
    replaces an optimal conic one."""
    sol = solve_coopt(problem, verbose=verbose)
    gap = None
    try:
        kkt = solve_coopt_kkt(problem)
        gap = abs(sol.total_energy_j - kkt.total_energy_j) / max(kkt.total_energy_j, 1e-300)
        if kkt.total_energy_j < sol.total_energy_j:
            sol = dataclasses.replace(kkt, status=sol.status if sol.optimal else kkt.status)
    except ValueError:
        pass
    return sol, gap


def plan_drive(channel_map: ChannelMap, path_m, q_bits_per_hz: float, t_tot_s: float, *,
               motion: MotionParams = PIONEER_MOTION, p_b_th: float = DEFAULT_P_B_TH,
               segment_m: float = DEFAULT_SEGMENT_M, what: str = "drive", verbose: bool = False) -> DrivePlan:
    """Solve the fixed-path co-optimisation (4.2) along ``path_m`` on a predicted channel map.

    The path is cut into sub-trajectories of ``segment_m``; each gets the predicted E{1/Υ} (2.13)
    of ``channel_map`` averaged along it, and (4.2) is solved by :func:`solve_coopt_checked`
    (exponential-cone program cross-checked by the KKT conditions (4.3)). The two baselines of
    4.3 (no planning, separate optimisation) are computed on the same instance.

    Parameters
    ----------
    channel_map : ChannelMap
        Predicted CNR map (dB re 1/W, Lemma 2) of the base station the robot sends to.
    path_m : array_like, shape (k, 2)
        Polyline of k >= 2 vertices (x, y), m, every vertex inside ``channel_map``'s extent.
    q_bits_per_hz : float
        Data to send, Q_tot/B, bits/Hz (> 0), constraint of (4.1).
    t_tot_s : float
        Deadline T, s; must be >= D/v_max (footnote 2 of ch. 4), D the path length.
    motion : MotionParams, default PIONEER_MOTION
        Motion model (2.25): PIONEER_MOTION = κ1 = 0, κ2 = 7.4 W s/m, κ4 = 0.29 W,
        v_max = 1 m/s, the Pioneer 3DX parameters of 5.3 (after [86]).
    p_b_th : float, default DEFAULT_P_B_TH = 1e-6
        Target BER p_b,th of (2.7); not given in 4.3, 1e-6 is this project's
        chapter-4 configuration (see the constant).
    segment_m : float, default DEFAULT_SEGMENT_M = 10 m
        Sub-trajectory length, m (> 0); 4.3 cuts its 240 m path into 10 m pieces.
    what : str, default "drive"
        Name used in error messages.
    verbose : bool, default False
        Print the solver's (Clarabel's) log on the console.

    Returns
    -------
    DrivePlan
        Sub-trajectories ``starts_m``/``ends_m`` (N, 2), m; ``einv_w`` (N,), W; the (4.2)
        ``problem`` and optimal ``solution`` (times s, rates bits/s/Hz, energies J); the
        ``no_planning`` and ``separate`` baselines; solver ``status``; ``gap`` the relative
        difference of the conic and KKT optimal values (None if the KKT solver failed);
        ``defaults`` the motion, p_b_th and segment_m used.

    Raises
    ------
    ValueError
        Naming ``what`` and the key: ``q_bits_per_hz`` not finite or <= 0; ``path_m`` with fewer
        than two points, non-finite positions or zero length; ``segment_m`` not a positive length;
        ``t_tot_s`` below D/v_max; ``p_b_th`` outside (0, 0.2) (checked by
        :func:`commaware.comm.k_coefficient`); ``motion`` not a MotionParams.
    ChannelError
        (a ValueError) a ``path_m`` vertex or sample point outside ``channel_map``'s extent.
    """
    if not (np.isfinite(q_bits_per_hz) and q_bits_per_hz > 0):
        raise ValueError(f"{what}: q_bits_per_hz must be > 0, got {q_bits_per_hz!r}")
    starts, ends = split_polyline(path_m, segment_m, f"{what}: path_m")
    channel_map.check_inside(path_m, f"{what}: path_m point")
    d = np.linalg.norm(ends - starts, axis=1)
    t_min = float(d.sum()) / motion.v_max
    if not t_tot_s >= t_min:
        raise ValueError(f"{what}: t_tot_s = {t_tot_s:g} s is infeasible: the least feasible T is "
                         f"D/v_max = {t_min:.6g} s (path {d.sum():.6g} m at {motion.v_max:g} m/s)")
    einv = _einv_along(channel_map, starts, ends, f"{what}: path_m point")
    prob = FixedPathProblem(d, einv, float(q_bits_per_hz), float(t_tot_s), motion, float(p_b_th))
    sol, gap = solve_coopt_checked(prob, verbose=verbose)
    defaults = {"motion": dataclasses.asdict(motion), "p_b_th": float(p_b_th), "segment_m": float(segment_m)}
    return DrivePlan(starts, ends, einv, prob, sol, no_planning(prob), separate_optimization(prob), sol.status,
                     gap, defaults)
