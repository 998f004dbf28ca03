"""The large-campaign benchmark: simulated campaigns, the CSV it ingests, the table; the pipeline's
large-link branch (local kriging)."""

import logging

import numpy as np
import pandas as pd
import pytest

from commaware import io
from commaware.channel import ChannelParams, table
from commaware.channel.large_bench import (
    COLUMNS,
    GRID_CELLS,
    main,
    run_benchmark,
    simulate_large_campaign,
    write_large_csv,
)
from commaware.channel.local_predict import LOCAL_K, LocalPredictor


def test_simulated_campaign_holds_out_the_map_grid():
    a = simulate_large_campaign(400, seed=3)
    b = simulate_large_campaign(400, seed=3)
    assert a["q"].shape == (400, 2) and a["grid"].shape == (GRID_CELLS**2, 2)
    for k in a:
        assert a[k].tobytes() == b[k].tobytes()
    train = {tuple(p) for p in a["q"]}
    assert len(train) == 400
    assert not train & {tuple(p) for p in a["grid"]}
    np.testing.assert_allclose(a["grid"][:, 0].min(), 0.5)
    np.testing.assert_allclose(a["grid"][:, 1].max(), 99.5)
    with pytest.raises(ValueError, match="m: must be an integer >= 3"):
        simulate_large_campaign(2)
    with pytest.raises(ValueError, match="m: at most 631601 samples fit on the benchmark lattice"):
        simulate_large_campaign(10**6)


def test_large_csv_fast_reader_equals_the_csv_reader(tmp_path, monkeypatch):
    csv, meta = tmp_path / "c.csv", tmp_path / "c.yaml"
    write_large_csv(csv, meta, 3000, seed=1)
    fast = table.read_campaign(csv, meta)
    assert fast.report["duplicate_rows"] > 0 and fast.report["censored_excluded"] > 0
    assert fast.report["rows_read"] == 3000
    monkeypatch.setattr(table, "_read_csv_fast", lambda raw: None)
    slow = table.read_campaign(csv, meta)
    pd.testing.assert_frame_equal(fast.frame, slow.frame)
    assert fast.report == slow.report


def test_fast_reader_hands_problems_to_the_csv_reader(tmp_path):
    meta = tmp_path / "m.yaml"
    meta.write_text("name: t\ntx: {a: [0.0, 0.0]}\n")
    p = tmp_path / "t.csv"
    p.write_text("x_m,y_m,rssi_dbm\n1,2,-50\n3,x,-60\n")
    with pytest.raises(table.CampaignError, match="row 3, column 'y_m': 'x' is not a number"):
        table.read_campaign(p, meta)
    p.write_text("x_m,y_m,rssi_dbm\r\n1,2,-50\r\n\r\n3,4,-60,7\r\n")
    with pytest.raises(table.CampaignError, match="row 4: expected 3 fields as in the header, found 4"):
        table.read_campaign(p, meta)
    p.write_text("x_m,y_m,rssi_dbm\n1,2,-50\n\n3,4,-60\n")
    c = table.read_campaign(p, meta)
    assert c.report["samples"] == 2


def test_benchmark_table(tmp_path):
    frame = run_benchmark(sizes=[300, 1500], csv_rows=2000, exact_max_m=300, repeats=1, seed=0)
    assert list(frame.columns) == COLUMNS
    assert list(frame["case"]) == ["fit_map", "fit_map", "ingest_csv"]
    small, large, ingest = (frame.iloc[i] for i in range(3))
    assert small["predictor"] == "exact" and large["predictor"] == "local"
    assert pd.isna(small["target_s"]) and small["meets_target"] is None
    assert small["total_s"] >= small["fit_s"] and small["peak_mb"] > 0
    # the local predictor against the exact one at m = 300 (both at the same fitted parameters)
    assert small["mean_absdiff_db"] < 0.05 and small["sd_absdiff_db"] < 0.05
    assert abs(small["rmse_local_db"] - small["rmse_exact_db"]) < 0.05
    for r in (small, large):
        assert 0.85 < r["coverage95"] <= 1.0 and 0 < r["rmse_db"] < 10
    assert pd.isna(large["mean_absdiff_db"])  # above exact_max_m: no exact map
    assert ingest["m"] == 2000 and ingest["total_s"] > 0 and ingest["write_s"] > 0
    with pytest.raises(ValueError, match="repeats: must be an integer >= 1"):
        run_benchmark(sizes=[300], csv_rows=0, repeats=0)


def test_cli_errors(capsys):
    with pytest.raises(SystemExit):
        main(["--sizes", "2", "--csv-rows", "0"])
    assert "sizes: must be an integer >= 3" in capsys.readouterr().err


def test_predict_campaign_uses_local_kriging_above_the_threshold(tmp_path, caplog):
    from commaware.channel.pipeline import predict_campaign

    sim = simulate_large_campaign(200, seed=4)
    frame = pd.DataFrame({"x_m": sim["q"][:, 0], "y_m": sim["q"][:, 1], "rssi_dbm": sim["y_db"], "tx_id": "tx"})
    meta = table.CampaignMeta(name="big", tx={"tx": (-10.0, -10.0)}, tx_power_dbm=0.0, noise_dbm=0.0)
    campaign = table.validate_frame(frame, meta)
    csv, yml, fit_json, npz = (tmp_path / n for n in ("c.csv", "c.yaml", "fit.json", "p.npz"))
    table.write_campaign(campaign, csv, yml)
    params = ChannelParams(alpha_db=35.0, n_pl=2.3, xi2_db=9.0, beta_m=5.0, rho2_db=4.0)
    io.write_json(fit_json, {"links": {"tx": {"ml": {"ok": True, "params": params.as_dict()}}}})
    with caplog.at_level(logging.INFO, logger="commaware.channel.pipeline"):
        predict_campaign(csv, yml, fit_json, npz, None, "big", ["prob_plsh", "det_pl"], None, 12, max_samples=100)
    assert f"200 samples > 100: local kriging, each grid tile conditioned on its {LOCAL_K} nearest samples" in caplog.text
    out = io.read_npz(npz)
    links = table.read_campaign(csv, yml).links()
    X, Y = np.meshgrid(out["tx__x_m"], out["tx__y_m"])
    want = LocalPredictor.from_samples(links["tx"], params).predict(np.column_stack([X.ravel(), Y.ravel()]), "prob_plsh")
    np.testing.assert_allclose(out["tx__prob_plsh__mean_db"].ravel(), want.mean_db, atol=1e-10)
    np.testing.assert_allclose(out["tx__prob_plsh__var_db"].ravel(), want.var_db, atol=1e-10)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="commaware.channel.pipeline"):
        predict_campaign(csv, yml, fit_json, npz, None, "big", ["prob_plsh"], None, 12, max_samples=200)
    assert "exact Lemma 2 on all 200 samples" in caplog.text


def test_canonical_csv_writer_matches_pandas():
    rng = np.random.default_rng(0)
    special = np.array([0.0, -0.0, 1e22, 1e-7, 1e16, 5e-324, 0.1 + 0.2, 3.0, -2.5e-5, 1e15, 123.0])
    n = 5000 + special.size
    frame = pd.DataFrame({
        "x_m": np.concatenate([rng.normal(0, 1e3, 5000), special]),
        "y_m": np.concatenate([rng.lognormal(0, 30, 5000), special[::-1]]),
        "tx_id": pd.Series(rng.choice(["a", "tx-2", "b_c"], n), dtype=object),
        "t_s": np.round(rng.uniform(0, 1e5, n), 1),
    })
    want = frame.to_csv(index=False, lineterminator="\n")
    assert table.canonical_csv_text(frame) == want
    quoted = frame.copy()
    quoted.loc[3, "tx_id"] = 'a,"b"'
    assert table.canonical_csv_text(quoted) == quoted.to_csv(index=False, lineterminator="\n")
