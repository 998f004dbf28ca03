"""Evaluation of the ch. 5 claims from the stage's artifacts (already read into dicts).

Pure functions, no file I/O, so that crafted artifacts with a known verdict test them
(issue 12.15). Every claim that rests on solves passes ``n_solved``/``n_total`` (issue 12.9);
every claim that neither holds nor reproduces gets a ``why`` computed from the numbers.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..claims import evaluate, not_computed

__all__ = ["evaluate_ch5", "WORKSPACE_DRAWS"]

# The 5.3 workspace is one simulated channel (workspace_step).
WORKSPACE_DRAWS = 1
LEMMA20_GRID = "T in {10, 100, 300} s x 41 equally spaced Q/B in [0, R_max T]: closed form (5.3)-(5.6) vs the LP (5.2)"


def _ok(status) -> int:
    return int(status == "optimal")


def _plain_5_3(eq: Mapping, case: str) -> Mapping | None:
    return next((r for r in eq.get("instances", []) if r.get("instance") == f"5.3_{case}"), None)


def _calib_text(calib: Mapping | None) -> str:
    if not calib:
        return "no calibration artifact"
    grid = calib.get("grid", [])
    both = [r for r in grid if r.get("solved") and float(r["objective_m"]) <= float(calib["tol_m"])]
    reach = (f"{len(both)} of {len(grid)} grid points reach both Fig. 5.2 lengths within {calib['tol_m']:g} m"
             if grid else "no calibration grid")
    low_ok = [r for r in grid if r.get("solved") and abs(r["low"]["excess_m"]) <= float(calib["tol_m"])]
    if grid and low_ok:
        best_high = max(r["high"]["excess_m"] for r in low_ok)
        reach += (f"; where the low-demand trajectory stays minimal the high-demand detour is at most "
                  f"{best_high:.2f} m (paper 14.8 m)")
    return (f"calibrated alpha_PL,dB = {calib['alpha_db']:g} dB and minimum station distance "
            f"{calib['min_station_dist_m']:g} m (objective {calib['objective_m']:.2f} m, "
            f"{calib['n_near']} grid points within {calib['tol_m']:g} m of the best); {reach}")


def _length_claim(cid: str, rec: Mapping, paper_excess: float, calib: Mapping | None, final_m=None) -> dict:
    tol = 0.5 * float(rec.get("max_sub_m", 2.0))
    measured = {"length_m": rec["length_m"], "min_length_m": rec["min_length_m"], "tol_m": tol,
                "excess_m": rec["length_m"] - rec["min_length_m"]}
    if final_m is not None:
        measured["final_m"] = final_m
    res = evaluate(cid, measured, details={"calibration": _calib_text(calib), "order": rec["order"]},
                   n_draws=WORKSPACE_DRAWS, n_solved=_ok(rec["status"]), n_total=1)
    if res["status"] not in ("reproduced", "holds"):
        res["why"] = " ".join(x for x in [
            f"the trajectory is {rec['length_m']:.2f} m, {measured['excess_m']:.2f} m beyond our minimum "
            f"{rec['min_length_m']:.2f} m, against a paper excess of {paper_excess:.1f} m (tolerance {tol:g} m); "
            f"{_calib_text(calib)}",
            res["why"]] if x)
    return res


def _online_claims(onl: Mapping, calib: Mapping | None) -> list[dict]:
    n_eval = int(onl.get("n_draws_evaluated", 0))
    if int(onl.get("n_mp_draws", 0)) < 1:
        reason = "no multipath redraws were configured (online.n_mp_draws = 0): no spread to decide the rule on"
        return [not_computed("ch5.online_saving", reason), not_computed("ch5.online_saving_halfdouble", reason)]
    cs, ms = onl["comm_share"], onl["moving_comm_share"]
    spread = {"q25": 100 * onl["saving_total_q25"], "q75": 100 * onl["saving_total_q75"],
              "mean": 100 * onl["saving_total_mean"],
              "comm_share_pct": {k: 100 * cs[k] for k in ("median", "q25", "q75")},
              "moving_comm_share_pct": {k: 100 * ms[k] for k in ("median", "q25", "q75")}}
    why = (f"over {onl['n_mp_draws']} multipath redraws the median saving is {100 * onl['saving_total']:.2f} % "
           f"(IQR [{spread['q25']:.2f}, {spread['q75']:.2f}] %); communication is only "
           f"{100 * cs['median']:.2f} % (IQR [{100 * cs['q25']:.2f}, {100 * cs['q75']:.2f}] %) of the offline "
           f"plan's total energy on the true channel, an upper bound of any online saving, and "
           f"{100 * (1 - onl['stop_bits_share']):.2f} % of the bits ({100 * ms['median']:.2f} % of the energy) go "
           f"out on the moving sub-routes, the only part (5.29) can adapt: the stop at the first point of the "
           f"final sub-route sees a single channel value, so online and offline coincide there; "
           f"{_calib_text(calib)}")
    details = {k: v for k, v in onl.items() if k not in ("mp_draws", "saving_draws")}
    solved = int(onl.get("n_draws_all_lp_optimal", n_eval))
    res = [evaluate("ch5.online_saving", 100.0 * onl["saving_total"], spread=spread, details=details,
                    n_draws=onl["n_mp_draws"], n_solved=solved, n_total=n_eval)]
    if res[0]["status"] != "reproduced":
        res[0]["why"] = " ".join(x for x in [why, res[0]["why"]] if x)
    r2 = evaluate("ch5.online_saving_halfdouble", 100.0 * onl["saving_of_means"], spread=spread, details=details,
                  n_draws=onl["n_mp_draws"], n_solved=solved, n_total=n_eval)
    if r2["status"] != "reproduced":
        r2["why"] = " ".join(x for x in [f"the saving of the mean energies is {100 * onl['saving_of_means']:.2f} %; "
                                         + why, r2["why"]] if x)
    return res + [r2]


def _time_claims(case: str, rec: Mapping, eq: Mapping) -> list[dict]:
    plain = _plain_5_3(eq, case)
    measured: dict[str, Any] = {"time_s": rec["solve_time_s"], "gap": rec["gap"], "status": rec["status"]}
    if plain is not None:
        measured.update({"same_formulation_s": plain["plain_time_s"],
                         "same_formulation": f"plain (5.26) in Pyomo + HiGHS, same instance and machine "
                                             f"({plain['plain_status']}, gap {plain['plain_gap']:.2g})",
                         "same_formulation_status": plain["plain_status"]})
    details = {"n_lp": rec["n_lp"], "n_nodes": rec["n_nodes"], "method": rec["method"]}
    out = []
    for cid in (f"ch5.solve_time_{case}", f"ch5.solve_time_{case}_target"):
        r = evaluate(cid, measured, details=details, n_draws=WORKSPACE_DRAWS, n_solved=_ok(rec["status"]), n_total=1)
        if r["status"] not in ("reproduced", "holds"):
            r["why"] = " ".join(x for x in [
                f"the fast path ended '{rec['status']}' with gap {rec['gap']:.2g} after {rec['solve_time_s']:.2f} s "
                f"({rec['n_lp']} LPs, {rec['n_nodes']} nodes) on a shared, loaded machine", r["why"]] if x)
        out.append(r)
    return out


def evaluate_ch5(low: Mapping, high: Mapping, onl: Mapping, eq: Mapping, g: Mapping, calib: Mapping | None,
                 lemma20_worst: float, lemma22: Mapping, n_sweep: int) -> list[dict]:
    """All ch. 5 claim results from the artifacts: the two 5.3 solutions, the online run, the
    plain-vs-fast equivalence run, the Fig. 5.4 aggregate, the calibration, the Lemma 20 grid's
    worst relative difference, the Lemma 22 check and the number of Fig. 5.4 sweep points."""
    res = [evaluate("ch5.lemma20_closed_form", lemma20_worst, details={"grid": LEMMA20_GRID}, n_draws=0)]
    mc = g["milp_checks"]
    t4_bad = int(g["theorem5"]["t4_violations"]) + sum(
        int(bool(c["t4_full"])) + int(bool(c["t4_exact"]))
        + int(abs(c["full_j"] - c["exact_j"]) > 1e-5 * abs(c["exact_j"]))
        + int(abs(c["reduced_j"] - c["exact_j"]) > 1e-5 * abs(c["exact_j"])) for c in mc)
    milp_ok = sum(_ok(c["full_status"]) + _ok(c["reduced_status"]) for c in mc)
    r = evaluate("ch5.theorem4_properties", {"violations": t4_bad, "checked": n_sweep + len(mc)},
                 details={"milp_checks": mc}, n_draws=g["n_draws"],
                 **({"n_solved": milp_ok, "n_total": 2 * len(mc)} if mc else {}))
    if r["status"] not in ("holds",) and t4_bad:
        r["why"] = " ".join(x for x in [f"{t4_bad} violations of Theorem 4 or of the MILP/reduction agreement", r["why"]] if x)
    res.append(r)
    t5 = g["theorem5"]
    viol = t5["stay_violations"] + t5["move_violations"] + lemma22["violations"]
    r = evaluate("ch5.theorem5_conditions", {"violations": viol, "stay_holds": t5["stay_holds"],
                                             "move_holds": t5["move_holds"]},
                 details={"theorem5": t5, "lemma22": lemma22}, n_draws=g["n_draws"])
    if r["status"] != "holds":
        r["why"] = (f"{viol} violations ({t5['stay_violations']} stay, {t5['move_violations']} move, "
                    f"{lemma22['violations']} Lemma 22); {t5['stay_holds']} stay and {t5['move_holds']} move "
                    "conditions held on the sweep")
    res.append(r)
    r = evaluate("ch5.low_demand_min_length",
                 {"excess_m": low["poi_length_m"] - low["min_length_m"], "final_m": low["final_length_m"]},
                 details={"length_m": low["length_m"], "min_length_m": low["min_length_m"],
                          "second_length_m": low["second_length_m"],
                          "theorem7_condition_5_27": low["theorem7_low_condition"]},
                 n_draws=WORKSPACE_DRAWS, n_solved=_ok(low["status"]), n_total=1)
    if r["status"] != "holds":
        r["why"] = " ".join(x for x in [
            f"the low-demand trajectory visits the POIs in {low['poi_length_m'] - low['min_length_m']:.2f} m more "
            f"than the minimum and moves {low['final_length_m']:.2f} m beyond the last POI; (5.27) "
            f"{'holds' if low['theorem7_low_condition'] else 'does not hold'} at this setting; {_calib_text(calib)}",
            r["why"]] if x)
    res.append(r)
    res.append(_length_claim("ch5.low_demand_length", low, 0.0, calib))
    res.append(_length_claim("ch5.high_demand_deviates", high, 94.9 - 80.1, calib, final_m=high["final_length_m"]))
    r = evaluate("ch5.high_demand_longer_than_min",
                 {"high_m": high["length_m"], "min_m": high["min_length_m"], "final_m": high["final_length_m"],
                  "low_m": low["length_m"]},
                 details={"order_low": low["order"], "order_high": high["order"]}, n_draws=WORKSPACE_DRAWS,
                 n_solved=_ok(high["status"]), n_total=1)
    if r["status"] != "holds":
        r["why"] = " ".join(x for x in [
            f"high-demand length {high['length_m']:.2f} m vs minimum {high['min_length_m']:.2f} m, "
            f"{high['final_length_m']:.2f} m beyond the last POI; {_calib_text(calib)}", r["why"]] if x)
    res.append(r)
    rows = eq["instances"]
    viol = len(low["theorem6_violations"]) + len(high["theorem6_violations"]) + sum(
        len(x["theorem6_plain"]) + len(x["theorem6_fast"]) for x in rows)
    n_ok = _ok(low["status"]) + _ok(high["status"]) + sum(_ok(x["plain_status"]) + _ok(x["fast_status"]) for x in rows)
    r = evaluate("ch5.theorem6_properties", {"violations": viol, "checked": 2 + 2 * len(rows)},
                 details={"low": low["theorem6_violations"], "high": high["theorem6_violations"],
                          "sampled": f"the 5.3 low/high instances and {len(rows)} equivalence instances "
                                     "(random POI positions) on the one simulated workspace channel"},
                 n_draws=WORKSPACE_DRAWS, n_solved=n_ok, n_total=2 + 2 * len(rows))
    if r["status"] != "holds" and viol:
        r["why"] = " ".join(x for x in [f"{viol} Theorem 6 violations on the solutions checked", r["why"]] if x)
    res.append(r)
    res += _online_claims(onl, calib)
    name = next(iter(g["sets"]))
    qs = g["sets"][name]["q"]["saving_of_means"]
    r = evaluate("ch5.go_saves_at_high_demand", {"saving_low_q": qs[0], "saving_high_q": qs[-1]},
                 spread={"q25": g["sets"][name]["q"]["q25_saving"][-1], "q75": g["sets"][name]["q"]["q75_saving"][-1]},
                 details={"q_sweep": g["q_sweep"], "saving_of_means": qs}, n_draws=g["n_draws"])
    if r["status"] != "holds":
        r["why"] = (f"saving of the mean energies {qs[0]:.3f} at the lowest and {qs[-1]:.3f} at the highest Q/B "
                    f"({name}, {g['n_draws']} draws)")
    res.append(r)
    for case, rec in (("high", high), ("low", low)):
        res += _time_claims(case, rec, eq)
    both = [x for x in rows if x["plain_status"] == "optimal" and x["fast_status"] == "optimal"]
    diffs = [float(x["rel_diff"]) for x in both]
    meas = {"max_rel_diff": max(diffs) if diffs else math.nan, "n": len(both),
            "plain_optimal": sum(x["plain_status"] == "optimal" for x in rows)}
    det = {"instances": rows, "sampled": f"{len(rows)} instances (random POI positions, or the 5.3 POIs) on the one "
                                         "simulated workspace channel"}
    for cid in ("ch5.fast_equals_plain", "ch5.fast_equals_plain_all_optimal"):
        m = dict(meas, n=len(rows)) if cid.endswith("all_optimal") else meas
        if cid.endswith("all_optimal"):
            all_d = [float(x["rel_diff"]) for x in rows if math.isfinite(float(x["rel_diff"]))]
            m["max_rel_diff"] = max(all_d) if len(all_d) == len(rows) and all_d else math.nan
        r = evaluate(cid, m, details=det, n_draws=WORKSPACE_DRAWS, n_solved=len(both), n_total=len(rows))
        if r["status"] != "holds":
            bad = [f"{x['instance']}: plain {x['plain_status']}, fast {x['fast_status']}, rel. diff {x['rel_diff']:.2g}"
                   for x in rows if x["plain_status"] != "optimal" or x["fast_status"] != "optimal"
                   or not float(x["rel_diff"]) <= 1e-5]
            r["why"] = " ".join(x for x in ["; ".join(bad) or f"max relative difference {m['max_rel_diff']:.3g}",
                                            r["why"]] if x)
        res.append(r)
    return res
