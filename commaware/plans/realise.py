"""A plan re-evaluated with other channel values than those it was planned on.

The plans stage asks what a plan would realise when the channel at the positions it uses is not the
predicted one: the true field of a simulated campaign (``realised_on_true_field`` of ``plan.json``) or the
held-out readings of a measured one (``validated_on_measurements``, :mod:`.validate`). Both go through the
functions here: the plan's decisions (times, rates, stops, router positions) are kept and only its
channel values are replaced.

============  ==========================================  ============================================
task          what is replaced                            what is recomputed
============  ==========================================  ============================================
drive (4)     E{1/Υ_i} of each sub-trajectory, W          (2.9) energies of the same R_i, t_mo,i, t_st,i
visit (5)     E{1/Υ} of each sub-route, W                 comm energy: each sub-route's scales with it
relay (3)     ln E{p_c} of the first and last hop         end-to-end BER 1 − Π_k E{p_c,k} (3.36)
collect (6)   α_PL,dB, n_PL, χ² of the sensors' links     (6.3) cost of the same stops and tour
============  ==========================================  ============================================
"""

from __future__ import annotations

import dataclasses
import math
import numpy as np

__all__ = ["drive_realised", "visit_realised", "relay_realised", "collect_realised"]


def drive_realised(plan, einv_w, method: str) -> dict[str, dict[str, float]]:
    """The energies of a drive plan and of its two 4.3 baselines under other E{1/Υ_i}.

    Parameters
    ----------
    plan : commaware.fixed_path.plan.DrivePlan
        The plan (its rates and times are kept).
    einv_w : array_like, shape (N,)
        E{1/Υ_i} of each sub-trajectory T_i to evaluate on, W.
    method : str
        Label of the re-evaluated solutions (e.g. "realised on the true field").

    Returns
    -------
    dict
        ``{"plan" | "no planning (4.3)" | "separate optimization (4.3)": {"comm_j", "motion_j", "total_j"}}``, J.
    """
    from ..fixed_path.coopt import FixedPathProblem, solution_from_times

    p = plan.problem
    tp = FixedPathProblem(p.d_m, np.asarray(einv_w, dtype=float), p.q_bits_per_hz, p.t_tot_s, p.motion, p.p_b_th)
    out = {}
    for label, s in (("plan", plan.solution), ("no planning (4.3)", plan.no_planning),
                     ("separate optimization (4.3)", plan.separate)):
        r = solution_from_times(tp, s.rate, s.t_mo_s, s.t_st_s, method=method)
        out[label] = {"comm_j": float(r.e_comm_j.sum()), "motion_j": float(r.e_motion_j.sum()),
                      "total_j": r.total_energy_j}
    return out


def visit_realised(plan, einv_w) -> dict[str, dict[str, float]]:
    """The energy of a visit plan under other E{1/Υ} of its sub-routes.

    Parameters
    ----------
    plan : commaware.site_visit.plan.VisitPlan
        The plan (route, times and rates are kept).
    einv_w : array_like, shape (number of sub-routes,)
        E{1/Υ} of each sub-route of ``plan.route`` (at its midpoint, the value (5.26) uses), W.

    Returns
    -------
    dict
        ``{"plan": {"comm_j", "motion_j", "total_j"}}``, J: the communication energy of each sub-route
        scales with its E{1/Υ} (2.9) at the same times and rates; the motion energy is unchanged.
    """
    r = plan.route
    e = np.asarray(einv_w, dtype=float)
    pred = np.asarray(r["einv_w"], dtype=float)
    scale = np.where(pred > 0, e / np.where(pred > 0, pred, 1.0), 0.0)
    comm = float(np.sum(np.asarray(r["e_comm_j"]) * scale))
    return {"plan": {"comm_j": comm, "motion_j": plan.motion_energy_j, "total_j": comm + plan.motion_energy_j}}


def relay_realised(plan, log_first: float, log_last: float) -> dict[str, float]:
    """The end-to-end BER of a relay plan when its first and last hops are replaced.

    Parameters
    ----------
    plan : commaware.router.plan.RelayPlan
        The plan; its router-to-router hops (no measurements there) keep their predicted terms.
    log_first, log_last : float
        ln E{1 − 0.2 exp(−cΥ)} (3.37 term) of the hop TX → r_1 and of the hop r_n → RX.

    Returns
    -------
    dict
        ``{"ber": 1 − exp(Σ_k ln E{p_c,k})}`` (3.36), the plan's routers unchanged.
    """
    hops = np.asarray(plan.link_ber, dtype=float)
    middle = float(np.sum(np.log1p(-hops[1:-1]))) if hops.size > 2 else 0.0
    return {"ber": -math.expm1(float(log_first) + middle + float(log_last))}


def collect_realised(plan, alpha_db: float, n_pl: float, chi2_db: float) -> dict[str, float]:
    """The (6.3) cost of a collect plan's stops and tour under other sensor-link parameters.

    Parameters
    ----------
    plan : commaware.clustering.plan.CollectPlan
        The plan (stops in tour order are kept; the motion times are re-solved, as for any stops).
    alpha_db : float
        α_PL,dB of the sensors' links, dB re 1/W.
    n_pl : float
        Path-loss exponent n_PL.
    chi2_db : float
        Total fading variance χ² = ξ² + ρ², dB².

    Returns
    -------
    dict
        ``{"comm_j", "motion_j", "weighted_motion_j", "total_j"}``, J (as ``CollectPlan.energies``).
    """
    from ..clustering.algorithms import evaluate_plan
    from ..clustering.cost import sensor_demand

    prm = dataclasses.replace(plan.params, alpha_pl_db=float(alpha_db), n_pl=float(n_pl), chi2_db=float(chi2_db))
    p = evaluate_plan(prm, sensor_demand(plan.sensors_m), plan.plan.stops_m)
    return {"comm_j": float(p.comm_j), "motion_j": float(p.motion_j),
            "weighted_motion_j": float(prm.varpi * p.motion_j), "total_j": float(p.total_j)}

