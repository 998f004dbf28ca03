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
