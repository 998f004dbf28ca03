"""The report's view of ``validated_on_measurements`` (:mod:`.validate`): one table row per plan and, for a
drive or visit plan, a figure of the predicted and measured CNR along its route."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .. import io

__all__ = ["VALIDATION_COLUMNS", "validation_row", "validation_figure", "VALIDATION_TABLE_CAPTION"]

#: Columns of the report's table of plans checked against held-out readings.
VALIDATION_COLUMNS = ["plan", "task", "campaigns", "training share (realised)", "radius (m)",
                      "positions with a held-out reading", "RMSE (dB)", "bias, predicted - measured (dB)", "95 % coverage",
                      "predicted", "realised on held-out readings"]
VALIDATION_TABLE_CAPTION = (
    "Plans on measured campaigns checked against held-out readings: each plan re-made on a map built from a "
    "spatially blocked training share of its campaign's readings (same fit method, predictor and planner), its "
    "predicted CNR at the positions it uses (drive: sub-trajectory midpoints; visit: sub-route midpoints and "
    "stops; relay: the end routers, each end on its own link; collect: the stops) compared with the mean of the "
    "held-out readings within the radius. RMSE and bias (predicted minus measured) in dB and the coverage of the "
    "95 % interval over the positions with a reading near; predicted and realised total energy (J) or BER of the "
    "plan, realised with the measured values in place of the predicted ones where there are some "
    "(validated_on_measurements in plan.json)")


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


def validation_row(doc: Mapping[str, Any]) -> list[Any] | None:
    """The report-table row (:data:`VALIDATION_COLUMNS`) of one ``plan.json``; None if it was not checked
    (a simulated campaign: ``realised_on_true_field`` is its check)."""
    v = doc.get("validated_on_measurements")
    if not v:
        return None
    ends = v.get("ends") or {}
    shares = ", ".join(f"{e['train_share_realised']:.2f}" for _, e in sorted(ends.items()))
    status = v["status"]
    if status.startswith("not run"):
        used = status
    else:
        used = f"{v['heldout_count']} of {v['positions']}"
    real = _outcome(doc["task"], v.get("realised"))
    if v.get("realised") is None and not status.startswith("not run"):
        real = v.get("realised_note", "n/a")
    elif v.get("realised") is not None and doc["task"] == "collect":
        real += ", path loss and fading fitted on the held-out readings"
    return [doc["plan"], doc["task"], ", ".join(doc["campaigns"]),
            f"{v['train_share']:g} ({shares})" if shares else f"{v['train_share']:g}", _num(v["radius_m"], "g"), used,
            _num(v["rmse_db"]), _num(v["bias_db"]), _num(v["coverage_95"], ".2f"),
            _outcome(doc["task"], v.get("predicted")), real]


def validation_figure(out_png, plan_json) -> None:
    """Predicted CNR (mean and 95 % interval) and the held-out readings' mean along a drive or visit route.

    x: distance along the route, m (a drive's sub-trajectory midpoints; a visit's sub-route midpoints, its
    stops at the start of their sub-route); y: CNR, dB re 1/W. Written atomically (:func:`commaware.io.save_figure`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    doc = io.read_json(plan_json)
    v = doc.get("validated_on_measurements") or {}
    pts = v.get("points") or []
    fig, ax = plt.subplots(figsize=(7.6, 4.2))
    for kind, style in (("sub-trajectory midpoint", "C0"), ("sub-route midpoint", "C0"), ("stop", "C3")):
        rows = [r for r in pts if r["kind"] == kind and r.get("along_m") is not None]
        if not rows:
            continue
        s = np.array([r["along_m"] for r in rows])
        mu = np.array([r["predicted_db"] for r in rows])
        sd = np.array([r["sd_db"] for r in rows])
        where = "midpoints" if "midpoint" in kind else "stops"
        if kind == "stop":
            ax.errorbar(s, mu, yerr=1.96 * sd, fmt="s", color=style, mfc="none", ms=7, capsize=3,
                        label="predicted at the stops (95 %)")
        else:
            ax.plot(s, mu, "-", color=style, lw=1.5, label=f"predicted at the {where} (training map)")
            ax.fill_between(s, mu - 1.96 * sd, mu + 1.96 * sd, color=style, alpha=0.2, lw=0, label="95 % interval")
        got = [r for r in rows if r["measured_db"] is not None]
        if got:
            ax.plot([r["along_m"] for r in got], [r["measured_db"] for r in got], "o" if kind != "stop" else "D",
                    color="k" if kind != "stop" else "C3", ms=6, zorder=3,
                    label=f"held-out readings near the {where} (mean)")
    if not pts:
        ax.text(0.5, 0.5, v.get("status", "not checked"), ha="center", va="center", transform=ax.transAxes, wrap=True)
    summary = (f"{v.get('heldout_count', 0)} of {v.get('positions', 0)} positions with a held-out reading within "
               f"{_num(v.get('radius_m'), 'g')} m; RMSE {_num(v.get('rmse_db'))} dB, bias {_num(v.get('bias_db'))} dB, "
               f"95 % coverage {_num(v.get('coverage_95'), '.2f')}")
    ax.set_title(f"plan {doc['plan']} ({doc['task']}) on {', '.join(doc['campaigns'])}: predicted vs measured CNR\n"
                 + summary, fontsize=9)
    ax.set_xlabel("distance along the route (m)")
    ax.set_ylabel("CNR (dB re 1/W)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.tight_layout()
    io.save_figure(fig, out_png)
