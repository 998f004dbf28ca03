"""A site-visit plan executed on a revealed channel: offline, online and in hindsight (ch. 5.2.2).

A visit plan (:class:`~.plan.VisitPlan`, (5.26) on a predicted map) fixes the route (visiting order,
final point) and per sub-route h the bits Q_h/B = Σ_l R^l t_tr,h,l (bits/Hz) and the time
T_h = τ_mo,h + t_st,h (s). Executing it, the robot meets the channel chunk by chunk: sub-route h is
cut into n_MP,h chunks of length Δl (:func:`~.online.online_chunks`, one map cell; the final stop is
one chunk where the robot stands) whose CNR γ_h,i (1/W) is taken as constant. Three executions on the
same revealed γ_h,i:

- offline (:func:`offline_execution`): the plan as in plan.csv: what a sub-route sends while stopped is
  sent at its start (chunk 0), what it sends while moving is spread evenly over its chunks, so
  E_C,h = J_h/K (s_h/γ_h,0 + (1 - s_h) mean_i 1/γ_h,i), with J_h = Σ_l (2^R^l - 1) t_tr,h,l ((5.2), (2.9))
  and s_h the share of its transmit time spent stopped;
- online (:func:`online_execution`): after each POI (5.2.2: "after visiting each POI") the map is
  conditioned on every chunk measured so far (Lemma 2, through the ``predict`` callable) and the rest of
  the route is re-planned with its order and final point kept: the fixed-order LP of (5.26)
  (:func:`~.order_lp.solve_order_lp`; 5.2.2's "adapt the transmission power/rate and stop times ... without
  changing the order") on the bits on board and still to gather, the time left and the conditioned
  E{1/Υ} (the mean of (2.13) over each sub-route's chunks). Along each sub-route the bits and time are
  then assigned chunk by chunk by the online LP (5.29)-(5.30) (:func:`~.online.run_online`, ``n_ch``
  levels of the sub-route's conditioned law);
- hindsight (:func:`hindsight_lp`): the fixed-order LP on the chunks, each its own sub-route with the
  revealed 1/γ_h,i as E{1/Υ} and a stop allowed at every chunk of a sub-route where (5.26) allows one.
  Every offline or online execution of this route is a feasible point of it with the same energy, so
  it bounds both from below -- for this route (another order or final point is not searched).

Every execution drives the same route at v_max (Theorem 6.1), so the motion energy is the plan's.

Feasibility: (5.29) sends each sub-route's Q_h within its T_h (:func:`~.online.run_online` raises
otherwise) and every re-plan LP sends all the bits left within the time left, so the online execution
delivers Q_tot/B within T_tot by construction. A re-plan LP that does not end optimal keeps the previous
allocation of the rest of the route (planned for these bits and this time) and is counted; a (5.29) LP
that fails keeps the chunk's even share (counted by run_online); :func:`check_delivery` raises on a
shortfall beyond round-off (never a silent drop).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from .online import run_online
from .order_lp import OrderLPResult, solve_order_lp
from .plan import VisitPlan
from .problem import SiteVisitProblem, Trajectory

__all__ = ["VisitExecution", "offline_execution", "online_execution", "hindsight_lp", "route_geometry",
           "check_delivery", "REPLAN_RULE", "DEFAULT_N_CH"]

_A = math.log(10.0) / 10.0
#: Channel levels of (5.29) (the n_ch,h of 5.2.2), as in the chapter-5 reproduction.
DEFAULT_N_CH = 8
#: The re-planning rule of :func:`online_execution`, as reported.
REPLAN_RULE = ("after each POI: condition the map on every chunk measured so far (Lemma 2) and re-solve the "
               "fixed-order LP of (5.26) on the rest of the route (order and final point kept) with the bits on "
               "board and still to gather and the time left; along every sub-route, assign bits and time chunk by "
               "chunk with the online LP (5.29)-(5.30) on the sub-route's conditioned law")

Predict = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclasses.dataclass(frozen=True)
class VisitExecution:
    """One execution of a visit on the revealed channel.

    Attributes
    ----------
    comm_h_j : (H,) ndarray
        Communication energy of each sub-route on the revealed channel, J.
    bits_h : (H,) ndarray
        Bits sent on each sub-route, Q_h/B, bits/Hz.
    time_h_s : (H,) ndarray
        Time spent on each sub-route (moving and stopped), s.
    motion_j : float
        Motion energy (2.25) of the route, J.
    n_replans, n_replans_failed : int
        Re-plan LPs that ended optimal and that did not (the previous allocation kept).
    replan_statuses : tuple of str
        The status of every re-plan, in order.
    n_lp, n_lp_failed : int
        (5.29) LPs solved, and those that did not end optimal (the chunk kept its even share).
    n_guarded : int
        Chunks where the lookahead kept the even share over the (5.29) allocation.
    """

    comm_h_j: np.ndarray
    bits_h: np.ndarray
    time_h_s: np.ndarray
    motion_j: float
    n_replans: int = 0
    n_replans_failed: int = 0
    replan_statuses: tuple = ()
    n_lp: int = 0
    n_lp_failed: int = 0
    n_guarded: int = 0

    @property
    def comm_j(self) -> float:
        return float(self.comm_h_j.sum())

    @property
    def total_j(self) -> float:
        return self.comm_j + float(self.motion_j)

    @property
    def bits_per_hz(self) -> float:
        return float(self.bits_h.sum())

    @property
    def time_s(self) -> float:
        return float(self.time_h_s.sum())

    def energies(self) -> dict[str, float]:
        return {"comm_j": self.comm_j, "motion_j": float(self.motion_j), "total_j": self.total_j}


def _structure(plan: VisitPlan) -> tuple[SiteVisitProblem, Trajectory, np.ndarray]:
    if plan.problem is None or plan.trajectory is None or plan.t_tr is None:
        raise ValueError("plan: carries no solver route (problem, trajectory, t_tr): build it with plan_visit")
    return plan.problem, plan.trajectory, np.asarray(plan.t_tr, dtype=float)


def route_geometry(plan: VisitPlan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(starts (H, 2), ends (H, 2), driven length (H,), m) of the plan's sub-routes, the final stop of
    length 0: what :func:`~.online.online_chunks` cuts into chunks."""
    _, tr, _ = _structure(plan)
    return tr.starts, tr.ends, np.where(tr.tau_mo_s > 0, tr.d_m, 0.0)


def _inverse_cnr(tr: Trajectory, revealed_db) -> list[np.ndarray]:
    if len(revealed_db) != tr.d_m.size:
        raise ValueError(f"revealed_db: need one array per sub-route ({tr.d_m.size}), got {len(revealed_db)}")
    out = [10.0 ** (-np.asarray(db, dtype=float).reshape(-1) / 10.0) for db in revealed_db]
    if any(x.size == 0 or not np.all(np.isfinite(x)) for x in out):
        raise ValueError("revealed_db: every sub-route needs at least one finite CNR (dB)")
    return out


def offline_execution(plan: VisitPlan, revealed_db: Sequence[np.ndarray]) -> VisitExecution:
    """The plan as written (plan.csv) on the revealed channel (module docstring): ``revealed_db[h]`` the
    CNR of the chunks of sub-route h, dB re 1/W, chunk 0 at its start."""
    p, tr, t_tr = _structure(plan)
    inv = _inverse_cnr(tr, revealed_db)
    r = plan.route
    tx = np.asarray(r["t_transmit_s"], dtype=float)
    share = np.where(tx > 0, np.asarray(r["t_transmit_stopped_s"], dtype=float) / np.where(tx > 0, tx, 1.0), 0.0)
    cost = t_tr @ p.comm.c / p.comm.k  # J_h / K, s
    comm = np.array([cost[h] * (share[h] * inv[h][0] + (1.0 - share[h]) * inv[h].mean()) for h in range(len(inv))])
    return VisitExecution(comm, t_tr @ p.comm.r, tr.tau_mo_s + np.asarray(r["t_stop_s"], dtype=float),
                          float(plan.motion_energy_j))


def _suffix(tr: Trajectory, h0: int, legs_done: int, einv) -> Trajectory:
    """The trajectory from sub-route ``h0`` (the start of leg ``legs_done``) on, nodes renumbered from 0."""
    sl = slice(h0, None)
    edge = np.where(tr.edge_of[sl] >= 0, tr.edge_of[sl] - legs_done, -1)
    d = tr.d_m[sl]
    return Trajectory(tuple(range(len(tr.order) - legs_done)), tr.final_route, tr.final_pos, d, np.asarray(einv),
                      tr.tau_mo_s[sl], tr.starts[sl], tr.ends[sl], edge, tr.leg_end[legs_done:] - h0,
                      tr.stop_ok[sl], float(d[edge >= 0].sum()), float(d[edge < 0].sum()))


def _replan(p: SiteVisitProblem, tr: Trajectory, h0: int, legs_done: int, einv, sent: float, used: float,
            t_tr: np.ndarray, t_st: np.ndarray) -> tuple[bool, str]:
    """Re-solve the fixed-order LP on the rest of the route; on success the rest of ``t_tr``/``t_st`` is
    replaced in place. Returns (ok, status)."""
    order = list(tr.order)
    onboard = max(float(p.q_norm[order[: legs_done + 1]].sum()) - sent, 0.0)
    q = np.r_[onboard, p.q_norm[order[legs_done + 1:]]]
    if q.sum() <= 1e-9 * p.q_tot_norm:
        return True, "nothing left to send: allocation kept"
    sub = _suffix(tr, h0, legs_done, einv)
    sub_p = dataclasses.replace(p, xy_m=p.xy_m[order[legs_done:]], q_norm=q,
                                t_tot_s=max(p.t_tot_s - used, sub.length_m / p.motion.v_max))
    res = solve_order_lp(sub_p, sub)
    if res.status != "optimal":
        return False, res.status
    t_tr[h0:] = res.t_tr
    t_st[h0:] = res.t_st
    return True, res.status


def _laws(predict: Predict, chunk_pts, h0: int, seen_q, seen_db):
    """Per sub-route h >= h0: (mean dB, variance dB², E{1/Υ} W) of its chunks given the measurements."""
    n = [len(c) for c in chunk_pts[h0:]]
    mean, var = predict(np.vstack(chunk_pts[h0:]), np.vstack(seen_q), np.concatenate(seen_db))
    starts = np.concatenate([[0], np.cumsum(n)[:-1]])
    e = np.exp(0.5 * _A**2 * np.asarray(var) - _A * np.asarray(mean))  # (2.13)
    return tuple(np.add.reduceat(np.asarray(a, dtype=float), starts) / np.asarray(n) for a in (mean, var, e))


def online_execution(plan: VisitPlan, chunk_pts: Sequence[np.ndarray], revealed_db: Sequence[np.ndarray],
                     predict: Predict, n_ch: int = DEFAULT_N_CH, guard: bool = True) -> VisitExecution:
    """Execute ``plan`` re-planning as it measures (module docstring, :data:`REPLAN_RULE`).

    Parameters
    ----------
    plan : VisitPlan
        The offline plan ((5.26) or (5.1) on the predicted map), from :func:`~.plan.plan_visit`.
    chunk_pts : sequence of (n_MP,h, 2) arrays
        Chunk centres of each sub-route, m (:func:`~.online.online_chunks` of :func:`route_geometry`).
    revealed_db : sequence of (n_MP,h,) arrays
        The CNR the robot measures in each chunk, dB re 1/W.
    predict : callable
        ``predict(points, measured_points, measured_db) -> (mean_db, var_db)``: the CNR law (dB re 1/W, dB²)
        given the measurements so far (Lemma 2).
    n_ch : int
        Channel levels n_ch,h of (5.29).
    guard : bool
        (5.29) with the one-step lookahead of :mod:`.online` (default), or as printed (False).
    """
    p, tr, t_tr0 = _structure(plan)
    _inverse_cnr(tr, revealed_db)
    t_tr, t_st = t_tr0.copy(), np.asarray(plan.route["t_stop_s"], dtype=float).copy()
    H = tr.d_m.size
    replan_at = {int(e) + 1: k for k, e in enumerate(tr.leg_end, start=1) if int(e) + 1 < H}
    geo = route_geometry(plan)[2]
    seen_q, seen_db = [np.zeros((0, 2))], [np.zeros(0)]
    mean_h, var_h, _ = _laws(predict, chunk_pts, 0, seen_q, seen_db)
    comm, bits, times = np.zeros(H), np.zeros(H), np.zeros(H)
    sent = used = 0.0
    statuses, n_ok, n_lp, n_fail, n_guard = [], 0, 0, 0, 0
    for h in range(H):
        if h in replan_at:
            m, v, e = _laws(predict, chunk_pts, h, seen_q, seen_db)
            mean_h[h:], var_h[h:] = m, v
            ok, status = _replan(p, tr, h, replan_at[h], e, sent, used, t_tr, t_st)
            statuses.append(status)
            n_ok += ok
        n = len(chunk_pts[h])
        bits[h], times[h] = float(t_tr[h] @ p.comm.r), float(tr.tau_mo_s[h] + t_st[h])
        dt = geo[h] / n / p.motion.v_max if geo[h] > 0 else 0.0
        res = run_online([bits[h]], [times[h]], [n], [mean_h[h]], [var_h[h]], [revealed_db[h]], p.comm.r, p.comm.k,
                         [dt], n_ch, guard=guard)
        comm[h], n_lp, n_fail, n_guard = res.online_j, n_lp + res.n_lp, n_fail + res.n_lp_failed, n_guard + res.n_guarded
        sent, used = sent + bits[h], used + times[h]
        seen_q.append(np.asarray(chunk_pts[h], dtype=float).reshape(-1, 2))
        seen_db.append(np.asarray(revealed_db[h], dtype=float).reshape(-1))
    return VisitExecution(comm, bits, times, float(plan.motion_energy_j), n_ok, len(statuses) - n_ok,
                          tuple(statuses), n_lp, n_fail, n_guard)


def hindsight_lp(plan: VisitPlan, chunk_pts: Sequence[np.ndarray], revealed_db: Sequence[np.ndarray]
                 ) -> OrderLPResult:
    """The fixed-order LP of the plan's route on its chunks with the revealed 1/γ as E{1/Υ} (module
    docstring): the least energy any execution of this route could reach knowing the channel in advance."""
    p, tr, _ = _structure(plan)
    inv = _inverse_cnr(tr, revealed_db)
    n = np.array([x.size for x in inv])
    if any(len(c) != k for c, k in zip(chunk_pts, n)):
        raise ValueError("chunk_pts and revealed_db differ in their number of chunks")
    rep = np.repeat(np.arange(n.size), n)
    pts = np.vstack(chunk_pts)
    chunks = Trajectory(tr.order, tr.final_route, tr.final_pos, tr.d_m[rep] / n[rep], np.concatenate(inv),
                        tr.tau_mo_s[rep] / n[rep], pts, pts, tr.edge_of[rep], np.cumsum(n)[tr.leg_end] - 1,
                        tr.stop_ok[rep], tr.poi_length_m, tr.final_length_m)
    return solve_order_lp(p, chunks)


def check_delivery(ex: VisitExecution, plan: VisitPlan, what: str = "visit", rtol: float = 1e-6) -> None:
    """Raise RuntimeError (naming ``what``) unless ``ex`` sent all the gathered bits (to ``rtol``) within T_tot."""
    p, _, _ = _structure(plan)
    q, t = p.q_tot_norm, p.t_tot_s
    if ex.bits_per_hz < q * (1.0 - rtol) or ex.time_s > t * (1.0 + rtol):
        raise RuntimeError(f"{what}: the online execution sent {ex.bits_per_hz:.9g} of {q:.9g} bits/Hz in "
                           f"{ex.time_s:.9g} s of {t:.9g} s (beyond round-off)")
