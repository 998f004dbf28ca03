"""``online: true`` for drive and visit plans: the offline plan executed on a revealed channel, re-planned
online (4.2: (4.2) per sub-trajectory with Lemma 18's stop; 5.2.2: the fixed-order LP of (5.26) per POI with
(5.29) per chunk), and planned in hindsight; plan.json's online block; bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from commaware.channel import ChannelParams, LinkSamples
from commaware.channel.maps import ChannelMap, predict_map
from commaware.channel.simulate import make_grid, sample_field, simulate_channel
from commaware.claims.stats import paired_bootstrap
from commaware.fixed_path import plan_drive
from commaware.fixed_path.online import chunk_stop_thresholds, nested_expectations, stop_thresholds
from commaware.plans.online import MapConditioner, RevealedChannel, simulate_execution
from commaware.site_visit import plan_visit
from conftest import REPO

# The downtown parameters of 5.3 on a 40 m x 40 m yard, the CNR in dB re 1/mW; multipath lognormal, so that the
# revealed channel follows the law Lemma 2 predicts (the online methods' model), at the true parameters.
PARAMS_MW = ChannelParams(alpha_db=64.0, n_pl=4.4, xi2_db=6.76, beta_m=22.6, rho2_db=4.0)
EXTENT = (0.0, 40.0, 0.0, 40.0)
DRIVE = ([[5.0, 30.0], [30.0, 30.0], [30.0, 5.0]], 200.0, 100.0)  # path, Q/B, T: 6 sub-trajectories, a stop
VISIT = ([35.0, 35.0], [[30.0, 20.0], [20.0, 25.0]], 400.0, 200.0)  # start, 2 POIs, Q/B per POI, T
N_SEEDS = 40


def _draw(seed: int):
    """One truth draw and its 10 % a priori samples: (predicted map, revealed truth, conditioner)."""
    grid = make_grid(*EXTENT, 1.0)
    rng = np.random.default_rng([seed, 0])
    field = simulate_channel(PARAMS_MW, grid, np.array([0.0, 0.0]), rng, multipath="lognormal")
    samples, _ = sample_field(field, 0.1, rng)
    m = predict_map(samples, PARAMS_MW, EXTENT, 1.0, unit="1/mW", campaign="sim", tx_id="tx")
    truth = ChannelMap.from_db(grid.x_m, grid.y_m, field.total_db, np.zeros_like(field.total_db), (0.0, 0.0),
                               PARAMS_MW, unit="1/mW", campaign="sim", tx_id="tx", predictor="truth")
    per_w = LinkSamples(samples.q, samples.y_db + 30.0, samples.q_b, samples.name)
    return m, RevealedChannel.from_truth(m, truth), MapConditioner(per_w, m.params, m.predictor)


@pytest.fixture(scope="module")
def paired():
    """offline, online, hindsight energies (J) of one drive and one visit per seed."""
    out = {"drive": [], "visit": []}
    for seed in range(N_SEEDS):
        m, revealed, cond = _draw(seed)
        plans = {"drive": plan_drive(m, DRIVE[0], DRIVE[1], DRIVE[2]),
                 "visit": plan_visit(m, VISIT[0], VISIT[1], VISIT[2], VISIT[3], baseline=False)}
        for task, plan in plans.items():
            b = simulate_execution(plan, m, revealed, cond, f"seed {seed} {task}")
            out[task].append((b["offline_j"], b["online_j"], b["hindsight_j"], b["n_replans_failed"]))
    return {k: np.array(v) for k, v in out.items()}


def test_chunk_thresholds_with_one_law_are_lemma18s():
    c = nested_expectations(-20.0, 9.0, 5)
    np.testing.assert_allclose(chunk_stop_thresholds(np.full(6, -20.0), np.full(6, 9.0)), stop_thresholds(c),
                               rtol=1e-12)
    # a chunk predicted better ahead lowers the bar of stopping now
    ahead = chunk_stop_thresholds([-20.0, -10.0], [9.0, 9.0])
    assert ahead[0] < chunk_stop_thresholds([-20.0, -20.0], [9.0, 9.0])[0] and ahead[1] == np.inf


@pytest.mark.parametrize("task", ["drive", "visit"])
def test_online_is_not_worse_than_offline_in_expectation(paired, task):
    """Paired over the seeds: the 95 % bootstrap interval (seeded) of mean(online - offline) lies below 1 % of
    the mean offline energy (the differences are heavy-tailed: one multipath draw at a stop decides a seed); no
    re-plan failed."""
    e = paired[task]
    cmp = paired_bootstrap(e[:, 1], e[:, 0], statistic="mean", seed=0)
    tol = 1e-2 * float(e[:, 0].mean())
    assert cmp.n == N_SEEDS and cmp.ci_high <= tol, (cmp, tol)
    assert np.all(e[:, 3] == 0)


@pytest.mark.parametrize("task", ["drive", "visit"])
def test_hindsight_bounds_offline_and_online_on_every_seed(paired, task):
    e = paired[task]
    tol = 1e-6 * e[:, 0]
    assert np.all(e[:, 2] <= e[:, 1] + tol) and np.all(e[:, 2] <= e[:, 0] + tol)


# ----------------------------------------------------------------------------- plan.json, on both kinds of campaign
EXAMPLE_CSV, EXAMPLE_YAML = REPO / "data" / "example" / "example.csv", REPO / "data" / "example" / "example.yaml"
SIM_SPEC = {"params": {"alpha_db": 94.0, "n_pl": 4.4, "xi2_db": 6.76, "beta_m": 22.6, "rho2_db": 4.0},
            "multipath": "lognormal", "extent_m": [0.0, 40.0, 0.0, 40.0], "step_m": 1.0, "q_b": [0.0, 0.0],
            "fraction": 0.1, "seed": 3}
PLANS = {
    "ex_drive": {"task": "drive", "tx": {"campaign": "example", "tx_id": "ap1"},
                 "path_m": [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]], "q_bits_per_hz": 500.0, "t_tot_s": 120.0},
    "ex_visit": {"task": "visit", "tx": {"campaign": "example", "tx_id": "ap1"}, "start_m": [38.0, 28.0],
                 "pois_m": [[30.0, 20.0], [20.0, 25.0]], "q_bits_per_hz": 50.0, "t_tot_s": 200.0,
                 "online_radius_m": 1.5},
    "sim_drive": {"task": "drive", "tx": {"campaign": "sim", "tx_id": "tx"}, "path_m": DRIVE[0],
                  "q_bits_per_hz": DRIVE[1], "t_tot_s": DRIVE[2]},
    "sim_visit": {"task": "visit", "tx": {"campaign": "sim", "tx_id": "tx"}, "start_m": VISIT[0], "pois_m": VISIT[1],
                  "q_bits_per_hz": 200.0, "t_tot_s": 150.0},
}


@pytest.fixture(scope="module")
def artifacts(tmp_path_factory):
    from commaware.channel.pipeline import fit_campaign, predict_campaign, simulate_campaign

    tmp = tmp_path_factory.mktemp("online")
    fit_campaign(EXAMPLE_CSV, EXAMPLE_YAML, tmp / "ex_fit.json", None, "example")
    predict_campaign(EXAMPLE_CSV, EXAMPLE_YAML, tmp / "ex_fit.json", tmp / "ex_map.npz", None, "example",
                     ["prob_plsh"], None, 20)
    sim = {k: tmp / f"sim{k}" for k in (".csv", ".yaml", "_truth.npz", "_fit.json", "_map.npz")}
    simulate_campaign(sim[".csv"], sim[".yaml"], sim["_truth.npz"], "sim", SIM_SPEC)
    fit_campaign(sim[".csv"], sim[".yaml"], sim["_fit.json"], None, "sim")
    predict_campaign(sim[".csv"], sim[".yaml"], sim["_fit.json"], sim["_map.npz"], None, "sim", ["prob_plsh"], SIM_SPEC, 20)
    inputs = {"example": {"fit": str(tmp / "ex_fit.json"), "npz": str(tmp / "ex_map.npz"), "meta": str(EXAMPLE_YAML),
                          "truth": None, "csv": str(EXAMPLE_CSV)},
              "sim": {"fit": str(sim["_fit.json"]), "npz": str(sim["_map.npz"]), "meta": str(sim[".yaml"]),
                      "truth": str(sim["_truth.npz"]), "csv": str(sim[".csv"])}}
    return tmp, inputs


@pytest.fixture(scope="module")
def written(artifacts):
    from commaware.plans.pipeline import run_plan

    tmp, inputs = artifacts
    docs = {}
    for name, spec in PLANS.items():
        out = tmp / "plans" / name
        run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", name, {**spec, "online": True}, inputs)
        docs[name] = json.loads((out / "plan.json").read_text())
    off = tmp / "plans" / "ex_drive_offline"
    run_plan(off / "plan.json", off / "plan.csv", off / "plan.png", "ex_drive_offline", PLANS["ex_drive"], inputs)
    docs["ex_drive_offline"] = json.loads((off / "plan.json").read_text())
    return tmp, docs


@pytest.mark.parametrize("name", sorted(PLANS))
def test_online_plan_json_has_the_three_energies_on_the_revealed_channel(written, name):
    o = written[1][name]["online"]
    assert o["status"] == "ok" and o["replan_rule"] and o["replan_period"]
    for kind in ("offline", "online", "hindsight"):
        e = o[kind]
        assert np.isfinite(o[f"{kind}_j"]) and o[f"{kind}_j"] == e["total_j"] > 0
        assert e["comm_j"] + e["motion_j"] == pytest.approx(e["total_j"], rel=1e-12)
    assert o["hindsight_j"] <= min(o["online_j"], o["offline_j"]) * (1 + 1e-6)
    assert o["n_replans"] >= 1 and o["n_replans_failed"] == 0 and len(o["replan_statuses"]) == o["n_replans"]
    d = o["delivery"]
    assert d["bits_per_hz"] == pytest.approx(d["q_bits_per_hz"], rel=1e-6) and d["time_s"] <= d["t_tot_s"] * (1 + 1e-6)
    r = o["revealed"]
    assert r["n_measured"] + r["n_predicted"] == r["n_chunks"] > 0
    if name.startswith("sim"):  # the true field everywhere
        assert r["n_predicted"] == 0 and "true field" in r["source"] and r["radius_m"] is None
    else:  # the campaign's readings near the robot, else the prediction
        assert "readings" in r["source"] and 0 < r["n_measured"] < r["n_chunks"]
        assert r["radius_m"] == PLANS[name].get("online_radius_m", written[1][name]["maps"]["tx"]["step_m"])


def test_a_plan_that_is_not_online_has_no_block_and_the_report_shows_the_three(written):
    from commaware.plans.pipeline import summarise

    tmp, docs = written
    assert docs["ex_drive_offline"]["online"] is None and docs["ex_drive_offline"]["inputs"].get("online") is None
    # the offline plan is the same whether or not it is also executed online
    assert docs["ex_drive_offline"]["energies"] == docs["ex_drive"]["energies"]
    names = [*sorted(PLANS), "ex_drive_offline"]
    summarise(tmp / "section.json", [tmp / "plans" / n / "plan.json" for n in names],
              [tmp / "plans" / n / "plan.png" for n in names])
    section = json.loads((tmp / "section.json").read_text())
    tab = section["tables"][0]
    col = tab["columns"].index("online: offline / online / hindsight (revealed channel)")
    cells = {row[0]: row[col] for row in tab["rows"]}
    assert cells["ex_drive_offline"] == "n/a"
    for name in PLANS:
        o = docs[name]["online"]
        assert cells[name].startswith(f"offline {o['offline_j']:.4g} J, online {o['online_j']:.4g} J, "
                                      f"hindsight {o['hindsight_j']:.4g} J")


# ----------------------------------------------------------------------------- bad input
PLANS_SCHEMA = str(REPO / "workflow" / "schemas" / "stage_plans.schema.yaml")
ONLINE_SCHEMA_BAD = {  # key, value -> fragment of the schema's message
    ("online", "yes"): "'yes' is not of type 'boolean'",
    ("online", 1): "1 is not of type 'boolean'",
    ("online", None): "None is not of type 'boolean'",
    ("online_radius_m", 0.0): "0.0 is less than or equal to the minimum of 0",
    ("online_radius_m", "near"): "'near' is not of type 'number'",
}


@pytest.mark.parametrize("key, value", sorted(ONLINE_SCHEMA_BAD, key=repr))
def test_online_keys_are_refused_by_the_stage_schema(key, value):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    with pytest.raises(WorkflowError) as info:
        validate({"plans": {"p1": {**PLANS["ex_drive"], key: value}}}, PLANS_SCHEMA)
    text = str(info.value)
    assert ONLINE_SCHEMA_BAD[key, value] in text and f"['plans']['p1']['{key}']" in text, text


def test_the_schema_accepts_online_and_defaults_it_to_false():
    from snakemake.utils import validate

    cfg = {"plans": {"p1": dict(PLANS["ex_drive"]), "p2": {**PLANS["ex_visit"], "online": True}}}
    validate(cfg, PLANS_SCHEMA)
    assert cfg["plans"]["p1"]["online"] is False and cfg["plans"]["p2"]["online"] is True


RELAY = {"task": "relay", "tx": {"campaign": "example", "tx_id": "ap1"}, "rx": {"campaign": "example", "tx_id": "ap2"}}
COLLECT = {"task": "collect", "tx": {"campaign": "example", "tx_id": "ap1"}, "layout": {"m_sensors": 10}}
RUN_BAD = {  # plan, its spec -> what the stage says (at DAG-build time and again before any solve)
    "relay": ({**RELAY, "online": True}, "plan 'p1': key 'online': online re-planning exists for drive (4.2) and "
                                         "visit (5.2.2) plans only, not for a relay plan"),
    "collect": ({**COLLECT, "online": True}, "plan 'p1': key 'online': online re-planning exists for drive (4.2) and "
                                             "visit (5.2.2) plans only, not for a collect plan"),
    "not a boolean": ({**PLANS["ex_drive"], "online": "yes"}, "plan 'p1': key 'online': must be true or false, got 'yes'"),
    "radius": ({**PLANS["ex_drive"], "online": True, "online_radius_m": -1.0},
               "plan 'p1': key 'online_radius_m': must be a positive finite distance (m), got -1.0"),
}


@pytest.mark.parametrize("case", sorted(RUN_BAD))
def test_online_keys_are_refused_when_the_dag_is_built(case):
    from commaware.plans import active_plans

    spec, msg = RUN_BAD[case]
    with pytest.raises(ValueError) as info:
        active_plans({"p1": spec}, ["example"], real_present=False)
    assert type(info.value) is ValueError and msg in str(info.value)


@pytest.mark.parametrize("case", sorted(RUN_BAD))
def test_online_keys_are_refused_by_the_run_before_any_write(artifacts, case):
    from commaware.plans.pipeline import run_plan

    tmp, inputs = artifacts
    spec, msg = RUN_BAD[case]
    outs = (tmp / "bad" / "plan.json", tmp / "bad" / "plan.csv", tmp / "bad" / "plan.png")
    with pytest.raises(ValueError) as info:
        run_plan(*outs, "p1", spec, inputs)
    assert type(info.value) is ValueError and msg in str(info.value)
    assert not any(p.exists() for p in outs)


def test_an_online_plan_without_its_campaign_table_is_refused_before_any_write(artifacts):
    from commaware.plans.pipeline import run_plan

    tmp, inputs = artifacts
    outs = (tmp / "bad2" / "plan.json", tmp / "bad2" / "plan.csv", tmp / "bad2" / "plan.png")
    no_csv = {**inputs, "example": {**inputs["example"], "csv": None}}
    with pytest.raises(ValueError, match=r"plan 'p1': key 'online': needs the canonical table of campaign 'example'"):
        run_plan(*outs, "p1", {**PLANS["ex_drive"], "online": True}, no_csv)
    assert not any(p.exists() for p in outs)


def test_the_lookahead_guard_of_5_29_is_never_worse_than_the_even_split_in_expectation():
    """Chunks drawn from the sub-route's own law (the model of (5.29)): the guarded (5.29) is a rollout of the
    even split, so its mean energy is at most the even split's. (5.29) as printed, which prices only the chunk
    at hand, exceeds it here (about 47 J against 40 J; guarded about 36 J). A 2-chunk sub-route carrying a
    long stop, as the visits above."""
    from commaware.site_visit.online import run_online

    rates, k, mean_db, var_db = (0.0, 2.0, 4.0, 6.0, 8.0), 0.1226, 27.9, 4.9
    rng = np.random.default_rng(5)
    draws = mean_db + np.sqrt(var_db) * rng.standard_normal((100, 2))
    e = {g: np.array([run_online([362.7], [74.9], [2], [mean_db], [var_db], [d], rates, k, [0.97], guard=g).online_j
                      for d in draws]) for g in (False, True)}
    even = np.array([run_online([362.7], [74.9], [2], [mean_db], [var_db], [d], rates, k, [0.97]).offline_j
                     for d in draws])
    assert e[True].mean() <= even.mean() < e[False].mean()
