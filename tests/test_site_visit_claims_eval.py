"""Claim evaluation of ch. 5 on crafted artifacts with known verdicts (issue 12.15)."""

import copy
import math

import pytest

from commaware.site_visit.claims_eval import evaluate_ch5


def _sol(case, length, min_len, final, status="optimal", time_s=0.5, gap=0.0):
    return {"case": case, "length_m": length, "min_length_m": min_len, "poi_length_m": length - final,
            "final_length_m": final, "second_length_m": min_len + 3.0, "theorem7_low_condition": True,
            "theorem6_violations": [], "order": [0, 1, 2], "status": status, "gap": gap, "solve_time_s": time_s,
            "n_lp": 10, "n_nodes": 3, "method": "fast", "max_sub_m": 2.0}


def _online(median, q25, q75, n=20, failed_draws=0, share=0.05):
    q = {"median": share, "q25": share * 0.9, "q75": share * 1.1}
    return {"n_mp_draws": n, "n_draws_evaluated": n, "n_draws_all_lp_optimal": n - failed_draws,
            "saving_total": median / 100, "saving_total_q25": q25 / 100, "saving_total_q75": q75 / 100,
            "saving_total_mean": median / 100, "saving_of_means": median / 100, "comm_share": q,
            "moving_comm_share": {k: v / 10 for k, v in q.items()}, "stop_bits_share": 0.97,
            "mp_draws": [], "field": {}, "n_lp": 100, "n_lp_failed": failed_draws}


def _eq(plain_status="optimal", rel=1e-12):
    rows = [{"instance": 0, "plain_status": plain_status, "fast_status": "optimal", "rel_diff": rel,
             "plain_time_s": 2.0, "plain_gap": 0.0, "theorem6_plain": [], "theorem6_fast": []},
            {"instance": "5.3_high", "plain_status": "optimal", "fast_status": "optimal", "rel_diff": 0.0,
             "plain_time_s": 30.0, "plain_gap": 0.0, "theorem6_plain": [], "theorem6_fast": []},
            {"instance": "5.3_low", "plain_status": "optimal", "fast_status": "optimal", "rel_diff": 0.0,
             "plain_time_s": 4.0, "plain_gap": 0.0, "theorem6_plain": [], "theorem6_fast": []}]
    return {"instances": rows}


def _go(saving_low=0.0, saving_high=0.3, milp_status="optimal"):
    q = {"saving_of_means": [saving_low, saving_high], "q25_saving": [0, 0.2], "q75_saving": [0, 0.4]}
    return {"n_draws": 2, "q_sweep": [10, 600], "sets": {"pioneer3dx": {"q": q}},
            "theorem5": {"t4_violations": 0, "stay_holds": 3, "stay_violations": 0, "move_holds": 4,
                         "move_violations": 0},
            "milp_checks": [{"t4_full": [], "t4_exact": [], "full_j": 5.0, "exact_j": 5.0, "reduced_j": 5.0,
                             "full_status": milp_status, "reduced_status": "optimal"}]}


CALIB = {"alpha_db": 65.0, "min_station_dist_m": 3.0, "objective_m": 1.2, "n_near": 2, "tol_m": 1.0}
L22 = {"violations": 0, "checked": 10, "move_decisions": 4}


def _run(low=None, high=None, onl=None, eq=None, go=None, lemma20=1e-12, l22=L22):
    res = evaluate_ch5(low or _sol("low", 80.0, 80.0, 0.0), high or _sol("high", 94.5, 80.0, 14.0),
                       onl or _online(13.0, 5.0, 20.0), eq or _eq(), go or _go(), CALIB, lemma20, l22, 16)
    return {r["id"]: r for r in res}


def test_all_pass_on_a_crafted_agreeing_run():
    r = _run()
    for cid in ("ch5.lemma20_closed_form", "ch5.theorem4_properties", "ch5.theorem5_conditions",
                "ch5.low_demand_min_length", "ch5.high_demand_longer_than_min", "ch5.theorem6_properties",
                "ch5.go_saves_at_high_demand", "ch5.fast_equals_plain", "ch5.fast_equals_plain_all_optimal",
                "ch5.solve_time_high_target", "ch5.solve_time_low_target"):
        assert r[cid]["status"] == "holds", cid
    for cid in ("ch5.low_demand_length", "ch5.high_demand_deviates", "ch5.online_saving",
                "ch5.online_saving_halfdouble", "ch5.solve_time_high", "ch5.solve_time_low"):
        assert r[cid]["status"] == "reproduced", cid
        assert r[cid]["why"] is None
    assert r["ch5.high_demand_deviates"]["role"] == "calibrates"
    assert r["ch5.online_saving"]["role"] == "validates"
    m = r["ch5.solve_time_high"]["measured"]
    assert m["same_formulation_s"] == 30.0 and "Pyomo + HiGHS" in m["same_formulation"]
    assert r["ch5.solve_time_high"]["solves"] == {"solved": 1, "total": 1}


def test_online_saving_outside_the_iqr_is_not_reproduced_with_a_computed_why():
    r = _run(onl=_online(-0.2, -0.5, 0.1, share=0.031))["ch5.online_saving"]
    assert r["status"] == "not reproduced"
    assert "3.10 %" in r["why"] and "IQR [-0.50, 0.10]" in r["why"] and "65 dB" in r["why"]
    assert r["spread"]["q25"] == pytest.approx(-0.5)


def test_online_saving_with_failed_lps_is_inconclusive():
    r = _run(onl=_online(13.0, 5.0, 20.0, failed_draws=2))["ch5.online_saving"]
    assert r["status"] == "inconclusive"
    assert r["solves"] == {"solved": 18, "total": 20}
    assert "only 18 of 20" in r["why"]


def test_online_saving_without_redraws_is_not_computed():
    onl = _online(13.0, 5.0, 20.0)
    onl["n_mp_draws"] = 0
    r = _run(onl=onl)
    assert r["ch5.online_saving"]["status"] == "not computed"
    assert "n_mp_draws = 0" in r["ch5.online_saving"]["why"]
    assert r["ch5.online_saving_halfdouble"]["status"] == "not computed"


def test_length_claims_fail_when_the_detour_is_off():
    r = _run(high=_sol("high", 86.0, 80.0, 6.0))
    assert r["ch5.high_demand_deviates"]["status"] == "not reproduced"
    assert "6.00 m beyond our minimum" in r["ch5.high_demand_deviates"]["why"]
    assert r["ch5.high_demand_longer_than_min"]["status"] == "holds"
    r = _run(low=_sol("low", 83.3, 80.0, 3.3))
    assert r["ch5.low_demand_length"]["status"] == "not reproduced"
    assert r["ch5.low_demand_min_length"]["status"] == "fails"
    assert "3.30 m beyond the last POI" in r["ch5.low_demand_min_length"]["why"]


def test_a_solve_not_proven_optimal_makes_passing_claims_inconclusive():
    r = _run(high=_sol("high", 94.5, 80.0, 14.0, status="time_limit", gap=1e-3, time_s=600.0))
    assert r["ch5.high_demand_deviates"]["status"] == "inconclusive"
    assert r["ch5.solve_time_high"]["status"] == "not reproduced"
    assert "'time_limit'" in r["ch5.solve_time_high"]["why"]
    assert r["ch5.theorem6_properties"]["status"] == "inconclusive"


def test_plain_milp_not_optimal():
    r = _run(eq=_eq(plain_status="maxTimeLimit", rel=2e-3))
    assert r["ch5.fast_equals_plain"]["status"] == "inconclusive"
    assert r["ch5.fast_equals_plain"]["solves"] == {"solved": 2, "total": 3}
    assert r["ch5.fast_equals_plain_all_optimal"]["status"] == "fails"
    assert "plain maxTimeLimit" in r["ch5.fast_equals_plain_all_optimal"]["why"]


def test_fast_and_plain_disagree_fails():
    r = _run(eq=_eq(rel=1e-3))
    assert r["ch5.fast_equals_plain"]["status"] == "fails"
    assert "rel. diff 0.001" in r["ch5.fast_equals_plain"]["why"]


def test_property_failures():
    r = _run(lemma20=1e-3, l22=dict(L22, violations=2), go=_go(saving_low=0.2, saving_high=0.05))
    assert r["ch5.lemma20_closed_form"]["status"] == "fails"
    assert r["ch5.theorem5_conditions"]["status"] == "fails"
    assert "2 Lemma 22" in r["ch5.theorem5_conditions"]["why"]
    assert r["ch5.go_saves_at_high_demand"]["status"] == "fails"
    r = _run(go=_go(milp_status="maxTimeLimit"))
    assert r["ch5.theorem4_properties"]["status"] == "inconclusive"
    assert r["ch5.theorem4_properties"]["solves"] == {"solved": 1, "total": 2}


def test_timing_beyond_the_dissertation_time_is_not_reproduced():
    r = _run(low=_sol("low", 80.0, 80.0, 0.0, time_s=40.0))
    assert r["ch5.solve_time_low"]["status"] == "not reproduced"
    assert r["ch5.solve_time_low_target"]["status"] == "fails"
    assert not math.isnan(r["ch5.solve_time_low"]["measured"]["time_s"])


def test_why_counts_the_calibration_points_that_reach_both_lengths():
    def pt(a, lo, hi):
        return {"alpha_db": a, "solved": True, "objective_m": max(abs(lo), abs(hi - 14.8)),
                "low": {"excess_m": lo}, "high": {"excess_m": hi}}

    calib = dict(CALIB, tol_m=2.0, grid=[pt(75, 0.0, 3.3), pt(65, 3.3, 10.0), pt(60, 6.6, 14.0)])
    res = evaluate_ch5(_sol("low", 83.3, 80.0, 3.3), _sol("high", 90.0, 80.0, 10.0), _online(0.0, 0.0, 0.0),
                       _eq(), _go(), calib, 1e-12, L22, 16)
    why = {r["id"]: r for r in res}["ch5.high_demand_deviates"]["why"]
    assert "0 of 3 grid points reach both Fig. 5.2 lengths within 2 m" in why
    assert "the high-demand detour is at most 3.30 m (paper 14.8 m)" in why
