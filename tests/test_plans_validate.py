"""Plans checked against measurements (commaware.plans.validate, .validate_compare): the comparison of held-out
readings with a map at their own positions, the blocked folds, the readings near a route, and the pooled
validated_on_measurements block of plan.json on a measured campaign."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from commaware import io
from commaware.channel import ChannelParams
from commaware.channel.maps import predict_map
from commaware.plans.validate import blocked_folds, validation_settings
from commaware.plans.validate_compare import Z_95, compare_readings, readings_near_segments, summarise_pairs
from conftest import EXAMPLE_CSV, EXAMPLE_TASK_SPECS, EXAMPLE_YAML, REPO, example_plan_inputs

#: the Fig. 3.8 path loss and shadowing power (dB re 1/W), a 2 m decorrelation and 1 dB² of multipath: 10 % of a
#: 0.25 m grid resolves the shadowing, so the map predicts much better than the prior sqrt(chi^2)
PARAMS = ChannelParams(alpha_db=35.21, n_pl=2.32, xi2_db=11.68, beta_m=2.0, rho2_db=1.0)
BLOCK_KEYS = {"status", "folds", "folds_checked", "split_rule", "seed", "radius_m", "radius_rule", "compared", "ends",
              "positions", "positions_near", "heldout_count", "left_out", "rmse_db", "bias_db", "coverage_95",
              "predicted", "realised", "realised_folds", "realised_basis", "realised_note", "note", "points",
              "per_fold"}


@pytest.fixture(scope="module")
def simulated():
    """A simulated link (PARAMS, 15 m x 15 m at 0.25 m), its map from 10 % of the cells with the
    true parameters (Lemma 2), and the cells not sampled (flat indices)."""
    from commaware.channel.simulate import make_grid, sample_field, simulate_channel

    grid = make_grid(0.0, 15.0, 0.0, 15.0, 0.25)
    rng = np.random.default_rng(7)
    field = simulate_channel(PARAMS, grid, np.array([0.0, 0.0]), rng, multipath="lognormal")
    samples, idx = sample_field(field, 0.1, rng)
    m = predict_map(samples, PARAMS, (0.0, 15.0, 0.0, 15.0), 0.25, unit="1/W")
    rest = np.setdiff1d(np.arange(field.total_db.size), idx)
    return field, m, rest


def test_held_out_truth_plus_noise_gives_a_small_rmse_and_95_percent_coverage(simulated):
    """Readings = the true field + 0.3 dB noise at 300 cells the map was not built from, each compared with the map
    at its own position: RMSE about the predicted spread (well below the prior's sqrt(chi^2)), no bias, coverage of
    the 95 % interval near 0.95, every reading counted."""
    field, m, rest = simulated
    rng = np.random.default_rng(3)
    pos = rng.choice(rest, 300, replace=False)
    pts = field.grid.points[pos]
    reading = field.total_db.ravel()[pos] + 0.3 * rng.standard_normal(300)
    mean, var = m.sample(pts)
    rows = compare_readings(pts, reading, mean, var)
    s = summarise_pairs(rows)
    assert s["heldout_count"] == len(rows) == 300
    spread = math.sqrt(float(np.mean(var)))
    assert 0.75 * spread < s["rmse_db"] < 1.25 * spread and s["rmse_db"] < 0.6 * math.sqrt(PARAMS.chi2_db)
    assert abs(s["bias_db"]) < 3.0 * spread / math.sqrt(300)
    assert 0.88 <= s["coverage_95"] <= 0.99
    err = np.array([r["predicted_db"] - r["measured_db"] for r in rows])
    sd = np.array([r["sd_db"] for r in rows])
    assert s["coverage_95"] == pytest.approx(float(np.mean(np.abs(err) <= Z_95 * sd)))


def test_no_reading_near_says_so_without_nan():
    idx, seg, along, dist = readings_near_segments([[0.0, 0.0]], [[10.0, 0.0]], [[5.0, 50.0], [-30.0, 0.0]], 2.0)
    assert idx.size == seg.size == along.size == dist.size == 0
    s = summarise_pairs(compare_readings(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0)))
    assert (s["heldout_count"], s["rmse_db"], s["bias_db"], s["coverage_95"]) == (0, None, None, None)
    json.dumps(io.to_jsonable(s), allow_nan=False)
    assert readings_near_segments([[0.0, 0.0]], [[1.0, 0.0]], np.zeros((0, 2)), 1.0)[0].size == 0  # no reading


def test_readings_near_a_polyline_belong_to_the_nearest_segment_with_their_distance_along_it():
    a = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])  # an L and a point (a segment of length 0)
    b = np.array([[10.0, 0.0], [10.0, 10.0], [10.0, 10.0]])
    q = np.array([[5.0, 1.5], [11.0, 4.0], [10.5, 10.4], [5.0, 2.5], [-1.0, 0.0], [12.0, 12.0]])
    idx, seg, along, dist = readings_near_segments(a, b, q, 2.0)
    np.testing.assert_array_equal(idx, [0, 1, 2, 4])
    np.testing.assert_array_equal(seg, [0, 1, 1, 0])  # (10.5, 10.4): the end of segment 1 is as near as the point
    np.testing.assert_allclose(along, [5.0, 14.0, 20.0, 0.0])
    np.testing.assert_allclose(dist, [1.5, 1.0, math.hypot(0.5, 0.4), 1.0])


def test_blocked_folds_are_seeded_whole_blocks_balanced_and_hold_every_reading_out_once():
    rng = np.random.default_rng(0)
    q = rng.random((600, 2)) * 40.0
    a, block = blocked_folds(q, 2.0, 5, np.random.default_rng([0, 0]))
    b, _ = blocked_folds(q, 2.0, 5, np.random.default_rng([0, 0]))
    c, _ = blocked_folds(q, 2.0, 5, np.random.default_rng([1, 0]))
    assert len(a) == 5 and all(np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    assert not np.array_equal(a[0][1], c[0][1])
    np.testing.assert_array_equal(np.sort(np.concatenate([te for _, te in a])), np.arange(600))
    cell = [tuple(v) for v in np.floor((q - q.min(axis=0)) / block).astype(int)]
    for train, test in a:
        assert train.size + test.size == 600 and not set(train) & set(test)
        assert abs(train.size / 600 - 0.8) < 0.03
        assert not {cell[i] for i in train} & {cell[i] for i in test}  # no block on both sides


def test_radius_default_is_the_larger_of_2_m_and_the_cell_and_folds_default_to_5_all_checked():
    s = validation_settings("p1")
    assert s.radius_for(0.5) == (2.0, "default: the larger of 2 m and the map cell")
    assert s.radius_for(40.0)[0] == 40.0 and (s.folds, s.folds_checked, s.n_checked) == (5, None, 5)
    assert validation_settings("p1", {"radius_m": 3.0}).radius_for(40.0) == (3.0, "validation.radius_m")
    # a plan's own key overrides the stage's
    assert validation_settings("p1", {"folds": 4}, {"validation": {"folds": 10, "folds_checked": 2}}).n_checked == 2


# ----------------------------------------------------------------------------- plan.json on a measured campaign
SPECS = EXAMPLE_TASK_SPECS


@pytest.fixture(scope="module")
def example_inputs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("validate")
    return tmp, example_plan_inputs(tmp, csv=True)[2]


DEFAULT_EXAMPLE_PLANS = ["example_relay", "example_drive", "example_visit", "example_collect"]


@pytest.fixture(scope="module")
def default_inputs(tmp_path_factory):
    """The example campaign fitted and predicted as the workflow does (config/config.yaml's grid), and the config."""
    import yaml

    from commaware.channel.pipeline import fit_campaign, predict_campaign

    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    tmp = tmp_path_factory.mktemp("validate_default")
    fit, npz = tmp / "fit.json", tmp / "map.npz"
    fit_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, None, "example")
    predict_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, npz, None, "example", ["prob_plsh"], None,
                     int(cfg["channel"]["predict"]["real_grid_cells"]))
    inputs = {"example": {"fit": str(fit), "npz": str(npz), "meta": str(EXAMPLE_YAML), "truth": None,
                          "csv": str(EXAMPLE_CSV)}}
    return tmp, inputs, cfg


def _run(tmp, inputs, task, name, validation):
    from commaware.plans.pipeline import run_plan

    spec = {"task": task, "tx": {"campaign": "example", "tx_id": "ap1"}, **SPECS[task]}
    out = tmp / name
    run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", name, spec, inputs, validation=validation)
    return io.read_json(out / "plan.json")


@pytest.mark.parametrize("task", list(SPECS))
def test_plan_on_a_measured_campaign_carries_its_check_against_held_out_readings(example_inputs, task):
    tmp, inputs = example_inputs
    doc = _run(tmp, inputs, task, f"v_{task}", {"radius_m": 5.0})
    v = doc["validated_on_measurements"]
    assert BLOCK_KEYS <= set(v), BLOCK_KEYS - set(v)
    assert (v["folds"], v["folds_checked"], v["seed"], v["radius_m"]) == (5, 5, 0, 5.0) and "blocked" in v["split_rule"]
    ends = {"tx", "rx"} if task == "relay" else {"tx"}
    assert set(v["ends"]) == ends and [f["fold"] for f in v["per_fold"]] == list(range(5))
    for key, e in v["ends"].items():
        assert sum(e["fold_sizes"]) == e["n_readings"] and e["k"] == 5
        for f in v["per_fold"]:
            fe = f["ends"][key]
            assert fe["n_train"] + fe["n_heldout"] == e["n_readings"] and abs(fe["train_share_realised"] - 0.8) < 0.1
            assert fe["fit_method"] == doc["maps"]["tx"]["fit_method"] or task == "collect"
    # pooled: the folds' counts add up, each row is one held-out reading of one fold, no reading twice
    assert v["heldout_count"] == len(v["points"]) == sum(f["heldout_count"] for f in v["per_fold"])
    assert v["positions"] == sum(f["positions"] for f in v["per_fold"]) == v["positions_near"] + v["left_out"]
    assert len({(p["end"], p["x_m"], p["y_m"], p["measured_db"]) for p in v["points"]}) == len(v["points"])
    if v["heldout_count"]:
        assert v["status"] == "checked" and v["rmse_db"] >= abs(v["bias_db"]) and 0.0 <= v["coverage_95"] <= 1.0
    else:
        assert v["rmse_db"] is None and " in any of the 5 folds" in v["status"]
    key = "ber" if task == "relay" else "total_j"
    assert v["predicted"]["plan"][key] > 0
    if v["realised"] is not None:
        assert v["realised"]["plan"][key] > 0 and 1 <= v["realised_folds"] <= 5
    else:
        assert v["realised_note"].startswith("not evaluated") and v["realised_folds"] == 0
    assert "validated_on_measurements" in doc["realised_note"]
    json.dumps(v, allow_nan=False)


@pytest.mark.parametrize("plan", DEFAULT_EXAMPLE_PLANS)
def test_every_default_plan_on_the_example_campaign_is_compared_with_held_out_readings(default_inputs, plan):
    """The default example plans of config/config.yaml with the stage's default validation, on the channel stage's
    grid: every one has held-out readings compared, a finite RMSE and a coverage, and every fold is checked."""
    from commaware.plans.pipeline import run_plan

    tmp, inputs, cfg = default_inputs
    out = tmp / plan
    run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", plan, cfg["plans"]["plans"][plan], inputs,
             validation=cfg["plans"]["validation"])
    v = io.read_json(out / "plan.json")["validated_on_measurements"]
    assert v["status"] == "checked" and v["folds_checked"] == v["folds"] == 5, v["status"]
    assert v["heldout_count"] > 0 and v["positions_near"] > 0
    assert math.isfinite(v["rmse_db"]) and math.isfinite(v["bias_db"]) and 0.0 <= v["coverage_95"] <= 1.0
    assert all(f["status"] == "checked" for f in v["per_fold"])


def test_pooled_folds_are_deterministic_and_the_single_split_is_their_first_fold(example_inputs):
    tmp, inputs = example_inputs
    a = _run(tmp, inputs, "drive", "det_a", {"radius_m": 5.0, "seed": 3})["validated_on_measurements"]
    b = _run(tmp, inputs, "drive", "det_b", {"radius_m": 5.0, "seed": 3})["validated_on_measurements"]
    assert a == b
    c = _run(tmp, inputs, "drive", "det_c", {"radius_m": 5.0, "seed": 4})["validated_on_measurements"]
    assert [f["ends"]["tx"]["n_heldout"] for f in a["per_fold"]] != [f["ends"]["tx"]["n_heldout"]
                                                                      for f in c["per_fold"]]
    assert a["heldout_count"] >= 1 and a["realised"] is not None  # readings near the path in some fold
    assert set(a["realised"]) == {"plan", "no planning (4.3)", "separate optimization (4.3)"}
    assert a["realised"]["plan"]["motion_j"] == pytest.approx(a["predicted"]["plan"]["motion_j"])
    one = _run(tmp, inputs, "drive", "det_one", {"radius_m": 5.0, "seed": 3, "folds_checked": 1})
    one = one["validated_on_measurements"]
    assert one["folds_checked"] == 1 and len(one["per_fold"]) == 1 and one["per_fold"][0] == a["per_fold"][0]
    assert one["heldout_count"] == a["per_fold"][0]["heldout_count"]
    off = _run(tmp, inputs, "drive", "det_off", {"enabled": False})["validated_on_measurements"]
    assert off["status"] == "not run: validation.enabled is false" and off["points"] == []


def test_nothing_within_the_radius_is_said_relative_to_it_in_the_block_and_the_report(example_inputs):
    from commaware.plans.validate_report import validation_row

    tmp, inputs = example_inputs
    doc = _run(tmp, inputs, "relay", "tiny_radius", {"radius_m": 1e-3})
    v = doc["validated_on_measurements"]
    assert v["heldout_count"] == 0 and v["rmse_db"] is None and v["coverage_95"] is None
    assert v["status"].startswith("no held-out reading within 0.001 m of the measured hops")
    assert v["status"].endswith("in any of the 5 folds") and v["realised"] is None
    row = validation_row(doc)
    assert row[5] == v["status"] and row[7] == "n/a"
    json.dumps(v, allow_nan=False)


def test_simulated_campaign_is_checked_on_its_true_field_not_on_readings(example_inputs):
    """A plan whose campaign has a true field gets no validated_on_measurements block (None)."""
    from commaware.channel.pipeline import fit_campaign, predict_campaign, simulate_campaign
    from commaware.plans.pipeline import run_plan

    tmp, _ = example_inputs
    sim = {"params": {"alpha_db": 94.0, "n_pl": 4.4, "xi2_db": 6.76, "beta_m": 22.6, "rho2_db": 0.0},
           "multipath": "rician", "k_ric": 3.9, "extent_m": [0.0, 40.0, 0.0, 40.0], "step_m": 2.0,
           "q_b": [0.0, 0.0], "fraction": 0.2, "seed": 2}
    c = tmp / "sim"
    simulate_campaign(c / "c.csv", c / "c.yaml", c / "truth.npz", "sim", sim)
    fit_campaign(c / "c.csv", c / "c.yaml", c / "fit.json", None, "sim")
    predict_campaign(c / "c.csv", c / "c.yaml", c / "fit.json", c / "p.npz", None, "sim", ["prob_plsh"], sim, 20)
    inputs = {"sim": {"fit": str(c / "fit.json"), "npz": str(c / "p.npz"), "meta": str(c / "c.yaml"),
                      "truth": str(c / "truth.npz"), "csv": str(c / "c.csv")}}
    spec = {"task": "drive", "tx": {"campaign": "sim", "tx_id": "tx"}, "path_m": [[5.0, 30.0], [30.0, 30.0]],
            "q_bits_per_hz": 200.0, "t_tot_s": 100.0}
    out = c / "plan"
    run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", "sim_drive", spec, inputs)
    doc = io.read_json(out / "plan.json")
    assert doc["validated_on_measurements"] is None and doc["realised_on_true_field"]["plan"]["total_j"] > 0


def test_report_table_and_route_figure(example_inputs):
    from commaware.plans.pipeline import summarise
    from commaware.plans.validate_report import VALIDATION_COLUMNS, validation_figure

    tmp, inputs = example_inputs
    docs = [_run(tmp, inputs, t, f"rep_{t}", {"radius_m": 5.0}) for t in ("drive", "visit", "relay")]
    jsons = [tmp / f"rep_{t}" / "plan.json" for t in ("drive", "visit", "relay")]
    figs = [tmp / f"rep_{t}" / "plan.png" for t in ("drive", "visit", "relay")]
    vfigs = [tmp / f"rep_{t}" / "validation.png" for t in ("drive", "visit")]
    for j, f in zip(jsons, vfigs):
        validation_figure(f, j)
        assert f.stat().st_size > 0
    summarise(tmp / "plans.json", [str(p) for p in jsons], [str(p) for p in figs],
              validation_figures=[str(p) for p in vfigs])
    section = io.read_json(tmp / "plans.json")
    tab = section["tables"][-1]
    assert tab["columns"] == VALIDATION_COLUMNS and [r[0] for r in tab["rows"]] == [d["plan"] for d in docs]
    assert len(section["figures"]) == 5 and section["figures"][-1]["path"] == str(vfigs[-1])
    assert "held-out readings" in section["intro"]
    for row, doc in zip(tab["rows"], docs):
        v = doc["validated_on_measurements"]
        assert row[3].startswith("5 (") and row[5].startswith(f"{v['heldout_count']} (")


# ----------------------------------------------------------------------------- the real datasets' plans
REAL_PLANS = {"danis_relay": ("danis_ble_tetam", ["danis_sensor12", "danis_sensor32"]),
              "powder_drive": ("powder_frs_outdoor", ["powder_cbrssdr1-honors-comp"])}


@pytest.mark.parametrize("plan", sorted(REAL_PLANS))
def test_real_dataset_plan_is_checked_against_its_held_out_readings(real_data, tmp_path, plan):
    """The default real-data plans of config/config.yaml (skipped when ../shared/data/real is absent): the channel
    stage's steps on their links, then the plan; its block is complete and JSON-clean whatever the count near."""
    import yaml

    from commaware.channel.pipeline import fit_campaign, ingest_real, predict_campaign
    from commaware.plans.pipeline import run_plan

    dataset, links = REAL_PLANS[plan]
    if not (real_data / dataset).is_dir():
        pytest.skip(f"real dataset {dataset} not present under {real_data}")
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    spec = cfg["plans"]["plans"][plan]
    files = {c: (tmp_path / f"{c}.csv", tmp_path / f"{c}.yaml") for c in links}
    ingest_real(dataset, real_data / dataset, {c: (str(a), str(b)) for c, (a, b) in files.items()},
                min_samples=int(cfg["channel"]["real"].get("min_samples", 30)))
    inputs = {}
    for c, (csv, meta) in files.items():
        fit, npz = tmp_path / f"{c}.json", tmp_path / f"{c}.npz"
        fit_campaign(csv, meta, fit, None, c)
        predict_campaign(csv, meta, fit, npz, None, c, ["prob_plsh"], None,
                         int(cfg["channel"]["predict"]["real_grid_cells"]))
        inputs[c] = {"fit": str(fit), "npz": str(npz), "meta": str(meta), "truth": None, "csv": str(csv)}
    out = tmp_path / plan
    run_plan(out / "plan.json", out / "plan.csv", out / "plan.png", plan, spec, inputs,
             validation=cfg["plans"]["validation"])
    v = io.read_json(out / "plan.json")["validated_on_measurements"]
    assert BLOCK_KEYS <= set(v) and v["positions"] == v["positions_near"] + v["left_out"] >= 1
    json.dumps(v, allow_nan=False)
