"""User campaigns (channel.tables) get the real datasets' quality check (issue 14, point 5)."""

import pandas as pd
import pytest

from commaware.channel.pipeline import table_quality_step
from commaware.channel.summary import _user_campaign_quality
from commaware.claims.ch2 import METHOD
from conftest import REPO

QUALITY = dict(seed=7, kfold=3, block_betas=3.0, min_block_m=2.0, holdout_fractions=[0.10], holdout_repeats=1,
               max_link_points=200, max_cv_points=120)


@pytest.fixture(scope="module")
def example_quality(tmp_path_factory):
    out = tmp_path_factory.mktemp("tq") / "table_example.csv"
    table_quality_step(REPO / "data/example/example.csv", REPO / "data/example/example.yaml", out, "example", QUALITY)
    return out


def test_every_link_of_the_campaign_is_validated_like_the_real_data(example_quality):
    df = pd.read_csv(example_quality)
    assert set(df["dataset"]) == {"example"}
    assert set(df["link"]) == {"ap1", "ap2"}  # the two transmitters of data/example/example.yaml
    assert set(df["scheme"]) == {"blocked_k3", "random_10pct"}
    assert {METHOD, "gstools/uk"} <= set(df["method"])
    # the declared method and gstools saw the same folds (same training and test sizes)
    keys = ["link", "scheme", "fold"]
    a = df[df.method == METHOD].set_index(keys)[["n_train", "n_test"]].sort_index()
    b = df[df.method == "gstools/uk"].set_index(keys)[["n_train", "n_test"]].sort_index()
    assert a.equals(b)
    assert (df.loc[df.error.fillna("") == "", "total_s"] > 0).all()


def test_report_shows_rmse_and_coverage_per_campaign(example_quality):
    tab, note = _user_campaign_quality({"example": str(example_quality)}, ["example", "other"])
    cols = tab["columns"] if isinstance(tab, dict) else tab.columns
    rows = tab["rows"] if isinstance(tab, dict) else tab.rows
    for c in ("campaign", "scheme", "mean_rmse_method_db", "mean_rmse_gstools_db", "coverage_method",
              "coverage_gstools"):
        assert c in cols
    assert sorted(r[cols.index("scheme")] for r in rows) == ["blocked_k3", "random_10pct"]
    df = pd.read_csv(example_quality)
    ok = df[(df.method == METHOD) & (df.error.fillna("") == "") & (df.scheme == "blocked_k3")]
    row = next(r for r in rows if r[cols.index("scheme")] == "blocked_k3")
    assert row[cols.index("coverage_method")] == pytest.approx(ok.coverage95.mean(), abs=1e-4)
    assert "User campaign example" in note and "RMSE" in note and "coverage" in note
    assert "without a quality check (channel.quality.tables is off): other" in note


def test_no_comparison_no_table():
    tab, note = _user_campaign_quality({}, ["example"])
    assert tab is None and "example" in note


def _one_link_campaign(tmp_path, tx):
    import yaml

    df = pd.read_csv(REPO / "data/example/example.csv")
    meta = yaml.safe_load((REPO / "data/example/example.yaml").read_text())
    meta["tx"] = {tx: meta["tx"][tx]}
    meta["name"] = f"example_{tx}"
    csv, yml = tmp_path / f"{tx}.csv", tmp_path / f"{tx}.yaml"
    df[df.tx_id == tx].to_csv(csv, index=False)
    yml.write_text(yaml.safe_dump(meta))
    return csv, yml


def test_one_job_per_real_link_gives_the_rows_of_the_per_dataset_run(tmp_path):
    """The real datasets' quality check runs one job per link (issue 14, point 3): link i of the sorted
    dataset gets the seed [seed, i] of `run_real_comparison`, so its rows are those of the per-dataset run."""
    from commaware.channel.pipeline import _load_links
    from commaware.channel.quality import run_real_comparison
    from commaware.channel.quality_steps import concat_quality_step, link_kwargs, real_link_quality_step

    files = {tx: _one_link_campaign(tmp_path, tx) for tx in ("ap1", "ap2")}
    links = {tx: next(iter(_load_links(*f).values())) for tx, f in files.items()}
    whole = run_real_comparison(links, "ds", seed=QUALITY["seed"], **link_kwargs(QUALITY))
    outs = []
    for i, tx in enumerate(sorted(files)):
        out = tmp_path / f"rows_{tx}.csv"
        real_link_quality_step(*files[tx], out, "ds", tx, i, QUALITY)
        outs.append(str(out))
    concat_quality_step(outs, tmp_path / "real_ds.csv")
    per_link = pd.read_csv(tmp_path / "real_ds.csv")
    from commaware.report.present import is_timing_column

    cols = [c for c in whole.columns if not is_timing_column(c) and c != "error"]
    pd.testing.assert_frame_equal(per_link[cols].reset_index(drop=True), whole[cols].reset_index(drop=True),
                                  check_dtype=False, rtol=1e-9)


def test_a_real_link_table_must_hold_one_transmitter(tmp_path):
    from commaware.channel.quality_steps import real_link_quality_step

    with pytest.raises(ValueError, match="exactly one transmitter, found 2"):
        real_link_quality_step(REPO / "data/example/example.csv", REPO / "data/example/example.yaml",
                               tmp_path / "x.csv", "ds", "example", 0, QUALITY)
    assert not (tmp_path / "x.csv").exists()
