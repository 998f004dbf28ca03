"""Plan a site visit on a measured map (ch. 5): route, stop point and the energy split.

Nodes: the start p_1 and the points of interest p_2..p_m (Q_i/B bits/Hz gathered at each);
the remote station is the map's transmitter. As in 5.3, the set of final points S_i (the
``final_points`` of (5.26): where the robot may end its route to transmit what is left) is
the single cell of best predicted channel (smallest E{1/Υ}, 2.13) at least
``min_station_dist_m`` from the station. The site-visiting MILP (5.26) is solved, up to
:data:`EXACT_MAX_POIS` POIs, by its exact fast path (:func:`solve_site_visit`: branch and bound
over visiting orders, proven optimal to ``rel_gap``); beyond, up to :data:`MAX_POIS`, by the
local search over visiting orders of :func:`.large.solve_site_visit_large` (each order valued
exactly by its fixed-order LP) with the certified lower bound of :mod:`.large_bound` (status
"feasible", ``gap`` = (energy - bound) / energy). With no POI the problem is "to go or not to
go" (5.1), solved exactly by the Theorem-4 reduction (:func:`solve_final_route`). Baseline ("not to go"): the
optimal visiting order, ending at the last POI without taking the final route (the fixed-order
LP of :mod:`.order_lp` at final position N_0 = the POI itself); without POIs, transmitting
everything at the start.

Output beyond the solver's: the stop points (positions where the robot stops) and, per
sub-route, the time spent moving, transmitting while stopped and waiting while stopped.

Two tables: ``VisitPlan.route`` is the solver's, one row per sub-route of the trajectory (its
last row is the final sub-route N_k of (5.26), which the robot reaches and stops at but does not
traverse); :meth:`VisitPlan.table` is what the robot executes, one leg per row (a move, or a
stop where it stands), with the columns of :data:`VISIT_COLUMNS`. A robot stops at the start
of a sub-route (as in (5.1): "move to the first point of T_i and stop there"), before driving it.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np
import pandas as pd

from ..channel.maps import ChannelMap
from ..comm import k_coefficient
from ..legs import LEG_GEOMETRY_COLUMNS
from .fast import SiteVisitSolution, evaluate_order, solve_site_visit
from .go_or_not import CommSetup, FinalRouteProblem, LinearMotion, solve_final_route
from .large import LARGE_MAX_POIS, path_local_search, solve_site_visit_large
from .large_bound import path_one_tree_bound
from .problem import SiteVisitProblem, Trajectory, build_problem, split_segment

__all__ = ["VisitPlan", "plan_visit", "best_station_point", "least_feasible_time_s", "DEFAULT_RATES",
           "PIONEER_LINEAR", "DEFAULT_P_B_TH", "DEFAULT_MAX_SUB_M", "DEFAULT_MIN_STATION_DIST_M", "VISIT_COLUMNS",
           "MAX_POIS", "EXACT_MAX_POIS", "ORDER_SEARCHES"]

#: Rate set R of 5.3, bits/s/Hz.
DEFAULT_RATES = (0.0, 2.0, 4.0, 6.0, 8.0)
#: Pioneer 3DX linear motion (2.25) of 5.3 [86]: κ2 = 7.4 W s/m, κ4 = 0.29 W, v_max = 1 m/s.
PIONEER_LINEAR = LinearMotion(kappa2=7.4, kappa4=0.29, v_max=1.0)
#: Target BER (not given in 5.3; 1e-6 as the chapter-5 configuration of this project).
DEFAULT_P_B_TH = 1e-6
#: Maximum sub-route length, m (the discretisation of the routes E_{i,j}, L_{i,j}).
DEFAULT_MAX_SUB_M = 2.0
#: S_i excludes cells closer than this to the station, m.
DEFAULT_MIN_STATION_DIST_M = 1.0
#: The most POIs :func:`plan_visit` takes.
MAX_POIS = LARGE_MAX_POIS
#: ``order_search="auto"`` takes the exact order search up to this many POIs and the local search
#: beyond. By measurement (5.3 workspace, T = 300 s, Q/B = 20 to 200 bits/Hz per POI up to the
#: feasibility limit, seeded POIs, a loaded 2-core machine): up to 11 POIs the exact search proved
#: optimality in at most 25 s on every feasible instance tried (most under 1 s); at 12 POIs one
#: high-demand instance took 4 minutes (the local search found the same order in about 1 s). On
#: the example yard, where communication is cheap, it stays under 3 s up to 14 POIs.
EXACT_MAX_POIS = 11
#: Values of ``order_search`` of :func:`plan_visit`: "auto" (exact up to :data:`EXACT_MAX_POIS`
#: POIs, local search beyond), "exact" (up to 14 POIs) or "local_search".
ORDER_SEARCHES = ("auto", "exact", "local_search")
#: The exact order search of :func:`solve_site_visit` stops at this many POIs.
_EXACT_LIMIT = 14

#: Columns of :meth:`VisitPlan.table` (``plan.csv`` of a visit plan), in order: name -> meaning (unit).
#: Rows are legs in execution order; consecutive legs join (each starts where the previous ended).
VISIT_COLUMNS = {
    "leg": "order of execution, 1-based",
    "action": "'move' (drive from (x0, y0) to (x1, y1) at v_max) or 'stop' (stand at (x0, y0) = (x1, y1))",
    "sub_route": "the solver's sub-route (1-based row of plan.json's plan_result.route) the leg belongs to",
    **LEG_GEOMETRY_COLUMNS,
    "duration_s": "time the leg takes, s (length / v_max for a move, the stop time for a stop)",
    "t_transmit_s": "time spent transmitting during the leg, s",
    "t_wait_s": "time stopped without transmitting, s (0 for a move)",
    "bits_per_hz": "data sent during the leg, Q/B, bits/Hz",
    "avg_rate_bits_per_s_hz": "bits_per_hz / duration_s, bits/s/Hz",
    "einv_w": "predicted E{1/Υ} (2.13) of the leg's sub-route (at its midpoint, the value (5.26) uses), W",
    "e_comm_j": "predicted communication energy of the leg (2.9), J",
    "e_motion_j": "motion energy of the leg (2.25): kappa2 length + kappa4 duration for a move, 0 for a stop, J",
}


def best_station_point(channel_map: ChannelMap, min_station_dist_m: float) -> np.ndarray:
    """The cell of smallest predicted E{1/Υ} at least ``min_station_dist_m`` from the station (5.3)."""
    pts = channel_map.points
    e = channel_map.einv_grid_w.ravel()
    e = np.where(np.linalg.norm(pts - channel_map.tx_m, axis=1) >= min_station_dist_m, e, np.inf)
    return pts[int(np.argmin(e))].copy()


def least_feasible_time_s(xy_m, q_norm, r_max: float, v_max: float) -> float:
    """Smallest T for which (5.26) is feasible: over visiting orders, max_k (arrival at node k +
    bits gathered at k and after / R_max) (bits of a node leave only after its visit, at R_max
    at best). Exact over all orders for up to 8 POIs; beyond, the lower bound
    max(Q/R_max, L_lb/v_max + min_u Q_u/R_max) (every order arrives at its last POI after at least
    L_lb metres, the 1-tree bound of :func:`.large_bound.path_one_tree_bound` on the lengths, and
    then sends that POI's bits), so a T below it is infeasible.

    Parameters
    ----------
    xy_m : (m, 2) array
        Start (row 0) and POIs, m.
    q_norm : (m,) array
        Q_i/B gathered at each node, bits/Hz.
    r_max : float
        Largest spectral efficiency, bits/s/Hz.
    v_max : float
        Largest speed, m/s.

    Returns
    -------
    float
        T, s (exact up to 8 POIs, a lower bound beyond).
    """
    xy = np.asarray(xy_m, dtype=float)
    q = np.asarray(q_norm, dtype=float)
    n = xy.shape[0] - 1
    if n == 0:
        return float(q.sum() / r_max)
    if n > 8:
        d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
        d[:, 0] = np.inf
        np.fill_diagonal(d, np.inf)
        o = path_local_search(d, np.zeros(n + 1))
        l_lb = path_one_tree_bound(d, np.zeros(n + 1), float(sum(d[o[r], o[r + 1]] for r in range(n))))
        return float(max(q.sum() / r_max, l_lb / v_max + q[1:].min() / r_max))
    perms = np.array(list(itertools.permutations(range(1, n + 1))), dtype=int).reshape(-1, n)
    orders = np.hstack([np.zeros((perms.shape[0], 1), dtype=int), perms])  # all orders at once
    seg = np.linalg.norm(np.diff(xy[orders], axis=1), axis=2)
    arr = np.hstack([np.zeros((orders.shape[0], 1)), np.cumsum(seg, axis=1)]) / v_max
    rest = np.cumsum(q[orders][:, ::-1], axis=1)[:, ::-1] / r_max
    return float(np.min(np.max(arr + rest, axis=1)))


@dataclasses.dataclass(frozen=True)
class VisitPlan:
    """A site-visit plan on a map (built by :func:`plan_visit`).

    ``route`` rows are the sub-routes in travel order; ``gap`` and ``lower_bound_j`` (J) state
    how far from the optimum of (5.26) the plan can be.

    Parameters
    ----------
    order : tuple of int
        Visiting order of the nodes (0 = the start).
    station_point_m : numpy.ndarray, shape (2,)
        The station point (5.3): the cell of smallest predicted E{1/Υ} at least
        ``min_station_dist_m`` from the station (:func:`best_station_point`), m.
    stop_points_m : numpy.ndarray, shape (k, 2)
        Starts of the sub-routes where the robot stops (t_stop > 1e-9 s), m.
    route : dict
        Per-sub-route columns (positions m, times s, rates bits/s/Hz, energies J).
    energy_j, comm_energy_j, motion_energy_j : float
        Total, communication and motion energies, J.
    status : str
        Solver status.
    gap : float
        Proven relative gap to the optimum of (5.26).
    method : str
        The solver used.
    solve_time_s : float
        Wall time, s.
    times_s : dict
        Totals of ``route``: moving_s, stopped_s, transmitting_s, transmitting_while_stopped_s,
        waiting_s, s.
    baseline : dict or None
        The baseline plan's energies, if computed.
    defaults : dict
        The named defaults used.
    search : dict, optional
        Counters of the order search (LPs, nodes or rounds, bounds); not in ``as_dict``.
    end_m : numpy.ndarray, optional
        Where the robot ends: the start of the final (stop) sub-route, m.
    lower_bound_j : float, optional
        Certified lower bound on the optimum of (5.26), J (None: none proven).
    problem : SiteVisitProblem, optional
        The (5.26) data (node bits, budget, rates, motion), for executing the plan (.replan).
    trajectory : Trajectory, optional
        The sub-routes of ``route`` with their legs and where a stop is allowed.
    t_tr : numpy.ndarray, shape (H, n_r + 1), optional
        Transmit time per sub-route and rate, s (column 0 unused).

    Raises
    ------
    None
        No validation (a plain record).
    """

    order: tuple
    station_point_m: np.ndarray
    stop_points_m: np.ndarray
    route: dict
    energy_j: float
    comm_energy_j: float
    motion_energy_j: float
    status: str
    gap: float
    method: str
    solve_time_s: float
    times_s: dict
    baseline: dict | None
    defaults: dict
    search: dict | None = None  # counters of the order search (LPs, nodes or rounds, bounds); not in as_dict
    end_m: np.ndarray | None = None  # where the robot ends: the start of the final (stop) sub-route
    lower_bound_j: float | None = None  # certified lower bound on the optimum of (5.26), J (None: none proven)
    # the solver's own view of the route, for executing it (.replan); not in as_dict:
    problem: SiteVisitProblem | None = None  # the (5.26) data (node bits, budget, rates, motion)
    trajectory: Trajectory | None = None  # the sub-routes of ``route`` with their legs and where a stop is allowed
    t_tr: np.ndarray | None = None  # (H, n_r + 1) transmit time per sub-route and rate, s (column 0 unused)

    def as_dict(self) -> dict[str, Any]:
        return {"order": list(self.order), "station_point_m": self.station_point_m.tolist(),
                "stop_points_m": self.stop_points_m.tolist(),
                "end_m": None if self.end_m is None else self.end_m.tolist(), "energy_j": self.energy_j,
                "comm_energy_j": self.comm_energy_j, "motion_energy_j": self.motion_energy_j,
                "status": self.status, "gap": self.gap, "lower_bound_j": self.lower_bound_j, "method": self.method,
                "solve_time_s": self.solve_time_s, "times_s": self.times_s, "baseline": self.baseline,
                "defaults": self.defaults}

    def table(self, tol_s: float = 1e-9) -> pd.DataFrame:
        """The legs the robot executes (columns :data:`VISIT_COLUMNS`), from :attr:`route`.

        Per sub-route: a stop at its start when its stop time exceeds ``tol_s`` (the transmission
        the route assigns to the stop, :func:`_split_times`), then the drive along it when the robot
        moves there (the final sub-route is reached, not driven). Bits and communication energy of
        a sub-route are split between its stop and its drive in proportion to transmit time (one
        E{1/Υ} for both); totals are the route's."""
        r = {k: np.asarray(v) for k, v in self.route.items()}
        rows, t = [], 0.0

        def leg(action, i, a, b, length, dur, tx, wait, share, e_motion):
            nonlocal t
            bits = float(r["bits_per_hz"][i]) * share
            rows.append({"leg": len(rows) + 1, "action": action, "sub_route": i + 1, "x0_m": a[0], "y0_m": a[1],
                         "x1_m": b[0], "y1_m": b[1], "length_m": length, "t_start_s": t, "duration_s": dur,
                         "t_transmit_s": tx, "t_wait_s": wait, "bits_per_hz": bits,
                         "avg_rate_bits_per_s_hz": bits / dur if dur > 0 else 0.0, "einv_w": float(r["einv_w"][i]),
                         "e_comm_j": float(r["e_comm_j"][i]) * share, "e_motion_j": e_motion})
            t += dur

        for i in range(r["x0_m"].size):
            a = (float(r["x0_m"][i]), float(r["y0_m"][i]))
            b = (float(r["x1_m"][i]), float(r["y1_m"][i]))
            tx, stop = float(r["t_transmit_s"][i]), float(r["t_stop_s"][i])
            tx_stop = float(r["t_transmit_stopped_s"][i]) if stop > tol_s else 0.0
            share = tx_stop / tx if tx > 0 else 0.0
            if stop > tol_s:
                leg("stop", i, a, a, 0.0, stop, tx_stop, float(r["t_wait_s"][i]), share, 0.0)
            if r["t_move_s"][i] > 0:
                leg("move", i, a, b, float(r["length_m"][i]), float(r["t_move_s"][i]), tx - tx_stop, 0.0,
                    1.0 - share, float(r["e_motion_j"][i]))
        return pd.DataFrame(rows, columns=list(VISIT_COLUMNS))


def _split_times(tau_mo, t_st, t_tr):
    """Per sub-route: transmitting while stopped and waiting while stopped (transmission fills
    the motion time first, the rest of it falls in the stop)."""
    tx = np.asarray(t_tr)[:, 1:].sum(axis=1)
    tx_stopped = np.clip(np.minimum(t_st, tx - tau_mo), 0.0, None)
    return tx, tx_stopped, np.clip(t_st - tx_stopped, 0.0, None)


def _route_table(starts, ends, d, einv, tau_mo, t_st, t_tr, comm: CommSetup, motion: LinearMotion) -> dict:
    tx, tx_st, wait = _split_times(tau_mo, t_st, t_tr)
    span = tau_mo + t_st
    bits = np.asarray(t_tr) @ comm.r
    tau = np.asarray(tau_mo, dtype=float)
    # (2.25) on the sub-routes driven (tau > 0); the final stop sub-route is reached, not driven
    e_motion = np.where(tau > 0, motion.kappa2 * np.asarray(d, dtype=float) + motion.kappa4 * tau, 0.0)
    return {"x0_m": starts[:, 0], "y0_m": starts[:, 1], "x1_m": ends[:, 0], "y1_m": ends[:, 1], "length_m": d,
            "einv_w": einv, "t_move_s": tau_mo, "t_stop_s": t_st, "t_transmit_s": tx,
            "t_transmit_stopped_s": tx_st, "t_wait_s": wait,
            "avg_rate_bits_per_s_hz": np.where(span > 1e-12, bits / np.where(span > 1e-12, span, 1.0), 0.0),
            "bits_per_hz": bits, "e_comm_j": (np.asarray(t_tr) @ comm.c) * np.asarray(einv) / comm.k,
            "e_motion_j": e_motion}


def _times(route: dict) -> dict:
    return {"moving_s": float(np.sum(route["t_move_s"])), "stopped_s": float(np.sum(route["t_stop_s"])),
            "transmitting_s": float(np.sum(route["t_transmit_s"])),
            "transmitting_while_stopped_s": float(np.sum(route["t_transmit_stopped_s"])),
            "waiting_s": float(np.sum(route["t_wait_s"]))}


def _stop_points(route: dict, tol_s: float = 1e-9) -> np.ndarray:
    st = np.asarray(route["t_stop_s"])
    idx = np.flatnonzero(st > tol_s)
    return np.column_stack([route["x0_m"][idx], route["y0_m"][idx]]) if idx.size else np.zeros((0, 2))


def _solve_5_26(xy, q, t_tot_s, einv_fn, final, comm, motion, max_sub_m, rel_gap, time_limit_s, exact, verbose):
    p = build_problem(xy, q, t_tot_s, einv_fn, final, comm, motion, max_sub_m)
    if exact:
        sol: SiteVisitSolution = solve_site_visit(p, rel_gap=rel_gap, time_limit_s=time_limit_s, verbose=verbose)
    else:
        sol = solve_site_visit_large(p, time_limit_s=time_limit_s, verbose=verbose)
    tr = sol.trajectory
    route = _route_table(tr.starts, tr.ends, tr.d_m, tr.einv, tr.tau_mo_s, sol.t_st, sol.t_tr, comm, motion)
    return p, sol, route


def _check_q(what, pois, q_bits_per_hz, q_start_bits_per_hz) -> np.ndarray:
    """(m,) Q/B of the start and the POIs, checked (ValueError naming ``what`` and the key)."""
    q_poi = np.broadcast_to(np.asarray(q_bits_per_hz, dtype=float), (pois.shape[0],)) if pois.shape[0] else np.zeros(0)
    if pois.shape[0] and np.asarray(q_bits_per_hz).ndim and np.asarray(q_bits_per_hz).size != pois.shape[0]:
        raise ValueError(f"{what}: q_bits_per_hz needs one value per POI ({pois.shape[0]}), got "
                         f"{np.asarray(q_bits_per_hz).size}")
    q = np.r_[float(q_start_bits_per_hz), q_poi]
    if not np.all(np.isfinite(q)) or np.any(q < 0) or (pois.shape[0] and np.any(q_poi <= 0)) or q.sum() <= 0:
        raise ValueError(f"{what}: q_bits_per_hz must be > 0 (per POI; q_start_bits_per_hz >= 0), got "
                         f"{np.asarray(q_bits_per_hz).tolist()}")
    return q


def _use_exact(what, k: int, order_search, time_limit_s) -> bool:
    """Whether (5.26) with ``k`` POIs goes to the exact order search (checks ``order_search``, the
    POI count and ``time_limit_s``; ValueError naming ``what`` and the key)."""
    if not (isinstance(order_search, str) and order_search in ORDER_SEARCHES):
        raise ValueError(f"{what}: order_search must be one of {list(ORDER_SEARCHES)}, got {order_search!r}")
    if k > MAX_POIS:
        raise ValueError(f"{what}: pois_m has {k} POIs; plan_visit takes at most {MAX_POIS} (the exact order search "
                         f"up to {EXACT_MAX_POIS} by default, a local search with a certified lower bound beyond)")
    if order_search == "exact" and k > _EXACT_LIMIT:
        raise ValueError(f"{what}: pois_m has {k} POIs; order_search='exact' takes at most {_EXACT_LIMIT} "
                         f"(use 'auto' or 'local_search')")
    if isinstance(time_limit_s, bool) or not (isinstance(time_limit_s, (int, float, np.integer, np.floating))
                                              and time_limit_s > 0):
        raise ValueError(f"{what}: time_limit_s must be a number > 0 (s), got {time_limit_s!r}")
    return order_search == "exact" or (order_search == "auto" and k <= EXACT_MAX_POIS)


def _plan_go_or_not(start, station, q, t_tot_s, einv_fn, comm, motion, max_sub_m, baseline, defaults) -> VisitPlan:
    """"To go or not to go" (5.1) on the segment start -> S (no POI), exact (Theorem 4)."""
    s, e = split_segment(start, station, max_sub_m)
    d = np.linalg.norm(e - s, axis=1)
    einv = einv_fn(0.5 * (s + e))
    fr = FinalRouteProblem(d, einv, float(q.sum()), float(t_tot_s), comm, motion)
    sol = solve_final_route(fr)
    route = _route_table(s, e, fr.d_m, fr.einv, sol.t_mo, sol.t_st, sol.t_tr, comm, motion)
    keep = np.arange(fr.n) <= sol.final_index
    route = {k: np.asarray(v)[keep] for k, v in route.items()}
    base = None
    if baseline:
        b = solve_final_route(dataclasses.replace(fr, d_m=fr.d_m[:1], einv=fr.einv[:1]))
        base = {"name": "not to go (transmit at the start)", "energy_j": b.energy_j,
                "comm_energy_j": b.comm_energy_j, "motion_energy_j": b.motion_energy_j}
    n = sol.final_index + 1
    d_tr = np.append(fr.d_m[: n - 1], 0.0)  # the final stop sub-route is reached, not traversed
    traj = Trajectory((0,), 0, 0, d_tr, fr.einv[:n], sol.t_mo[:n], s[:n], e[:n], np.full(n, -1),
                      np.zeros(0, dtype=int), np.arange(n) == n - 1, 0.0, float(d_tr.sum()))  # Thm 4.3: stop at i* only
    prob = SiteVisitProblem(start[None, :], np.array([q.sum()]), float(t_tot_s), comm, motion, {}, (), float(max_sub_m))
    return VisitPlan((0,), station, _stop_points(route), route, sol.energy_j, sol.comm_energy_j,
                     sol.motion_energy_j, sol.status, sol.gap, sol.method, sol.solve_time_s, _times(route),
                     base, defaults, end_m=s[sol.final_index].copy(), lower_bound_j=sol.energy_j * (1.0 - sol.gap),
                     problem=prob, trajectory=traj, t_tr=sol.t_tr[:n])


def plan_visit(channel_map: ChannelMap, start_m, pois_m, q_bits_per_hz, t_tot_s: float, *,
               q_start_bits_per_hz: float = 0.0, rates=DEFAULT_RATES, p_b_th: float = DEFAULT_P_B_TH,
               motion: LinearMotion = PIONEER_LINEAR, max_sub_m: float = DEFAULT_MAX_SUB_M,
               min_station_dist_m: float = DEFAULT_MIN_STATION_DIST_M, rel_gap: float = 1e-6,
               time_limit_s: float = 600.0, order_search: str = "auto", baseline: bool = True,
               what: str = "visit", verbose: bool = False) -> VisitPlan:
    """Plan a visit of ``pois_m`` from ``start_m``: gather Q_i/B at each POI and send all of it to
    the map's station within ``t_tot_s`` (5.26), at least energy.

    Parameters
    ----------
    channel_map : ChannelMap
        The predicted map; its transmitter is the remote station.
    start_m : (2,) array
        p_1, m.
    pois_m : (k, 2) array
        The POIs p_2..p_m, m; 0 to :data:`MAX_POIS` of them (none: "to go or not to go", (5.1)).
    q_bits_per_hz : float or (k,) array
        Q_i/B gathered at each POI, bits/Hz (> 0).
    t_tot_s : float
        Time budget T_tot, s.
    q_start_bits_per_hz : float, default 0
        Q_1/B on board at the start, bits/Hz (>= 0).
    rates : sequence of float, default DEFAULT_RATES = (0, 2, 4, 6, 8)
        Rate set R, bits/s/Hz: the rate set of 5.3.
    p_b_th : float, default DEFAULT_P_B_TH = 1e-6
        Target BER; not given in 5.3, 1e-6 is this project's chapter-5 configuration.
    motion : LinearMotion, default PIONEER_LINEAR
        The linear motion model (2.25) of the Pioneer 3DX in 5.3 [86]: κ2 = 7.4 W s/m,
        κ4 = 0.29 W, v_max = 1 m/s.
    max_sub_m : float, default DEFAULT_MAX_SUB_M = 2 m
        The longest sub-route of the discretisation of E_{i,j}, L_{i,j}, m (ours).
    min_station_dist_m : float, default DEFAULT_MIN_STATION_DIST_M = 1 m
        S_i excludes cells closer than this to the station, m (ours).
    rel_gap : float, default 1e-6
        The relative gap to which the exact search proves optimality (:func:`solve_site_visit`).
    time_limit_s : float, default 600 s
        Wall-clock limit of the order search, s (> 0); when it binds, status "time_limit" with the
        incumbent (exact search: no bound; local search: the bound computed by then).
    order_search : {"auto", "exact", "local_search"}, default "auto"
        "auto": the exact order search up to :data:`EXACT_MAX_POIS` = 11 POIs (chosen by
        measurement, see the constant), beyond the local search with a certified lower bound
        (:func:`.large.solve_site_visit_large`); "exact" (up to 14 POIs) or "local_search" force one.
    baseline : bool, default True
        Also value "not to go" (same order, staying at the last POI).
    what : str, default "visit"
        The prefix of error messages (the plan's name).
    verbose : bool, default False
        HiGHS' log of the LPs on the console.

    Returns
    -------
    VisitPlan
        ``method`` names the path ("order_branch_and_bound", "order_local_search" or, without
        POIs, (5.1)'s); ``status`` "optimal", "feasible" (local search, not proven optimal) or
        "time_limit"; ``lower_bound_j`` and ``gap`` = (energy - bound) / energy.

    Raises
    ------
    ValueError
        Naming ``what`` and the key: points outside the map, Q <= 0, more than :data:`MAX_POIS`
        POIs, a bad ``order_search`` or ``time_limit_s``, and a time budget below the least
        feasible T (which the message gives).
    """
    start = channel_map.check_inside(start_m, f"{what}: start_m").reshape(2)
    pois = np.zeros((0, 2)) if pois_m is None or len(pois_m) == 0 else channel_map.check_inside(pois_m, f"{what}: pois_m point")
    q = _check_q(what, pois, q_bits_per_hz, q_start_bits_per_hz)
    exact = _use_exact(what, pois.shape[0], order_search, time_limit_s)
    comm = CommSetup(tuple(float(r) for r in rates), float(k_coefficient(p_b_th)))
    xy = np.vstack([start, pois])
    t_min = least_feasible_time_s(xy, q, float(max(rates)), motion.v_max)
    if not t_tot_s >= t_min * (1 + 1e-9):
        raise ValueError(f"{what}: t_tot_s = {t_tot_s:g} s is infeasible: the least feasible T is "
                         f"{'at least ' if pois.shape[0] > 8 else ''}{t_min:.6g} s "
                         f"(visit every POI at v_max = {motion.v_max:g} m/s and send at R_max = {max(rates):g})")
    station = best_station_point(channel_map, min_station_dist_m)
    einv_fn = lambda p: channel_map.einv_w(p, f"{what}: route point")  # noqa: E731
    defaults = {"rates": [float(r) for r in rates], "p_b_th": float(p_b_th), "motion": dataclasses.asdict(motion),
                "max_sub_m": float(max_sub_m), "min_station_dist_m": float(min_station_dist_m),
                "rel_gap": float(rel_gap), "q_start_bits_per_hz": float(q_start_bits_per_hz),
                "order_search": order_search}
    if pois.shape[0] == 0:
        return _plan_go_or_not(start, station, q, t_tot_s, einv_fn, comm, motion, max_sub_m, baseline, defaults)
    p, sol, route = _solve_5_26(xy, q, t_tot_s, einv_fn, station[None, :], comm, motion, max_sub_m, rel_gap,
                                time_limit_s, exact, verbose)
    base = None
    if baseline:
        _, res = evaluate_order(p, sol.order, final_route=0, final_pos=0, verbose=verbose)
        base = {"name": "not to go (same order, stay at the last POI)", "energy_j": res.energy_j,
                "comm_energy_j": res.comm_energy_j, "motion_energy_j": res.motion_energy_j,
                "status": res.status, "order": list(sol.order)}
    return VisitPlan(tuple(int(o) for o in sol.order), station, _stop_points(route), route, sol.energy_j,
                     sol.comm_energy_j, sol.motion_energy_j, sol.status, sol.gap, sol.method, sol.solve_time_s,
                     _times(route), base, defaults, sol.counts, end_m=sol.trajectory.starts[-1].copy(),
                     lower_bound_j=float(sol.lower_bound) if math.isfinite(sol.lower_bound) else None,
                     problem=p, trajectory=sol.trajectory, t_tr=sol.t_tr)
