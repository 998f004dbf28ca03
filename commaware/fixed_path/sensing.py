"""Online sensing and data gathering along the trajectory (ch. 4.4): (4.12), Theorem 3.

Points of interest z_1..z_NI lie at the beginning of sub-trajectories Ind(z_j); the robot
holds Q_0 bits at the start and gathers Q_j at z_j. (4.12) is (4.2) with the extra causality
constraints Σ_{i < Ind(z_j)} R_i T_i <= Σ_{l < j} Q_l / B (it cannot send what it has not
gathered yet). Same exponential-cone program as (4.2).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .coopt import (
    FixedPathProblem,
    FixedPathSolution,
    build_42,
    finish_42,
    solve_cvxpy,
)
from .checks import strict_pairs

__all__ = ["SensingProblem", "solve_online_sensing", "local_areas", "check_theorem3"]


@dataclasses.dataclass(frozen=True)
class SensingProblem:
    """An instance of (4.12).

    Parameters
    ----------
    base : FixedPathProblem
        The trajectory/channel/motion data; its ``q_bits_per_hz`` must equal
        q0_bits_per_hz + Σ poi_bits_per_hz (the total to deliver, bits/Hz).
    poi_index : array_like of int, shape (N_I,)
        0-based index of the sub-trajectory each point of interest starts (strictly
        increasing, in [0, N-1]).
    poi_bits_per_hz : array_like, shape (N_I,)
        Q_j/B gathered at z_j, bits/Hz (finite, > 0).
    q0_bits_per_hz : float, default 0
        Q_0/B held at the start, bits/Hz (finite, >= 0).

    Raises
    ------
    ValueError
        ``poi_index`` not integers, out of range or not strictly increasing; ``poi_index`` and
        ``poi_bits_per_hz`` of different lengths; a Q_j not finite and > 0; Q_0 not finite and
        >= 0; base.q_bits_per_hz != Q_0 + Σ Q_j (relative 1e-9). :meth:`build` also raises the
        ValueErrors of :class:`FixedPathProblem`.
    """

    base: FixedPathProblem
    poi_index: np.ndarray
    poi_bits_per_hz: np.ndarray
    q0_bits_per_hz: float = 0.0

    def __post_init__(self) -> None:
        idx = np.asarray(self.poi_index).reshape(-1)
        if idx.size and not np.issubdtype(idx.dtype, np.integer):
            if not np.all(idx == np.round(idx)):
                raise ValueError(f"poi_index must be integers, got {idx!r}")
        idx = idx.astype(int)
        q = np.asarray(self.poi_bits_per_hz, dtype=float).reshape(-1)
        if idx.shape != q.shape:
            raise ValueError(f"poi_index has {idx.size} entries but poi_bits_per_hz has {q.size}")
        if idx.size and (idx.min() < 0 or idx.max() >= self.base.n):
            raise ValueError(f"poi_index must lie in [0, {self.base.n - 1}], got {idx!r}")
        if np.any(np.diff(idx) <= 0):
            raise ValueError(f"poi_index must be strictly increasing, got {idx!r}")
        if np.any(~np.isfinite(q)) or np.any(q <= 0):
            raise ValueError(f"poi_bits_per_hz must be finite and > 0, got {q!r}")
        q0 = float(self.q0_bits_per_hz)
        if not (math.isfinite(q0) and q0 >= 0):
            raise ValueError(f"q0_bits_per_hz must be finite and >= 0, got {self.q0_bits_per_hz!r}")
        total = q0 + float(q.sum())
        if abs(total - self.base.q_bits_per_hz) > 1e-9 * max(total, 1.0):
            raise ValueError(
                f"base.q_bits_per_hz = {self.base.q_bits_per_hz} must equal q0 + Σ poi bits = {total}"
            )
        object.__setattr__(self, "poi_index", idx)
        object.__setattr__(self, "poi_bits_per_hz", q)
        object.__setattr__(self, "q0_bits_per_hz", q0)

    @classmethod
    def build(cls, d_m, einv_w, t_tot_s, motion, poi_index, poi_bits_per_hz, q0_bits_per_hz=0.0, p_b_th=1e-6):
        total = float(q0_bits_per_hz) + float(np.sum(poi_bits_per_hz))
        base = FixedPathProblem(d_m, einv_w, total, t_tot_s, motion, p_b_th)
        return cls(base, np.asarray(poi_index), np.asarray(poi_bits_per_hz, dtype=float), q0_bits_per_hz)

    def prefix_constraints(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, c) with A b <= c the causality constraints of (4.12) (rows with an empty prefix dropped)."""
        n = self.base.n
        rows, caps = [], []
        gathered = self.q0_bits_per_hz
        for j, idx in enumerate(self.poi_index):
            if idx > 0:
                row = np.zeros(n)
                row[:idx] = 1.0
                rows.append(row)
                caps.append(gathered)
            gathered += self.poi_bits_per_hz[j]
        if not rows:
            return np.zeros((0, n)), np.zeros(0)
        return np.array(rows), np.array(caps)


def solve_online_sensing(problem: SensingProblem, *, solver: str = "CLARABEL", tol: float | None = None,
                         verbose: bool = False) -> FixedPathSolution:
    """Solve (4.12): (4.2) with the causality constraints of the points of interest.

    Exponential-cone program, as :func:`solve_coopt`.

    Parameters
    ----------
    problem : SensingProblem
        The (4.12) instance.
    solver : str, default "CLARABEL"
        cvxpy solver name.
    tol : float, optional
        Clarabel tolerance (default 1e-10, :data:`CLARABEL_OPTS`).
    verbose : bool, default False
        The solver's log on the console.

    Returns
    -------
    FixedPathSolution
        Method "online sensing (4.12)"; rates (bits/s/Hz), times (s), energies (J), status.

    Raises
    ------
    AttributeError
        ``problem`` not a SensingProblem (not checked). A solver failure does not raise: it is
        reported in ``status`` with NaN values.
    """
    A, c = problem.prefix_constraints()
    prob, handles = build_42(problem.base, A if A.size else None, c)
    elapsed, error = solve_cvxpy(prob, solver, tol, verbose)
    return finish_42(problem.base, prob, handles, elapsed, error, "online sensing (4.12)")


def local_areas(n: int, poi_index) -> list[np.ndarray]:
    """The intervals of Theorem 3: T_1..T_Ind(z1)-1, T_Ind(zj)..T_Ind(zj+1)-1, T_Ind(zNI)..T_N.

    Parameters
    ----------
    n : int
        Number N of sub-trajectories.
    poi_index : iterable of int
        0-based start index of each point of interest.

    Returns
    -------
    list of numpy.ndarray
        The 0-based sub-trajectory indices of each non-empty local area, in order.

    Raises
    ------
    TypeError, ValueError
        An index not convertible to int.
    """
    cuts = [0, *[int(i) for i in poi_index if int(i) > 0], n]
    cuts = sorted(set(cuts))
    return [np.arange(a, b) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]


def check_theorem3(
    problem: SensingProblem, sol: FixedPathSolution, *, rtol: float = 1e-4, rel_gap: float = 1e-6
) -> dict[str, Any]:
    """Check Theorem 3 on a solution of (4.12).

    Within each local area (no point of interest in between), E_i < E_j implies
    v_i <= v_j and R_i >= R_j; a stop (t_st,i > 0) only at a local-area minimum of E{1/Υ}.

    Parameters
    ----------
    problem : SensingProblem
        The (4.12) instance.
    sol : FixedPathSolution
        A solution of it.
    rtol : float, default 1e-4
        Relative tolerance on speeds (m/s) and rates (bits/s/Hz).
    rel_gap : float, default 1e-6
        E_i < E_j only when smaller by more than this (relative).

    Returns
    -------
    dict
        ``monotone``, ``stops_in_k_best``, ``holds`` (bools), ``n_pairs``, ``n_stops``,
        ``stop_index``, ``k_best`` (lists of indices) and the worst violations
        ``worst_speed_violation_mps`` (m/s) and ``worst_rate_violation`` (bits/s/Hz).

    Raises
    ------
    ValueError, IndexError
        ``sol``'s arrays not of N entries; nothing is raised for a solution that violates the
        theorem (see the returned flags).
    """
    base = problem.base
    e = base.einv_w
    v_tol = rtol * max(float(np.max(sol.speed_mps)), 1.0)
    r_tol = rtol * max(float(np.max(sol.rate)), 1.0)
    st_tol = 1e-6 * base.t_tot_s
    mono = True
    worst_v = worst_r = -math.inf
    k_best = np.zeros(base.n, dtype=bool)
    n_pairs = 0
    for area in local_areas(base.n, problem.poi_index):
        ea = e[area]
        i, j = strict_pairs(ea, rel_gap)
        n_pairs += int(i.size)
        if i.size:
            dv = sol.speed_mps[area][i] - sol.speed_mps[area][j]
            dr = sol.rate[area][j] - sol.rate[area][i]
            worst_v = max(worst_v, float(dv.max()))
            worst_r = max(worst_r, float(dr.max()))
            mono &= bool(dv.max() <= v_tol and dr.max() <= r_tol)
        k_best[area[ea <= ea.min() * (1 + rel_gap)]] = True
    stops = np.flatnonzero(sol.t_st_s > st_tol)
    stops_ok = bool(np.all(k_best[stops]))
    return {
        "monotone": bool(mono),
        "stops_in_k_best": stops_ok,
        "holds": bool(mono and stops_ok),
        "n_pairs": n_pairs,
        "n_stops": int(stops.size),
        "stop_index": stops.tolist(),
        "k_best": np.flatnonzero(k_best).tolist(),
        "worst_speed_violation_mps": worst_v,
        "worst_rate_violation": worst_r,
    }
