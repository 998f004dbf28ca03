"""Workflow edge of the plans stage: one function per step (files in, files out).

``run_plan`` reads the channel stage's artifacts of the campaigns a plan names
(``results/channel/fit/<c>.json``, ``results/channel/predict/<c>.npz``, the campaign
metadata and, for simulated campaigns, ``results/channel/truth/<c>.npz``), builds the
:class:`~commaware.channel.maps.ChannelMap` of each end (CNR converted to 1/W once, there),
calls the chapter's planner and writes ``plan.json``, a CSV a robot could execute (the planner's
``table()``: one documented column set per task, ``RELAY_COLUMNS``, ``DRIVE_COLUMNS``,
``VISIT_COLUMNS``, ``COLLECT_COLUMNS``) and a figure of the plan on the predicted map.
``summarise`` writes the report section.

A plan on a simulated campaign is re-evaluated on the true field (``realised_on_true_field``); a plan on a
measured one is re-made on the campaign's readings without one blocked fold, fold after fold, and checked
against each fold's held-out readings (``validated_on_measurements``, :mod:`.validate`); both re-evaluations go
through :mod:`.realise`.

Every ``plan.json`` copies the fit checks of each map it uses (``map_diagnostics``: per end, the
campaign, link, fit method, trust and flags of :mod:`commaware.channel.diagnostics`) and says in
``trust`` whether any of them is flagged (:func:`plan_trust`).
"""

from __future__ import annotations

import dataclasses
import logging
from typing import Any, Mapping, Sequence

import numpy as np

from .. import io
from ..channel.maps import ChannelMap, load_map
from .config import CHAPTER_OF_TASK, plan_campaigns, plan_ends
from .realise import drive_realised, visit_realised
from .validate import validate_plan, validation_settings

log = logging.getLogger(__name__)

__all__ = ["run_plan", "summarise", "build_maps", "plan_trust"]

_A = np.log(10.0) / 10.0


def build_maps(name: str, spec: Mapping[str, Any], inputs: Mapping[str, Mapping[str, str]],
               predictor: str) -> dict[str, ChannelMap]:
    """The map of each end of plan ``name`` (key -> map), with the plan's ``assume`` overrides."""
    assume = spec.get("assume", {}) or {}
    out = {}
    for key, campaign, tx_id in plan_ends(spec):
        files = inputs[campaign]
        try:
            out[key] = load_map(files["fit"], files["npz"], files["meta"], tx_id, predictor,
                                tx_power_dbm=assume.get("tx_power_dbm"), noise_dbm=assume.get("noise_dbm"),
                                fit_method="lemma1" if spec["task"] == "collect" else "auto")
        except ValueError as exc:
            raise ValueError(f"plan {name!r}: key '{key}.tx_id': {exc}") from exc
    return out


def plan_trust(maps: Mapping[str, ChannelMap]) -> str:
    """Whether a plan's maps can be trusted: ``"flagged: <codes>"`` (the flag codes of every map, in order of
    the ends) if any map's fit is flagged, else ``"not checked"`` if any map's fit was not checked, else ``"ok"``."""
    codes = [f.code for _, m in sorted(maps.items()) for f in (m.fit_flags or ())]
    if codes:
        return f"flagged: {', '.join(dict.fromkeys(codes))}"
    if any(m.fit_flags is None for m in maps.values()):
        return "not checked"
    return "ok"


def _truth_map(files: Mapping[str, str], m: ChannelMap) -> ChannelMap | None:
    if not files.get("truth"):
        return None
    z = io.read_npz(files["truth"])
    t = ChannelMap.from_db(z["x_m"], z["y_m"], z["total_db"], np.zeros_like(z["total_db"]), z["q_b"],
                           dataclasses.replace(m.params, alpha_db=m.params.alpha_db - 30.0), unit="1/mW",
                           campaign=m.campaign, tx_id=m.tx_id, predictor="truth")
    return t


# ----------------------------------------------------------------------------- tasks
def _relay(name, spec, maps, truth):
    from ..router.plan import (DEFAULT_M, DEFAULT_MIN_SPACING_M, DEFAULT_N_STARTS, DEFAULT_SEARCH, DEFAULT_SEED,
                               DEFAULT_WINDOW_M, plan_relay)

    kw = dict(tx_power_dbm=spec.get("tx_power_dbm"), M=int(spec.get("M", DEFAULT_M)),
              window_m=float(spec.get("window_m", DEFAULT_WINDOW_M)),
              min_spacing_m=spec.get("min_spacing_m", DEFAULT_MIN_SPACING_M), what=f"plan {name!r}")
    plan = plan_relay(maps["tx"], maps["rx"], int(spec.get("n_routers", 1)), search=spec.get("search", DEFAULT_SEARCH),
                      n_starts=spec.get("n_starts", DEFAULT_N_STARTS), seed=spec.get("seed", DEFAULT_SEED), **kw)
    res = plan.as_dict()
    csv = plan.table()
    metrics = {"ber_plan": plan.ber, "ber_straight_line": plan.ber_straight, "ber_best_cell": plan.ber_global,
               "ber_bound": plan.ber_bound}
    baselines = {"straight line (path-loss-only placement)": {"ber": plan.ber_straight}}
    if plan.search == "global":  # the online method of 3.3.3 on the same map, for comparison
        win = plan_relay(maps["tx"], maps["rx"], int(spec.get("n_routers", 1)), search="window", **kw)
        baselines["window search (3.3.3, online)"] = {"ber": win.ber, "status": win.status}
    return res, csv, plan.status, plan.gap, metrics, baselines, plan.defaults, None, plan


def _motion(spec, default):
    return dataclasses.replace(default, **{k: float(v) for k, v in (spec.get("motion") or {}).items()})


def _drive(name, spec, maps, truth):
    from ..fixed_path.plan import DEFAULT_P_B_TH, DEFAULT_SEGMENT_M, PIONEER_MOTION, plan_drive

    plan = plan_drive(maps["tx"], spec["path_m"], float(spec["q_bits_per_hz"]), float(spec["t_tot_s"]),
                      motion=_motion(spec, PIONEER_MOTION), p_b_th=float(spec.get("p_b_th", DEFAULT_P_B_TH)),
                      segment_m=float(spec.get("segment_m", DEFAULT_SEGMENT_M)), what=f"plan {name!r}")
    sched = plan.schedule()
    res = {"n_sub_trajectories": int(plan.problem.n), "length_m": plan.problem.length_m,
           "schedule": {k: np.asarray(v).tolist() for k, v in sched.items()}, "method": plan.solution.method}
    baselines = {"no planning (4.3)": plan.energies(plan.no_planning),
                 "separate optimization (4.3)": plan.energies(plan.separate)}
    realised = None
    if truth.get("tx") is not None:
        tm = truth["tx"]
        e_true = np.array([float(np.mean(1.0 / np.exp(_A * tm.sample(a + ((np.arange(8) + 0.5) / 8)[:, None] * (b - a))[0])))
                           for a, b in zip(plan.starts_m, plan.ends_m)])
        realised = drive_realised(plan, e_true, "realised on the true field")
    return res, plan.table(), plan.status, plan.gap, plan.energies(), baselines, plan.defaults, realised, plan


def _visit(name, spec, maps, truth):
    from ..site_visit.plan import (DEFAULT_MAX_SUB_M, DEFAULT_MIN_STATION_DIST_M, DEFAULT_P_B_TH, DEFAULT_RATES,
                                   PIONEER_LINEAR, plan_visit)

    plan = plan_visit(maps["tx"], spec["start_m"], spec.get("pois_m", []), spec["q_bits_per_hz"],
                      float(spec["t_tot_s"]), q_start_bits_per_hz=float(spec.get("q_start_bits_per_hz", 0.0)),
                      rates=tuple(spec.get("rates", DEFAULT_RATES)), p_b_th=float(spec.get("p_b_th", DEFAULT_P_B_TH)),
                      motion=_motion(spec, PIONEER_LINEAR), max_sub_m=float(spec.get("max_sub_m", DEFAULT_MAX_SUB_M)),
                      min_station_dist_m=float(spec.get("min_station_dist_m", DEFAULT_MIN_STATION_DIST_M)),
                      what=f"plan {name!r}")
    res = plan.as_dict()
    res.pop("solve_time_s")  # wall time: not in result files (determinism)
    res.pop("baseline")
    res["route"] = {k: np.asarray(v).tolist() for k, v in plan.route.items()}
    energies = {"comm_j": plan.comm_energy_j, "motion_j": plan.motion_energy_j, "total_j": plan.energy_j}
    baselines = {}
    if plan.baseline:
        b = plan.baseline
        baselines[b["name"]] = {"comm_j": b["comm_energy_j"], "motion_j": b["motion_energy_j"], "total_j": b["energy_j"]}
    realised = None
    if truth.get("tx") is not None:
        r = plan.route
        mid = np.column_stack([0.5 * (r["x0_m"] + r["x1_m"]), 0.5 * (r["y0_m"] + r["y1_m"])])
        realised = visit_realised(plan, 1.0 / np.exp(_A * truth["tx"].sample(mid)[0]))
    return res, plan.table(), plan.status, plan.gap, energies, baselines, plan.defaults, realised, plan


def _collect(name, spec, maps, truth):
    from ..clustering.plan import DEFAULTS_6_6, plan_collect, sensor_layout

    m = maps["tx"]
    ext = spec.get("extent_m") or list(m.extent_m)
    if "sensors_m" in spec:
        sensors = np.asarray(spec["sensors_m"], dtype=float).reshape(-1, 2)
        layout = "given"
    else:
        lay = spec["layout"]
        sensors = sensor_layout(ext, int(lay["m_sensors"]), int(lay.get("seed", 0)), lay.get("kind", "uniform"),
                                lay.get("means_m"), lay.get("sigma_m"), what=f"plan {name!r}: key 'layout'")
        layout = lay.get("kind", "uniform")
    kw = {k: spec[k] for k in DEFAULTS_6_6 if k in spec}
    plan = plan_collect(m, sensors, extent_m=ext, what=f"plan {name!r}", **kw)
    p = plan.plan
    res = {"layout": layout, "n_sensors": int(sensors.shape[0]), "stops_m": p.stops_m.tolist(),
           "leg_times_s": p.times_s.tolist(), "tour_length_m": p.tour_length_m, "n_stops": p.n_stops,
           "initial_n_stops": plan.initial.n_stops, "algorithm2_iterations": int(p.info.get("iterations", 0)),
           "refined_single_stop_6_21": plan.refined_single_stop, "stops_outside_extent": plan.stops_outside_extent,
           "sensors_m": sensors.tolist()}
    csv = plan.table()
    baselines = {"no clustering (centre of W, 6.4)": plan.energies(plan.no_clustering),
                 "visit every sensor (Figs 6.6-6.7)": plan.energies(plan.visit_all),
                 "Algorithm 1 only": plan.energies(plan.initial)}
    return res, csv, plan.status, None, plan.energies(), baselines, plan.defaults, None, plan


_TASK_FN = {"relay": _relay, "drive": _drive, "visit": _visit, "collect": _collect}


# ----------------------------------------------------------------------------- figure
def _figure(path, name, spec, maps, res, table) -> None:
    """The plan on the predicted map; ``table`` is the plan's CSV (what the robot executes). Each colour
    scale has its own colour bar axis beside the map (the map's, then the drive's rate)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    m = maps["tx"]
    fig, ax = plt.subplots(figsize=(7.6, 5.0))
    bars = make_axes_locatable(ax)
    x0, x1, y0, y1 = m.extent_m
    im = ax.imshow(m.mean_db, origin="lower", extent=(x0, x1, y0, y1), cmap="viridis", aspect="equal")
    fig.colorbar(im, cax=bars.append_axes("right", size="4%", pad=0.1),
                 label=f"predicted mean CNR of {m.tx_id}\n(dB re 1/W, {m.predictor})")
    ax.plot(*m.tx_m, "r*", ms=14, label=f"{m.tx_id} (station)")
    task = spec["task"]
    if task == "relay":
        ax.plot(*maps["rx"].tx_m, "m*", ms=14, label=f"{maps['rx'].tx_id}")
        st = np.asarray(res["straight_line_m"])
        rt = np.asarray(res["routers_m"])
        ax.plot(st[:, 0], st[:, 1], "wx", ms=9, label="straight line")
        ax.plot(rt[:, 0], rt[:, 1], "wo", mec="k", ms=9, label="routers (plan)")
    elif task == "drive":
        s = res["schedule"]
        xs = np.r_[s["x0_m"][0], s["x1_m"]]
        ys = np.r_[s["y0_m"][0], s["y1_m"]]
        ax.plot(xs, ys, "w-", lw=2, label="path")
        sc = ax.scatter(0.5 * (np.asarray(s["x0_m"]) + s["x1_m"]), 0.5 * (np.asarray(s["y0_m"]) + s["y1_m"]),
                        c=s["rate_bits_per_s_hz"], cmap="autumn", s=30, zorder=3, label="rate (bits/s/Hz)")
        stops = table[table["action"] == "stop"]
        if len(stops):
            ax.plot(stops["x0_m"], stops["y0_m"], "ms", mfc="none", ms=12, mew=2, zorder=4, label="stop")
        # its own axis, right of the map's bar and clear of that bar's two-line label
        fig.colorbar(sc, cax=bars.append_axes("right", size="4%", pad=0.95), label="rate R_i (bits/s/Hz)")
    elif task == "visit":
        moves = table[table["action"] == "move"]  # the legs driven (not the final sub-route, reached only)
        for a, b, c, d in zip(moves["x0_m"], moves["y0_m"], moves["x1_m"], moves["y1_m"]):
            ax.plot([a, c], [b, d], "w-", lw=2)
        pois = np.asarray(spec.get("pois_m", []), dtype=float).reshape(-1, 2)
        ax.plot(*np.asarray(spec["start_m"], dtype=float), "ws", ms=9, label="start")
        if pois.size:
            ax.plot(pois[:, 0], pois[:, 1], "wo", mec="k", ms=8, label="POIs")
        ax.plot(*res["station_point_m"], "c^", ms=10, label="S (best predicted cell)")
        sp = np.asarray(res["stop_points_m"]).reshape(-1, 2)
        if sp.size:
            ax.plot(sp[:, 0], sp[:, 1], "rs", mfc="none", ms=12, mew=2, label="stops")
    elif task == "collect":
        sn = np.asarray(res["sensors_m"])
        ax.plot(sn[:, 0], sn[:, 1], "w.", ms=4, label="sensors")
        sp = np.asarray(res["stops_m"])
        loop = np.vstack([sp, sp[:1]])
        ax.plot(loop[:, 0], loop[:, 1], "r-o", ms=7, label="stops / tour")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"plan {name} ({task}) on {m.campaign}", fontsize=10)
    # below the map, so that it hides no marker of the plan (a station in a corner, a stop)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=5, facecolor="0.45",
              edgecolor="none", framealpha=1.0, labelcolor="white")  # grey: the white markers show
    fig.tight_layout()
    io.save_figure(fig, path)


# ----------------------------------------------------------------------------- steps
def run_plan(out_json, out_csv, out_fig, plan: str, spec: Mapping[str, Any],
             inputs: Mapping[str, Mapping[str, str]], predictor: str = "prob_plsh",
             validation: Mapping[str, Any] | None = None, max_samples: int | None = None) -> None:
    """Run one plan and write ``plan.json``, the CSV and the figure (all atomically, all or none).

    ``inputs``: campaign -> {"fit", "npz", "meta", "truth" (simulated), "csv" (the readings)}. On a measured
    campaign the plan is also re-made without each blocked fold of its readings and checked against that fold
    (``validated_on_measurements``, :mod:`.validate`; ``online: true``: also executed on the revealed channel and re-planned, :mod:`.online`; ``validation``: the stage's ``plans.validation``,
    ``max_samples``: the channel stage's ``channel.predict.max_samples``)."""
    from .online import check_online, online_block

    task = spec["task"]
    settings = validation_settings(plan, validation, spec)
    check_online(plan, spec, inputs)
    maps = build_maps(plan, spec, inputs, predictor)
    truth = {k: _truth_map(inputs[c], maps[k]) for k, c, _ in plan_ends(spec)}
    res, csv, status, gap, energies, baselines, defaults, realised, obj = _TASK_FN[task](plan, spec, maps, truth)
    online = online_block(plan, spec, maps, truth, inputs, obj)  # None unless the plan is online (drive, visit)
    validated = None
    if all(t is None for t in truth.values()):  # measured: check the plan against held-out readings
        validated = validate_plan(plan, spec, maps, inputs, settings, predictor, max_samples,
                                  build=lambda inp: build_maps(plan, spec, inp, predictor),
                                  plan_on=lambda m: _TASK_FN[task](plan, spec, m, {})[-1])
    log.info("plan %s (%s): status %s, gap %s, %s", plan, task, status, gap, energies)
    trust = plan_trust(maps)
    if trust != "ok":
        log.warning("plan %s: its map is %s (see map_diagnostics in plan.json)", plan, trust)
    doc = {"plan": plan, "task": task, "chapter": CHAPTER_OF_TASK[task], "description": spec.get("description", ""),
           "campaigns": plan_campaigns(spec), "inputs": dict(spec), "maps": {k: m.describe() for k, m in maps.items()},
           "trust": trust, "map_diagnostics": {k: m.fit_checks() for k, m in sorted(maps.items())},
           "defaults_used": defaults, "status": status, "gap": gap, "energies": energies, "baselines": baselines,
           "realised_on_true_field": realised, "realised_note": _realised_note(task, truth, realised),
           "validated_on_measurements": validated, "online": online, "plan_result": res}
    # everything is computed before the first write; the three writes are atomic each
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        tmp_fig = f"{tmp}/fig.png"
        _figure(tmp_fig, plan, spec, maps, res, csv)
        io.write_csv(out_csv, csv)
        import shutil

        with io.atomic_path(out_fig) as dst:
            shutil.copyfile(tmp_fig, dst)
    io.write_json(out_json, doc)


def _realised_note(task, truth, realised) -> str:
    if realised is not None:
        return "the plan's schedule re-evaluated with the true CNR (results/channel/truth/) in place of the prediction"
    if not any(t is not None for t in truth.values()):
        return ("measured campaign: no true field to evaluate on (see validated_on_measurements: the plan re-made "
                "without each blocked fold of the readings and checked against that fold's readings)")
    if task == "relay":
        return "not evaluated: a relay needs both ends' true fields, and a simulated campaign has one transmitter"
    return "not evaluated: the sensors' links of ch. 6 are not mapped by the campaign (only its fitted parameters are used)"


def _metric(doc) -> tuple[str, str]:
    if doc["task"] == "relay":
        e = doc["energies"]
        base = f"straight line: BER {e['ber_straight_line']:.3g}"
        win = doc["baselines"].get("window search (3.3.3, online)")
        if win:
            base += f"; window search (3.3.3): BER {win['ber']:.3g}"
        return f"BER {e['ber_plan']:.3g} (bound {e['ber_bound']:.3g})", base
    tot = doc["energies"]["total_j"]
    base = "; ".join(f"{k}: {v['total_j']:.4g} J" for k, v in doc["baselines"].items())
    return (f"{tot:.4g} J (comm {doc['energies']['comm_j']:.4g} J, motion {doc['energies']['motion_j']:.4g} J)", base)


def summarise(out_section, plan_jsons: Sequence[str], figures: Sequence[str], skipped: Sequence[str] = (),
              validation_figures: Sequence[str] = ()) -> None:
    """The report section "Plans on measured maps": one figure and one table row per plan, the table of the
    plans checked against held-out readings and their figures (``validation_figures``: ``validation.png`` beside
    a drive or visit plan's ``plan.json``)."""
    from pathlib import Path

    from ..channel.diagnostics import N_PL_MAX, N_PL_MIN
    from ..report import assumption, figure, table, write_section
    from .validate_report import VALIDATION_COLUMNS, VALIDATION_TABLE_CAPTION, validation_row
    from .online import online_cell

    rows, figs, assumptions, flag_table, val_rows, val_figs = [], [], [], [], [], []
    val_fig_of = {Path(f).parent: f for f in validation_figures}
    for path, fig in zip(plan_jsons, figures, strict=True):
        doc = io.read_json(path)
        val_rows += [r for r in [validation_row(doc)] if r is not None]
        if Path(path).parent in val_fig_of:
            v = doc["validated_on_measurements"]
            val_figs.append(figure(val_fig_of[Path(path).parent], f"Plan {doc['plan']} ({doc['task']}) re-made on "
                                   f"the readings of {', '.join(doc['campaigns'])} without one blocked fold, for each "
                                   f"of {v['folds_checked']} folds: the predicted CNR (95 % interval) at every "
                                   f"held-out reading within {v['radius_m']:g} m of the route, and the reading "
                                   f"({v['status']}; {v['heldout_count']} readings).", 0))
        trust = doc.get("trust", "not checked")
        flag_table += _map_flag_rows(doc)
        plan_metric, base_metric = _metric(doc)
        real = doc.get("realised_on_true_field")
        real_txt = "" if not real else "; ".join(f"{k}: {v['total_j']:.4g} J" for k, v in real.items())
        gap = doc["gap"]
        rows.append([doc["plan"], doc["task"], ", ".join(doc["campaigns"]), trust, doc["status"],
                     "n/a" if gap is None else f"{gap:.2g}", plan_metric, base_metric, real_txt or "n/a",
                     online_cell(doc)])
        warn = "" if trust == "ok" else f" Map fit {trust} (see the table of map fit flags)."
        figs.append(figure(fig, f"Plan {doc['plan']} ({doc['task']}, ch. "
                                f"{ {'relay': 3, 'drive': 4, 'visit': 5, 'collect': 6}[doc['task']] }) on "
                                f"{', '.join(doc['campaigns'])}: {doc['description']}{warn}", 0))
        assumptions.append(assumption(f"{doc['plan']}: defaults", doc["defaults_used"],
                                      "library defaults (the dissertation's values where it gives them, "
                                      "see the chapter's plan module) unless the plan's config sets them"))
    intro = ("Each plan reads the channel stage's fit and predicted map of its campaign(s) (CNR converted once "
             "from 1/mW to 1/W) and runs that chapter's planner: relay (ch. 3, (3.37): the best cell of the map "
             "for one router, a search over the whole map with a lower bound on the BER for several, or the "
             "window search of 3.3.3), drive (ch. 4, (4.2)), visit (ch. 5, (5.26): the exact fast path for few "
             "POIs, a local search over visiting orders with a certified lower bound for many, (5.1) without POIs), "
             "collect (ch. 6, Algorithms 1-2). Energies are predicted; for simulated campaigns the schedule "
             "is also evaluated on the true field. A plan marked online is also executed on the channel revealed "
             "along its way (the true field, or the campaign's readings near the robot, else the prediction): as "
             "planned (offline), re-planned as the map is conditioned on what the robot measured (online: (4.2) "
             "re-solved per sub-trajectory with Lemma 18's stop, or the fixed-order LP of (5.26) per POI with "
             "(5.29) per chunk), and planned knowing that channel in advance (hindsight, a lower bound).")
    flagged = [r[0] for r in rows if str(r[3]).startswith("flagged")]
    intro += (" Each plan also carries the fit checks of its maps (map_diagnostics in plan.json; "
              "commaware.channel.diagnostics): "
              + (f"built on a flagged map: {', '.join(flagged)}." if flagged else "no plan is built on a flagged map."))
    if val_rows:
        intro += (" A plan on a measured campaign is also checked against the campaign's own readings: cut into "
                  "spatially blocked folds, each held out in turn, the plan re-made on a map built from the other "
                  "folds and that map's predicted CNR compared with the held-out readings near what the plan uses, "
                  "pooled over the folds (table of plans checked against held-out readings).")
    if skipped:
        intro += f" Skipped (real datasets absent): {', '.join(skipped)}."
    write_section(out_section, "plans", "Plans on measured maps", 7, intro, figs + val_figs,
                  [table("Plans: whether the fit of their map(s) is trusted (map fit: ok, or flagged with the flag "
                         "codes), solver status, gap and energy against the chapter's baselines",
                         ["plan", "task", "campaigns", "map fit", "status", "gap", "plan", "baselines",
                          "realised (true field)", "online: offline / online / hindsight (revealed channel)"], rows),
                   table("Map fit flags per plan: the checks of the fit each map's parameters come from (n_PL in "
                         f"[{N_PL_MIN:g}, {N_PL_MAX:g}], n_PL identified by the samples' distances, β between the "
                         "sample spacing and extent, ξ² and ρ² plausible), copied from "
                         "results/channel/fit/<campaign>.json",
                         ["plan", "end", "campaign", "link", "fit", "severity", "flag", "value", "plausible range",
                          "meaning"], flag_table)]
                  + ([table(VALIDATION_TABLE_CAPTION, VALIDATION_COLUMNS, val_rows)] if val_rows else []), assumptions)


def _map_flag_rows(doc: Mapping[str, Any]) -> list[list[Any]]:
    """Rows of the report's map-fit-flag table for one plan.json: one per flag, or one saying "no flags"
    (or "not checked") per map."""
    from ..channel.diagnostics import flag_rows

    rows = []
    for end, d in sorted((doc.get("map_diagnostics") or {}).items()):
        head = [doc["plan"], end, d.get("campaign", ""), d.get("tx_id", ""), d.get("fit_method", "")]
        rows += [head + r for r in flag_rows(d.get("fit_flags"))]
    return rows
