"""User campaigns (channel.tables) get the real datasets' quality check (issue 14, point 5)."""

import pandas as pd
import pytest

from commaware.channel.pipeline import table_quality_step
from commaware.channel.summary import user_campaign_quality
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
    tab, note = user_campaign_quality({"example": str(example_quality)}, ["example", "other"])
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
    tab, note = user_campaign_quality({}, ["example"])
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
    from commaware.channel.pipeline import load_links
    from commaware.channel.quality import run_real_comparison
    from commaware.channel.quality_steps import concat_quality_step, link_kwargs, real_link_quality_step

    files = {tx: _one_link_campaign(tmp_path, tx) for tx in ("ap1", "ap2")}
    links = {tx: next(iter(load_links(*f).values())) for tx, f in files.items()}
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


# ----------------------------------------------------------------------------- the bound of a user campaign's check
BOUNDED = {**QUALITY, "holdout_fractions": [0.5], "timing_runs": 3, "table_max_points": 60}


@pytest.fixture(scope="module")
def bounded_quality(tmp_path_factory):
    import contextlib
    import io as _io

    out = tmp_path_factory.mktemp("tqb") / "table_example.csv"
    err = _io.StringIO()
    with contextlib.redirect_stderr(err):
        table_quality_step(REPO / "data/example/example.csv", REPO / "data/example/example.yaml", out, "example",
                           BOUNDED)
    return pd.read_csv(out), err.getvalue()


def test_a_campaign_larger_than_the_bound_is_checked_on_subsets_of_at_most_the_bound(bounded_quality):
    df, _ = bounded_quality
    assert (df["n_samples_link"] > BOUNDED["table_max_points"]).all()  # ~140 samples per link of the example
    assert (df["table_max_points"] == BOUNDED["table_max_points"]).all()
    assert (df["max_link_points"] == 60).all() and (df["max_cv_points"] == 60).all()
    assert set(df["n_link"]) == {BOUNDED["table_max_points"]}  # every scheme's subset is the bound itself
    assert (df["n_train"] <= BOUNDED["table_max_points"]).all() and (df["n_train"] + df["n_test"] <= 60).all()
    assert set(df["link"]) == {"ap1", "ap2"} and set(df["scheme"]) == {"blocked_k3", "random_50pct"}


def test_the_bounded_check_prints_a_line_per_link_and_per_fold_group(bounded_quality):
    df, err = bounded_quality
    lines = err.strip().splitlines()
    for link in ("ap1", "ap2"):
        ours = [x for x in lines if x.startswith(f"example/{link}")]
        assert any("checked on at most 60 (hold-outs) and 60 (blocked CV)" in x for x in ours), ours
        assert any(x.startswith(f"example/{link} blocked_k3: 3 folds on 60 samples") for x in ours), ours
        assert any(x.startswith(f"example/{link} random_50pct: 1 fold on 60 samples, 30 training and 30 test")
                   for x in ours), ours
        assert any(x.startswith(f"example/{link}: {int((df.link == link).sum())} fold rows") for x in ours), ours


def test_the_report_says_at_which_size_a_user_campaign_was_checked(bounded_quality, tmp_path):
    df, _ = bounded_quality
    path = tmp_path / "rows.csv"
    df.to_csv(path, index=False)
    _, note = user_campaign_quality({"example": str(path)}, ["example"])
    n = {link: int(g.n_samples_link.iloc[0]) for link, g in df.groupby("link")}
    assert ("Its check ran on at most 60 samples per link for the hold-outs and 60 for the blocked CV "
            "(max_link_points / max_cv_points, bounded for user campaigns by channel.quality.table_max_points = 60)"
            ) in note, note
    assert f"ap1: blocked_k3 on 60, random_50pct on 60 of {n['ap1']} samples, at most " in note, note


def test_the_bound_caps_the_real_datasets_sizes_and_never_raises_them():
    from commaware.channel.quality_steps import TABLE_MAX_POINTS, link_kwargs, table_link_kwargs

    assert table_link_kwargs({**QUALITY, "table_max_points": 60})["max_link_points"] == 60
    kw = table_link_kwargs({**QUALITY, "table_max_points": 150})
    assert (kw["max_link_points"], kw["max_cv_points"]) == (150, 120)  # 200 capped; 120 already below
    assert table_link_kwargs({**QUALITY, "table_max_points": None}) == link_kwargs(QUALITY)
    big = {**QUALITY, "max_link_points": None, "max_cv_points": None}
    kw = table_link_kwargs(big)  # no key: the default bound
    assert (kw["max_link_points"], kw["max_cv_points"]) == (TABLE_MAX_POINTS, TABLE_MAX_POINTS)


@pytest.mark.parametrize("bad", [0, 49, 100.0, "1000", True])
def test_a_bad_bound_is_refused_by_the_step(bad, tmp_path):
    from commaware.channel.quality_steps import table_link_kwargs

    with pytest.raises(ValueError, match=r"channel.quality.table_max_points must be an integer >= 50 \(samples\) "
                                         rf"or null, got {bad!r}"):
        table_link_kwargs({**QUALITY, "table_max_points": bad})


CHANNEL_SCHEMA = str(REPO / "workflow" / "schemas" / "stage_channel.schema.yaml")


@pytest.mark.parametrize("bad, words", [(49, "49 is less than the minimum of 50"),
                                        ("1000", "'1000' is not of type 'integer', 'null'"),
                                        (2.5, "2.5 is not of type 'integer', 'null'")])
def test_the_config_key_is_validated_by_the_stage_schema(bad, words):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    with pytest.raises(WorkflowError) as info:
        validate({"quality": {"table_max_points": bad}}, CHANNEL_SCHEMA)
    assert words in str(info.value) and "['quality']['table_max_points']" in str(info.value), str(info.value)


def test_the_config_key_defaults_to_the_library_bound_and_null_is_allowed():
    from snakemake.utils import validate

    from commaware.channel.quality_steps import TABLE_MAX_POINTS

    cfg = {"quality": {}}
    validate(cfg, CHANNEL_SCHEMA)
    assert cfg["quality"]["table_max_points"] == TABLE_MAX_POINTS
    validate({"quality": {"table_max_points": None}}, CHANNEL_SCHEMA)


def test_the_report_states_the_sizes_in_force_when_the_real_datasets_caps_are_lower():
    from commaware.channel.summary import checked_size

    rows = pd.DataFrame({"link": ["ap1"] * 2, "scheme": ["blocked_k5", "random_5pct"], "n_link": [400, 400],
                         "n_train": [320, 20], "n_samples_link": [9998] * 2, "table_max_points": [1000] * 2,
                         "max_link_points": [400] * 2, "max_cv_points": [400] * 2})
    text = checked_size(rows)
    assert text.startswith("Its check ran on at most 400 samples per link for the hold-outs and 400 for the blocked "
                           "CV (max_link_points / max_cv_points, bounded for user campaigns by "
                           "channel.quality.table_max_points = 1,000): ap1: blocked_k5 on 400, random_5pct on 400 "
                           "of 9,998 samples, at most 320 training samples per fold."), text
