"""Plans checked against measurements: a plan re-made on a training share of a measured campaign's
readings and compared with the readings held out (``validated_on_measurements`` of ``plan.json``).

A measured campaign has no true field to evaluate a plan on, but it has its readings. For every plan whose
campaigns are all measured:

1. **Split.** Per end of the plan (its campaign and transmitter), the link's readings are split into a
   training and a held-out set by spatially blocked k-fold (:func:`commaware.channel.splits.blocked_kfold_splits`,
   square blocks of :func:`~commaware.channel.splits.cv_block_size_m`: three decorrelation distances β of the
   channel stage's fit, clipped), seeded with ``[seed, end]`` (end 0 = tx, 1 = rx). The smaller of the two sets
   is one fold: for a declared training share s, k = round(1 / min(s, 1 − s)), so the realised share is about
   1 − 1/k (s ≥ 1/2) or 1/k (the folds are balanced in readings); both are reported. Should the blocks be too
   few for k folds, their side is halved (up to four times).
2. **Map.** The training readings are fitted with the estimator the channel stage's map came from (the
   likelihood fit when the channel stage's succeeded, else Lemma 1; Lemma 1 as well, which a collect plan reads)
   and predicted on the channel stage's grid with the plan's predictor (exact Lemma 2, local kriging above
   ``max_samples`` readings, as the channel stage). These are written in the channel stage's artifact formats
   and read back by the plan's own map loader, so the map is built as the plan's map is (the +30 dB conversion
   to 1/W and the plan's ``assume`` overrides included); the same conversion is applied to the held-out readings.
3. **Plan** on that map with the same planner and inputs.
4. **Compare.** At every position the plan uses — drive: the midpoints of its sub-trajectories; visit: the
   midpoints of its sub-routes and its stop points; relay: r_1 on the TX's map and r_n on the RX's (each end
   against its own link's readings); collect: the stops — the predicted CNR (mean Ῡ_dB and σ_dB, Lemma 2, dB re
   1/W) is compared with the mean (in dB) of the held-out readings within ``radius_m`` (horizontal distance;
   default the larger of 2 m and the map's cell). Over the positions with at least one reading near: RMSE and
   bias (mean of predicted − measured), dB, and the coverage of the 95 % interval Ῡ ± 1.96 σ by the measured
   value. Positions without a reading near are counted (``left_out``) and left out. Where several readings are
   near, their mean varies less than one reading does, so the coverage tends to exceed 0.95 there.
5. **Realise.** The plan's energy (BER) when measured values replace the predicted ones at those positions,
   through :mod:`.realise` (the code path of ``realised_on_true_field``): E{1/Υ} at a position becomes the mean of
   1/Υ over the readings near, a relay hop's E{1 − 0.2 exp(−cΥ)} the mean over its readings; positions without
   a reading keep their predicted value. A relay needs readings near r_1 (TX's link) and near r_n (RX's link).
   A collect plan's energy depends on the sensors' links, which no campaign measures: it is re-evaluated with
   α_PL, n_PL and χ² of Lemma 1 fitted on the held-out readings (the campaign's channel standing in for the
   sensors', as in the plan).

The comparison is of one split: with few held-out readings near the plan (a single relay router; a coarse
route) the numbers rest on few positions, which ``heldout_count`` states.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from .. import io
from ..channel.maps import ChannelMap
from ..channel.types import ChannelError, LinkSamples
from .config import plan_ends
from .realise import collect_realised, drive_realised, relay_realised, visit_realised

__all__ = ["ValidationSettings", "validation_settings", "blocked_holdout", "compare_at", "summarise_points",
           "validate_plan", "DEFAULT_TRAIN_SHARE", "DEFAULT_SEED", "DEFAULT_MIN_RADIUS_M", "Z_95"]

#: Declared training share of a link's readings (the channel stage's blocked 5-fold trains on 4/5).
DEFAULT_TRAIN_SHARE = 0.8
#: Seed of the blocked split (numpy ``default_rng([seed, end])``).
DEFAULT_SEED = 0
#: Default radius: the larger of this and the map's cell, m.
DEFAULT_MIN_RADIUS_M = 2.0
#: Two-sided 95 % quantile of the standard normal.
Z_95 = 1.959963984540054
#: Settable keys (``plans.validation`` or a plan's ``validation``).
KEYS = ("enabled", "train_share", "radius_m", "seed")
_A = math.log(10.0) / 10.0
SPLIT_RULE = ("spatially blocked k-fold (commaware.channel.splits.blocked_kfold_splits; blocks of "
              "cv_block_size_m, 3 decorrelation distances of the channel stage's fit, clipped); the smaller "
              "set is one fold, k = round(1 / min(share, 1 - share)); seeded per end with [seed, end]")


@dataclasses.dataclass(frozen=True)
class ValidationSettings:
    """How a plan on a measured campaign is checked (module docstring).

    Attributes
    ----------
    enabled : bool
        Whether the check runs (default True).
    train_share : float
        Declared share of each link's readings the map is built from, in (0, 1) (default 0.8).
    radius_m : float or None
        Held-out readings within this horizontal distance of a position are compared with it, m (> 0);
        None: the larger of :data:`DEFAULT_MIN_RADIUS_M` and the map's cell.
    seed : int
        Seed of the split (>= 0).
    """

    enabled: bool = True
    train_share: float = DEFAULT_TRAIN_SHARE
    radius_m: float | None = None
    seed: int = DEFAULT_SEED

    def radius_for(self, cell_m: float) -> tuple[float, str]:
        """(radius in m, how it was chosen) on a map of cell ``cell_m`` (m)."""
        if self.radius_m is not None:
            return float(self.radius_m), "validation.radius_m"
        return (max(DEFAULT_MIN_RADIUS_M, float(cell_m)),
                f"default: the larger of {DEFAULT_MIN_RADIUS_M:g} m and the map cell")


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) and math.isfinite(float(v))


def validation_settings(plan: str, stage: Mapping[str, Any] | None = None,
                        spec: Mapping[str, Any] | None = None) -> ValidationSettings:
    """The settings of plan ``plan``: the stage's ``plans.validation`` overridden by the plan's ``validation``.

    Raises
    ------
    ValueError
        Naming the plan and the key: an unknown key, ``enabled`` not a boolean, ``train_share`` outside
        (0, 1) or not a number, ``radius_m`` <= 0 or not finite, ``seed`` not an integer >= 0.
    """
    cfg = {**dict(stage or {}), **dict((spec or {}).get("validation") or {})}
    where = f"plan {plan!r}: key 'validation."
    for k in cfg:
        if k not in KEYS:
            raise ValueError(f"{where}{k}': unknown key (known: {', '.join(KEYS)})")
    enabled = cfg.get("enabled", True)
    if not isinstance(enabled, (bool, np.bool_)):
        raise ValueError(f"{where}enabled': must be true or false, got {enabled!r}")
    share = cfg.get("train_share", DEFAULT_TRAIN_SHARE)
    if not (_real(share) and 0.0 < float(share) < 1.0):
        raise ValueError(f"{where}train_share': the training share must be a number in (0, 1), got {share!r}")
    radius = cfg.get("radius_m")
    if radius is not None and not (_real(radius) and float(radius) > 0):
        raise ValueError(f"{where}radius_m': the radius must be a finite distance > 0 (m) or null, got {radius!r}")
    seed = cfg.get("seed", DEFAULT_SEED)
    if isinstance(seed, (bool, np.bool_)) or not _real(seed) or not float(seed).is_integer() or seed < 0:
        raise ValueError(f"{where}seed': must be an integer >= 0, got {seed!r}")
    return ValidationSettings(bool(enabled), float(share), None if radius is None else float(radius), int(seed))


# ----------------------------------------------------------------------------- split, fit, map
def blocked_holdout(q, beta_m: float, train_share: float, rng) -> tuple[np.ndarray, np.ndarray, int, float]:
    """A spatially blocked training / held-out split of readings at ``q`` (m, d), positions in m.

    One fold of :func:`~commaware.channel.splits.blocked_kfold_splits` with k = round(1 / min(s, 1 − s)) is
    the smaller set (held out for s >= 1/2, else the training set); blocks of
    :func:`~commaware.channel.splits.cv_block_size_m` (``beta_m``, m), halved up to four times when they are
    fewer than k. Returns (train indices, held-out indices, k, block side in m).
    """
    from ..channel.splits import blocked_kfold_splits, cv_block_size_m

    small = min(train_share, 1.0 - train_share)
    k = max(2, int(round(1.0 / small)))
    block = cv_block_size_m(max(float(beta_m), 0.0), q, k)
    for _ in range(5):
        try:
            train, test = blocked_kfold_splits(q, block, k, rng)[0]
            break
        except ChannelError:
            block /= 2.0
    else:
        raise ChannelError(f"the readings fill fewer than k = {k} blocks even of side {2 * block:g} m")
    return (train, test, k, block) if train_share >= 0.5 else (test, train, k, block)


def _fit_entry(samples: LinkSamples, method: str) -> dict[str, Any]:
    """One method's entry of a fit JSON (as the channel stage writes it) for ``samples``."""
    from ..channel.diagnostics import fit_diagnostics
    from ..channel.fit import fit_lemma1, fit_ml

    try:
        fit = {"lemma1": fit_lemma1, "ml": fit_ml}[method](samples)
    except ValueError as exc:
        return {"ok": False, "error": str(exc)}
    return {"ok": True, "params": fit.params.as_dict(),
            "fit_flags": [f.as_dict() for f in fit_diagnostics(samples, fit.params)]}


def _training_artifacts(tmp: Path, ends: Mapping[tuple[str, str], dict], predictor: str,
                        max_samples: int | None) -> dict[str, dict[str, str]]:
    """Write the training fit JSON and predicted npz of every campaign (channel stage formats, CNR in 1/mW)."""
    from ..channel.local_predict import EXACT_MAX_M, make_predictor
    from ..channel.types import ChannelParams

    fits: dict[str, dict] = {}
    arrays: dict[str, dict[str, np.ndarray]] = {}
    for (campaign, tx_id), e in ends.items():
        entry = {"n_samples": e["train"].m, "lemma1": _fit_entry(e["train"], "lemma1")}
        if e["method"] == "ml":
            entry["ml"] = _fit_entry(e["train"], "ml")
        if not entry["lemma1"]["ok"]:
            raise ChannelError(f"{campaign}/{tx_id}: Lemma 1 fails on the training readings: "
                               f"{entry['lemma1']['error']}")
        method = "ml" if entry.get("ml", {}).get("ok") else "lemma1"
        e["fit_used"] = method
        m: ChannelMap = e["map"]
        pred, e["predictor_kind"] = make_predictor(e["train"], ChannelParams(**entry[method]["params"]),
                                                   EXACT_MAX_M if max_samples is None else int(max_samples))
        z = {"z_m": float(np.mean(e["all"].q[:, 2]))} if e["all"].q.shape[1] == 3 else {}
        p = pred.predict(m.points, predictor, **z)
        e["raw_mean_db"] = p.mean_db.reshape(m.shape)
        arrays.setdefault(campaign, {}).update({
            f"{tx_id}__x_m": m.x_m, f"{tx_id}__y_m": m.y_m, f"{tx_id}__{predictor}__mean_db": e["raw_mean_db"],
            f"{tx_id}__{predictor}__var_db": p.var_db.reshape(m.shape)})
        fits.setdefault(campaign, {"campaign": campaign, "links": {}})["links"][tx_id] = entry
    out = {}
    for campaign, fit in fits.items():
        out[campaign] = {"fit": str(tmp / f"{campaign}.json"), "npz": str(tmp / f"{campaign}.npz")}
        io.write_json(out[campaign]["fit"], fit)
        io.write_npz(out[campaign]["npz"], **arrays[campaign])
    return out


# ----------------------------------------------------------------------------- comparison
def compare_at(points, mean_db, var_db, q_read, cnr_read_db, radius_m: float) -> tuple[list[dict], list[np.ndarray]]:
    """The predicted CNR at ``points`` against the readings within ``radius_m``.

    Parameters
    ----------
    points : (n, 2) array_like
        Positions the plan uses, m.
    mean_db, var_db : (n,) array_like
        Predicted mean CNR Ῡ_dB (dB re 1/W) and variance σ²_dB (dB²) there.
    q_read : (r, d) array_like
        Held-out reading positions, m (only x, y are used).
    cnr_read_db : (r,) array_like
        Their CNR, dB re 1/W.
    radius_m : float
        Readings within this horizontal distance of a position are its measured values, m.

    Returns
    -------
    rows : list of dict
        Per position: ``x_m``, ``y_m``, ``predicted_db``, ``sd_db``, ``measured_db`` (mean in dB of the readings
        near; None if none), ``n_readings``.
    near : list of int arrays
        Per position, the indices of the readings near it.
    """
    from scipy.spatial import cKDTree

    p = np.atleast_2d(np.asarray(points, dtype=float)).reshape(-1, 2)
    q = np.atleast_2d(np.asarray(q_read, dtype=float))
    y = np.asarray(cnr_read_db, dtype=float).reshape(-1)
    mean, var = np.asarray(mean_db, dtype=float).reshape(-1), np.asarray(var_db, dtype=float).reshape(-1)
    if y.size:
        near = [np.asarray(sorted(i), dtype=int) for i in cKDTree(q[:, :2]).query_ball_point(p, float(radius_m))]
    else:
        near = [np.zeros(0, dtype=int) for _ in range(p.shape[0])]
    rows = [{"x_m": float(a[0]), "y_m": float(a[1]), "predicted_db": float(mu), "sd_db": float(math.sqrt(max(v, 0.0))),
             "measured_db": float(np.mean(y[i])) if i.size else None, "n_readings": int(i.size)}
            for a, mu, v, i in zip(p, mean, var, near)]
    return rows, near


def summarise_points(rows) -> dict[str, Any]:
    """RMSE and bias (predicted − measured, dB), the 95 % coverage and the counts of ``compare_at`` rows.

    Returns ``positions``, ``heldout_count`` (positions with >= 1 reading near), ``left_out``,
    ``readings_near`` (summed over positions) and ``rmse_db``, ``bias_db``, ``coverage_95`` (None when no
    position has a reading near).
    """
    used = [r for r in rows if r["n_readings"] > 0]
    out: dict[str, Any] = {"positions": len(rows), "heldout_count": len(used), "left_out": len(rows) - len(used),
                           "readings_near": int(sum(r["n_readings"] for r in rows)),
                           "rmse_db": None, "bias_db": None, "coverage_95": None}
    if used:
        err = np.array([r["predicted_db"] - r["measured_db"] for r in used])
        sd = np.array([r["sd_db"] for r in used])
        out.update(rmse_db=float(np.sqrt(np.mean(err**2))), bias_db=float(np.mean(err)),
                   coverage_95=float(np.mean(np.abs(err) <= Z_95 * sd)))
    return out


def _rows(end: str, kind: str, points, along, m: ChannelMap, held: Mapping[str, np.ndarray],
          radius_m: float) -> tuple[list[dict], list[np.ndarray]]:
    """:func:`compare_at` on map ``m`` at ``points``, each row tagged with its end, kind, index and
    distance along the route (``along``, m; None where it has no meaning)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float)).reshape(-1, 2)
    mean, var = m.sample(pts) if pts.size else (np.zeros(0), np.zeros(0))
    rows, near = compare_at(pts, mean, var, held["q"], held["cnr_db"], radius_m)
    s = [None] * len(rows) if along is None else [float(v) for v in along]
    for i, (r, a) in enumerate(zip(rows, s)):
        r.update(end=end, kind=kind, index=i, along_m=a)
    return rows, near


def _einv_measured(predicted_w, near, cnr_db) -> np.ndarray:
    """E{1/Υ} (W) per position: the mean of 1/Υ over the readings near, else the predicted value."""
    out = np.array(predicted_w, dtype=float)
    for i, idx in enumerate(near):
        if idx.size:
            out[i] = float(np.mean(np.exp(-_A * cnr_db[idx])))
    return out


def _drive_check(plan, vmaps, held, radius_m):
    d = plan.problem.d_m
    rows, near = _rows("tx", "sub-trajectory midpoint", 0.5 * (plan.starts_m + plan.ends_m), np.cumsum(d) - 0.5 * d,
                       vmaps["tx"], held["tx"], radius_m)
    predicted = {"plan": plan.energies(), "no planning (4.3)": plan.energies(plan.no_planning),
                 "separate optimization (4.3)": plan.energies(plan.separate)}
    if not any(i.size for i in near):
        return rows, predicted, None
    e = _einv_measured(plan.einv_w, near, held["tx"]["cnr_db"])
    return rows, predicted, drive_realised(plan, e, "realised on the held-out readings")


def _visit_check(plan, vmaps, held, radius_m):
    r = {k: np.asarray(v, dtype=float) for k, v in plan.route.items()}
    start = np.cumsum(r["length_m"]) - r["length_m"]
    mid = np.column_stack([0.5 * (r["x0_m"] + r["x1_m"]), 0.5 * (r["y0_m"] + r["y1_m"])])
    rows, near = _rows("tx", "sub-route midpoint", mid, start + 0.5 * r["length_m"], vmaps["tx"], held["tx"], radius_m)
    st = np.flatnonzero(r["t_stop_s"] > 1e-9)  # the stop points of the plan (VisitPlan.stop_points_m)
    stops, _ = _rows("tx", "stop", np.column_stack([r["x0_m"][st], r["y0_m"][st]]), start[st], vmaps["tx"],
                     held["tx"], radius_m)
    predicted = {"plan": {"comm_j": plan.comm_energy_j, "motion_j": plan.motion_energy_j, "total_j": plan.energy_j}}
    if not any(i.size for i in near):
        return rows + stops, predicted, None
    return rows + stops, predicted, visit_realised(plan, _einv_measured(r["einv_w"], near, held["tx"]["cnr_db"]))


def _log_success(cnr_db, p_tx_db: float, c: float) -> float:
    """ln of the mean over readings of 1 − 0.2 exp(−cΥ) (3.10), SNR Υ = P_C · CNR (CNR dB re 1/W, P_C dBW)."""
    from ..router.objectives import log_link_success

    snr = 10.0 ** ((np.asarray(cnr_db, dtype=float) + p_tx_db) / 10.0)
    return float(np.log(np.mean(np.exp(log_link_success(snr, 0.0, c)))))


def _relay_check(plan, vmaps, held, radius_m):
    r = np.asarray(plan.routers_m, dtype=float).reshape(-1, 2)
    rows_tx, near_tx = _rows("tx", "router r_1 (hop from TX)", r[:1], None, vmaps["tx"], held["tx"], radius_m)
    rows_rx, near_rx = _rows("rx", f"router r_{r.shape[0]} (hop to RX)", r[-1:], None, vmaps["rx"], held["rx"],
                             radius_m)
    predicted = {"plan": {"ber": plan.ber}}
    if not (near_tx[0].size and near_rx[0].size):
        return rows_tx + rows_rx, predicted, None
    p_tx_db, c = float(plan.defaults["tx_power_dbm"]) - 30.0, float(plan.defaults["c"])
    first = _log_success(held["tx"]["cnr_db"][near_tx[0]], p_tx_db, c)
    last = _log_success(held["rx"]["cnr_db"][near_rx[0]], p_tx_db, c)
    return rows_tx + rows_rx, predicted, {"plan": relay_realised(plan, first, last)}


def _collect_check(plan, vmaps, held, radius_m):
    from ..channel.fit import fit_lemma1

    rows, _ = _rows("tx", "stop", plan.plan.stops_m, None, vmaps["tx"], held["tx"], radius_m)
    predicted = {"plan": plan.energies()}
    from ..channel.diagnostics import fit_diagnostics

    samples = held["tx"]["samples"]
    try:
        p = fit_lemma1(samples).params
    except ValueError:  # too few or degenerate held-out readings
        return rows, predicted, None
    alpha = p.alpha_db + held["tx"]["offset_db"]  # to dB re 1/W, as the map's
    fit = {"alpha_db_per_w": alpha, "n_pl": p.n_pl, "chi2_db": p.chi2_db,
           "fit_flags": [f.code for f in fit_diagnostics(samples, p)]}
    return rows, predicted, {"plan": collect_realised(plan, alpha, p.n_pl, p.chi2_db), "heldout_lemma1": fit}


_CHECKS = {"drive": _drive_check, "visit": _visit_check, "relay": _relay_check, "collect": _collect_check}
_REALISED_BASIS = {
    "drive": "E{1/Υ_i} of each sub-trajectory with a held-out reading near its midpoint replaced by the mean of "
             "1/Υ over those readings; same rates and times (2.9)",
    "visit": "E{1/Υ} of each sub-route with a held-out reading near its midpoint replaced by the mean of 1/Υ over "
             "those readings; same times and rates (2.9)",
    "relay": "the hops TX -> r_1 and r_n -> RX replaced by the mean of 1 - 0.2 exp(-cΥ) over the held-out readings "
             "near the router (each end's own link); router-to-router hops as predicted (3.36)",
    "collect": "the same stops and tour under alpha_PL, n_PL and chi^2 of Lemma 1 fitted on the held-out readings "
               "(the sensors' links are not measured; the campaign's channel stands in for them, as in the plan)",
}
_NOT_REALISED = {
    "drive": "no held-out reading near the plan",
    "visit": "no held-out reading near the plan",
    "relay": "a relay needs held-out readings of both ends' links near its end routers (r_1 for TX, r_n for RX)",
    "collect": "Lemma 1 fails on the held-out readings",
}


# ----------------------------------------------------------------------------- the plan's check
def _split_ends(ends, maps, inputs, settings: ValidationSettings) -> tuple[dict, dict]:
    """Per end: its link's readings, the blocked split and the fit method of the channel stage's map."""
    from ..channel.table import read_campaign

    links, info = {}, {}
    for i, (key, campaign, tx_id) in enumerate(ends):
        files = inputs[campaign]
        have = read_campaign(files["csv"], files["meta"]).links()
        if tx_id not in have:
            raise ChannelError(f"campaign {campaign}: no reading of {tx_id!r} in {files['csv']}")
        samples = have[tx_id]
        entry = io.read_json(files["fit"])["links"][tx_id]
        method = "ml" if entry.get("ml", {}).get("ok") else "lemma1"  # as the channel stage's prediction
        tr, te, k, block = blocked_holdout(samples.q, entry[method]["params"]["beta_m"], settings.train_share,
                                           np.random.default_rng([settings.seed, i]))
        links[(campaign, tx_id)] = {"all": samples, "train": samples.subset(tr), "held": samples.subset(te),
                                    "method": method, "map": maps[key]}
        info[key] = {"campaign": campaign, "tx_id": tx_id, "n_readings": samples.m, "n_train": int(tr.size),
                     "n_heldout": int(te.size), "train_share_realised": tr.size / samples.m, "k": k, "block_m": block}
    return links, info


def _not_run(head: dict, why: str) -> dict:
    return {**head, "status": f"not run: {why}", "positions": 0, "heldout_count": 0, "left_out": 0,
            "readings_near": 0, "rmse_db": None, "bias_db": None, "coverage_95": None, "predicted": None,
            "realised": None, "points": []}


def validate_plan(name: str, spec: Mapping[str, Any], maps: Mapping[str, ChannelMap],
                  inputs: Mapping[str, Mapping[str, str]], settings: ValidationSettings, predictor: str,
                  max_samples: int | None, build: Callable[[dict], dict], plan_on: Callable[[dict], Any]) -> dict:
    """The ``validated_on_measurements`` block of plan ``name`` (module docstring).

    Parameters
    ----------
    name, spec : the plan's name and config entry.
    maps : the plan's maps (key -> :class:`ChannelMap`): their grids are the training maps' grids.
    inputs : campaign -> {"fit", "npz", "meta", "csv"}: the channel stage's artifacts and readings table.
    settings : :func:`validation_settings` of the plan.
    predictor : the plan's predictor ("prob_plsh", ...).
    max_samples : readings above which the map is kriged locally (None: the library's EXACT_MAX_M).
    build : maps from inputs of the same form (the plan's map loader, ``build_maps``).
    plan_on : the plan's planner on maps, returning the plan object.

    Returns
    -------
    dict
        JSON-ready: ``status``, ``train_share``, ``split_rule``, ``seed``, ``radius_m`` (m), ``radius_rule``,
        ``ends`` (per end: readings, training and held-out counts, realised share, k, block side in m, fit
        method, trust of the training map), :func:`summarise_points` (``heldout_count``, ``left_out``,
        ``rmse_db``, ``bias_db``, ``coverage_95``), ``predicted`` and ``realised`` energies in J (BER for a
        relay) with ``realised_basis`` and ``realised_note``, ``points`` (one row per position).
    """
    radius, rule = settings.radius_for(maps["tx"].step_m)
    head = {"train_share": settings.train_share, "split_rule": SPLIT_RULE, "seed": settings.seed,
            "radius_m": radius, "radius_rule": rule, "ends": {}}
    if not settings.enabled:
        return _not_run(head, "validation.enabled is false")
    ends = plan_ends(spec)
    missing = sorted({c for _, c, _ in ends if not inputs[c].get("csv")})
    if missing:
        return _not_run(head, f"no readings table given for {', '.join(missing)}")
    try:
        links, head["ends"] = _split_ends(ends, maps, inputs, settings)
        with tempfile.TemporaryDirectory() as tmp:
            tin = _training_artifacts(Path(tmp), links, predictor, max_samples)
            vmaps = build({c: {**f, "meta": inputs[c]["meta"], "truth": None} for c, f in tin.items()})
    except ChannelError as exc:
        return _not_run(head, str(exc))
    held = {}
    for key, campaign, tx_id in ends:
        e = links[(campaign, tx_id)]
        off = float(vmaps[key].mean_db.flat[0] - e["raw_mean_db"].flat[0])  # the map's conversion to dB re 1/W
        held[key] = {"q": e["held"].q, "cnr_db": e["held"].y_db + off, "samples": e["held"], "offset_db": off}
        head["ends"][key].update(fit_method=e["fit_used"], kriging=e["predictor_kind"], trust=vmaps[key].trust)
    rows, predicted, realised = _CHECKS[spec["task"]](plan_on(vmaps), vmaps, held, radius)
    out = {**head, **summarise_points(rows), "predicted": predicted, "realised": realised,
           "realised_basis": _REALISED_BASIS[spec["task"]], "points": rows}
    n, used = out["positions"], out["heldout_count"]
    out["status"] = "checked" if used else f"no held-out reading within {radius:g} m of any of the plan's {n} positions"
    kept = " (their predicted values are kept in the realised energy)" if realised is not None and spec["task"] in (
        "drive", "visit") else ""
    out["note"] = (f"{used} of {n} positions have a held-out reading within {radius:g} m; the other {n - used} are "
                   f"left out of the comparison{kept}")
    out["realised_note"] = (f"not evaluated: {_NOT_REALISED[spec['task']]}" if realised is None
                            else f"the plan's decisions kept; {_REALISED_BASIS[spec['task']]}")
    return out
