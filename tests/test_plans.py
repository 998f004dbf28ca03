"""Plans on measured maps (issue 11): the map type and its unit, the four planners, bad plan input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from commaware.channel import ChannelParams, LinkSamples, read_campaign
from commaware.channel.maps import MW_TO_W_DB, ChannelMap, load_map, predict_map
from commaware.clustering import plan_collect, sensor_layout
from commaware.fixed_path import plan_drive
from commaware.fixed_path.plan import PIONEER_MOTION
from commaware.plans import active_plans
from commaware.router import plan_relay
from commaware.site_visit import plan_visit
from conftest import EXAMPLE_CSV, EXAMPLE_YAML, example_plan_inputs

PARAMS_MW = ChannelParams(alpha_db=22.0, n_pl=2.5, xi2_db=16.0, beta_m=3.0, rho2_db=2.0)


def _pathloss_map(tx, unit="1/W", extent=(0.0, 40.0, 0.0, 30.0), step=0.5, params=PARAMS_MW, var_db=0.0, **kw):
    x = np.arange(extent[0], extent[1] + 1e-9, step)
    y = np.arange(extent[2], extent[3] + 1e-9, step)
    X, Y = np.meshgrid(x, y)
    d = np.maximum(np.hypot(X - tx[0], Y - tx[1]), 0.5)
    mean = params.alpha_db - 10 * params.n_pl * np.log10(d)
    return ChannelMap.from_db(x, y, mean, np.full_like(mean, var_db), tx, params, unit=unit, **kw)


@pytest.fixture(scope="module")
def example_maps():
    c = read_campaign(EXAMPLE_CSV, EXAMPLE_YAML)
    links = c.links()
    return {tx: predict_map(s, PARAMS_MW, (0.0, 40.0, 0.0, 30.0), 1.0, unit="1/mW", campaign="example", tx_id=tx,
                            tx_power_dbm=20.0) for tx, s in links.items()}, links


# ----------------------------------------------------------------------------- the map and its unit
def test_map_converts_per_mw_to_per_w_once():
    m_mw = _pathloss_map((5.0, 5.0), unit="1/mW")
    m_w = _pathloss_map((5.0, 5.0), unit="1/W")
    assert m_mw.unit == m_w.unit == "1/W"
    assert m_mw.source_unit == "1/mW"
    np.testing.assert_allclose(m_mw.mean_db - m_w.mean_db, MW_TO_W_DB)
    assert m_mw.params.alpha_db == pytest.approx(PARAMS_MW.alpha_db + 30.0)
    # E{1/Υ} in W is 1/1000 of the per-mW value (2.13)
    p = np.array([[20.0, 15.0]])
    np.testing.assert_allclose(m_mw.einv_w(p) * 1000.0, m_w.einv_w(p), rtol=1e-12)


def test_map_bad_input_is_refused_and_the_callers_arrays_stay_writable():
    x, y = np.arange(5.0), np.arange(4.0)
    mean = np.zeros((4, 5))
    ChannelMap(x, y, mean, np.zeros((4, 5)), (0.0, 0.0), PARAMS_MW)
    mean[0, 0] = 1.0  # still writable
    with pytest.raises(ValueError, match=r"unit: the CNR unit must be one of \['1/W', '1/mW'\], got 'dBm'"):
        ChannelMap.from_db(x, y, mean, np.zeros((4, 5)), (0.0, 0.0), PARAMS_MW, unit="dBm")
    with pytest.raises(ValueError, match=r"must both be \(ny, nx\) = \(4, 5\)"):
        ChannelMap(x, y, mean.T, np.zeros((5, 4)), (0.0, 0.0), PARAMS_MW)
    with pytest.raises(ValueError, match=r"prediction variances must be >= 0"):
        ChannelMap(x, y, mean, np.full((4, 5), -1.0), (0.0, 0.0), PARAMS_MW)


def test_einv_is_the_lognormal_closed_form():
    m = _pathloss_map((5.0, 5.0), var_db=9.0)
    p = np.array([[12.0, 7.5]])  # a grid node: no interpolation
    mean, var = m.sample(p)
    a = math.log(10) / 10
    assert m.einv_w(p)[0] == pytest.approx(math.exp(0.5 * a * a * 9.0) / 10 ** (mean[0] / 10), rel=1e-12)


def test_same_plan_from_dbm_campaign_and_from_the_equivalent_map_in_per_w(example_maps):
    """The units pin: a campaign in dBm (tx_power_dbm, noise_dbm: CNR in 1/mW) and the same map given in 1/W."""
    _, links = example_maps
    s = links["ap1"]
    from_campaign = predict_map(s, PARAMS_MW, (0.0, 40.0, 0.0, 30.0), 1.0, unit="1/mW")
    s_w = LinkSamples(s.q, s.y_db + 30.0, s.q_b, s.name)
    p_w = dataclasses.replace(PARAMS_MW, alpha_db=PARAMS_MW.alpha_db + 30.0)
    from_w = predict_map(s_w, p_w, (0.0, 40.0, 0.0, 30.0), 1.0, unit="1/W")
    np.testing.assert_allclose(from_campaign.mean_db, from_w.mean_db, atol=1e-9)
    path = [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]]
    a = plan_drive(from_campaign, path, 500.0, 120.0)
    b = plan_drive(from_w, path, 500.0, 120.0)
    for k, v in a.energies().items():
        assert b.energies()[k] == pytest.approx(v, rel=1e-6)
    va = plan_visit(from_campaign, [38.0, 28.0], [[30.0, 20.0], [20.0, 25.0]], 50.0, 200.0, baseline=False)
    vb = plan_visit(from_w, [38.0, 28.0], [[30.0, 20.0], [20.0, 25.0]], 50.0, 200.0, baseline=False)
    assert vb.energy_j == pytest.approx(va.energy_j, rel=1e-6)
    # the trap: the per-mW numbers taken as per-W make the communication 1000x dearer
    wrong = ChannelMap.from_db(from_campaign.x_m, from_campaign.y_m, from_campaign.mean_db - 30.0,
                               from_campaign.var_db, from_campaign.tx_m, PARAMS_MW, unit="1/W")
    assert plan_drive(wrong, path, 500.0, 120.0).energies()["comm_j"] > 2.0 * a.energies()["comm_j"]


def test_load_map_reads_the_channel_artifacts(tmp_path):
    fit, npz, _ = example_plan_inputs(tmp_path)
    m = load_map(fit, npz, EXAMPLE_YAML, "ap2")
    assert m.tx_m.tolist() == [32.0, 24.0] and m.source_unit == "1/mW" and m.tx_power_dbm == 20.0
    with np.load(npz) as z:
        np.testing.assert_allclose(m.mean_db, z["ap2__prob_plsh__mean_db"] + 30.0)
    shifted = load_map(fit, npz, EXAMPLE_YAML, "ap2", noise_dbm=-105.0)
    np.testing.assert_allclose(shifted.mean_db - m.mean_db, 10.0)  # 10 dB less noise
    with pytest.raises(ValueError, match=r"tx_id 'ap3' is not in its metadata \(known: ap1, ap2\)"):
        load_map(fit, npz, EXAMPLE_YAML, "ap3")
    with pytest.raises(ValueError, match=r"no 'det_pl' map of 'ap1'"):
        load_map(fit, npz, EXAMPLE_YAML, "ap1", "det_pl")


# ----------------------------------------------------------------------------- the planners
def test_relay_one_router_on_symmetric_path_loss_maps_stands_at_the_midpoint():
    """Equal path-loss links above the Remark-4 threshold: (3.14) is maximised at equal hops (Lemma 5),
    here the midpoint cell; below it (weak links) one good hop beats two mediocre ones."""
    tx, rx = (5.0, 15.0), (35.0, 15.0)
    a = _pathloss_map(tx, unit="1/mW", tx_power_dbm=20.0)
    b = _pathloss_map(rx, unit="1/mW", tx_power_dbm=20.0)
    plan = plan_relay(a, b, 1)
    np.testing.assert_allclose(plan.routers_m[0], [20.0, 15.0])
    assert plan.status == "optimal" and plan.gap == 0.0
    assert plan.ber == pytest.approx(plan.ber_global)
    assert plan.ber <= plan.ber_straight + 1e-15
    win = plan_relay(a, b, 1, search="window")  # unimodal: the window search of 3.3.3 reaches the same cell
    np.testing.assert_allclose(win.routers_m, plan.routers_m)
    assert win.status == "window optimum" and win.gap == pytest.approx(0.0)
    weak = plan_relay(a, b, 1, tx_power_dbm=0.0)  # SNR about -7 dB at the midpoint
    assert abs(weak.routers_m[0, 0] - 20.0) > 5.0 and weak.ber < weak.ber_straight


def test_relay_on_example_maps_beats_the_straight_line(example_maps):
    maps, _ = example_maps
    for n in (1, 2):
        plan = plan_relay(maps["ap1"], maps["ap2"], n)
        assert plan.routers_m.shape == (n, 2)
        assert plan.ber <= plan.ber_straight
        assert plan.status == "optimal" and plan.gap == 0.0  # two routers: the chain relaxation is exact
        win = plan_relay(maps["ap1"], maps["ap2"], n, search="window")
        assert win.status == "window optimum" and plan.ber <= win.ber <= win.ber_straight


def test_drive_plan_is_feasible_and_beats_both_baselines(example_maps):
    maps, _ = example_maps
    plan = plan_drive(maps["ap1"], [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]], 500.0, 120.0)
    s = plan.solution
    assert plan.status == "optimal" and plan.gap < 1e-4
    assert float(np.sum(s.t_mo_s + s.t_st_s)) <= 120.0 * (1 + 1e-6)
    assert float(np.sum(s.bits_per_hz)) == pytest.approx(500.0, rel=1e-6)
    assert np.all(s.speed_mps <= PIONEER_MOTION.v_max * (1 + 1e-6))
    tot = plan.energies()["total_j"]
    assert tot <= plan.energies(plan.no_planning)["total_j"] and tot <= plan.energies(plan.separate)["total_j"]
    assert plan.problem.length_m == pytest.approx(62.0)


def test_visit_plan_gives_stop_points_and_splits_transmit_from_wait(example_maps):
    maps, _ = example_maps
    plan = plan_visit(maps["ap1"], [38.0, 28.0], [[30.0, 20.0], [20.0, 25.0], [10.0, 28.0]], 50.0, 200.0)
    assert plan.status == "optimal" and plan.gap <= 1e-6
    assert sorted(plan.order) == [0, 1, 2, 3]
    assert plan.energy_j <= plan.baseline["energy_j"] + 1e-9
    t = plan.times_s
    assert t["moving_s"] + t["stopped_s"] == pytest.approx(200.0, rel=1e-6)
    assert t["transmitting_while_stopped_s"] + t["waiting_s"] == pytest.approx(t["stopped_s"], rel=1e-9, abs=1e-9)
    assert plan.stop_points_m.shape[1] == 2 and plan.stop_points_m.shape[0] >= 1
    bits = float(np.sum(plan.route["bits_per_hz"]))
    assert bits == pytest.approx(150.0, rel=1e-6)
    assert plan.energy_j == pytest.approx(plan.comm_energy_j + plan.motion_energy_j)


def test_visit_with_seven_pois_on_a_100_by_100_cell_map_is_proven_optimal():
    m = _pathloss_map((0.0, 0.0), unit="1/W", extent=(0.0, 49.5, 0.0, 49.5), step=0.5,
                      params=ChannelParams(75.0, 4.4, 6.76, 22.6, 0.0), var_db=4.0)
    assert m.shape == (100, 100)
    pois = [[44.9, 44.9], [39.2, 35.4], [44.9, 25.9], [35.4, 18.4], [27.8, 26.9], [20.3, 18.4], [12.7, 25.9]]
    plan = plan_visit(m, [8.9, 14.6], pois, 100.0, 300.0, baseline=False)
    assert plan.status == "optimal" and plan.gap <= 1e-6
    assert sorted(plan.order) == list(range(8))


def test_go_or_not_without_pois(example_maps):
    maps, _ = example_maps
    plan = plan_visit(maps["ap1"], [38.0, 28.0], [], 0.0, 300.0, q_start_bits_per_hz=600.0)
    assert plan.method == "theorem4_enumeration" and plan.status == "optimal"
    assert plan.energy_j <= plan.baseline["energy_j"] + 1e-9


def test_collect_on_a_rectangle_refines_a_single_stop(example_maps):
    maps, _ = example_maps
    sensors = sensor_layout((0.0, 40.0, 0.0, 30.0), 50, seed=1)
    assert np.all((sensors[:, 0] <= 40.0) & (sensors[:, 1] <= 30.0))
    plan = plan_collect(maps["ap1"], sensors, extent_m=(0.0, 40.0, 0.0, 30.0))
    assert plan.plan.total_j <= plan.initial.total_j + 1e-12
    assert plan.plan.total_j <= plan.no_clustering.total_j + 1e-12
    if plan.plan.n_stops == 1:  # Algorithm 1 chose one stop: (6.21) refines it
        assert plan.refined_single_stop or plan.plan.total_j <= plan.initial.total_j
    assert plan.defaults["channel"]["n_pl"] == pytest.approx(PARAMS_MW.n_pl)
    # planned on the rectangle itself, not its bounding square: every stop lies in the yard
    ws = plan.defaults["workspace"]
    assert (ws["width_m"], ws["height_m"]) == (pytest.approx(40.0), pytest.approx(30.0))
    assert plan.stops_outside_extent == 0


# ----------------------------------------------------------------------------- bad plan input
PLAN = "plan 'p1'"


def test_unknown_campaign_names_the_plan_and_key():
    spec = {"task": "drive", "tx": {"campaign": "nope", "tx_id": "ap1"}, "path_m": [[0, 0], [1, 1]],
            "q_bits_per_hz": 1.0, "t_tot_s": 10.0}
    with pytest.raises(ValueError, match=r"plan 'p1': key 'tx.campaign': unknown campaign 'nope' \(known: example\)"):
        active_plans({"p1": spec}, ["example"], real_present=False)
    # a real-data plan is skipped cleanly when the real folder is absent
    assert active_plans({"p1": {**spec, "real": True}}, ["example"], real_present=False) == {}


def test_relay_without_rx_is_refused():
    with pytest.raises(ValueError, match=r"plan 'p1': key 'rx'"):
        active_plans({"p1": {"task": "relay", "tx": {"campaign": "example", "tx_id": "ap1"}}}, ["example"], False)


def test_missing_task_keys_are_refused():
    with pytest.raises(ValueError, match=r"plan 'p1': key 't_tot_s': a drive plan needs 't_tot_s'"):
        active_plans({"p1": {"task": "drive", "tx": {"campaign": "example", "tx_id": "ap1"},
                             "path_m": [[0, 0], [1, 1]], "q_bits_per_hz": 1.0}}, ["example"], False)
    with pytest.raises(ValueError, match=r"plan 'p1': key 'layout': a collect plan needs sensors_m or a layout"):
        active_plans({"p1": {"task": "collect", "tx": {"campaign": "example", "tx_id": "ap1"}}}, ["example"], False)


def test_point_outside_the_map_is_refused(example_maps):
    maps, _ = example_maps
    with pytest.raises(ValueError, match=r"plan 'p1': path_m point 1 at \[50.0, 28.0\] m is outside the extent"):
        plan_drive(maps["ap1"], [[2.0, 28.0], [50.0, 28.0]], 500.0, 120.0, what=PLAN)
    with pytest.raises(ValueError, match=r"plan 'p1': pois_m point 0 at \[-3.0, 1.0\] m is outside"):
        plan_visit(maps["ap1"], [38.0, 28.0], [[-3.0, 1.0]], 50.0, 200.0, what=PLAN)


def test_polyline_with_fewer_than_two_points_is_refused(example_maps):
    maps, _ = example_maps
    with pytest.raises(ValueError, match=r"plan 'p1': path_m: a polyline needs at least two"):
        plan_drive(maps["ap1"], [[2.0, 28.0]], 500.0, 120.0, what=PLAN)


def test_infeasible_time_budget_gives_the_least_feasible_t(example_maps):
    maps, _ = example_maps
    with pytest.raises(ValueError, match=r"plan 'p1': t_tot_s = 30 s is infeasible: the least feasible T is D/v_max = 62 s"):
        plan_drive(maps["ap1"], [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]], 500.0, 30.0, what=PLAN)
    # visit: 8 m to the POI at 1 m/s, then 80 bits/Hz at R_max = 8: at least 18 s
    with pytest.raises(ValueError, match=r"plan 'p1': t_tot_s = 10 s is infeasible: the least feasible T is 18 s"):
        plan_visit(maps["ap1"], [38.0, 28.0], [[30.0, 28.0]], 80.0, 10.0, what=PLAN)


def test_non_positive_q_is_refused(example_maps):
    maps, _ = example_maps
    with pytest.raises(ValueError, match=r"plan 'p1': q_bits_per_hz must be > 0"):
        plan_drive(maps["ap1"], [[2.0, 28.0], [38.0, 28.0]], 0.0, 120.0, what=PLAN)
    with pytest.raises(ValueError, match=r"plan 'p1': q_bits_per_hz must be > 0"):
        plan_visit(maps["ap1"], [38.0, 28.0], [[30.0, 20.0]], -5.0, 200.0, what=PLAN)


def test_sensor_layout_without_sensors_is_refused(example_maps):
    maps, _ = example_maps
    with pytest.raises(ValueError, match=r"plan 'p1': the sensor layout has no sensors"):
        plan_collect(maps["ap1"], np.zeros((0, 2)), what=PLAN)
    with pytest.raises(ValueError, match=r"plan 'p1': a sensor layout needs m_sensors >= 1, got 0"):
        sensor_layout((0.0, 40.0, 0.0, 30.0), 0, seed=1, what=PLAN)


COLLECT_BAD = [  # (plan_collect keywords, sensors, message): each names the plan, the value and what to do
    ({}, [[10.0, 10.0], [45.0, 10.0]],
     r"plan 'p1': sensors_m point 1 at \[45.0, 10.0\] m is outside the extent \[0.0, 40.0, 0.0, 30.0\]"),
    ({}, [[10.0, 10.0], [np.nan, 10.0]], r"plan 'p1': sensors_m point 1 at \[nan, 10.0\] m is outside the extent"),
    ({"extent_m": (0.0, 0.0, 0.0, 30.0)}, [[0.0, 10.0]], r"plan 'p1': extent_m must have x1 > x0 and y1 > y0"),
    ({}, "grid10k", r"plan 'p1': 10000 sensors at sensing_rate_bps = 800000 bit/s send m rho = 8e\+09 bit/s, not "
                    r"below the channel's B R = 1e\+09 bit/s \(6.2\): set sensing_rate_bps below 100000, or raise "
                    r"bandwidth_hz or rate_bits"),
    ({"sensing_rate_bps": 0.0}, [[10.0, 10.0]], r"plan 'p1': sensing_rate_bps must be finite and > 0, got 0.0"),
    ({"t_tot_s": -1.0}, [[10.0, 10.0]], r"plan 'p1': t_tot_s must be finite and > 0, got -1.0"),
]


@pytest.mark.parametrize("kw, sensors, words", COLLECT_BAD, ids=[w[:40] for _, _, w in COLLECT_BAD])
def test_bad_collect_input_is_refused_with_the_plan_and_the_remedy(example_maps, kw, sensors, words):
    maps, _ = example_maps
    if sensors == "grid10k":  # 10,000 sensors at the default rho: m rho = 8e9 > B R = 1e9 (at most 1,249)
        sensors = sensor_layout((0.0, 40.0, 0.0, 30.0), 10_000, seed=1)
    with pytest.raises(ValueError, match=words):
        plan_collect(maps["ap1"], sensors, **{"extent_m": (0.0, 40.0, 0.0, 30.0), **kw}, what=PLAN)


def test_10k_sensors_at_a_feasible_rate_are_planned(example_maps):
    """m = 10,000 (m rho = 4e8 bit/s as in 6.6) is planned on the yard; tests/bench_clustering.py times it."""
    maps, _ = example_maps
    sensors = sensor_layout((0.0, 40.0, 0.0, 30.0), 10_000, seed=1)
    plan = plan_collect(maps["ap1"], sensors, extent_m=(0.0, 40.0, 0.0, 30.0), sensing_rate_bps=4e4, what=PLAN)
    assert plan.plan.total_j <= plan.initial.total_j + 1e-12 and plan.visit_all.n_stops == 10_000
    assert int(plan.table()["n_sensors"].sum()) == 10_000


def test_bad_plan_leaves_no_artifact(tmp_path):
    """run_plan refuses before any write: no plan.json, CSV or figure appears."""
    from commaware.plans.pipeline import run_plan

    fit, npz, inputs = example_plan_inputs(tmp_path)
    out = tmp_path / "out"
    outs = (out / "plan.json", out / "plan.csv", out / "plan.png")
    bad = {"task": "drive", "tx": {"campaign": "example", "tx_id": "ap1"},
           "path_m": [[2.0, 28.0], [38.0, 28.0]], "q_bits_per_hz": 100.0, "t_tot_s": 5.0}
    with pytest.raises(ValueError, match=r"plan 'p1': t_tot_s = 5 s is infeasible"):
        run_plan(*outs, "p1", bad, inputs)
    with pytest.raises(ValueError, match=r"plan 'p1': key 'tx.tx_id': .*tx_id 'ap9'"):
        run_plan(*outs, "p1", {**bad, "tx": {"campaign": "example", "tx_id": "ap9"}}, inputs)
    assert not any(p.exists() for p in outs)
    good = {**bad, "t_tot_s": 60.0}
    run_plan(*outs, "p1", good, inputs)
    assert all(p.exists() for p in outs)


def test_relay_plan_json_records_the_search_keys_status_and_gap(tmp_path):
    """plan.json: the keys as given (inputs), every setting used (defaults_used), what is proven (status, gap)."""
    import json

    from commaware.plans.pipeline import run_plan

    fit, npz, inputs = example_plan_inputs(tmp_path)
    relay = {"task": "relay", "tx": {"campaign": "example", "tx_id": "ap1"},
             "rx": {"campaign": "example", "tx_id": "ap2"}, "n_routers": 2}
    keys = {"search": "window", "min_spacing_m": 2.0, "n_starts": 3, "seed": 4}
    docs = {}
    for name, extra in (("default", {}), ("window", keys)):
        out = tmp_path / name
        run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", name, {**relay, **extra}, inputs)
        docs[name] = json.loads((out / "plan.json").read_text())
    d, w = docs["default"], docs["window"]
    assert {k: d["defaults_used"][k] for k in ("search", "min_spacing_m", "n_starts", "seed")} == {
        "search": "global", "min_spacing_m": 1.0, "n_starts": 10, "seed": 0}
    assert d["status"] == "optimal" and d["gap"] == 0.0 and d["plan_result"]["ber_bound"] == d["energies"]["ber_plan"]
    assert d["energies"]["ber_plan"] <= d["baselines"]["window search (3.3.3, online)"]["ber"]
    assert {k: w["inputs"][k] for k in keys} == keys
    assert w["defaults_used"]["search"] == "window" and w["defaults_used"]["min_spacing_m"] == 2.0
    assert w["status"] == "window optimum" and w["gap"] >= 0.0 and "window search (3.3.3, online)" not in w["baselines"]
    r = np.asarray(w["plan_result"]["routers_m"])
    assert np.linalg.norm(r[0] - r[1]) >= 2.0
