"""Checks of the properties the dissertation proves for the optimal solutions (Theorems 4, 6, 7).

Each check returns a list of human-readable violations (empty = the property holds)."""

from __future__ import annotations

import itertools

import numpy as np

from .fast import SiteVisitSolution
from .go_or_not import FinalRouteProblem, FinalRouteSolution, acceptable_indices
from .problem import SiteVisitProblem

__all__ = ["theorem4_violations", "theorem6_violations", "min_poi_path_lengths", "theorem7_low_condition"]


def theorem4_violations(p: FinalRouteProblem, s: FinalRouteSolution, tol: float = 1e-6) -> list[str]:
    """Theorem 4 (1)-(4) on a solution of (5.1)."""
    out = []
    i = s.final_index
    e, v, T = p.einv, p.motion.v_max, p.t_tot_s
    if i > 0 and not np.all(e[i] < e[:i]):
        out.append(f"4.1: final sub-route {i} is not better than all before it")
    if i > 0 and np.max(np.abs(s.t_mo[:i] - p.d_m[:i] / v)) > tol * max(1.0, T):
        out.append("4.2: motion time differs from d/v_max before the final sub-route")
    if i > 0 and np.max(s.t_st[:i]) > tol * max(1.0, T):
        out.append("4.3: stops before the final sub-route")
    deficit = (T - p.d_m[:i].sum() / v) - s.t_st[i]
    rate_final = float(s.t_tr[i] @ np.asarray(p.comm.rates)) / max(s.t_st[i], 1e-12)
    # a shorter final stop is an alternative optimum only when more time would not lower the
    # cost there, i.e. when the final sub-route already sends at an average rate <= R^1
    if abs(deficit) > tol * max(1.0, T) and (deficit < 0 or rate_final > p.comm.rates[1] + 1e-9):
        out.append("4.3: final stop time is not T - sum d/v_max")
    rate = s.avg_rate(p.comm.rates)[: i + 1]
    for a in range(i + 1):
        for b in range(i + 1):
            if e[a] < e[b] * (1 - 1e-9) and rate[a] < rate[b] - 1e-6:
                out.append(f"4.4: sub-route {a} has a better channel but lower average rate than {b}")
                return out
    return out


def theorem6_violations(p: SiteVisitProblem, s: SiteVisitSolution, t_mo=None, tol: float = 1e-6) -> list[str]:
    """Theorem 6 (1)-(3) on a solution of (5.26); ``t_mo`` are the solver's motion times
    (defaults to the trajectory's l/v_max)."""
    out = []
    tr = s.trajectory
    v = p.motion.v_max
    T = p.t_tot_s
    if t_mo is not None:
        moving = tr.tau_mo_s > 0
        if np.max(np.abs(np.asarray(t_mo)[moving] - tr.tau_mo_s[moving]), initial=0.0) > tol * max(1.0, T):
            out.append("6.1: a motion time differs from l/v_max")
    e = tr.einv
    for h in np.flatnonzero(s.t_st > tol * max(1.0, T)):
        later = e[h + 1:][tr.stop_ok[h + 1:]]
        if later.size and not np.all(e[h] < later):
            out.append(f"6.2: stop at sub-route {h} whose channel is not better than all later stops")
    span = tr.tau_mo_s + s.t_st
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(span > 1e-12, s.t_tr @ p.comm.r / np.where(span > 1e-12, span, 1), np.nan)
    for leg in range(tr.leg_end.size):
        idx = np.flatnonzero(tr.edge_of == leg)
        for a in idx:
            for b in idx:
                if e[a] < e[b] * (1 - 1e-9) and rate[a] < rate[b] - 1e-5:
                    out.append(f"6.3: leg {leg}: sub-route {a} better channel but lower rate than {b}")
                    break
    return out


def min_poi_path_lengths(p: SiteVisitProblem, max_orders: int = 400000) -> tuple[float, float, tuple]:
    """(L_min, L_second, best order): the shortest and the second-shortest lengths over all
    visiting orders (paths from p_1 through every POI), by enumeration."""
    L = p.length_matrix()
    pois = list(range(1, p.m))
    lens = []
    best = None
    for k, perm in enumerate(itertools.permutations(pois)):
        if k >= max_orders:
            raise ValueError(f"xy_m: more than {max_orders} orders to enumerate")
        o = (0,) + perm
        ln = float(sum(L[o[a], o[a + 1]] for a in range(len(o) - 1)))
        lens.append(ln)
        if best is None or ln < best[0]:
            best = (ln, o)
    arr = np.sort(np.asarray(lens))
    second = float(arr[arr > arr[0] + 1e-9][0]) if np.any(arr > arr[0] + 1e-9) else float("inf")
    return float(arr[0]), second, best[1]


def theorem7_low_condition(p: SiteVisitProblem, einv_last: float, l_min: float, l_other: float) -> bool:
    """The sufficient condition (5.27) of Theorem 7.1 for a minimum-length trajectory whose
    last sub-trajectory has E{1/Upsilon} = einv_last."""
    from .ncomm import j_ncomm

    t_left = p.t_tot_s - l_min / p.motion.v_max
    if t_left <= 0:
        return False
    lhs = einv_last / p.comm.k * float(j_ncomm(p.q_tot_norm, t_left, p.comm.rates))
    return bool(lhs <= p.motion.kappa_m * (l_other - l_min))
