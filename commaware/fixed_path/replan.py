"""A drive plan executed on a revealed channel: offline, online (re-planned) and in hindsight (ch. 4).

A drive plan (:class:`~.plan.DrivePlan`, (4.2) on a predicted map) fixes per sub-trajectory T_i a
rate R_i (bits/s/Hz), a motion time t_mo,i and a stop time t_st,i (s). Executing it, the robot meets
the channel chunk by chunk: T_i is cut into k_i equal chunks T_i,j (:func:`~.plan.chunk_points`, the
chunks of 4.2) whose CNR γ_i,j (1/W) is taken as constant. Along T_i the robot spends t_mo,i/k_i in
each chunk and t_st,i at one chunk j*, sending at R_i throughout (the power follows the channel to hold
the BER, (2.7)), so the energy of T_i is

    E_C,i = (2^R_i - 1)/K [ (t_mo,i/k_i) Σ_j 1/γ_i,j + t_st,i/γ_i,j* ]               (2.7), (2.9)
    E_M,i = κ1 d_i²/t_mo,i + κ4 t_mo,i + κ2 d_i                                         (2.22)

Three executions on the same revealed γ_i,j:

- offline (:func:`offline_execution`): the plan as written in plan.csv, the stop at the start of T_i
  (j* = 0);
- online (:func:`online_execution`): at the start of every T_i, i >= 1, the map is conditioned on every
  chunk measured so far (Lemma 2, through the ``predict`` callable) and (4.2) is re-solved on the rest
  of the path T_i..T_N with the bits and the time left, E{1/Υ_k} of each T_k being the mean of (2.13)
  over its chunks; along T_i the stop chunk j* is then chosen as the chunks are measured by Lemma 18
  ((4.8)), with one threshold per chunk from the conditioned laws
  (:func:`~.online.chunk_stop_thresholds`, (4.11));
- hindsight (:func:`hindsight_solution`): (4.2) with every chunk its own sub-trajectory and the revealed
  1/γ_i,j as its E{1/Υ}. Any offline or online execution is a feasible point of that problem with the
  same energy (R constant over T_i, t_mo,i split evenly over its chunks, the stop at one chunk), so its
  optimum is a lower bound of both.

Feasibility: every (4.2) solve sends exactly the bits left within the time left, so the online
execution delivers Q_tot/B within T_tot by construction. A re-plan that does not end optimal (or
whose problem cannot be built) keeps the previous schedule of the rest of the path, which was planned
for exactly these bits and this time, and is counted; :func:`check_delivery` raises on a shortfall
beyond round-off (never a silent drop).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from ..comm import k_coefficient
from .coopt import LN2, FixedPathProblem, FixedPathSolution
from .online import A_DB, chunk_stop_thresholds, stop_chunk
from .plan import DrivePlan, solve_coopt_checked

__all__ = ["DriveExecution", "Predict", "offline_execution", "online_execution", "hindsight_solution",
           "check_delivery", "REPLAN_RULE"]

#: ``predict(points (n, 2), measured_points (M, 2), measured_db (M,)) -> (mean_db (n,), var_db (n,))``: the
#: CNR law at ``points`` (dB re 1/W, dB²) given the robot's measurements so far (Lemma 2).
Predict = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

#: The re-planning rule of :func:`online_execution`, as reported.
REPLAN_RULE = ("at the start of every sub-trajectory T_i (i >= 2, every segment_m): condition the map on every "
               "chunk measured so far (Lemma 2), re-solve (4.2) on T_i..T_N with the bits and the time left "
               "(E{1/Υ} of each T_k: the mean of (2.13) over its chunks); along T_i, spend the stop time at the "
               "first chunk whose measured 1/γ is at most the Lemma 18 threshold ((4.8), (4.11), one law per "
               "chunk), else at the last chunk")


@dataclasses.dataclass(frozen=True)
class DriveExecution:
    """One execution of a drive on the revealed channel.

    Attributes
    ----------
    rate : (N,) ndarray
        R_i executed on T_i, bits/s/Hz.
    t_mo_s, t_st_s : (N,) ndarray
        Motion and stop time executed on T_i, s.
    stop_chunk : (N,) ndarray of int
        The chunk of T_i (0-based) where its stop time was spent; -1 where there was no stop.
    comm_j, motion_j : (N,) ndarray
        Communication (2.7) and motion (2.22) energy of T_i on the revealed channel, J.
    n_replans, n_replans_failed : int
        Re-plans that ended optimal and that did not (the previous schedule kept).
    replan_statuses : tuple of str
        The status of every re-plan, in order.
    """

    rate: np.ndarray
    t_mo_s: np.ndarray
    t_st_s: np.ndarray
    stop_chunk: np.ndarray
    comm_j: np.ndarray
    motion_j: np.ndarray
    n_replans: int = 0
    n_replans_failed: int = 0
    replan_statuses: tuple = ()

    @property
    def total_j(self) -> float:
        """Σ E_C,i + E_M,i, J."""
        return float(self.comm_j.sum() + self.motion_j.sum())

    @property
    def bits_per_hz(self) -> float:
        """Σ R_i (t_mo,i + t_st,i): what was sent, bits/Hz."""
        return float(np.sum(self.rate * (self.t_mo_s + self.t_st_s)))

    @property
    def time_s(self) -> float:
        """Σ t_mo,i + t_st,i, s."""
        return float(np.sum(self.t_mo_s + self.t_st_s))

    def energies(self) -> dict[str, float]:
        return {"comm_j": float(self.comm_j.sum()), "motion_j": float(self.motion_j.sum()), "total_j": self.total_j}


def _inverse_cnr(problem: FixedPathProblem, chunk_pts, revealed_db) -> list[np.ndarray]:
    """1/γ_i,j (W) of every chunk, checked against the plan's sub-trajectories."""
    if len(chunk_pts) != problem.n or len(revealed_db) != problem.n:
        raise ValueError(f"chunk_pts and revealed_db need one entry per sub-trajectory ({problem.n}), got "
                         f"{len(chunk_pts)} and {len(revealed_db)}")
    out = []
    for i, (p, db) in enumerate(zip(chunk_pts, revealed_db)):
        db = np.asarray(db, dtype=float).reshape(-1)
        if db.size != np.asarray(p).reshape(-1, 2).shape[0] or db.size == 0 or not np.all(np.isfinite(db)):
            raise ValueError(f"revealed_db[{i}]: need one finite CNR (dB) per chunk of T_{i + 1}")
        out.append(10.0 ** (-db / 10.0))
    return out


def _sub_energy(k: float, motion, d_m: float, rate: float, t_mo: float, t_st: float, inv: np.ndarray,
                j: int) -> tuple[float, float]:
    """(E_C,i, E_M,i) of one sub-trajectory on its revealed chunks (module docstring), J."""
    p = math.expm1(rate * LN2) / k
    comm = p * (t_mo / inv.size * float(inv.sum()) + (t_st * float(inv[j]) if t_st > 0 else 0.0))
    return comm, motion.kappa1 * d_m**2 / t_mo + motion.kappa4 * t_mo + motion.kappa2 * d_m


def _execution(problem, rate, t_mo, t_st, stops, inv, **counts) -> DriveExecution:
    k = float(k_coefficient(problem.p_b_th))
    e = np.array([_sub_energy(k, problem.motion, float(problem.d_m[i]), float(rate[i]), float(t_mo[i]),
                              float(t_st[i]), inv[i], max(int(stops[i]), 0)) for i in range(problem.n)])
    return DriveExecution(np.asarray(rate, float), np.asarray(t_mo, float), np.asarray(t_st, float),
                          np.asarray(stops, dtype=int), e[:, 0], e[:, 1], **counts)


def offline_execution(plan: DrivePlan, chunk_pts: Sequence[np.ndarray], revealed_db: Sequence[np.ndarray],
                      stop_tol_s: float = 1e-9) -> DriveExecution:
    """The plan's schedule executed on the revealed channel, each stop at the start of its T_i (chunk 0),
    as plan.csv has it. ``revealed_db[i]``: CNR of the chunks of T_i (dB re 1/W, at ``chunk_pts[i]``)."""
    inv = _inverse_cnr(plan.problem, chunk_pts, revealed_db)
    s = plan.solution
    stops = np.where(s.t_st_s > stop_tol_s, 0, -1)
    return _execution(plan.problem, s.rate, s.t_mo_s, s.t_st_s, stops, inv)


def hindsight_solution(plan: DrivePlan, chunk_pts: Sequence[np.ndarray], revealed_db: Sequence[np.ndarray]
                       ) -> tuple[FixedPathSolution, float | None]:
    """(4.2) on the chunks with the revealed 1/γ_i,j as E{1/Υ} (each chunk its own sub-trajectory of
    length d_i/k_i): the least energy any execution of this path could reach knowing the channel in
    advance. Returns (solution, relative conic/KKT gap) (:func:`~.plan.solve_coopt_checked`)."""
    inv = _inverse_cnr(plan.problem, chunk_pts, revealed_db)
    p = plan.problem
    d = np.concatenate([np.full(e.size, p.d_m[i] / e.size) for i, e in enumerate(inv)])
    chunks = FixedPathProblem(d, np.concatenate(inv), p.q_bits_per_hz, p.t_tot_s, p.motion, p.p_b_th)
    return solve_coopt_checked(chunks)


def _replan(problem: FixedPathProblem, i: int, sizes, mean_db, var_db, sent: float, used: float,
            sched: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[bool, str]:
    """Re-solve (4.2) on T_i..T_N with the bits and time left and the conditioned E{1/Υ_k}; on success
    the rest of ``sched`` (rate, t_mo, t_st, changed in place) is replaced. Returns (ok, status)."""
    q_rem = problem.q_bits_per_hz - sent
    if q_rem <= 1e-9 * problem.q_bits_per_hz:
        return True, "nothing left to send: schedule kept"
    e = np.exp(0.5 * A_DB**2 * np.asarray(var_db) - A_DB * np.asarray(mean_db))  # (2.13), W
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    einv = np.add.reduceat(e, starts) / np.asarray(sizes)
    d = problem.d_m[i:]
    t_rem = max(problem.t_tot_s - used, float(d.sum()) / problem.motion.v_max)
    try:
        sub = FixedPathProblem(d, einv, q_rem, t_rem, problem.motion, problem.p_b_th)
    except ValueError as exc:
        return False, f"not re-planned: {exc}"
    sol, _ = solve_coopt_checked(sub)
    if not sol.optimal:
        return False, sol.status
    for a, v in zip(sched, (sol.rate, sol.t_mo_s, sol.t_st_s)):
        a[i:] = v
    return True, sol.status


def online_execution(plan: DrivePlan, chunk_pts: Sequence[np.ndarray], revealed_db: Sequence[np.ndarray],
                     predict: Predict, stop_tol_s: float = 1e-9) -> DriveExecution:
    """Execute ``plan`` re-planning as it measures (module docstring, :data:`REPLAN_RULE`).

    Parameters
    ----------
    plan : DrivePlan
        The offline plan ((4.2) on the predicted map); it is executed as planned on T_1.
    chunk_pts : sequence of (k_i, 2) arrays
        Chunk centres of each T_i, m (:func:`~.plan.chunk_points` with the map's step).
    revealed_db : sequence of (k_i,) arrays
        The CNR the robot measures in each chunk, dB re 1/W.
    predict : Predict
        The CNR law at given points conditioned on given measurements (Lemma 2); called with no
        measurement for T_1.
    stop_tol_s : float
        Stop times up to this (s) are no stop.
    """
    prob = plan.problem
    inv = _inverse_cnr(prob, chunk_pts, revealed_db)
    sched = tuple(np.array(a, dtype=float) for a in (plan.solution.rate, plan.solution.t_mo_s, plan.solution.t_st_s))
    rate, t_mo, t_st = sched
    stops = np.full(prob.n, -1, dtype=int)
    seen_q, seen_db = [np.zeros((0, 2))], [np.zeros(0)]
    sent = used = 0.0
    statuses, n_ok = [], 0
    for i in range(prob.n):
        rest = chunk_pts[i:] if i > 0 else chunk_pts[:1]
        mean, var = predict(np.vstack(rest), np.vstack(seen_q), np.concatenate(seen_db))
        if i > 0:
            ok, status = _replan(prob, i, [len(c) for c in rest], mean, var, sent, used, sched)
            statuses.append(status)
            n_ok += ok
        k_i = len(chunk_pts[i])
        if t_st[i] > stop_tol_s:
            stops[i] = stop_chunk(inv[i], chunk_stop_thresholds(mean[:k_i], var[:k_i]))
        sent += float(rate[i] * (t_mo[i] + t_st[i]))
        used += float(t_mo[i] + t_st[i])
        seen_q.append(np.asarray(chunk_pts[i], dtype=float).reshape(-1, 2))
        seen_db.append(np.asarray(revealed_db[i], dtype=float).reshape(-1))
    return _execution(prob, rate, t_mo, t_st, stops, inv, n_replans=n_ok, n_replans_failed=len(statuses) - n_ok,
                      replan_statuses=tuple(statuses))


def check_delivery(ex: DriveExecution, problem: FixedPathProblem, what: str = "drive", rtol: float = 1e-6) -> None:
    """Raise RuntimeError (naming ``what``) unless ``ex`` sent Q_tot/B (to ``rtol``) within T_tot."""
    q, t = problem.q_bits_per_hz, problem.t_tot_s
    if abs(ex.bits_per_hz - q) > rtol * q or ex.time_s > t * (1.0 + rtol):
        raise RuntimeError(f"{what}: the online execution sent {ex.bits_per_hz:.9g} of {q:.9g} bits/Hz in "
                           f"{ex.time_s:.9g} s of {t:.9g} s (beyond round-off)")
