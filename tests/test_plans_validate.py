"""Plans checked against measurements (commaware.plans.validate): the comparison against held-out readings,
the blocked split, and the validated_on_measurements block of plan.json on a measured campaign."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from commaware import io
from commaware.channel import ChannelParams
from commaware.channel.maps import predict_map
from commaware.plans.validate import Z_95, blocked_holdout, compare_at, summarise_points, validation_settings
from conftest import REPO

EXAMPLE_CSV = REPO / "data" / "example" / "example.csv"
EXAMPLE_YAML = REPO / "data" / "example" / "example.yaml"
#: the Fig. 3.8 path loss and shadowing power (dB re 1/W), a 2 m decorrelation and 1 dB² of multipath: 10 % of a
#: 0.25 m grid resolves the shadowing, so the map predicts much better than the prior sqrt(chi^2)
PARAMS = ChannelParams(alpha_db=35.21, n_pl=2.32, xi2_db=11.68, beta_m=2.0, rho2_db=1.0)
BLOCK_KEYS = {"status", "train_share", "split_rule", "seed", "radius_m", "radius_rule", "ends", "positions",
              "heldout_count", "left_out", "readings_near", "rmse_db", "bias_db", "coverage_95", "predicted",
              "realised", "realised_basis", "realised_note", "note", "points"}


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
    """Readings = the true field + 0.3 dB noise at 300 cells the map was not built from, each position its
    own cell's reading: RMSE about the predicted spread (well below the prior's sqrt(chi^2)), no bias, coverage of
    the 95 % interval near 0.95, every position counted."""
    field, m, rest = simulated
    rng = np.random.default_rng(3)
    pos = rng.choice(rest, 300, replace=False)
    pts = field.grid.points
    reading = field.total_db.ravel() + 0.3 * rng.standard_normal(field.total_db.size)
    mean, var = m.sample(pts[pos])
    rows, near = compare_at(pts[pos], mean, var, pts[rest], reading[rest], radius_m=0.1)
    s = summarise_points(rows)
    assert s["positions"] == s["heldout_count"] == 300 and s["left_out"] == 0
    assert all(i.size == 1 for i in near) and s["readings_near"] == 300
    spread = math.sqrt(float(np.mean(var)))
    assert 0.75 * spread < s["rmse_db"] < 1.25 * spread and s["rmse_db"] < 0.6 * math.sqrt(PARAMS.chi2_db)
    assert abs(s["bias_db"]) < 3.0 * spread / math.sqrt(300)
    assert 0.88 <= s["coverage_95"] <= 0.99
    err = np.array([r["predicted_db"] - r["measured_db"] for r in rows])
    sd = np.array([r["sd_db"] for r in rows])
    assert s["coverage_95"] == pytest.approx(float(np.mean(np.abs(err) <= Z_95 * sd)))


def test_no_reading_near_says_so_without_nan(simulated):
    field, m, rest = simulated
    pts = field.grid.points[rest[:5]]
    mean, var = m.sample(pts)
    far = pts + 100.0
    rows, near = compare_at(pts, mean, var, far, np.zeros(5), radius_m=1.0)
    s = summarise_points(rows)
    assert (s["heldout_count"], s["left_out"], s["rmse_db"], s["coverage_95"]) == (0, 5, None, None)
    assert all(r["measured_db"] is None and r["n_readings"] == 0 for r in rows)
    json.dumps(io.to_jsonable({"rows": rows, **s}), allow_nan=False)
    rows, _ = compare_at(pts, mean, var, np.zeros((0, 2)), np.zeros(0), radius_m=1.0)  # no held-out reading at all
    assert summarise_points(rows)["heldout_count"] == 0


def test_blocked_holdout_is_seeded_whole_blocks_and_near_the_declared_share():
    rng = np.random.default_rng(0)
    q = rng.random((600, 2)) * 40.0
    a = blocked_holdout(q, 2.0, 0.8, np.random.default_rng([0, 0]))
    b = blocked_holdout(q, 2.0, 0.8, np.random.default_rng([0, 0]))
    c = blocked_holdout(q, 2.0, 0.8, np.random.default_rng([1, 0]))
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[1], c[1])
    train, test, k, block = a
    assert k == 5 and train.size + test.size == 600 and not set(train) & set(test)
    assert abs(train.size / 600 - 0.8) < 0.03
    cell = [tuple(v) for v in np.floor((q - q.min(axis=0)) / block).astype(int)]
    assert not {cell[i] for i in train} & {cell[i] for i in test}  # no block on both sides
    tr, te, k, _ = blocked_holdout(q, 2.0, 0.25, np.random.default_rng([0, 0]))  # a small training share
    assert k == 4 and abs(tr.size / 600 - 0.25) < 0.03


def test_radius_default_is_the_larger_of_2_m_and_the_cell():
    s = validation_settings("p1")
    assert s.radius_for(0.5) == (2.0, "default: the larger of 2 m and the map cell")
    assert s.radius_for(40.0)[0] == 40.0
    assert validation_settings("p1", {"radius_m": 3.0}).radius_for(40.0) == (3.0, "validation.radius_m")
    # a plan's own key overrides the stage's
    assert validation_settings("p1", {"train_share": 0.7}, {"validation": {"train_share": 0.6}}).train_share == 0.6


# ----------------------------------------------------------------------------- plan.json on a measured campaign
SPECS = {
    "drive": {"path_m": [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]], "q_bits_per_hz": 500.0, "t_tot_s": 120.0},
    "visit": {"start_m": [38.0, 28.0], "pois_m": [[30.0, 20.0], [20.0, 25.0], [10.0, 28.0]], "q_bits_per_hz": 50.0,
              "t_tot_s": 200.0},
    "relay": {"rx": {"campaign": "example", "tx_id": "ap2"}, "n_routers": 1},
    "collect": {"layout": {"kind": "uniform", "m_sensors": 20, "seed": 1}},
}


@pytest.fixture(scope="module")
def example_inputs(tmp_path_factory):
    from commaware.channel.pipeline import fit_campaign, predict_campaign

    tmp = tmp_path_factory.mktemp("validate")
    fit, npz = tmp / "fit.json", tmp / "map.npz"
    fit_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, None, "example")
    predict_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, npz, None, "example", ["prob_plsh"], None, 20)
    return tmp, {"example": {"fit": str(fit), "npz": str(npz), "meta": str(EXAMPLE_YAML), "truth": None,
                             "csv": str(EXAMPLE_CSV)}}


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
    assert v["train_share"] == 0.8 and v["seed"] == 0 and v["radius_m"] == 5.0 and "blocked" in v["split_rule"]
    ends = {"tx", "rx"} if task == "relay" else {"tx"}
    assert set(v["ends"]) == ends
    for e in v["ends"].values():
        assert e["n_train"] + e["n_heldout"] == e["n_readings"] and abs(e["train_share_realised"] - 0.8) < 0.1
        assert e["fit_method"] == doc["maps"]["tx"]["fit_method"] or task == "collect"
    assert v["positions"] == len(v["points"]) == v["heldout_count"] + v["left_out"] >= 1
    assert v["heldout_count"] == sum(p["measured_db"] is not None for p in v["points"])
    if v["heldout_count"]:
        assert v["status"] == "checked" and v["rmse_db"] >= abs(v["bias_db"]) and 0.0 <= v["coverage_95"] <= 1.0
    else:
        assert v["status"].startswith("no held-out reading within 5 m") and v["rmse_db"] is None
    key = "ber" if task == "relay" else "total_j"
    assert v["predicted"]["plan"][key] > 0
    if v["realised"] is not None:
        assert v["realised"]["plan"][key] > 0
    else:
        assert v["realised_note"].startswith("not evaluated")
    assert "validated_on_measurements" in doc["realised_note"]


def test_drive_check_realises_the_plan_on_the_readings_and_is_deterministic(example_inputs):
    tmp, inputs = example_inputs
    a = _run(tmp, inputs, "drive", "det_a", {"radius_m": 5.0, "seed": 3})["validated_on_measurements"]
    b = _run(tmp, inputs, "drive", "det_b", {"radius_m": 5.0, "seed": 3})["validated_on_measurements"]
    assert a == b
    assert a["heldout_count"] >= 1 and a["realised"] is not None  # this seed holds out readings near the path
    assert set(a["realised"]) == {"plan", "no planning (4.3)", "separate optimization (4.3)"}
    assert a["realised"]["plan"]["motion_j"] == pytest.approx(a["predicted"]["plan"]["motion_j"])
    off = _run(tmp, inputs, "drive", "det_off", {"enabled": False})["validated_on_measurements"]
    assert off["status"] == "not run: validation.enabled is false" and off["points"] == []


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
    assert BLOCK_KEYS <= set(v) and v["positions"] == v["heldout_count"] + v["left_out"] >= 1
    json.dumps(v, allow_nan=False)
