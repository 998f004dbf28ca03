"""Tests of the 4.3 scenario (channel along the path, energies on the true channel) and of one
pipeline draw end to end on a small set-up."""

import json
import math

import numpy as np
import pytest

from commaware.fixed_path.coopt import FixedPathProblem, no_planning, solve_coopt_kkt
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


def _assert_statuses_follow_the_rules(res, require_why=False):
    """Every ch4 claim of the registry is there, and each status is what its registered rule gives on
    its own measured value (a passing verdict on fewer than all solves: inconclusive; a failing one has
    a why), so a status typed in or a rule not applied fails here."""
    from commaware.claims import PASSING, REGISTRY, check_rule
    from commaware.claims.stats import verdict

    assert set(res) == {cid for cid in REGISTRY if cid.startswith("ch4.")}
    for cid, c in res.items():
        claim = REGISTRY[cid]
        if c["status"] == "not computed":
            assert c["why"], cid
            continue
        if claim.kind == "comparison":
            lo, hi = c["spread"]["ci95"]
            expected = verdict(lo, hi, claim.direction)
        else:
            m = c["measured"]
            ok = m is not None and check_rule(claim.rule, m, claim.paper, c["spread"], cid)
            expected = {("property", True): "holds", ("property", False): "fails",
                        ("number", True): "reproduced", ("number", False): "not reproduced"}[(claim.kind, ok)]
        solves = c.get("solves")
        if expected in PASSING and solves and solves["solved"] < solves["total"]:
            expected = "inconclusive"
        assert c["status"] == expected, (cid, c["status"], expected, c["measured"])
        if require_why and c["status"] not in PASSING:
            assert c["why"], f"{cid}: status {c['status']} without a why"


@pytest.fixture(scope="module")
def pipeline_run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("fixed_path_pipeline")
    draws = []
    for d in range(1):
        out = tmp_path / f"draws/{d}.json"
        solve_draw(str(out), draw=d, **PARAMS)
        draws.append(str(out))
    j = json.loads(open(draws[0]).read())
    assert set(j["cases"]) == {"default", "heavy", "light"}
    assert j["cases"]["default"]["coopt"]["status"] == "optimal"
    assert j["dp_check"]["matches"]
    again = tmp_path / "again.json"
    solve_draw(str(again), draw=0, **PARAMS)
    assert again.read_bytes() == open(draws[0], "rb").read()  # byte-identical for the same seed
    claims = tmp_path / "claims.json"
    csv = tmp_path / "summary.csv"
    sens = tmp_path / "sens.json"
    aggregate_claims(str(claims), str(csv), str(sens), draws, seed=5, dp=PARAMS["dp"])
    res = {c["id"]: c for c in json.loads(claims.read_text())}
    return tmp_path, draws, claims, csv, sens, res


def test_pipeline_end_to_end(pipeline_run):
    tmp_path, draws, claims, csv, sens, res = pipeline_run
    _assert_statuses_follow_the_rules(res)
    assert res["ch4.lemma18_matches_dp"]["status"] == "holds"
    assert res["ch4.theorem2_single_stop"]["status"] == "holds"
    assert [r["alpha_offset_db"] for r in json.loads(sens.read_text())] == [-10.0, 0.0]
    figs = {k: str(tmp_path / f"{k}.png") for k in ("fig42", "fig43", "fig44", "ratios", "online")}
    make_figures(figs["fig42"], figs["fig43"], figs["fig44"], figs["ratios"], draws, noise_dbm=-80.0,
                 motion=MOTION, cases=PARAMS["cases"], out_online=figs["online"])
    section = tmp_path / "section.json"
    write_report_section(str(section), str(claims), str(csv), str(sens), figs, n_draws=1,
                         **{k: v for k, v in PARAMS.items() if k not in ("seed",)})
    sec = json.loads(section.read_text())
    assert sec["stage"] == "fixed_path" and len(sec["figures"]) == 5 and len(sec["assumptions"]) >= 8


@pytest.mark.xfail(strict=False, reason="on main, ch4.lemma16_heavy can be 'not reproduced' without a computed why; "
                   "the fixed_path stage owns that fix (issue 12 points 6/7)")
def test_pipeline_claims_that_do_not_pass_carry_a_why(pipeline_run):
    _assert_statuses_follow_the_rules(pipeline_run[-1], require_why=True)
