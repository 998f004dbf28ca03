"""Tests of the 4.3 scenario (channel along the path, energies on the true channel) and of one
pipeline draw end to end on a small set-up."""

import json
import math

import numpy as np
import pytest

from commaware.claims import MET, REGISTRY
from commaware.fixed_path.calibration import calibrate, sweep_draw
from commaware.fixed_path.coopt import FixedPathProblem, no_planning
from commaware.fixed_path.kkt import solve_coopt_kkt
from commaware.fixed_path.pipeline import aggregate_claims, build_setup, make_figures, solve_draw, write_report_section
from commaware.fixed_path.scenario import PathSetup, online_stop_chunks, predict_segments, realized_energy, simulate_path_channel
from commaware.motion import MotionParams

MOTION = dict(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=6.0)
PARAMS = dict(
    seed=5,
    path=dict(length_m=60.0, segment_m=10.0, step_m=1.0, station_xy_m=[30.0, -200.0]),
    channel=dict(alpha_db=101.2, n_pl=4.4, xi_db=2.6, beta_m=22.6, k_ric=3.9),
    noise_dbm=-80.0, sample_fraction=0.2, predictor="prob_plsh", fit="reml", p_b_th=1e-6, motion=MOTION,
    cases=dict(default=dict(q_bits_per_hz=60.0, t_tot_s=30.0), heavy=dict(q_bits_per_hz=300.0, t_tot_s=50.0),
               light=dict(q_bits_per_hz=3.0, t_tot_s=50.0)),
    sensing=dict(poi_m=[20.0, 40.0], q0_bits_per_hz=20.0, poi_bits_per_hz=[20.0, 20.0], t_tot_s=30.0),
    dp=dict(n_values=5, n_units=4, n_random=3),
    alpha_offsets_db=[-10.0, 0.0],
)


# the small set-up (60 m path, 1 draw) cannot reach 154 s: the calibrating time does not reproduce, the
# calibrating speed is calibrated, the headline numbers (a single draw's band is a point) do not reproduce;
# every property holds
EXPECTED_STATUS = {
    "ch4.coopt_beats_no_planning": "holds", "ch4.coopt_beats_separate": "holds", "ch4.online_beats_offline": "holds",
    "ch4.corollary1_speed": "holds", "ch4.lemma12_general_equals_42": "holds", "ch4.lemma16_closed_form": "holds",
    "ch4.lemma16_heavy": "not reproduced", "ch4.lemma17_light": "calibrated", "ch4.lemma18_matches_dp": "holds",
    "ch4.online_saving": "not reproduced", "ch4.ratio_no_planning": "not reproduced",
    "ch4.ratio_separate": "not reproduced",
    "ch4.theorem2_monotone": "holds", "ch4.theorem2_single_stop": "holds", "ch4.theorem3_properties": "holds",
}
REMOVED = ("ch4.lemma16_heavy_band10", "ch4.ratio_no_planning_total", "ch4.ratio_separate_total",
           "ch4.online_saving_total")


def small_setup(**kw):
    return build_setup(PARAMS["path"], PARAMS["channel"], -80.0, 0.2, "prob_plsh", kw.get("fit", "reml"))


def test_setup_geometry_and_errors():
    s = small_setup()
    assert s.n_segments == 6 and s.n_chunks == 10
    assert s.points.shape == (60, 2) and np.allclose(s.points[:2, 0], [0.5, 1.5])
    assert np.allclose(s.segment_centres[:, 0], np.arange(5, 60, 10))
    with pytest.raises(ValueError, match="must be integers"):
        PathSetup(s.channel, length_m=65.0)
    with pytest.raises(ValueError, match="fit must be one of"):
        PathSetup(s.channel, fit="guess")
    with pytest.raises(ValueError, match="sample_fraction"):
        PathSetup(s.channel, sample_fraction=0.0)


def test_channel_draw_is_seeded_and_predicts_every_segment():
    s = small_setup(fit="true")
    a = predict_segments(s, simulate_path_channel(s, np.random.default_rng(1)), np.random.default_rng(2))
    b = predict_segments(s, simulate_path_channel(s, np.random.default_rng(1)), np.random.default_rng(2))
    assert np.array_equal(a.true_db, b.true_db) and np.array_equal(a.einv_w, b.einv_w)
    assert a.true_db.shape == (6, 10) and a.einv_w.shape == (6,) and np.all(a.einv_w > 0)
    assert a.sample_idx.size == 12
    # (2.13) with the predictor's mean and variance
    assert np.allclose(a.einv_w, np.exp(0.5 * (math.log(10) / 10) ** 2 * a.var_db) / 10 ** (a.mean_db / 10))


def test_realized_energy_constant_channel_equals_predicted():
    p = FixedPathProblem(np.full(4, 10.0), np.array([2.0, 1.0, 3.0, 2.0]), 40.0, 30.0, MotionParams(**MOTION))
    s = solve_coopt_kkt(p)
    inv = np.repeat(p.einv_w[:, None], 5, axis=1)  # true 1/γ equal to E{1/Υ}: no fading
    r = realized_energy(p, s, inv)
    assert r["total_j"] == pytest.approx(s.total_energy_j, rel=1e-12)
    assert r["total_wo_kappa2_j"] == pytest.approx(s.objective_j, rel=1e-12)
    with pytest.raises(ValueError, match="inv_gamma_w"):
        realized_energy(p, s, inv[:2])


def test_online_stop_never_worse_than_worst_chunk_and_uses_the_policy():
    p = FixedPathProblem(np.full(4, 10.0), np.array([2.0, 1.0, 3.0, 2.0]), 40.0, 60.0, MotionParams(**MOTION))
    s = solve_coopt_kkt(p)
    assert s.t_st_s[1] > 0
    inv = np.ones((4, 5))
    inv[1] = [5.0, 0.01, 3.0, 0.001, 2.0]
    mean_db = -10 * np.log10(p.einv_w)
    stops = online_stop_chunks(s, inv, mean_db, np.full(4, 10.0))
    assert stops[1] >= 0 and np.all(stops[[0, 2, 3]] == -1)
    assert inv[1, stops[1]] <= 0.01  # the first chunk below its threshold
    on = realized_energy(p, s, inv, stops)
    off = realized_energy(p, s, inv)
    assert on["total_j"] < off["total_j"]
    assert off["total_j"] - on["total_j"] == pytest.approx(
        (off["stop_comm_j"] - on["stop_comm_j"]), rel=1e-12)


def _expected(claim, rule, c):
    """The status that ``rule`` gives on the analysis ``c`` (measured, spread, solves) of ``claim``."""
    from commaware.claims import MET, check_rule
    from commaware.claims.ch4 import BAND_WIDTH_MAX
    from commaware.claims.stats import verdict

    if claim.kind == "comparison":
        lo, hi = c["spread"]["ci95"]
        expected = verdict(lo, hi, claim.direction)
    else:
        m = c["measured"]
        ok = m is not None and not (isinstance(m, float) and math.isnan(m)) and check_rule(
            rule, m, claim.paper, c["spread"], claim.id)
        expected = {("property", True): "holds", ("property", False): "fails",
                    ("number", True): "calibrated" if claim.role == "calibrates" else "reproduced",
                    ("number", False): "not reproduced"}[(claim.kind, ok)]
    solves = c.get("solves")
    if expected in MET and solves and solves["solved"] < solves["total"]:
        expected = "inconclusive"
    if expected in MET and claim.id in BAND_WIDTH_MAX and c["spread"]["q95"] - c["spread"]["q05"] > BAND_WIDTH_MAX[claim.id]:
        expected = "inconclusive"
    return expected


def _assert_statuses_follow_the_rules(res, require_why=False):
    """Every ch4 claim of the registry is there once, and each status is what its registered rule gives on
    its own measured value, and each amended verdict what the amended rule gives on the amended analysis (a
    passing verdict on fewer than all solves or on a band wider than its bound: inconclusive; a verdict whose
    rule was not met has a why), so a status typed in or a rule not applied fails here."""
    from commaware.claims import MET, REGISTRY

    assert set(res) == {cid for cid in REGISTRY if cid.startswith("ch4.")}
    for cid, c in res.items():
        claim = REGISTRY[cid]
        assert c["rule"] == claim.analysis(0)["rule"] and c.get("verdict_registered", c["status"]) == c["status"], cid
        analyses = [(c, c["rule"])] + ([(c["amended"], claim.analysis()["rule"])] if claim.amendments else [])
        if claim.amendments:
            assert c["verdict_amended"] == c["amended"]["status"] and c["amended"]["rule"] == claim.analysis()["rule"]
            assert [a["commit"] for a in c["amendments"]] == [a.commit for a in claim.amendments]
        for a, rule in analyses:
            if a["status"] == "not computed":
                assert a["why"], cid
                continue
            expected = _expected(claim, rule, a)
            assert a["status"] == expected, (cid, a["status"], expected, a["measured"])
            if require_why and a["status"] not in MET:
                assert a["why"], f"{cid}: status {a['status']} without a why"


CAL = dict(seed=9, n_draws=2, station_distance_m=[100.0, 200.0], cnr_closest_db=[0.0, 10.0])


def test_pipeline_end_to_end(tmp_path):
    cal_draws = []
    for d in range(CAL["n_draws"]):
        out = tmp_path / f"cal/{d}.json"
        sweep_draw(str(out), draw=d, calibration=CAL, **PARAMS)
        cal_draws.append(str(out))
    cal_json = tmp_path / "calibration.json"
    calibrate(str(cal_json), cal_draws, calibration=CAL, **PARAMS)
    cal = json.loads(cal_json.read_text())
    assert cal["n_grid"] == 4 and len(cal["grid"]) == 4
    best = min((g for g in cal["grid"] if g["n_solved"] == g["n_total"]), key=lambda g: g["objective"])
    assert cal["calibrated"]["objective"] == best["objective"]
    assert cal["calibrated"]["alpha_db"] == pytest.approx(best["cnr_closest_db"] + 44.0 * math.log10(best["station_distance_m"]))
    draws = []
    for d in range(1):
        out = tmp_path / f"draws/{d}.json"
        solve_draw(str(out), draw=d, calibration_json=str(cal_json), **PARAMS)
        draws.append(str(out))
    j = json.loads(open(draws[0]).read())
    assert set(j["cases"]) == {"default", "heavy", "light"}
    assert j["cases"]["default"]["coopt"]["status"] == "optimal"
    assert j["dp_check"]["matches"]
    again = tmp_path / "again.json"
    solve_draw(str(again), draw=0, calibration_json=str(cal_json), **PARAMS)
    assert again.read_bytes() == open(draws[0], "rb").read()  # byte-identical for the same seed
    assert j["alpha_db"] == pytest.approx(cal["calibrated"]["alpha_db"])
    assert j["station_xy_m"] == cal["calibrated"]["station_xy_m"]
    claims = tmp_path / "claims.json"
    csv = tmp_path / "summary.csv"
    sens = tmp_path / "sens.json"
    aggregate_claims(str(claims), str(csv), str(sens), draws, seed=5, dp=PARAMS["dp"], calibration_json=str(cal_json))
    listed = json.loads(claims.read_text())
    res = {c["id"]: c for c in listed}
    assert len(listed) == len(res) and set(res) == {k for k in REGISTRY if k.startswith("ch4.")}
    assert not set(REMOVED) & set(REGISTRY)
    assert {k: c["status"] for k, c in res.items()} == EXPECTED_STATUS
    _assert_statuses_follow_the_rules(res, require_why=True)
    for c in res.values():
        assert (c["status"] in MET) or c["why"], c["id"]  # every claim whose rule was not met carries a computed why
    assert res["ch4.ratio_no_planning"]["role"] == "validates" and res["ch4.lemma16_heavy"]["role"] == "calibrates"
    assert res["ch4.ratio_no_planning"]["solves"] == {"solved": 1, "total": 1}
    assert res["ch4.lemma18_matches_dp"]["status"] == "holds"
    assert res["ch4.theorem2_single_stop"]["status"] == "holds"
    assert [r["alpha_offset_db"] for r in json.loads(sens.read_text())] == [-10.0, 0.0]
    figs = {k: str(tmp_path / f"{k}.png") for k in ("fig42", "fig43", "fig44", "ratios", "online", "calibration")}
    make_figures(figs["fig42"], figs["fig43"], figs["fig44"], figs["ratios"], draws, noise_dbm=-80.0,
                 motion=MOTION, cases=PARAMS["cases"], out_online=figs["online"], calibration_json=str(cal_json),
                 out_calibration=figs["calibration"])
    section = tmp_path / "section.json"
    write_report_section(str(section), str(claims), str(csv), str(sens), figs, n_draws=1,
                         calibration_json=str(cal_json), **{k: v for k, v in PARAMS.items() if k not in ("seed",)})
    sec = json.loads(section.read_text())
    assert sec["stage"] == "fixed_path" and len(sec["figures"]) == 6 and len(sec["assumptions"]) >= 8
    params = {a["parameter"]: a for a in sec["assumptions"]}
    assert "calibration: fit quality" in params and f"J = {cal['calibrated']['objective']:.3g}" in params["calibration: fit quality"]["value"]
    # a failed solve is counted, never dropped: the same draw with the default case's solve marked failed
    bad = json.loads(open(draws[0]).read())
    c = bad["cases"]["default"]
    c["coopt"]["status"] = "max_iter_reached"
    for k in ("coopt", "coopt_online"):
        c["realized"][k] = {key: float("nan") for key in c["realized"][k]}
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "0.json").write_text(json.dumps(bad))
    aggregate_claims(str(tmp_path / "bad_claims.json"), str(tmp_path / "bad.csv"), str(tmp_path / "bad_sens.json"),
                     [str(tmp_path / "bad" / "0.json")], seed=5, dp=PARAMS["dp"], calibration_json=str(cal_json))
    br = {c["id"]: c for c in json.loads((tmp_path / "bad_claims.json").read_text())}
    assert br["ch4.theorem2_monotone"]["solves"] == {"solved": 2, "total": 3}
    assert br["ch4.theorem2_monotone"]["status"] == "inconclusive"  # holds on the 2 solved, but 1 of 3 failed
    assert "only 2 of 3 solves succeeded" in br["ch4.theorem2_monotone"]["why"]
    assert br["ch4.ratio_no_planning"]["solves"] == {"solved": 0, "total": 1}
    assert br["ch4.ratio_no_planning"]["status"] == "not reproduced" and br["ch4.ratio_no_planning"]["why"]
    assert br["ch4.coopt_beats_no_planning"]["solves"] == {"solved": 0, "total": 1}
    assert br["ch4.coopt_beats_no_planning"]["status"] == "inconclusive"


# ------------------------------------------------------ failed solves are counted, not dropped
def test_quantiles_count_nan_draws():
    from commaware.fixed_path.aggregate import quantiles

    q = quantiles([1.0, float("nan"), 3.0, None, 2.0])
    assert q["n"] == 3 and q["n_total"] == 5 and q["q50"] == 2.0
    e = quantiles([float("nan")])
    assert e["n"] == 0 and e["n_total"] == 1 and math.isnan(e["q50"])


def test_headline_metrics_not_computed_from_a_failed_solve():
    import dataclasses

    from commaware.fixed_path.calibration import headline_metrics

    p = FixedPathProblem(np.full(4, 10.0), np.array([2.0, 1.0, 3.0, 2.0]), 40.0, 60.0, MotionParams(**MOTION))
    s = solve_coopt_kkt(p)
    inv = np.repeat(p.einv_w[:, None], 5, axis=1)
    ok = headline_metrics(p, s, inv, -10 * np.log10(p.einv_w), np.full(4, 4.0))
    assert ok["ratio_no_planning"] > 1 and ok["online_saving_pct"] == pytest.approx(0.0, abs=1e-9)  # flat chunks
    failed = headline_metrics(p, dataclasses.replace(s, status="max_iter_reached"), inv,
                              -10 * np.log10(p.einv_w), np.full(4, 4.0))
    assert all(math.isnan(v) for v in failed.values())


def test_calibrate_rejects_no_draws_and_unsolved_grid(tmp_path):
    from commaware.fixed_path.calibration import alpha_for_cnr

    with pytest.raises(ValueError, match="no calibration draws"):
        calibrate(str(tmp_path / "c.json"), [], calibration=CAL, **PARAMS)
    row = dict(station_distance_m=100.0, cnr_closest_db=0.0, alpha_db=88.0, all_optimal=False,
               **{k: float("nan") for k in ("heavy_time_at_best_s", "light_mean_speed_mps", "ratio_no_planning",
                                            "ratio_separate", "online_saving_pct", "ratio_no_planning_total",
                                            "ratio_separate_total", "online_saving_total_pct", "comm_share")})
    (tmp_path / "d.json").write_text(json.dumps({"draw": 0, "seed": 1, "rows": [row]}))
    with pytest.raises(ValueError, match="no grid point has all its solves optimal"):
        calibrate(str(tmp_path / "c.json"), [str(tmp_path / "d.json")], calibration=CAL, **PARAMS)
    with pytest.raises(ValueError, match="station distance must be finite and > 0"):
        alpha_for_cnr(0.0, 0.0, 4.4)
    assert alpha_for_cnr(3.0, 100.0, 4.4) == pytest.approx(3.0 + 88.0)


def test_lemma16_check_compares_the_solver_with_the_closed_form(monkeypatch):
    import commaware.fixed_path.pipeline as pl
    from commaware.fixed_path.coopt import heavy_load_solution

    e = np.array([2.0, 1.0, 1.5, 2.5, 1.8, 2.2])
    p = FixedPathProblem(np.full(6, 10.0), e, 300.0, 50.0, MotionParams(**MOTION))
    ok = pl.lemma16_check(p, 0.0)
    assert ok["applies"] and ok["status"] == "optimal" and ok["matches"]
    assert ok["t_best_closed_form_s"] == pytest.approx(50.0 - 50.0 / 6.0)

    def wrong(problem):  # a closed form that is off by 1 s at the best sub-trajectory
        h = heavy_load_solution(problem)
        return {**h, "t_best_s": h["t_best_s"] - 1.0}

    monkeypatch.setattr(pl, "heavy_load_solution", wrong)
    assert not pl.lemma16_check(p, 0.0)["matches"]


# ------------------------------------------------------ amended claims: both verdicts from the same draws
@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """One solved draw of the small set-up at its calibrated setting, and the calibration."""
    tmp = tmp_path_factory.mktemp("fp")
    cal_draws = []
    for d in range(CAL["n_draws"]):
        sweep_draw(str(tmp / f"cal{d}.json"), draw=d, calibration=CAL, **PARAMS)
        cal_draws.append(str(tmp / f"cal{d}.json"))
    calibrate(str(tmp / "calibration.json"), cal_draws, calibration=CAL, **PARAMS)
    solve_draw(str(tmp / "0.json"), draw=0, calibration_json=str(tmp / "calibration.json"), **PARAMS)
    return json.loads((tmp / "0.json").read_text()), json.loads((tmp / "calibration.json").read_text())


def _with_no_planning_ratios(draw, ratios):
    """Copies of ``draw`` whose no-planning E_C + Ẽ_M is ``r`` times the co-optimized one (κ2 D added alike)."""
    out = []
    for i, r in enumerate(ratios):
        d = json.loads(json.dumps(draw))
        d["draw"] = i
        real = d["cases"]["default"]["realized"]
        co, nop = real["coopt"], real["no_planning"]
        k2d = co["total_j"] - co["total_wo_kappa2_j"]
        nop["total_wo_kappa2_j"] = r * co["total_wo_kappa2_j"]
        nop["total_j"] = nop["total_wo_kappa2_j"] + k2d
        out.append(d)
    return out


def _ch4(ds, cal):
    from commaware.fixed_path.aggregate import evaluate_ch4

    res = evaluate_ch4(ds, cal, seed=5, dp=PARAMS["dp"])
    assert len(res) == len({r["id"] for r in res})
    return {r["id"]: r for r in res}


def test_heavy_time_fixed_by_geometry_passes_the_registered_band_and_fails_the_amended_one(solved):
    draw, cal = solved
    d = json.loads(json.dumps(draw))
    d["cases"]["heavy"]["time_at_best_s"] = 161.7  # T_tot - 230 m / v_max of 4.3: inside ±10 %, outside ±3 %
    r = _ch4([d], cal)["ch4.lemma16_heavy"]
    assert r["status"] == "calibrated" and r["rule"] == REGISTRY["ch4.lemma16_heavy"].rule
    assert r["verdict_amended"] == "not reproduced" and r["amended"]["why"]
    assert r["amendments"][0]["replayable"] is False  # the calibrated setting: applied to both analyses
    assert r["amendments"][1]["commit"] == "cf950dd" and r["amendments"][1]["moved"] == "away from passing"
    d["cases"]["heavy"]["time_at_best_s"] = 120.0  # the registered band fails too: below 138.6 s
    assert _ch4([d], cal)["ch4.lemma16_heavy"]["status"] == "not reproduced"


def test_headline_ratio_on_total_energy_and_on_e_tilde_disagree(solved):
    draw, cal = solved
    res = _ch4(_with_no_planning_ratios(draw, [1.9, 2.06, 2.2]), cal)
    r = res["ch4.ratio_no_planning"]
    # registered: total energy, κ2 D pulls every ratio towards 1; amended: E_C + Ẽ_M, 2.06 inside a narrow band
    assert r["status"] == "not reproduced" and r["measured"] < 1.9 and "total energy" in r["why"]
    assert r["verdict_amended"] == "reproduced" and r["amended"]["measured"] == pytest.approx(2.06)
    assert [a["moved"] for a in r["amendments"]][0] == "toward passing"
    assert r["design"]["energy"].startswith("total")
    _assert_statuses_follow_the_rules(res, require_why=True)


def test_a_band_wider_than_the_effect_is_inconclusive(solved):
    from commaware.claims.ch4 import BAND_WIDTH_MAX
    from commaware.fixed_path.aggregate import band_gate

    draw, cal = solved
    res = _ch4(_with_no_planning_ratios(draw, [1.2, 2.06, 3.5]), cal)
    a = res["ch4.ratio_no_planning"]["amended"]
    lo, hi = a["spread"]["q05"], a["spread"]["q95"]
    assert lo <= 2.06 <= hi and hi - lo > BAND_WIDTH_MAX["ch4.ratio_no_planning"] == pytest.approx(1.06)
    assert a["status"] == "inconclusive" and "no evidence" in a["why"] and f"{hi - lo:.3g} wide" in a["why"]
    _assert_statuses_follow_the_rules(res, require_why=True)
    # the bound itself: a met rule on a range just inside it stays, just outside it becomes inconclusive
    base = {"id": "ch4.ratio_separate", "status": "reproduced", "paper": 1.76, "why": None}
    inside = band_gate({**base, "spread": {"q05": 1.4, "q95": 2.15}}, "ch4.ratio_separate")
    outside = band_gate({**base, "spread": {"q05": 1.4, "q95": 2.17}}, "ch4.ratio_separate")
    assert inside["status"] == "reproduced" and outside["status"] == "inconclusive"
    assert band_gate({**base, "status": "not reproduced", "spread": {"q05": 0.0, "q95": 9.0}},
                     "ch4.ratio_separate")["status"] == "not reproduced"
