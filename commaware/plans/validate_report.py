"""The report's view of ``validated_on_measurements`` (:mod:`.validate`): one table row per plan and, for a
drive or visit plan, a figure of the predicted and measured CNR at the held-out readings along its route."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .. import io

__all__ = ["VALIDATION_COLUMNS", "validation_row", "validation_figure", "VALIDATION_TABLE_CAPTION"]

#: Columns of the report's table of plans checked against held-out readings.
VALIDATION_COLUMNS = ["plan", "task", "campaigns", "folds (training share)", "radius (m)",
                      "held-out readings compared (per fold)", "positions with a reading near", "RMSE (dB)",
                      "bias, predicted - measured (dB)", "95 % coverage", "predicted (mean over folds)",
                      "realised on held-out readings (mean over folds)"]
VALIDATION_TABLE_CAPTION = (
    "Plans on measured campaigns checked against held-out readings: each campaign's readings cut into spatially "
    "blocked folds, each fold held out in turn, the plan re-made on a map built from the other folds (same fit "
    "method, predictor and planner) and its map's predicted CNR compared with each held-out reading at the "
    "reading's own position, for the readings near what the plan uses: drive, within the radius of the path; "
    "visit, of the route driven (sub-routes and stops); relay, of each measured hop (TX's link near TX to r_1, "
    "RX's near r_n to RX); collect, at the distances of the plan's sensor-to-stop links, against the path loss "
    "of Lemma 1 with variance chi^2 (the channel model the plan uses). RMSE and bias (predicted minus measured) "
    "in dB and the share of readings inside the predicted 95 % interval, pooled over the folds (each reading "
    "held out once); positions: the plan's sub-trajectories, sub-routes, hops or sensor links over the folds; "
    "predicted and realised total energy (J) or BER of the folds' plans, realised with the measured values in "
    "place of the predicted ones where there are some (validated_on_measurements in plan.json)")


def _num(v, fmt: str = ".3g") -> str:
    return "n/a" if v is None else format(float(v), fmt)


def _outcome(task: str, d: Mapping[str, Any] | None) -> str:
    """The plan's BER (relay) or total energy with its communication part (J), of a predicted/realised entry."""
    if not d or not d.get("plan"):
        return "n/a"
    p = d["plan"]
    if task == "relay":
        return f"BER {_num(p['ber'])}"
    return f"{_num(p['total_j'], '.4g')} J (comm {_num(p['comm_j'], '.3g')} J)"


def _shares(v: Mapping[str, Any]) -> str:
    """"k (lowest - highest realised training share)" over the folds and ends checked."""
    shares = [e["train_share_realised"] for f in v.get("per_fold") or () for e in (f.get("ends") or {}).values()]
    k = f"{v['folds']}" if v.get("folds_checked") in (None, v["folds"]) else f"{v['folds_checked']} of {v['folds']}"
    return f"{k} ({min(shares):.2f}-{max(shares):.2f})" if shares else k


def validation_row(doc: Mapping[str, Any]) -> list[Any] | None:
    """The report-table row (:data:`VALIDATION_COLUMNS`) of one ``plan.json``; None if it was not checked
    (a simulated campaign: ``realised_on_true_field`` is its check)."""
    v = doc.get("validated_on_measurements")
    if not v:
        return None
    status = v["status"]
    if v["heldout_count"]:
        used = f"{v['heldout_count']} ({', '.join(str(f.get('heldout_count', 0)) for f in v['per_fold'])})"
    else:
        used = status  # not run, or nothing near: the reason, relative to the radius
    real = _outcome(doc["task"], v.get("realised"))
    if v.get("realised") is None and not status.startswith("not run"):
        real = v.get("realised_note", "n/a")
    elif v.get("realised") is not None:
        real += f" over {v['realised_folds']} folds"
        if doc["task"] == "collect":
            real += ", path loss and fading fitted on the held-out readings"
    radius = "n/a (sensor-link distances)" if doc["task"] == "collect" else _num(v["radius_m"], "g")
    return [doc["plan"], doc["task"], ", ".join(doc["campaigns"]), _shares(v), radius, used,
            f"{v['positions_near']} of {v['positions']}", _num(v["rmse_db"]), _num(v["bias_db"]),
            _num(v["coverage_95"], ".2f"), _outcome(doc["task"], v.get("predicted")), real]


def validation_figure(out_png, plan_json) -> None:
    """Predicted CNR (mean and 95 % interval) of each fold's map at each held-out reading along a drive or visit
    route, and the reading.

    x: distance along the route of the reading's projection on it, m (each fold's plan's route); y: CNR, dB re
    1/W. Written atomically (:func:`commaware.io.save_figure`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    doc = io.read_json(plan_json)
    v = doc.get("validated_on_measurements") or {}
    pts = [r for r in v.get("points") or [] if r.get("along_m") is not None]
    fig, ax = plt.subplots(figsize=(7.6, 4.2))
    for kind, colour in (("near the path", "C0"), ("near the route", "C0"), ("near a stop", "C3")):
        rows = sorted((r for r in pts if r["kind"] == kind), key=lambda r: r["along_m"])
        if not rows:
            continue
        s = np.array([r["along_m"] for r in rows])
        mu = np.array([r["predicted_db"] for r in rows])
        sd = np.array([r["sd_db"] for r in rows])
        ax.errorbar(s, mu, yerr=1.96 * sd, fmt="s" if kind == "near a stop" else "o", color=colour, mfc="none",
                    ms=6, capsize=2, lw=1, label=f"predicted at the readings {kind} (95 %)")
        ax.plot(s, [r["measured_db"] for r in rows], "D" if kind == "near a stop" else ".", color="k", ms=6, zorder=3,
                label=f"held-out reading {kind}")
    if not pts:
        ax.text(0.5, 0.5, v.get("status", "not checked"), ha="center", va="center", transform=ax.transAxes, wrap=True)
    summary = (f"{v.get('heldout_count', 0)} held-out readings within {_num(v.get('radius_m'), 'g')} m over "
               f"{v.get('folds_checked', 0)} folds; RMSE {_num(v.get('rmse_db'))} dB, "
               f"bias {_num(v.get('bias_db'))} dB, 95 % coverage {_num(v.get('coverage_95'), '.2f')}")
    ax.set_title(f"plan {doc['plan']} ({doc['task']}) on {', '.join(doc['campaigns'])}: predicted vs measured CNR\n"
                 + summary, fontsize=9)
    ax.set_xlabel("distance along the route (m)")
    ax.set_ylabel("CNR (dB re 1/W)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.tight_layout()
    io.save_figure(fig, out_png)
