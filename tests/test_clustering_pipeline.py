"""Workflow edge of ch. 6: configuration to parameters, and one tiny planned example end to end."""

import math

import numpy as np
import pytest

from commaware.clustering.pipeline import alpha_pl_db, build_params, plan_case, realise_draw
from commaware.io import read_json, read_npz

SETUP = dict(side_m=1000.0, m_sensors=500, n_pl=4.57, chi2_db=64.0, path_gain_1m_db=0.0, noise_dbw_per_hz=-204.0,
             rate_bits=2.0, p_b_th=1e-6, bandwidth_hz=5e8, t_tot_s=3600.0, varpi=0.1, kappa=[0.77, 10.1, 5.47, 4.24])
NONUNIF = dict(sensing_rate_bps=8e4, means_m=[[250.0, 250.0], [750.0, 250.0], [250.0, 750.0]], sigma_m=125.0)


def test_alpha_from_noise_and_gain():
    assert alpha_pl_db(SETUP) == pytest.approx(204.0 - 10 * math.log10(5e8))
    p = build_params(SETUP, 8e5, chi2_db=32.0)
    assert p.chi2_db == 32.0 and p.motion.kappa3 == 5.47
    with pytest.raises(ValueError, match="kappa"):
        build_params({**SETUP, "kappa": [1.0, 2.0]}, 8e5)


@pytest.mark.parametrize("case", ["uniform", "nonuniform"])
def test_plan_and_draw_roundtrip(tmp_path, case):
    cfg = {"sensing_rate_bps": 8e5 if case == "uniform" else 8e4}
    pj, pn = tmp_path / "plan.json", tmp_path / "plan.npz"
    plan_case(pj, pn, case, SETUP, cfg, NONUNIF, n_grid=24, depth=30, tour_method="sfc_2opt", max_iter=3)
    plan = read_json(pj)
    arr = read_npz(pn)
    assert plan["n_stops"] == arr["stops_m"].shape[0] > 1
    assert plan["ratio"] <= plan["ratio_initial"] <= 1.0
    dj = tmp_path / "draw.json"
    realise_draw(dj, pj, pn, case, 0, 6, SETUP, cfg, NONUNIF, depth=30)
    d = read_json(dj)
    assert sum(d["sensors_per_stop"]) == 500
    assert 0 < d["ratio_no_clustering"] < 1 and d["visit_all_j"] > 0
    # the same seed gives the same draw
    dj2 = tmp_path / "draw2.json"
    realise_draw(dj2, pj, pn, case, 0, 6, SETUP, cfg, NONUNIF, depth=30)
    assert dj.read_bytes() == dj2.read_bytes()


def test_curve_study_records_what_it_sampled(tmp_path):
    # issue 7: the curve checks draw test points, not sensors: n_draws 0, with what was sampled in the details
    from commaware.clustering.pipeline import curve_study

    out = tmp_path / "curve.json"
    curve_study(out, tmp_path / "fig6_2.png", seed=6, depth=30, n_pairs=40, n_uniform=300, fig_level=3, fig_points=9)
    c = read_json(out)
    assert c["n_draws"] == 0 and c["fig_points"] == 9
    assert set(c["sampled"]) == {"locality", "lemma24", "lemma25"}
    assert "300" in c["sampled"]["lemma24"] and str(4 * 40) in c["sampled"]["locality"]
    assert c["lemma25_all_checks"] is True
    assert (tmp_path / "fig6_2.png").stat().st_size > 0


def test_plan_records_solves_same_formulation_and_nmax(tmp_path):
    pj, pn = tmp_path / "plan.json", tmp_path / "plan.npz"
    plan_case(pj, pn, "uniform", SETUP, {"sensing_rate_bps": 8e5}, NONUNIF, n_grid=16, depth=30,
              tour_method="sfc_2opt", max_iter=2)
    p = read_json(pj)
    assert p["solves"]["total"] >= p["initial_info"]["n_max"] - 1 > 0
    assert 0 <= p["solves"]["solved"] <= p["solves"]["total"]
    from commaware.clustering.pipeline import same_formulation_case

    sj = tmp_path / "same.json"
    same_formulation_case(sj, "uniform", SETUP, {"sensing_rate_bps": 8e5}, NONUNIF, n_grid=16, depth=30,
                          tour_method="sfc_2opt", max_iter=2)
    sf = read_json(sj)
    assert sf["wall_s"] > 0 and sf["n_stops"] == p["n_stops"] and sf["solves"]["total"] > 0
    assert sf["ratio"] == pytest.approx(p["ratio"], rel=1e-2)  # the same formulation, other solvers
    nm = p["nmax_check"]
    assert nm["n_max_extended"] == 2 * nm["n_max"] and nm["n_star_extended"] >= nm["n_star"]
    assert nm["final_total_extended_j"] <= nm["final_total_j"] or not nm["matters"]
    assert p["quadrature"]["n_grid_half"] == 8 and p["quadrature"]["error"] >= 0


def test_tour_study_is_deterministic_and_proves_optimality(tmp_path):
    from commaware.clustering.pipeline import tour_study

    outs = []
    for k in range(2):
        c, j, f = tmp_path / f"t{k}.csv", tmp_path / f"t{k}.json", tmp_path / f"t{k}.png"
        tour_study(c, j, f, seed=6, exact_sizes=[7, 14], heuristic_sizes=[20], reps=2, large_sizes=[300])
        outs.append((c.read_bytes(), j.read_bytes()))
    assert outs[0] == outs[1]
    t = read_json(tmp_path / "t0.json")
    assert t["largest_proven"]["n"] == 14 and t["largest_proven"]["n_solved"] == 2
    assert t["proven_statuses"] == {"optimal": 4}
    assert t["largest_proven"]["ratio_min"] >= 1.0  # no tour beats the proven optimum
    lo, hi = t["largest_proven"]["ratio_ci95"]
    assert lo <= t["largest_proven"]["ratio_mean"] <= hi


def test_sweep_point_records_the_time_budget(tmp_path):
    from commaware.clustering.pipeline import sweep_point

    out = tmp_path / "s.json"
    sweep = {"rates_bps": [8e5], "chi2_db": [64.0], "rate_for_chi2_bps": 8e5}
    sweep_point(out, "nonuniform", "rate", 1.6e6, 6, SETUP, sweep, NONUNIF, n_grid=16, depth=30,
                tour_method="sfc_2opt", max_iter=2, n_draws=1)
    s = read_json(out)
    assert s["transmit_share"] == pytest.approx(500 * 1.6e6 / (5e8 * 2.0))
    assert s["motion_budget_s"] == pytest.approx(3600.0 * (1 - s["transmit_share"]))
    d = s["draws"][0]
    # the budget binds the visit-all tour exactly when its unconstrained time exceeds the budget
    assert d["visit_all_time_budget_binds"] == (d["visit_all_free_time_s"] > s["motion_budget_s"])
    assert d["visit_all_motion_j"] > 0 and d["visit_all_motion_status"] == "optimal"


def test_setup_height_gives_a_rectangle():
    p = build_params({**SETUP, "side_m": 40.0, "height_m": 30.0}, 8e5)
    assert (p.workspace.side_m, p.workspace.height_m) == (40.0, 30.0)
    assert p.side_m == 40.0  # S of 6.3.2 is max(S, H) on a rectangle
    assert build_params(SETUP, 8e5).workspace.is_square
