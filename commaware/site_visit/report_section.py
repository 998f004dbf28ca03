"""The report section of the site_visit stage (ch. 5): tables, figures and assumptions, read from the
stage's artifacts with :mod:`commaware.io`."""

from __future__ import annotations

import numpy as np

from ..io import read_json
from .claims_eval import WORKSPACE_DRAWS

__all__ = ["report_step"]


def _calib(calib_json):
    return None if calib_json is None else read_json(calib_json)


def report_step(out_json, claims_json, low_json, high_json, online_json, equivalence_json, speed_json, go_json,
                workspace_json, figures, go=None, channel=None, workspace=None, cases=None, pois_m=None,
                p_b_th=1e-6, bandwidth_hz=1e7, noise_dbm=-104.0, motion_sets=None, max_sub_m=2.0, online=None,
                calib_json=None, **_):
    """The report section of the stage."""
    from ..report import assumption, figure, table, write_section

    low, high, onl = read_json(low_json), read_json(high_json), read_json(online_json)
    cal = _calib(calib_json)
    eq, sp, g, wsj = read_json(equivalence_json), read_json(speed_json), read_json(go_json), read_json(workspace_json)
    tabs = [
        table("5.3 solutions of (5.26) by the exact fast path",
              ["case", "order", "POI length (m)", "final route (m)", "total (m)", "energy (J)", "comm (J)",
               "status", "gap", "time (s)", "LPs", "B&B nodes"],
              [[r["case"], "-".join(str(o) for o in r["order"]), round(r["poi_length_m"], 2),
                round(r["final_length_m"], 2), round(r["length_m"], 2), round(r["energy_j"], 2),
                round(r["comm_energy_j"], 2), r["status"], r["gap"], round(r["solve_time_s"], 3), r["n_lp"],
                r["n_nodes"]] for r in (low, high)]),
        table("Plain (5.26) in Pyomo/HiGHS vs the exact fast path (small instances)",
              ["instance", "Q_i/B", "plain E (J)", "plain time (s)", "plain status", "plain gap", "fast E (J)",
               "fast time (s)", "rel. diff"],
              [[r["instance"], r["q_bits_per_hz"], round(r["plain_energy_j"], 4), round(r["plain_time_s"], 2),
                r["plain_status"], r["plain_gap"], round(r["fast_energy_j"], 4), round(r["fast_time_s"], 3),
                r["rel_diff"]] for r in eq["instances"]]),
        table("Solve times of the fast path on seeded random instances",
              ["instance", "POIs", "Q_i/B", "time (s)", "status", "gap", "LPs", "nodes", "comm share"],
              [[r["instance"], r["n_pois"], r["q_bits_per_hz"], round(r["time_s"], 3), r["status"], r["gap"],
                r["n_lp"], r["n_nodes"], round(r["comm_share"], 3)] for r in sp["instances"]]),
        table("Online adaptation (5.29) on the true channel, high demand (final stop at the first point of the "
              "final sub-route); per-draw medians [q25, q75] over the multipath redraws",
              ["channel", "offline total (J)", "online total (J)", "saving (%)", "comm share of total (%)",
               "moving comm share (%)", "chunks", "LPs (failed)"],
              [["simulated field", round(onl["field"]["offline_comm_j"] + onl["motion_j"], 2),
                round(onl["field"]["online_comm_j"] + onl["motion_j"], 2), round(100 * onl["field"]["saving_total"], 3),
                round(100 * onl["field"]["comm_share"], 3), round(100 * onl["field"]["moving_comm_share"], 3),
                onl["n_chunks"], f"{onl['field']['n_lp']} ({onl['field']['n_lp_failed']})"],
               [f"{onl['n_mp_draws']} multipath redraws (mean energies)", round(onl["offline_total_true_j"], 2),
                round(onl["online_total_true_j"], 2),
                f"median {100 * onl['saving_total']:.3f} [{100 * onl['saving_total_q25']:.3f}, "
                f"{100 * onl['saving_total_q75']:.3f}]; of means {100 * onl['saving_of_means']:.3f}",
                f"{100 * onl['comm_share']['median']:.3f} [{100 * onl['comm_share']['q25']:.3f}, "
                f"{100 * onl['comm_share']['q75']:.3f}]",
                f"{100 * onl['moving_comm_share']['median']:.3f} [{100 * onl['moving_comm_share']['q25']:.3f}, "
                f"{100 * onl['moving_comm_share']['q75']:.3f}]", onl["n_chunks"],
                f"{onl['n_lp']} ({onl['n_lp_failed']})"]]),
    ]
    if cal is not None:
        tabs.append(table(
            f"Calibration of alpha_PL,dB and the minimum station distance on the Fig. 5.2 lengths (objective "
            f"{cal['objective']}; chosen: {cal['alpha_db']:g} dB, {cal['min_station_dist_m']:g} m, objective "
            f"{cal['objective_m']:.2f} m; {cal['n_solved']} of {cal['n_total']} grid points solved at both demands)",
            ["alpha_PL,dB", "min. station dist. (m)", "S_i (m)", "low length (m)", "high length (m)",
             "min. length (m)", "objective (m)", "comm share high", "solved", "chosen"],
            [[r["alpha_db"], r["min_station_dist_m"], [round(float(x), 2) for x in r["best_point_m"]],
              round(r["low"]["length_m"], 2), round(r["high"]["length_m"], 2), round(r["low"]["min_length_m"], 2),
              round(r["objective_m"], 2), round(r["high"]["comm_share"], 4), r["solved"],
              r["alpha_db"] == cal["alpha_db"] and r["min_station_dist_m"] == cal["min_station_dist_m"]]
             for r in cal["grid"]]))
    for name in motion_sets:
        s = g["sets"][name]
        tabs.append(table(f"Fig. 5.4 savings ({name}), {g['n_draws']} draws",
                          ["sweep", "value", "mean energy (J)", "send-at-start (J)", "saving of means"],
                          [["Q/B", x, round(e, 2), round(st, 2), round(v, 4)] for x, e, st, v in
                           zip(go["q_sweep"], s["q"]["mean_energy_j"], s["q"]["mean_stay_j"], s["q"]["saving_of_means"])]
                          + [["T", x, round(e, 2), round(st, 2), round(v, 4)] for x, e, st, v in
                             zip(go["t_sweep"], s["t"]["mean_energy_j"], s["t"]["mean_stay_j"], s["t"]["saving_of_means"])]))
    asm = [
        assumption("POI positions (m)", pois_m, "Not in the text (only a figure); a chain of POIs in the "
                   "50 m x 50 m workspace whose minimum-length trajectory (p_1 first) is "
                   f"{low['min_length_m']:.1f} m, near the dissertation's 80.1 m."),
        assumption("alpha_PL,dB (5.3 workspace)", cal["alpha_db"] if cal else channel["alpha_db"],
                   "Transmit power and path-loss intercept are not given (the CNR at 1 m for the transmit power used). "
                   + (f"Calibrated by the rule site_visit_calibrate on the Fig. 5.2 lengths 80.1 m / 94.9 m (the field "
                      f"is simulated at {cal['alpha_ref_db']:g} dB and shifted exactly): low {cal['low']['length_m']:.2f} m, "
                      f"high {cal['high']['length_m']:.2f} m (min. {cal['low']['min_length_m']:.2f} m), objective "
                      f"{cal['objective_m']:.2f} m; the online saving is not used." if cal else "Not calibrated.")),
        assumption("minimum distance of S_i from the station (m)",
                   cal["min_station_dist_m"] if cal else (workspace or {}).get("min_station_dist_m", 1.0),
                   "Not given. " + ("Calibrated jointly with alpha_PL,dB (same rule)." if cal else "")),
        assumption("alpha_PL,dB (Fig. 5.4 line)", go["alpha_db"], "Not given; at 400 m the path-loss CNR is "
                   f"{go['alpha_db'] - 44 * np.log10(400):.1f} dB so that sending at the start costs about as much "
                   "as a 100 m move at the largest Q/B."),
        assumption("target BER p_b,th", p_b_th, "Not given in 5.3; the value used in 6.6."),
        assumption("Q_1 (bits on board at p_1)", 0, "Not given; the robot starts empty."),
        assumption("sub-route length (m)", max_sub_m, "The speed target asks for sub-routes no longer than 2 m."),
        assumption("predicted channel of a sub-route", "E{1/Upsilon} at its midpoint (grid cell)",
                   "The text treats each sub-route as stationary."),
        assumption("S_i", cal["best_point_m"] if cal else wsj["best_point_m"],
                   "The grid point of best predicted channel, at least the minimum station distance from the station."),
        assumption("noise power / bandwidth", [noise_dbm, bandwidth_hz], "Folded into alpha_PL (CNR per unit "
                   "transmit power); bits are normalised by B throughout (Q/B in bits/Hz)."),
        assumption("channel fit", "Lemma 1 on 5 % of a 0.5 m grid", f"fitted {wsj['fitted_params']}"),
        assumption("V_1 and constraint 4 of (5.26)", "V_1 = Q_1; constraint 4 per final route (i, j)",
                   "Implied by the text; needed for a well-posed MILP."),
        assumption("online chunks / levels", {"chunk_m": onl["chunk_m"], **(online or {})},
                   "A moving sub-route of length l has round(l / grid step) chunks: the simulated multipath is "
                   "uncorrelated between grid cells and constant within one, so a cell is the length over which the "
                   "channel is constant (Delta l of 5.2.2). The final stop is held at the first point of the final "
                   "sub-route (footnote of 5.1): one chunk, one channel value, no motion. Constraint 5 of (5.30) "
                   "read as Q_rem - R^n_r (T_rem - T_j) <= Q_j; a (5.29) LP that does not end optimal keeps the "
                   f"offline share and is counted ({onl['n_lp_failed']} of {onl['n_lp']})."),
        assumption("second motion set (Fig. 5.4)", motion_sets, "The text uses two sets from [86] without "
                   "values; the second uses the linear part of the ch. 4 parameters."),
        assumption("Fig. 5.4 prediction", "Lemma 2 with the true channel parameters, 5 % samples on the line",
                   "Along a line the 5 % samples are too few to fit Lemma 1."),
        assumption("solver choice", "Pyomo (appsi HiGHS) for the MILPs; highspy directly for the fixed-order LPs",
                   "Building a Pyomo model per LP costs 20-50 ms, the highspy solve ~1 ms."),
    ]
    solved = (f"solves: low {low['status']} (gap {low['gap']:.2g}), high {high['status']} (gap {high['gap']:.2g}); "
              f"{int(low['status'] == 'optimal') + int(high['status'] == 'optimal')} of 2 proven optimal")
    at = (f" At the calibrated alpha_PL,dB = {cal['alpha_db']:g} dB, minimum station distance "
          f"{cal['min_station_dist_m']:g} m." if cal else "")
    figs = [figure(figures["fig52"], "Fig. 5.2: optimal trajectories of (5.26) at low (left) and high (right) "
                   f"demand over the predicted channel map ({solved}).{at}", WORKSPACE_DRAWS),
            figure(figures["fig53"], "Fig. 5.3: average spectral efficiency and stop times along the trajectories; "
                   f"dashed lines mark the POIs ({solved}).", WORKSPACE_DRAWS),
            figure(figures["fig54"], "Fig. 5.4: energy of the optimal (5.1) versus sending everything at the start, "
                   "averaged over channel draws.", g["n_draws"])]
    write_section(out_json, "site_visit", "Chapter 5 — co-optimisation with trajectory planning", 5,
                  intro="The site-visiting MILP (5.26) is solved exactly by a decomposition: Theorems 4/6 fix the "
                        "motion times, and for a fixed visiting order and final stop the rest is an LP (solved with "
                        "HiGHS); a branch and bound over orders with Lagrangian/Held-Karp lower bounds proves "
                        "optimality. The plain (5.26) in Pyomo/HiGHS is solved on small instances for comparison.",
                  figures=figs, tables=tabs, assumptions=asm)
