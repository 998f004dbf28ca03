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
