"""Plans checked against measurements: a plan re-made on the readings of all but one fold of a measured campaign
and compared with the fold's readings, fold after fold (``validated_on_measurements`` of ``plan.json``).

A measured campaign has no true field to evaluate a plan on, but it has its readings. For every plan whose
campaigns are all measured:

1. **Folds.** Per end of the plan (its campaign and transmitter), the link's readings are cut into k spatially
   blocked folds (:func:`commaware.channel.splits.blocked_kfold_splits`, square blocks of
   :func:`~commaware.channel.splits.cv_block_size_m`: three decorrelation distances β of the channel stage's
   fit, clipped; whole blocks, balanced in readings), seeded with ``[seed, end]`` (end 0 = tx, 1 = rx). Should
   the blocks be too few for k folds, their side is halved (up to four times). Fold f is held out in turn
   (f = 0 .. ``folds_checked`` − 1, all k by default; ``folds_checked: 1`` is a single split), so the map is
   built from about 1 − 1/k of the readings; a relay's two ends hold out their fold f together.
2. **Map.** The other folds' readings are fitted with the estimator the channel stage's map came from (the
   likelihood fit when the channel stage's succeeded, else Lemma 1; Lemma 1 as well, which a collect plan reads)
   and predicted on the channel stage's grid with the plan's predictor (exact Lemma 2, local kriging above
   ``max_samples`` readings, as the channel stage). These are written in the channel stage's artifact formats
   and read back by the plan's own map loader, so the map is built as the plan's map is (the +30 dB conversion
   to 1/W and the plan's ``assume`` overrides included); the same conversion is applied to the held-out readings.
3. **Plan** on that map with the same planner and inputs.
4. **Compare** (:mod:`.validate_compare`): every held-out reading near what the plan uses — drive: within
   ``radius_m`` of the path; visit: of the route driven (sub-routes and stops); relay: of r_1 (TX's link) and of
   r_n (RX's link); collect: at the distances of the plan's sensor links — against the fold's map at the
   reading's own position (collect: against Lemma 1's path loss, the plan's channel model). ``radius_m`` is a
   horizontal distance, by default the larger of 2 m and the map's cell.
5. **Pool** the folds: RMSE and bias (predicted − measured, dB) and the coverage of the 95 % interval
   Ῡ ± 1.96 σ over every reading compared (each held out once), per fold as well; the realised energy of each
   fold's plan (:mod:`.realise`: the measured values in place of the predicted ones) and their means.

When no held-out reading is near the plan in any fold, the block says so (``status``) and has no RMSE.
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
from .validate_compare import COMPARED, NOT_REALISED, REALISED_BASIS, Z_95, check_fold, pool_folds

__all__ = ["ValidationSettings", "validation_settings", "blocked_folds", "validate_plan", "DEFAULT_FOLDS",
           "DEFAULT_SEED", "DEFAULT_MIN_RADIUS_M", "Z_95"]

#: Number k of spatially blocked folds (as the channel stage's blocked cross-validation).
DEFAULT_FOLDS = 5
#: Seed of the blocked folds (numpy ``default_rng([seed, end])``).
DEFAULT_SEED = 0
#: Default radius: the larger of this and the map's cell, m.
DEFAULT_MIN_RADIUS_M = 2.0
#: Settable keys (``plans.validation`` or a plan's ``validation``).
KEYS = ("enabled", "folds", "folds_checked", "radius_m", "seed")
SPLIT_RULE = ("spatially blocked k-fold (commaware.channel.splits.blocked_kfold_splits; blocks of "
              "cv_block_size_m, 3 decorrelation distances of the channel stage's fit, clipped), seeded per end "
              "with [seed, end]; each fold checked is held out in turn, the map built from the other folds")


@dataclasses.dataclass(frozen=True)
class ValidationSettings:
    """How a plan on a measured campaign is checked (module docstring).

    Attributes
    ----------
    enabled : bool
        Whether the check runs (default True).
    folds : int
        Number k >= 2 of blocked folds of each link's readings (default 5: maps from about 4/5 of them).
    folds_checked : int or None
        How many of the folds are held out in turn (the first ones, 1 .. k); None: all k (default).
    radius_m : float or None
        Held-out readings within this horizontal distance of the plan are compared with it, m (> 0);
        None: the larger of :data:`DEFAULT_MIN_RADIUS_M` and the map's cell.
    seed : int
        Seed of the folds (>= 0).
    """

    enabled: bool = True
    folds: int = DEFAULT_FOLDS
    folds_checked: int | None = None
    radius_m: float | None = None
    seed: int = DEFAULT_SEED

    @property
    def n_checked(self) -> int:
        """The number of folds held out in turn."""
        return self.folds if self.folds_checked is None else self.folds_checked

    def radius_for(self, cell_m: float) -> tuple[float, str]:
        """(radius in m, how it was chosen) on a map of cell ``cell_m`` (m)."""
        if self.radius_m is not None:
            return float(self.radius_m), "validation.radius_m"
        return (max(DEFAULT_MIN_RADIUS_M, float(cell_m)),
                f"default: the larger of {DEFAULT_MIN_RADIUS_M:g} m and the map cell")


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) and math.isfinite(float(v))


def _int_at_least(v, low: int) -> bool:
    return _real(v) and float(v).is_integer() and v >= low


def validation_settings(plan: str, stage: Mapping[str, Any] | None = None,
                        spec: Mapping[str, Any] | None = None) -> ValidationSettings:
    """The settings of plan ``plan``: the stage's ``plans.validation`` overridden by the plan's ``validation``.

    Raises
    ------
    ValueError
        Naming the plan and the key: an unknown key, ``enabled`` not a boolean, ``folds`` not an integer >= 2,
        ``folds_checked`` not null or an integer in [1, folds], ``radius_m`` <= 0 or not finite, ``seed`` not
        an integer >= 0.
    """
    cfg = {**dict(stage or {}), **dict((spec or {}).get("validation") or {})}
    where = f"plan {plan!r}: key 'validation."
    for k in cfg:
        if k not in KEYS:
            hint = "; the training share is set by 'folds' now (about 1 - 1/folds)" if k == "train_share" else ""
            raise ValueError(f"{where}{k}': unknown key (known: {', '.join(KEYS)}){hint}")
    enabled = cfg.get("enabled", True)
    if not isinstance(enabled, (bool, np.bool_)):
        raise ValueError(f"{where}enabled': must be true or false, got {enabled!r}")
    folds = cfg.get("folds", DEFAULT_FOLDS)
    if not _int_at_least(folds, 2):
        raise ValueError(f"{where}folds': the number of blocked folds must be an integer >= 2, got {folds!r}")
    checked = cfg.get("folds_checked")
    if checked is not None and not (_int_at_least(checked, 1) and checked <= folds):
        raise ValueError(f"{where}folds_checked': must be null (all folds) or an integer in [1, folds = {int(folds)}], "
                         f"got {checked!r}")
    radius = cfg.get("radius_m")
    if radius is not None and not (_real(radius) and float(radius) > 0):
        raise ValueError(f"{where}radius_m': the radius must be a finite distance > 0 (m) or null, got {radius!r}")
    seed = cfg.get("seed", DEFAULT_SEED)
    if not _int_at_least(seed, 0):
        raise ValueError(f"{where}seed': must be an integer >= 0, got {seed!r}")
    return ValidationSettings(bool(enabled), int(folds), None if checked is None else int(checked),
                              None if radius is None else float(radius), int(seed))


# ----------------------------------------------------------------------------- folds, fit, map
def blocked_folds(q, beta_m: float, k: int, rng) -> tuple[list[tuple[np.ndarray, np.ndarray]], float]:
    """k spatially blocked folds of readings at ``q`` (m, d), positions in m.

    :func:`~commaware.channel.splits.blocked_kfold_splits` with blocks of
    :func:`~commaware.channel.splits.cv_block_size_m` (``beta_m``, m), halved up to four times when they are
    fewer than k. Returns the k pairs (training indices, held-out indices) and the block side in m.

    Raises
    ------
    ChannelError
        When even blocks of 1/16 of the first side are fewer than k.
    """
    from ..channel.splits import blocked_kfold_splits, cv_block_size_m

    block = cv_block_size_m(max(float(beta_m), 0.0), q, k)
    for _ in range(5):
        try:
            return blocked_kfold_splits(q, block, k, rng), block
        except ChannelError:
            block /= 2.0
    raise ChannelError(f"the readings fill fewer than k = {k} blocks even of side {2 * block:g} m")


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


# ----------------------------------------------------------------------------- the plan's check
def _split_ends(ends, maps, inputs, settings: ValidationSettings) -> tuple[dict, dict]:
    """Per end: its link's readings, its k blocked folds and the fit method of the channel stage's map."""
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
        splits, block = blocked_folds(samples.q, entry[method]["params"]["beta_m"], settings.folds,
                                      np.random.default_rng([settings.seed, i]))
        links[(campaign, tx_id)] = {"key": key, "all": samples, "splits": splits, "method": method, "map": maps[key]}
        info[key] = {"campaign": campaign, "tx_id": tx_id, "n_readings": samples.m, "k": settings.folds,
                     "block_m": block, "fold_sizes": [int(te.size) for _, te in splits]}
    return links, info


def _fold_maps(links: Mapping[tuple[str, str], dict], fold: int, inputs, predictor: str, max_samples: int | None,
               build: Callable[[dict], dict]) -> tuple[dict, dict, dict]:
    """Fold ``fold``'s training maps (key -> map), its held-out readings per end (dB re 1/W, as the map) and
    per end its counts, fit method, kriging and trust. Raises ChannelError when a training fit fails."""
    fold_links = {}
    for ck, e in links.items():
        tr, te = e["splits"][fold]
        fold_links[ck] = {**e, "train": e["all"].subset(tr), "held": e["all"].subset(te)}
    with tempfile.TemporaryDirectory() as tmp:
        tin = _training_artifacts(Path(tmp), fold_links, predictor, max_samples)
        vmaps = build({c: {**f, "meta": inputs[c]["meta"], "truth": None} for c, f in tin.items()})
    held, ends = {}, {}
    for e in fold_links.values():
        key = e["key"]
        off = float(vmaps[key].mean_db.flat[0] - e["raw_mean_db"].flat[0])  # the map's conversion to dB re 1/W
        held[key] = {"q": e["held"].q, "cnr_db": e["held"].y_db + off, "samples": e["held"], "offset_db": off}
        ends[key] = {"n_train": e["train"].m, "n_heldout": e["held"].m,
                     "train_share_realised": e["train"].m / e["all"].m, "fit_method": e["fit_used"],
                     "kriging": e["predictor_kind"], "trust": vmaps[key].trust}
    return vmaps, held, ends


def _not_run(head: dict, why: str) -> dict:
    return {**head, "status": f"not run: {why}", "positions": 0, "positions_near": 0, "left_out": 0,
            "heldout_count": 0, "rmse_db": None, "bias_db": None, "coverage_95": None, "predicted": None,
            "realised": None, "realised_folds": 0, "points": [], "per_fold": []}


def _none_near(task: str, radius: float, pooled: Mapping[str, Any]) -> str:
    """The status of a check without any reading compared, relative to the radius (or, collect, distances)."""
    if task == "collect":
        lo, hi = pooled["per_fold"][0]["sensor_link_distance_m"]
        return f"no held-out reading at {lo:.3g} - {hi:.3g} m from the transmitter (the plan's sensor-link distances)"
    what = {"drive": "the path", "visit": "the route",
            "relay": "the measured hops (TX -> r_1 on TX's link, r_n -> RX on RX's)"}
    return f"no held-out reading within {radius:g} m of {what[task]}"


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
        JSON-ready: ``status``, ``folds`` (k), ``folds_checked``, ``split_rule``, ``seed``, ``radius_m`` (m),
        ``radius_rule``, ``compared`` (what the plan is compared at), ``ends`` (per end: readings, k, block
        side in m, fold sizes), the pooled :func:`~.validate_compare.pool_folds` (``heldout_count``: readings
        compared, ``rmse_db``, ``bias_db``, ``coverage_95``, ``positions``, ``positions_near``, ``left_out``,
        ``predicted`` and ``realised`` energies in J, BER for a relay, ``realised_folds``, ``points``: one row
        per reading, ``per_fold``: per fold its counts, RMSE, energies and ends), ``note``, ``realised_basis``,
        ``realised_note``.
    """
    task = spec["task"]
    radius, rule = settings.radius_for(maps["tx"].step_m)
    head = {"folds": settings.folds, "folds_checked": settings.n_checked, "split_rule": SPLIT_RULE,
            "seed": settings.seed, "radius_m": radius, "radius_rule": rule, "compared": COMPARED[task],
            "realised_basis": REALISED_BASIS[task], "ends": {}}
    if not settings.enabled:
        return _not_run(head, "validation.enabled is false")
    ends = plan_ends(spec)
    missing = sorted({c for _, c, _ in ends if not inputs[c].get("csv")})
    if missing:
        return _not_run(head, f"no readings table given for {', '.join(missing)}")
    try:
        links, head["ends"] = _split_ends(ends, maps, inputs, settings)
    except ChannelError as exc:
        return _not_run(head, str(exc))
    checks, fold_ends, failed = [], {}, []
    for f in range(settings.n_checked):
        try:
            vmaps, held, fold_ends[f] = _fold_maps(links, f, inputs, predictor, max_samples, build)
        except ChannelError as exc:
            failed.append({"fold": f, "status": f"not run: {exc}"})
            continue
        checks.append((f, check_fold(task, plan_on(vmaps), vmaps, held, radius)))
    if not checks:
        return {**_not_run(head, f"no fold could be fitted ({failed[0]['status']})"), "per_fold": failed}
    out = {**head, **pool_folds(checks)}
    for row in out["per_fold"]:
        row.update(status="checked", ends=fold_ends[row["fold"]])
    out["per_fold"] = sorted(out["per_fold"] + failed, key=lambda r: r["fold"])
    out["left_out"] = out["positions"] - out["positions_near"]
    used, n = out["heldout_count"], len(checks)
    out["status"] = "checked" if used else f"{_none_near(task, radius, out)} in any of the {n} folds"
    per = ", ".join(str(r.get("heldout_count", 0)) for r in out["per_fold"])
    out["note"] = (f"{used} held-out readings compared over {n} folds ({per} per fold); {out['positions_near']} of "
                   f"the {out['positions']} positions of the folds' plans have one")
    out["realised_note"] = (f"not evaluated in any fold: {NOT_REALISED[task]}" if out["realised"] is None else
                            f"means over the {out['realised_folds']} of {n} folds evaluated (predicted over the same "
                            f"folds); the plan's decisions kept; {REALISED_BASIS[task]}")
    return out
