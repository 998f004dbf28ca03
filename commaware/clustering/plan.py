"""Plan a data collection on a measured map (ch. 6): stops, tour and the energy split.

Sensors (given positions, or a seeded uniform / Gaussian-mixture layout over the map's
extent) upload their data to a robot that stops at N collection points (6.3). The link
from a sensor to the robot follows the campaign's channel: α_PL,dB (in 1/W), n_PL and the
total fading power χ² = ξ² + ρ² fitted from the campaign (Lemma 1; uncorrelated channel of
6.2). The plan is Algorithm 1 (curve stops, best N) refined by Algorithm 2 (6.4); when the
best N is 1, the single stop is also refined by (6.21) (:func:`optimal_single_stop`) and kept
if cheaper. Baselines: no clustering (one stop at the centre of W, (6.4)) and visiting every
sensor (Figs 6.6–6.7).

Workspace: ch. 6 states W as a square; a rectangular extent (e.g. a 40 m × 30 m yard) is
planned on that rectangle itself (:meth:`Workspace.from_bounds`: the curve, the density grid
and the stop optimisation live there); ``stops_outside_extent`` counts stops that fall
outside it (0 unless an optimiser leaves the rectangle).

What the robot executes, per period T_tot, is :meth:`CollectPlan.table` (columns
:data:`COLLECT_COLUMNS`): at each stop in tour order it collects from the sensors of its Voronoi
cell (Lemma 23), each sending ϱ T_tot bits at rate R (ϱ T_tot/(B R) s each, one after another:
constraint 4 of (6.3)), then drives to the next stop; the last drive closes the tour. With one
stop there is no drive.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pandas as pd

from ..channel.maps import ChannelMap
from ..motion import MotionParams
from .algorithms import Plan, algorithm1, algorithm2, evaluate_plan, no_clustering_plan, optimal_single_stop, visit_all_plan
from .cost import ClusteringParams, assign_cells, sensor_demand
from .sfc import Workspace

__all__ = ["CollectPlan", "plan_collect", "sensor_layout", "DEFAULTS_6_6", "COLLECT_COLUMNS"]

#: The simulation parameters of 6.6 (motion κ1..κ4 of (2.17) after [85]; B, R, p_b,th, T_tot, ϖ).
DEFAULTS_6_6 = {
    "rate_bits": 2.0,
    "p_b_th": 1e-6,
    "bandwidth_hz": 5.0e8,
    "sensing_rate_bps": 8.0e5,
    "t_tot_s": 3600.0,
    "varpi": 0.1,
    "kappa": (0.77, 10.1, 5.47, 4.24),
    "tour_method": "sfc_2opt",
    "max_iter": 30,
    "depth": 40,
}

#: Columns of :meth:`CollectPlan.table` (``plan.csv`` of a collect plan), in order: name -> meaning (unit).
#: Rows are legs of one period in execution order; consecutive legs join, and the last ends at the first stop.
COLLECT_COLUMNS = {
    "leg": "order of execution, 1-based",
    "action": "'collect' (stand at stop (x0, y0) = (x1, y1) while its sensors upload) or 'move' (drive to the next stop)",
    "stop": "1-based stop in tour order: where the robot collects, or where the move ends",
    "x0_m": "x where the leg starts, m",
    "y0_m": "y where the leg starts, m",
    "x1_m": "x where the leg ends, m (a collect: x0_m)",
    "y1_m": "y where the leg ends, m (a collect: y0_m)",
    "length_m": "distance driven, m (0 for a collect)",
    "t_start_s": "time the leg begins, s after the period starts",
    "duration_s": "time the leg takes, s (n_sensors rho T_tot/(B R) for a collect, the motion time of (6.11) for a move)",
    "n_sensors": "sensors uploading at the stop (its Voronoi cell, Lemma 23); 0 for a move",
    "e_comm_j": "predicted communication energy of those sensors' uploads (6.3), J; 0 for a move",
    "e_motion_j": "motion energy of the drive (2.17), J (unweighted by varpi); 0 for a collect",
}


def sensor_layout(extent_m, m_sensors: int, seed: int, layout: str = "uniform", means_m=None,
                  sigma_m: float | None = None, what: str = "collect") -> np.ndarray:
    """``m_sensors`` positions drawn over the rectangle ``extent_m``: uniform, or the mixture of 6.6.

    ``nonuniform`` is the equal-weight Gaussian mixture (means, σ) of 6.6 truncated to the extent.

    Parameters
    ----------
    extent_m : sequence of 4 floats
        (x0, x1, y0, y1), m.
    m_sensors : int
        Number of sensors (integer >= 1).
    seed : int
        Seed of ``numpy.random.default_rng``.
    layout : {"uniform", "nonuniform"}, default "uniform"
        The layout.
    means_m : array_like, shape (k, 2), optional
        Mixture means, m (nonuniform).
    sigma_m : float, optional
        Mixture standard deviation, m (> 0; nonuniform).
    what : str, default "collect"
        Prefix of error messages.

    Returns
    -------
    numpy.ndarray, shape (m_sensors, 2)
        Positions, m.

    Raises
    ------
    ValueError
        Prefixed by ``what``: ``m_sensors`` not an integer >= 1; ``layout`` unknown; a
        nonuniform layout without (k, 2) means and sigma_m > 0; the mixture putting almost no
        mass inside the extent (1000 rounds).
    """
    if isinstance(m_sensors, bool) or int(m_sensors) != m_sensors or m_sensors < 1:
        raise ValueError(f"{what}: a sensor layout needs m_sensors >= 1, got {m_sensors!r}")
    x0, x1, y0, y1 = (float(v) for v in extent_m)
    lo, size = np.array([x0, y0]), np.array([x1 - x0, y1 - y0])
    rng = np.random.default_rng(int(seed))
    m = int(m_sensors)
    if layout == "uniform":
        return lo + rng.random((m, 2)) * size
    if layout != "nonuniform":
        raise ValueError(f"{what}: layout must be 'uniform' or 'nonuniform', got {layout!r}")
    mu = np.atleast_2d(np.asarray(means_m, dtype=float))
    if mu.shape[1] != 2 or not (sigma_m and sigma_m > 0):
        raise ValueError(f"{what}: a nonuniform layout needs means_m (k, 2) and sigma_m > 0")
    out = np.zeros((0, 2))
    for _ in range(1000):
        k = rng.integers(0, mu.shape[0], size=2 * m)
        pts = mu[k] + float(sigma_m) * rng.standard_normal((2 * m, 2))
        inside = np.all((pts >= lo) & (pts <= lo + size), axis=1)
        out = np.vstack([out, pts[inside]])
        if out.shape[0] >= m:
            return out[:m]
    raise ValueError(f"{what}: the mixture puts almost no mass inside the extent {list(extent_m)}")


@dataclasses.dataclass(frozen=True)
class CollectPlan:
    """Collection plan (built by :func:`plan_collect`): ``plan`` and the baselines.

    Parameters
    ----------
    sensors_m : numpy.ndarray, shape (m, 2)
        Sensor positions, m.
    plan : Plan
        The refined plan (stops in tour order, leg times s, energies J).
    initial : Plan
        Algorithm 1's plan.
    no_clustering, visit_all : Plan
        The baselines (one stop; a stop at every sensor).
    params : ClusteringParams
        The problem solved.
    status : str
        "converged" or "iteration limit".
    stops_outside_extent : int
        Stops outside the extent.
    refined_single_stop : bool
        Whether the single stop (6.21) replaced Algorithm 2's plan.
    defaults : dict
        The named defaults used (DEFAULTS_6_6 and the channel).

    Raises
    ------
    None
        No validation (a plain record).
    """

    sensors_m: np.ndarray
    plan: Plan
    initial: Plan
    no_clustering: Plan
    visit_all: Plan
    params: ClusteringParams
    status: str
    stops_outside_extent: int
    refined_single_stop: bool
    defaults: dict

    def energies(self, p: Plan | None = None) -> dict[str, float]:
        q = self.plan if p is None else p
        return {"comm_j": float(q.comm_j), "motion_j": float(q.motion_j),
                "weighted_motion_j": float(self.params.varpi * q.motion_j), "total_j": float(q.total_j)}

    def table(self) -> pd.DataFrame:
        """One period of the plan as executed (columns :data:`COLLECT_COLUMNS`): collect at each stop
        in tour order, then drive to the next; no drive with a single stop. A stop whose cell holds no
        sensor has no collect row, and a drive of zero length and zero time (two stops at one point) no
        move row: the robot does nothing there."""
        p, prm = self.plan, self.params
        stops = p.stops_m
        n = stops.shape[0]
        cell, dist = assign_cells(sensor_demand(self.sensors_m), stops)
        t_upload = prm.sensing_rate_bps * prm.t_tot_s / (prm.bandwidth_hz * prm.rate_bits)
        rows, t = [], 0.0
        for i in range(n):
            a = (float(stops[i, 0]), float(stops[i, 1]))
            k = int(np.sum(cell == i))
            if k:
                e_comm = float(prm.comm_coeff_j * np.sum(dist[cell == i] ** prm.n_pl))
                rows.append({"leg": len(rows) + 1, "action": "collect", "stop": i + 1, "x0_m": a[0], "y0_m": a[1],
                             "x1_m": a[0], "y1_m": a[1], "length_m": 0.0, "t_start_s": t, "duration_s": k * t_upload,
                             "n_sensors": k, "e_comm_j": e_comm, "e_motion_j": 0.0})
                t += k * t_upload
            j = (i + 1) % n
            b = (float(stops[j, 0]), float(stops[j, 1]))
            length, dur = float(np.hypot(b[0] - a[0], b[1] - a[1])), float(p.times_s[i])
            if n > 1 and (length > 0 or dur > 0):
                rows.append({"leg": len(rows) + 1, "action": "move", "stop": j + 1, "x0_m": a[0], "y0_m": a[1],
                             "x1_m": b[0], "y1_m": b[1], "length_m": length, "t_start_s": t, "duration_s": dur,
                             "n_sensors": 0, "e_comm_j": 0.0, "e_motion_j": float(p.motion.energy_j[i])})
                t += dur
        return pd.DataFrame(rows, columns=list(COLLECT_COLUMNS))


def plan_collect(channel_map: ChannelMap, sensors_m, *, extent_m=None, rate_bits: float = DEFAULTS_6_6["rate_bits"],
                 p_b_th: float = DEFAULTS_6_6["p_b_th"], bandwidth_hz: float = DEFAULTS_6_6["bandwidth_hz"],
                 sensing_rate_bps: float = DEFAULTS_6_6["sensing_rate_bps"], t_tot_s: float = DEFAULTS_6_6["t_tot_s"],
                 varpi: float = DEFAULTS_6_6["varpi"], kappa=DEFAULTS_6_6["kappa"],
                 tour_method: str = DEFAULTS_6_6["tour_method"], max_iter: int = DEFAULTS_6_6["max_iter"],
                 depth: int = DEFAULTS_6_6["depth"], what: str = "collect") -> CollectPlan:
    """Plan the collection from ``sensors_m`` with the channel fitted to ``channel_map``'s campaign (defaults: 6.6).

    Parameters
    ----------
    channel_map : ChannelMap
        The campaign's map; only its fitted n_PL, chi^2_dB = xi^2 + rho^2 and alpha_PL,dB (1/W) are used.
    sensors_m : array_like, shape (m, 2)
        Sensor positions, m; every one inside ``extent_m``.
    extent_m : sequence of 4 floats, optional
        The operating area (x0, x1, y0, y1), m; default the map's extent.
    rate_bits : float, default DEFAULTS_6_6["rate_bits"] = 2 bits/s/Hz
        Spectral efficiency R of every upload, bits/s/Hz (> 0); 6.6.
    p_b_th : float, default DEFAULTS_6_6["p_b_th"] = 1e-6
        Target BER p_b,th of (2.7), in (0, 0.2); 6.6.
    bandwidth_hz : float, default DEFAULTS_6_6["bandwidth_hz"] = 5e8 Hz
        Channel bandwidth B, Hz (> 0); 6.6.
    sensing_rate_bps : float, default DEFAULTS_6_6["sensing_rate_bps"] = 8e5 bit/s
        Sensing rate rho of each sensor, bit/s (> 0); 6.6. m rho must stay below B R (6.2).
    t_tot_s : float, default DEFAULTS_6_6["t_tot_s"] = 3600 s
        Period T_tot, s (> 0); 6.6.
    varpi : float, default DEFAULTS_6_6["varpi"] = 0.1
        Weight ϖ of the motion energy in the cost (6.3) (> 0); 6.6.
    kappa : sequence of 4 floats, default DEFAULTS_6_6["kappa"] = (0.77, 10.1, 5.47, 4.24)
        κ1..κ4 of the motion model (2.17) (units of :class:`commaware.motion.MotionParams`;
        each finite and >= 0), the values of 6.6 after [85].
    tour_method : str, default DEFAULTS_6_6["tour_method"] = "sfc_2opt"
        Algorithm 2's tour update, one of "sfc", "sfc_2opt", "keep" (:func:`algorithm2`; ours).
    max_iter : int, default DEFAULTS_6_6["max_iter"] = 30
        Iteration limit of Algorithm 2 (ours).
    depth : int, default DEFAULTS_6_6["depth"] = 40
        Depth of the space-filling curve of Algorithm 1/2 (ours).
    what : str, default "collect"
        Prefix of every error message (the workflow passes "plan '<name>'").

    Returns
    -------
    CollectPlan
        The refined plan (Algorithm 2, or the single stop (6.21) when cheaper), Algorithm 1's plan,
        and the no-clustering and visit-every-sensor baselines; energies in J, positions in m,
        with ``status`` ("converged" or "iteration limit"), the number of stops outside the
        extent, and the ``defaults`` used.

    Raises
    ------
    ValueError
        Prefixed by ``what``: ``sensors_m`` not an (m >= 1, 2) array; ``extent_m`` without
        x1 > x0 and y1 > y0; a sensor outside the extent; m rho >= B R (6.2); a parameter
        rejected by :class:`ClusteringParams` (n_PL, R, B, rho, T_tot or ϖ not finite and > 0,
        chi^2_dB negative, alpha_PL,dB not finite, p_b_th outside (0, 0.2)); a κ negative or not
        finite (:class:`commaware.motion.MotionParams`); ``tour_method`` unknown
        (:func:`algorithm2`, not prefixed).

    Notes
    -----
    The time grows about linearly in m: per Algorithm 2 iteration O(m log N) (nearest-stop cells by a k-d
    tree, O(m) sums) plus O(N) for the stops and times, and the visit-every-sensor baseline sorts the m sensors
    along the curve once; N depends on the channel, the motion and the extent, not on m at fixed m rho.
    Measured on one core (tests/bench_clustering.py, 6.6's channel on its 1 km square, m rho = 4e8 bit/s):
    0.2-0.4 s for m = 10,000 (13-18 stops), 2-5 s for m = 100,000.
    """
    s = np.asarray(sensors_m, dtype=float)
    if s.ndim != 2 or s.shape[0] == 0 or s.shape[1] != 2:
        raise ValueError(f"{what}: the sensor layout has no sensors (need an (m >= 1, 2) array, got shape {s.shape})")
    ext = tuple(float(v) for v in (channel_map.extent_m if extent_m is None else extent_m))
    x0, x1, y0, y1 = ext
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"{what}: extent_m must have x1 > x0 and y1 > y0, got {list(ext)}")
    inside = (s[:, 0] >= x0) & (s[:, 0] <= x1) & (s[:, 1] >= y0) & (s[:, 1] <= y1)
    if not inside.all():
        k = int(np.flatnonzero(~inside)[0])
        raise ValueError(f"{what}: sensors_m point {k} at {s[k].tolist()} m is outside the extent {list(ext)}")
    ws = Workspace.from_bounds(x0, x1, y0, y1)
    k1, k2, k3, k4 = (float(v) for v in kappa)
    motion = MotionParams(kappa1=k1, kappa2=k2, kappa3=k3, kappa4=k4)
    p = channel_map.params
    m = int(s.shape[0])
    capacity = float(bandwidth_hz) * float(rate_bits)
    if m * float(sensing_rate_bps) >= capacity:  # B R > m rho (6.2): the uploads must fit in the period
        raise ValueError(f"{what}: {m} sensors at sensing_rate_bps = {float(sensing_rate_bps):g} bit/s send "
                         f"m rho = {m * float(sensing_rate_bps):g} bit/s, not below the channel's B R = {capacity:g} "
                         f"bit/s (6.2): set sensing_rate_bps below {capacity / m:g}, "
                         "or raise bandwidth_hz or rate_bits")
    try:
        params = ClusteringParams(ws, m, float(p.n_pl), float(p.chi2_db), float(p.alpha_db), float(rate_bits),
                                  float(p_b_th), float(bandwidth_hz), float(sensing_rate_bps), float(t_tot_s),
                                  float(varpi), motion)
    except ValueError as exc:
        raise ValueError(f"{what}: {exc}") from exc
    demand = sensor_demand(s)
    init = algorithm1(params, demand, depth=depth)
    plan = algorithm2(params, demand, init, tour_method=tour_method, max_iter=max_iter, depth=depth)
    refined = False
    if plan.n_stops == 1:
        q1 = optimal_single_stop(params, demand)
        single = evaluate_plan(params, demand, q1[None, :], info={**plan.info, "single_stop": "(6.21)"})
        if single.total_j < plan.total_j:
            plan, refined = single, True
    out = int(np.sum(~((plan.stops_m[:, 0] >= x0) & (plan.stops_m[:, 0] <= x1) & (plan.stops_m[:, 1] >= y0)
                       & (plan.stops_m[:, 1] <= y1))))
    status = "converged" if plan.info.get("iterations", 0) < max_iter or plan.n_stops == 1 else "iteration limit"
    defaults = {"rate_bits": rate_bits, "p_b_th": p_b_th, "bandwidth_hz": bandwidth_hz,
                "sensing_rate_bps": sensing_rate_bps, "t_tot_s": t_tot_s, "varpi": varpi, "kappa": [k1, k2, k3, k4],
                "tour_method": tour_method, "max_iter": int(max_iter), "depth": int(depth),
                "channel": {"alpha_pl_db_per_w": float(p.alpha_db), "n_pl": float(p.n_pl), "chi2_db": float(p.chi2_db)},
                "workspace": {"width_m": ws.width_m, "height_m": float(ws.height_m), "x0_m": ws.x0_m,
                              "y0_m": ws.y0_m, "note": "the campaign's rectangular extent (ch. 6 states W as a square)"}}
    return CollectPlan(s, plan, init, no_clustering_plan(params, demand), visit_all_plan(params, s, depth=depth),
                       params, status, out, refined, defaults)
