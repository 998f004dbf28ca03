"""A plan re-made on one fold's training map, compared with that fold's held-out readings, and the folds pooled
(the comparison of :mod:`.validate`).

Every comparison is of one held-out reading with the fold's training map at the reading's own position: the
predicted CNR there (mean Ῡ_dB and σ_dB of the plan's predictor, bilinear in the map's cells, dB re 1/W) against
the reading (dB re 1/W). σ² is the variance of a new reading (shadowing and multipath, Lemma 2), so about 95 % of
readings fall inside Ῡ ± 1.96 σ when the map is right. Which readings a plan is compared with, and what it counts
as its positions (per fold; ``radius_m``: horizontal distance, m):

=======  =============================================================  =============================================
task     held-out readings compared                                     positions
=======  =============================================================  =============================================
drive    of the TX's link, within ``radius_m`` of the path (the         the sub-trajectories; a reading belongs to the
         polyline of the sub-trajectories)                              nearest
visit    of the TX's link, within ``radius_m`` of the route driven      the sub-routes (the last one, reached but not
         (every sub-route of non-zero length, the final point; the      driven, as its point); a reading belongs to
         stops lie on it)                                               the nearest
relay    of the TX's link within ``radius_m`` of the hop TX → r_1       the two measured hops, TX → r_1 and r_n → RX
         (the segment, r_1 included) and of the RX's link within
         ``radius_m`` of r_n → RX: the CNR a router on the hop would
         have, the readings near the router itself tagged
         (router-to-router hops are not measured)
collect  of the TX's link at a distance from the TX within the range    the sensor links (sensor to its stop); near: a
         of the plan's sensor-to-stop distances, against the path       link whose distance lies in the range of the
         loss of Lemma 1 with σ² = χ² (the plan uses only α_PL, n_PL,   compared readings' distances
         χ², not the map; the radius does not apply)
=======  =============================================================  =============================================

Pooled over the folds, each reading is held out in exactly one fold, so no reading counts twice (per link): RMSE
and bias (mean of predicted − measured) in dB and the share of readings inside the 95 % interval, over all the
readings compared (``heldout_count``).

The energy a fold's plan realises (:mod:`.realise`, its decisions kept): drive and visit: E{1/Υ} of each
sub-trajectory (sub-route) with a reading belonging to it replaced by the mean of 1/Υ over those readings, the
others predicted; relay: the hops TX → r_1 and r_n → RX replaced by the mean of 1 − 0.2 exp(−cΥ) over the
readings within ``radius_m`` of r_1 (TX's link) and of r_n (RX's link), both needed; collect: the same stops and
tour under α_PL, n_PL, χ² of Lemma 1 fitted on the fold's held-out readings.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..channel.maps import ChannelMap
from .realise import collect_realised, drive_realised, relay_realised, visit_realised

__all__ = ["Z_95", "FoldCheck", "compare_readings", "summarise_pairs", "readings_near_segments", "check_fold",
           "pool_folds", "REALISED_BASIS", "NOT_REALISED", "COMPARED"]

#: Two-sided 95 % quantile of the standard normal.
Z_95 = 1.959963984540054
_A = math.log(10.0) / 10.0

#: What each task's plan is compared at (the report's and plan.json's wording).
COMPARED = {
    "drive": "held-out readings within the radius of the path, at their own positions",
    "visit": "held-out readings within the radius of the route driven (sub-routes and stops), at their own positions",
    "relay": "held-out readings of each end's link within the radius of its measured hop (TX's near the segment "
             "TX -> r_1, RX's near r_n -> RX), at their own positions",
    "collect": "held-out readings at the distances of the plan's sensor-to-stop links, against Lemma 1's path loss "
               "with variance chi^2 (the channel model the plan uses)",
}
REALISED_BASIS = {
    "drive": "E{1/Υ_i} of each sub-trajectory with held-out readings within the radius (each reading belonging to "
             "the nearest) replaced by the mean of 1/Υ over them; same rates and times (2.9)",
    "visit": "E{1/Υ} of each sub-route with held-out readings within the radius (each reading belonging to the "
             "nearest) replaced by the mean of 1/Υ over them; same times and rates (2.9)",
    "relay": "the hops TX -> r_1 and r_n -> RX replaced by the mean of 1 - 0.2 exp(-cΥ) over the held-out readings "
             "near the router (each end's own link); router-to-router hops as predicted (3.36)",
    "collect": "the same stops and tour under alpha_PL, n_PL and chi^2 of Lemma 1 fitted on the held-out readings "
               "(the sensors' links are not measured; the campaign's channel stands in for them, as in the plan)",
}
NOT_REALISED = {
    "drive": "no held-out reading near the plan",
    "visit": "no held-out reading near the plan",
    "relay": "a relay needs held-out readings of both ends' links near its end routers (r_1 for TX, r_n for RX)",
    "collect": "Lemma 1 fails on the held-out readings, or its n_PL or chi^2 is not > 0 there",
}


@dataclasses.dataclass(frozen=True)
class FoldCheck:
    """One fold's plan against the fold's held-out readings.

    Attributes
    ----------
    rows : list of dict
        One per reading compared (:func:`compare_readings` rows, tagged with end, kind, position index,
        ``along_m`` (m along the route, or None) and ``distance_m`` (to the route or router, m; None for collect)).
    positions : int
        The plan's positions checked (module table).
    positions_near : int
        Those with at least one reading compared.
    predicted : dict
        The fold's plan's predicted energies in J (a relay: its BER), as ``plan.json`` gives them.
    realised : dict or None
        The same with the measured values in place of the predicted ones (None: not evaluable, NOT_REALISED).
    extra : dict
        Task-specific facts (collect: the Lemma 1 fit on the held-out readings; the distance range compared).
    """

    rows: list
    positions: int
    positions_near: int
    predicted: dict
    realised: dict | None
    extra: dict = dataclasses.field(default_factory=dict)


def compare_readings(q_read, cnr_read_db, mean_db, var_db) -> list[dict[str, Any]]:
    """One row per reading: the predicted CNR at its position against the reading.

    Parameters
    ----------
    q_read : (r, d) array_like
        Reading positions, m (only x, y are reported).
    cnr_read_db : (r,) array_like
        The readings' CNR, dB re 1/W.
    mean_db, var_db : (r,) array_like
        Predicted mean CNR Ῡ_dB (dB re 1/W) and variance σ²_dB (dB²) at those positions.

    Returns
    -------
    list of dict
        ``x_m``, ``y_m``, ``predicted_db``, ``sd_db`` (σ_dB, variance clipped at 0), ``measured_db``.
    """
    y = np.asarray(cnr_read_db, dtype=float).reshape(-1)
    q = np.asarray(q_read, dtype=float).reshape(y.size, -1) if y.size else np.zeros((0, 2))
    mean, var = np.asarray(mean_db, dtype=float).reshape(-1), np.asarray(var_db, dtype=float).reshape(-1)
    return [{"x_m": float(a[0]), "y_m": float(a[1]), "predicted_db": float(mu), "sd_db": math.sqrt(max(float(v), 0.0)),
             "measured_db": float(m)} for a, m, mu, v in zip(q, y, mean, var)]


def summarise_pairs(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """``heldout_count`` (readings compared), ``rmse_db`` and ``bias_db`` (predicted − measured, dB) and
    ``coverage_95`` (share with |predicted − measured| <= 1.96 σ) of :func:`compare_readings` rows; the last
    three None when there is no row."""
    out: dict[str, Any] = {"heldout_count": len(rows), "rmse_db": None, "bias_db": None, "coverage_95": None}
    if rows:
        err = np.array([r["predicted_db"] - r["measured_db"] for r in rows])
        sd = np.array([r["sd_db"] for r in rows])
        out.update(rmse_db=float(np.sqrt(np.mean(err**2))), bias_db=float(np.mean(err)),
                   coverage_95=float(np.mean(np.abs(err) <= Z_95 * sd)))
    return out


def readings_near_segments(a_m, b_m, q_read, radius_m: float) -> tuple[np.ndarray, ...]:
    """The readings within ``radius_m`` of a polyline of segments a_i → b_i (a point where a_i = b_i).

    Parameters
    ----------
    a_m, b_m : (s, 2) array_like
        Segment ends, m, in route order.
    q_read : (r, d) array_like
        Reading positions, m (x, y used).
    radius_m : float
        Horizontal distance, m.

    Returns
    -------
    idx, seg : int arrays
        The readings within the radius (sorted) and the segment nearest to each (the first on ties).
    along_m, dist_m : float arrays
        Distance along the route of each reading's projection on its segment, and to it, m.
    """
    a = np.asarray(a_m, dtype=float).reshape(-1, 2)
    b = np.asarray(b_m, dtype=float).reshape(-1, 2)
    q = np.atleast_2d(np.asarray(q_read, dtype=float))[:, :2] if np.size(q_read) else np.zeros((0, 2))
    if not (a.shape[0] and q.shape[0]):
        empty = np.zeros(0, dtype=int)
        return empty, empty, np.zeros(0), np.zeros(0)
    ab = b - a
    ln2 = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("rij,ij->ri", q[:, None, :] - a[None], ab) / np.where(ln2 > 0, ln2, 1.0)
    t = np.clip(np.where(ln2 > 0, t, 0.0), 0.0, 1.0)  # (r, s)
    d = np.linalg.norm(q[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=2)
    seg = np.argmin(d, axis=1)
    dist = d[np.arange(q.shape[0]), seg]
    idx = np.flatnonzero(dist <= float(radius_m))
    seg = seg[idx]
    length = np.sqrt(ln2)
    along = (np.cumsum(length) - length)[seg] + t[idx, seg] * length[seg]
    return idx, seg, along, dist[idx]


def _tagged(m: ChannelMap, held: Mapping[str, Any], idx, end: str, kind, index, along, dist) -> list[dict]:
    """:func:`compare_readings` of the held-out readings ``idx`` on map ``m``, each row tagged."""
    q = held["q"][idx, :2]
    mean, var = m.sample(q) if idx.size else (np.zeros(0), np.zeros(0))
    rows = compare_readings(q, held["cnr_db"][idx], mean, var)
    kinds = [kind] * len(rows) if isinstance(kind, str) else list(kind)
    for r, k, i, s, g in zip(rows, kinds, index, along, dist):
        r.update(end=end, kind=k, index=int(i), along_m=None if s is None else float(s),
                 distance_m=None if g is None else float(g))
    return rows


def _inside(m: ChannelMap, held: Mapping[str, Any]) -> dict[str, Any]:
    """The held-out readings inside map ``m``'s extent (the others cannot be compared with it)."""
    keep = m.contains(held["q"][:, :2])
    return {**held, "q": held["q"][keep], "cnr_db": held["cnr_db"][keep]}


def _einv_measured(predicted_w, seg, n: int, cnr_db) -> np.ndarray:
    """E{1/Υ} (W) per position 0..n-1: the mean of 1/Υ over the readings belonging to it, else the predicted."""
    out = np.array(predicted_w, dtype=float)
    for i in range(n):
        got = seg == i
        if np.any(got):
            out[i] = float(np.mean(np.exp(-_A * np.asarray(cnr_db)[got])))
    return out


def _drive(plan, vmaps, held, radius_m) -> FoldCheck:
    h = _inside(vmaps["tx"], held["tx"])
    idx, seg, along, dist = readings_near_segments(plan.starts_m, plan.ends_m, h["q"], radius_m)
    rows = _tagged(vmaps["tx"], h, idx, "tx", "near the path", seg, along, dist)
    predicted = {"plan": plan.energies(), "no planning (4.3)": plan.energies(plan.no_planning),
                 "separate optimization (4.3)": plan.energies(plan.separate)}
    n = int(plan.problem.n)
    realised = None
    if idx.size:
        realised = drive_realised(plan, _einv_measured(plan.einv_w, seg, n, h["cnr_db"][idx]),
                                  "realised on the held-out readings")
    return FoldCheck(rows, n, int(np.unique(seg).size), predicted, realised)


def _visit(plan, vmaps, held, radius_m) -> FoldCheck:
    r = {k: np.asarray(v, dtype=float) for k, v in plan.route.items()}
    a = np.column_stack([r["x0_m"], r["y0_m"]])
    b = np.where((r["length_m"] > 0)[:, None], np.column_stack([r["x1_m"], r["y1_m"]]), a)  # not driven: its point
    h = _inside(vmaps["tx"], held["tx"])
    idx, seg, along, dist = readings_near_segments(a, b, h["q"], radius_m)
    stops = np.asarray(plan.stop_points_m, dtype=float).reshape(-1, 2)
    at_stop = (np.min(np.linalg.norm(h["q"][idx, None, :2] - stops[None], axis=2), axis=1) <= radius_m
               if stops.size and idx.size else np.zeros(idx.size, dtype=bool))
    kinds = np.where(at_stop, "near a stop", "near the route")
    rows = _tagged(vmaps["tx"], h, idx, "tx", kinds, seg, along, dist)
    predicted = {"plan": {"comm_j": plan.comm_energy_j, "motion_j": plan.motion_energy_j, "total_j": plan.energy_j}}
    n = a.shape[0]
    realised = visit_realised(plan, _einv_measured(r["einv_w"], seg, n, h["cnr_db"][idx])) if idx.size else None
    return FoldCheck(rows, n, int(np.unique(seg).size), predicted, realised)


def _log_success(cnr_db, p_tx_db: float, c: float) -> float:
    """ln of the mean over readings of 1 − 0.2 exp(−cΥ) (3.10), SNR Υ = P_C · CNR (CNR dB re 1/W, P_C dBW)."""
    from ..router.objectives import log_link_success

    snr = 10.0 ** ((np.asarray(cnr_db, dtype=float) + p_tx_db) / 10.0)
    return float(np.log(np.mean(np.exp(log_link_success(snr, 0.0, c)))))


def _relay(plan, vmaps, held, radius_m) -> FoldCheck:
    r = np.asarray(plan.routers_m, dtype=float).reshape(-1, 2)
    n = r.shape[0]
    hops = (("tx", np.asarray(plan.tx_m, dtype=float)[:2], r[0], r[0], "TX -> r_1", 0),
            ("rx", r[-1], np.asarray(plan.rx_m, dtype=float)[:2], r[-1], f"r_{n} -> RX", n))
    p_tx_db, c = float(plan.defaults["tx_power_dbm"]) - 30.0, float(plan.defaults["c"])
    rows, logs, near = [], {}, 0
    for end, a, b, router, hop, index in hops:
        h = _inside(vmaps[end], held[end])
        idx, _, along, dist = readings_near_segments(a, b, h["q"], radius_m)
        at = np.linalg.norm(h["q"][idx, :2] - router, axis=1) <= radius_m
        kinds = np.where(at, f"near the router of hop {hop}", f"along hop {hop}")
        rows += _tagged(vmaps[end], h, idx, end, kinds, [index] * idx.size, along, dist)
        near += int(idx.size > 0)
        if np.any(at):  # the hop's realised success: the readings where its router stands
            logs[end] = _log_success(h["cnr_db"][idx[at]], p_tx_db, c)
    realised = {"plan": relay_realised(plan, logs["tx"], logs["rx"])} if len(logs) == 2 else None
    return FoldCheck(rows, 2, near, {"plan": {"ber": plan.ber}}, realised, {"routers_m": r.tolist()})


def _collect(plan, vmaps, held, radius_m) -> FoldCheck:
    from ..channel.diagnostics import fit_diagnostics
    from ..channel.fit import fit_lemma1
    from ..clustering.cost import assign_cells, sensor_demand

    m, h = vmaps["tx"], held["tx"]
    _, link_d = assign_cells(sensor_demand(plan.sensors_m), plan.plan.stops_m)
    lo, hi = float(np.min(link_d)), float(np.max(link_d))
    d = np.linalg.norm(h["q"][:, :2] - m.tx_m, axis=1)
    idx = np.flatnonzero((d >= lo) & (d <= hi))
    q = h["q"][idx, :2]
    rows = compare_readings(q, h["cnr_db"][idx], m.pathloss_db(q) if idx.size else np.zeros(0),
                            np.full(idx.size, m.params.chi2_db))
    for row, dist in zip(rows, d[idx]):
        row.update(end="tx", kind="path loss at a sensor link's distance", index=None, along_m=None,
                   distance_m=None, tx_distance_m=float(dist))
    near = int(np.sum((link_d >= d[idx].min()) & (link_d <= d[idx].max()))) if idx.size else 0
    extra = {"sensor_link_distance_m": [lo, hi]}
    predicted, realised = {"plan": plan.energies()}, None
    try:
        p = fit_lemma1(h["samples"]).params
    except ValueError:  # too few or degenerate held-out readings
        return FoldCheck(rows, int(link_d.size), near, predicted, None, extra)
    alpha = p.alpha_db + h["offset_db"]  # to dB re 1/W, as the map's
    extra["heldout_lemma1"] = {"alpha_db_per_w": alpha, "n_pl": p.n_pl, "chi2_db": p.chi2_db,
                               "fit_flags": [f.code for f in fit_diagnostics(h["samples"], p)]}
    try:  # a fold's readings are a few blocks: n_PL may come out <= 0 there, which (6.3) cannot take
        realised = {"plan": collect_realised(plan, alpha, p.n_pl, p.chi2_db)}
    except ValueError as exc:
        extra["heldout_lemma1"]["not_realised"] = str(exc)
    return FoldCheck(rows, int(link_d.size), near, predicted, realised, extra)


_CHECKS = {"drive": _drive, "visit": _visit, "relay": _relay, "collect": _collect}


def check_fold(task: str, plan, vmaps: Mapping[str, ChannelMap], held: Mapping[str, Mapping[str, Any]],
               radius_m: float) -> FoldCheck:
    """One fold's plan ``plan`` (made on ``vmaps``) against the fold's held-out readings (module table).

    ``held``: per end, ``q`` (r, d) positions in m, ``cnr_db`` (r,) in dB re 1/W (the map's unit),
    ``samples`` (the held-out :class:`~commaware.channel.types.LinkSamples`, as read) and ``offset_db``
    (the map's conversion of them to dB re 1/W)."""
    return _CHECKS[task](plan, vmaps, held, float(radius_m))


def _mean_tree(items: Sequence[Any]) -> Any:
    """The element-wise mean of nested dicts of numbers (same keys), e.g. energies of several folds."""
    if isinstance(items[0], Mapping):
        return {k: _mean_tree([d[k] for d in items]) for k in items[0]}
    if isinstance(items[0], str):
        return items[0]
    return float(np.mean(items))


def pool_folds(checks: Sequence[tuple[int, FoldCheck]]) -> dict[str, Any]:
    """The pooled comparison of the folds ``checks`` ((fold index, :class:`FoldCheck`), at least one).

    Returns
    -------
    dict
        :func:`summarise_pairs` of every fold's rows together (each row tagged with its ``fold``), ``positions``
        and ``positions_near`` summed over the folds, ``predicted`` and ``realised``: the means over the folds
        whose realised energy was evaluated (``realised_folds``; when none was, ``predicted`` is the mean over
        all the folds and ``realised`` None), ``points`` (the rows) and ``per_fold`` (per fold: its index,
        :func:`summarise_pairs`, positions, predicted, realised and task facts).
    """
    rows, per_fold = [], []
    for f, c in checks:
        rows += [{**r, "fold": int(f)} for r in c.rows]
        per_fold.append({"fold": int(f), **summarise_pairs(c.rows), "positions": c.positions,
                         "positions_near": c.positions_near, "predicted": c.predicted, "realised": c.realised,
                         **c.extra})
    real = [c for _, c in checks if c.realised is not None]
    out = {**summarise_pairs(rows), "positions": int(sum(c.positions for _, c in checks)),
           "positions_near": int(sum(c.positions_near for _, c in checks)), "realised_folds": len(real),
           "predicted": _mean_tree([c.predicted for c in (real or [c for _, c in checks])]),
           "realised": _mean_tree([c.realised for c in real]) if real else None}
    return {**out, "points": rows, "per_fold": per_fold}
