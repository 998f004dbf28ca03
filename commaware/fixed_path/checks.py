"""Property checks of chapter 4 on a solution of (4.2): Theorem 2, Corollaries 1 and 2."""

from __future__ import annotations

from typing import Any

import numpy as np

from .coopt import FixedPathProblem, FixedPathSolution

__all__ = ["check_theorem2", "check_corollary1", "check_corollary2", "strict_pairs"]


# ---------------------------------------------------------------------- property checks
def strict_pairs(e: np.ndarray, rel_gap: float):
    """Index pairs (i, j) with E_i < E_j by more than ``rel_gap`` (relative)."""
    i, j = np.nonzero(e[:, None] * (1.0 + rel_gap) < e[None, :])
    return i, j


def check_theorem2(
    problem: FixedPathProblem,
    sol: FixedPathSolution,
    *,
    rtol: float = 1e-4,
    rel_gap: float = 1e-6,
    stop_tol_s: float | None = None,
) -> dict[str, Any]:
    """Check Theorem 2 on a solution of (4.2).

    - monotone: E_i < E_j  =>  v_i <= v_j and R_i >= R_j (up to ``rtol``);
    - threshold: the transmitting set {R_i > 0} is {E_i < c} for some c (no R_i = 0 below
      a transmitting E_j);
    - single_stop: t_st,i > 0 only where E_i = min_j E_j.

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.2) instance.
    sol : FixedPathSolution
        A solution of it (arrays of N entries).
    rtol : float, default 1e-4
        Relative tolerance on speeds (m/s) and rates (bits/s/Hz).
    rel_gap : float, default 1e-6
        E_i < E_j only when smaller by more than this (relative).
    stop_tol_s : float, optional
        A stop counts when t_st,i exceeds this, s (default 1e-6 T_tot).

    Returns
    -------
    dict
        ``monotone_speed``, ``monotone_rate``, ``monotone``, ``threshold``, ``single_stop``
        (bools), ``n_pairs``, ``n_stops`` and the worst violations
        ``worst_speed_violation_mps`` (m/s) and ``worst_rate_violation`` (bits/s/Hz).

    Raises
    ------
    ValueError, IndexError
        ``sol``'s arrays not of ``problem.n`` entries (numpy broadcasting or indexing errors);
        nothing is raised for a solution that violates the property (see the returned flags).
    """
    e = problem.einv_w
    v = sol.speed_mps
    r = sol.rate
    i, j = strict_pairs(e, rel_gap)
    v_tol = rtol * max(float(np.max(v)), 1.0)
    r_tol = rtol * max(float(np.max(r)), 1.0)
    dv = v[i] - v[j]  # should be <= 0
    dr = r[j] - r[i]  # should be <= 0
    worst_v = float(dv.max()) if dv.size else 0.0
    worst_r = float(dr.max()) if dr.size else 0.0
    tx = r > r_tol
    threshold = bool(not tx.any() or e[~tx].size == 0 or e[~tx].min() >= e[tx].max() * (1 - rel_gap))
    st_tol = 1e-6 * problem.t_tot_s if stop_tol_s is None else stop_tol_s
    stops = np.flatnonzero(sol.t_st_s > st_tol)
    best = e <= e.min() * (1.0 + rel_gap)
    single = bool(np.all(best[stops]))
    return {
        "monotone_speed": bool(worst_v <= v_tol),
        "monotone_rate": bool(worst_r <= r_tol),
        "monotone": bool(worst_v <= v_tol and worst_r <= r_tol),
        "threshold": threshold,
        "single_stop": single,
        "n_pairs": int(i.size),
        "n_stops": int(stops.size),
        "worst_speed_violation_mps": worst_v,
        "worst_rate_violation": worst_r,
    }


def check_corollary1(problem: FixedPathProblem, sol: FixedPathSolution, *, rtol: float = 1e-4) -> dict[str, Any]:
    """Check Corollary 1 on a solution of (4.2).

    v_i >= √(κ4/κ1) when v_max > √(κ4/κ1); if t_st,best > 0 then v_best = √(κ4/κ1);
    if v_max <= √(κ4/κ1): v_i = v_max and t_st,best = T_tot - D/v_max.

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.2) instance.
    sol : FixedPathSolution
        A solution of it (arrays of N entries).
    rtol : float, default 1e-4
        Relative tolerance on speeds and on the stop time (relative to T_tot).

    Returns
    -------
    dict
        ``case``, the case's flags (``lower_bound``/``stop_speed`` or ``all_vmax``/``stop_best``),
        ``holds``, ``min_speed_mps`` and ``v_opt_mps`` (m/s).

    Raises
    ------
    ValueError, IndexError
        ``sol``'s arrays not of ``problem.n`` entries (numpy broadcasting or indexing errors);
        nothing is raised for a solution that violates the property (see the returned flags).
    """
    m = problem.motion
    v_opt = problem.v_motion_opt
    kb = int(np.argmin(problem.einv_w))
    v = sol.speed_mps
    st_tol = 1e-6 * problem.t_tot_s
    if m.v_max > v_opt:
        lower = bool(np.all(v >= v_opt * (1 - rtol)))
        at_best = bool(sol.t_st_s[kb] <= st_tol or abs(v[kb] - v_opt) <= rtol * v_opt)
        return {"case": "v_max > v_opt", "lower_bound": lower, "stop_speed": at_best,
                "holds": lower and at_best, "min_speed_mps": float(v.min()), "v_opt_mps": v_opt}
    vmax_all = bool(np.all(np.abs(v - m.v_max) <= rtol * m.v_max))
    expect = problem.t_tot_s - problem.length_m / m.v_max
    st_ok = bool(abs(sol.t_st_s[kb] - expect) <= rtol * problem.t_tot_s + st_tol)
    return {"case": "v_max <= v_opt", "all_vmax": vmax_all, "stop_best": st_ok,
            "holds": vmax_all and st_ok, "min_speed_mps": float(v.min()), "v_opt_mps": v_opt}


def check_corollary2(
    problem: FixedPathProblem, sol: FixedPathSolution, *, rtol: float = 1e-4, rel_gap: float = 1e-6
) -> dict[str, Any]:
    """Check Corollary 2: E_i < E_j => E_M,norm,i <= E_M,norm,j and E_C,norm,i >= E_C,norm,j.

    The normalised energies are per metre of sub-trajectory (J/m).

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.2) instance.
    sol : FixedPathSolution
        A solution of it (arrays of N entries).
    rtol : float, default 1e-4
        Tolerance relative to the largest normalised energy (at least 1 J/m).
    rel_gap : float, default 1e-6
        E_i < E_j only when smaller by more than this (relative).

    Returns
    -------
    dict
        ``motion_norm``, ``comm_norm``, ``holds`` (bools) and ``n_pairs``.

    Raises
    ------
    ValueError, IndexError
        ``sol``'s arrays not of ``problem.n`` entries (numpy broadcasting or indexing errors);
        nothing is raised for a solution that violates the property (see the returned flags).
    """
    e = problem.einv_w
    m = problem.motion
    em = (m.kappa1 * problem.d_m / sol.t_mo_s + m.kappa4 * sol.t_mo_s / problem.d_m)
    ec = sol.e_comm_j / problem.d_m
    i, j = strict_pairs(e, rel_gap)
    tm = rtol * max(float(em.max()), 1.0)
    tc = rtol * max(float(ec.max()), 1.0)
    ok_m = bool(np.all(em[i] <= em[j] + tm))
    ok_c = bool(np.all(ec[i] >= ec[j] - tc))
    return {"motion_norm": ok_m, "comm_norm": ok_c, "holds": ok_m and ok_c, "n_pairs": int(i.size)}
