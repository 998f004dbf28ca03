"""Canonical RSSI table (commaware.channel.table): validation error paths, counts, round trip."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from commaware.channel.table import (
    MIN_DISTANCE_M,
    NUMERIC_COLUMNS,
    OPTIONAL_COLUMNS,
    REQUIRED_COLUMNS,
    SCHEMA_DIR,
    Campaign,
    CampaignError,
    CampaignMeta,
    meta_schema,
    meta_to_dict,
    read_campaign,
    read_meta,
    table_schema,
    validate_frame,
    write_campaign,
)
from commaware.channel.types import ChannelError, LinkSamples

REPO = Path(__file__).resolve().parents[1]

META_2TX = """\
name: t
tx:
  a: [0.0, 0.0]
  b: [10.0, 0.0]
tx_power_dbm: 20
noise_dbm: -90
censor_floor_dbm: -100
"""


def write(tmp_path: Path, text: str | bytes, name: str = "c.csv") -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text, encoding="utf-8")
    return p


@pytest.fixture
def meta_path(tmp_path):
    return write(tmp_path, META_2TX, "m.yaml")


def err(tmp_path, csv_text, meta_path) -> CampaignError:
    p = write(tmp_path, csv_text)
    with pytest.raises(CampaignError) as info:
        read_campaign(p, meta_path)
    return info.value


# ------------------------------------------------------------------ happy path and counts


def test_read_counts_cnr_and_order(tmp_path, meta_path):
    csv = (
        "x_m,y_m,rssi_dbm,tx_id,extra\n"
        "3,4,-60,a,foo\n"  # d = 5
        "1,0,-101,a,x\n"  # censored (<= -100)
        "12,0,-50,b,y\n"
        "\n"  # blank line: skipped, numbering kept
        "12,0,-54,b,z\n"  # duplicate of line 4 -> averaged to -52
        "1,1,-100,b,w\n"  # censored (== floor)
    )
    c = read_campaign(write(tmp_path, csv), meta_path)
    assert isinstance(c, Campaign)
    r = c.report
    assert r["rows_read"] == 5
    assert r["censored_excluded"] == 2
    assert r["duplicate_rows"] == 1 and r["duplicates_merged"] == 1
    assert r["samples"] == 2
    assert r["ignored_columns"] == ["extra"]
    assert r["per_tx"]["a"] == {"rows_read": 2, "censored_excluded": 1, "duplicate_rows": 0,
                                "duplicates_merged": 0, "samples": 1}
    assert r["per_tx"]["b"]["censored_excluded"] == 1 and r["per_tx"]["b"]["duplicates_merged"] == 1
    f = c.frame
    assert list(f.columns) == ["x_m", "y_m", "rssi_dbm", "tx_id", "cnr_db"]
    assert list(f["tx_id"]) == ["a", "b"]
    assert f["rssi_dbm"].tolist() == [-60.0, -52.0]
    # CNR_dB = rssi - tx power - noise power
    np.testing.assert_allclose(f["cnr_db"], f["rssi_dbm"] - 20.0 + 90.0)
    links = c.links()
    assert set(links) == {"a", "b"}
    assert isinstance(links["a"], LinkSamples)
    np.testing.assert_allclose(links["a"].distances_m, [5.0])
    np.testing.assert_allclose(links["b"].q_b, [10.0, 0.0])
    assert links["b"].name == "t/b"
    np.testing.assert_allclose(links["b"].y_db, [-52.0 - 20.0 + 90.0])


def test_defaults_1w_and_zero_noise_single_tx_without_tx_id(tmp_path):
    m = write(tmp_path, "name: one\ntx: {base: [0, 0, 1.5]}\n", "m.yaml")
    meta = read_meta(m)
    assert meta.tx_power_dbm == 30.0 and meta.noise_dbm == 0.0 and meta.duplicates == "average"
    assert meta.tx == {"base": (0.0, 0.0, 1.5)} and meta.dim == 3
    c = read_campaign(write(tmp_path, "x_m,y_m,z_m,rssi_dbm\n3,4,1.5,-70\n0,0,0,-40\n"), m)
    assert c.dim == 3 and list(c.frame["tx_id"]) == ["base", "base"]
    np.testing.assert_allclose(c.frame["cnr_db"], c.frame["rssi_dbm"] - 30.0)
    # 3-D distance: (0,0,0) is 1.5 m from (0,0,1.5)
    np.testing.assert_allclose(sorted(c.links()["base"].distances_m), [1.5, 5.0])


def test_sorting_is_deterministic_and_independent_of_row_order(tmp_path):
    meta = CampaignMeta("s", {"a": (0.0, 0.0), "b": (50.0, 50.0)})
    rng = np.random.default_rng(3)
    n = 40
    f = pd.DataFrame({"x_m": rng.uniform(1, 20, n).round(1), "y_m": rng.uniform(1, 20, n).round(1),
                      "rssi_dbm": rng.normal(-70, 5, n), "tx_id": rng.choice(["a", "b"], n)})
    c1 = validate_frame(f, meta)
    c2 = validate_frame(f.iloc[rng.permutation(n)].reset_index(drop=True), meta)
    pd.testing.assert_frame_equal(c1.frame, c2.frame)
    assert c1.frame["tx_id"].is_monotonic_increasing


def test_average_duplicates_in_db_and_earliest_time(tmp_path):
    meta = CampaignMeta("d", {"a": (0.0, 0.0)})
    f = pd.DataFrame({"x_m": [1.0, 1.0, 1.0, 2.0], "y_m": [1.0, 1.0, 1.0, 0.0],
                      "rssi_dbm": [-60.0, -70.0, -80.0, -50.0], "t_s": [5.0, 3.0, 9.0, 1.0]})
    c = validate_frame(f, meta)
    assert c.report["duplicates_merged"] == 2
    row = c.frame[c.frame["x_m"] == 1.0].iloc[0]
    assert row["rssi_dbm"] == pytest.approx(-70.0)  # arithmetic mean in dB, not of powers
    assert row["t_s"] == 3.0
    # sorted by t_s within a transmitter
    assert c.frame["t_s"].tolist() == [1.0, 3.0]


def test_keep_duplicates(tmp_path):
    meta = CampaignMeta("k", {"a": (0.0, 0.0)}, duplicates="keep")
    f = pd.DataFrame({"x_m": [1.0, 1.0], "y_m": [1.0, 1.0], "rssi_dbm": [-60.0, -70.0]})
    c = validate_frame(f, meta)
    assert c.report["samples"] == 2 and c.report["duplicate_rows"] == 1 and c.report["duplicates_merged"] == 0


def test_refuse_duplicates_names_both_rows(tmp_path):
    m = write(tmp_path, "name: r\ntx: {a: [0, 0]}\nduplicates: refuse\n", "m.yaml")
    e = err(tmp_path, "x_m,y_m,rssi_dbm\n1,2,-50\n5,5,-60\n1,2,-55\n", m)
    assert e.row == 4 and "row 2" in str(e) and "duplicates: refuse" in str(e)
    assert str(e).startswith(str(tmp_path / "c.csv") + ": row 4, column 'x_m,y_m':")


# ------------------------------------------------------------------ error paths (CSV)


@pytest.mark.parametrize(
    "csv, row, column, words",
    [
        ("x_m,rssi_dbm,tx_id\n1,-50,a\n", 1, "y_m", "required column is missing"),
        ("y_m,x_m,tx_id\n1,2,a\n", 1, "rssi_dbm", "required column is missing"),
        ("x_m,y_m,rssi_dbm\n1,2,-50\n", 1, "tx_id", "2 transmitters"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n1,abc,-50,a\n", 3, "y_m", "'abc' is not a number"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n1,2,,a\n", 3, "rssi_dbm", "missing value"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,NaN,a\n", 2, "rssi_dbm", "NaN"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n2,inf,-50,a\n", 3, "y_m", "infinite"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n1,2,-50,zz\n", 3, "tx_id", "'zz' is not in the metadata"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,\n", 2, "tx_id", "missing tx_id"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n\n10,0,-40,b\n", 4, "x_m,y_m", "0 m from transmitter 'b'"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n0.0001,0,-40,a\n", 3, "x_m,y_m", "at least"),
        ("x_m,y_m,rssi_dbm,x_m\n1,2,-50,3\n", 1, "x_m", "duplicate header name"),
        ("x_m,y_m,z_m,rssi_dbm,tx_id\n1,2,0,-50,a\n", None, "z_m", "3-D"),
        ("x_m,y_m,rssi_dbm,tx_id\n1,2,-101,a\n3,3,-120,b\n", None, "rssi_dbm", "all 2 rows are censored"),
    ],
)
def test_csv_errors_name_file_row_column(tmp_path, meta_path, csv, row, column, words):
    e = err(tmp_path, csv, meta_path)
    assert isinstance(e, ChannelError) and isinstance(e, ValueError)
    assert e.source == str(tmp_path / "c.csv")
    assert e.row == row and e.column == column
    assert words in str(e)
    prefix = f"{tmp_path / 'c.csv'}: " + (f"row {row}, " if row else "") + f"column '{column}': "
    assert str(e).startswith(prefix), str(e)


def test_more_bad_values_are_counted(tmp_path, meta_path):
    e = err(tmp_path, "x_m,y_m,rssi_dbm,tx_id\n1,x,-50,a\n1,y,-50,a\n1,z,-50,a\n", meta_path)
    assert e.row == 2 and "(and 2 more bad values in this column)" in str(e)


@pytest.mark.parametrize(
    "content, row, words",
    [
        (b"", None, "empty file"),
        (b"\n  \n", None, "empty file"),
        (b"x_m,y_m,rssi_dbm,tx_id\n", 1, "no data rows"),
        (b"x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n3,4,-5\xe9,a\n", 3, "not valid UTF-8"),
        (b"x_m,y_m,rssi_dbm,tx_id\n1,2,-50,a\n1,2,-50,a,9\n", 3, "expected 4 fields"),
        (b"x_m,,rssi_dbm,tx_id\n1,2,-50,a\n", 1, "header field 2 is empty"),
        (b'x_m,y_m,rssi_dbm,tx_id\n1,2,"-50"x,a\n', 2, "malformed CSV"),
    ],
)
def test_file_level_errors(tmp_path, meta_path, content, row, words):
    e = err(tmp_path, content, meta_path)
    assert e.row == row and words in str(e), str(e)
    assert str(e).startswith(str(tmp_path / "c.csv") + ": ")


def test_latin1_file_is_refused_not_a_traceback(tmp_path, meta_path):
    e = err(tmp_path, "x_m,y_m,rssi_dbm,tx_id,note\n1,2,-50,a,caf\u00e9\n".encode("latin-1"), meta_path)
    assert e.row == 2 and "UTF-8" in str(e)


def test_utf8_bom_and_crlf_are_accepted(tmp_path, meta_path):
    c = read_campaign(write(tmp_path, "\ufeffx_m,y_m,rssi_dbm,tx_id\r\n1,2,-50,a\r\n3,4,-60,b\r\n"), meta_path)
    assert c.report["samples"] == 2


def test_missing_file(tmp_path, meta_path):
    with pytest.raises(CampaignError, match="table file not found"):
        read_campaign(tmp_path / "nope.csv", meta_path)
    with pytest.raises(CampaignError, match="metadata file not found"):
        read_campaign(write(tmp_path, "x_m,y_m,rssi_dbm\n1,2,-3\n"), tmp_path / "nope.yaml")


def test_2d_table_with_3d_transmitter(tmp_path):
    m = write(tmp_path, "name: t\ntx: {a: [0, 0, 2]}\n", "m.yaml")
    e = err(tmp_path, "x_m,y_m,rssi_dbm\n1,2,-50\n", m)
    assert e.column == "z_m" and "3-D" in str(e)


def test_error_pickles():
    e = CampaignError("f: row 2: x", source="f", row=2)
    assert str(pickle.loads(pickle.dumps(e))) == "f: row 2: x"


# ------------------------------------------------------------------ in-memory frames


def test_validate_frame_row_convention_and_numeric_dtypes():
    meta = CampaignMeta("f", {"a": (0.0, 0.0)})
    f = pd.DataFrame({"x_m": [1.0, np.nan], "y_m": [1.0, 2.0], "rssi_dbm": [-50.0, -60.0]})
    with pytest.raises(CampaignError) as info:
        validate_frame(f, meta, source="mem")
    assert str(info.value).startswith("mem: row 3, column 'x_m': NaN")
    with pytest.raises(CampaignError, match="row 12, column 'x_m'"):
        validate_frame(f, meta, source="mem", row_numbers=[11, 12])
    f2 = pd.DataFrame({"x_m": [1, 2], "y_m": [1.0, np.inf], "rssi_dbm": [-50, -60]})
    with pytest.raises(CampaignError, match="row 3, column 'y_m': infinite"):
        validate_frame(f2, meta)
    f3 = pd.DataFrame({"x_m": [True, False], "y_m": [1.0, 2.0], "rssi_dbm": [-50, -60]})
    with pytest.raises(CampaignError, match="column 'x_m'"):
        validate_frame(f3, meta)
    with pytest.raises(CampaignError, match="no data rows"):
        validate_frame(f.iloc[:0], meta)
    with pytest.raises(CampaignError, match="duplicate column name"):
        validate_frame(pd.DataFrame([[1.0, 2.0, -5.0, 3.0]], columns=["x_m", "y_m", "rssi_dbm", "x_m"]), meta)


def test_integer_tx_ids_match_yaml_integer_keys(tmp_path):
    m = write(tmp_path, "name: n\ntx:\n  1: [0, 0]\n  2: [5, 5]\n", "m.yaml")
    c = read_campaign(write(tmp_path, "x_m,y_m,rssi_dbm,tx_id\n1,1,-50,1\n2,2,-50,2\n"), m)
    assert set(c.links()) == {"1", "2"}


# ------------------------------------------------------------------ metadata


@pytest.mark.parametrize(
    "text, key, words",
    [
        ("tx: {a: [0, 0]}\n", "name", "required key is missing"),
        ("name: x\n", "tx", "required key is missing"),
        ("name: x\ntx: {}\n", "tx", "non-empty"),
        ("name: x\ntx: {a: [0]}\n", "tx.a", "too short"),
        ("name: x\ntx: {a: [0, 1, 2, 3]}\n", "tx.a", "too long"),
        ("name: x\ntx: {a: [0, north]}\n", "tx.a.1", "not of type 'number'"),
        ("name: x\ntx: {a: [0, 0], b: [1, 1, 1]}\n", "tx.b", "3-D but 'a' is 2-D"),
        ("name: x\ntx: {a: [0, .inf]}\n", "tx.a", "non-finite"),
        ("name: x\ntx: {a: [0, 0]}\ntx_power: 20\n", "tx_power", "unknown key"),
        ("name: x\ntx: {a: [0, 0]}\ntx_power_dbm: high\n", "tx_power_dbm", "not of type 'number'"),
        ("name: x\ntx: {a: [0, 0]}\nduplicates: median\n", "duplicates", "is not one of"),
        ("name: 'my campaign'\ntx: {a: [0, 0]}\n", "name", "does not match"),
        ("name: x\ntx: {a: [0, 0]}\nfrequency_hz: -5\n", "frequency_hz", "less than or equal"),
    ],
)
def test_meta_errors_name_file_and_key(tmp_path, text, key, words):
    p = write(tmp_path, text, "m.yaml")
    with pytest.raises(CampaignError) as info:
        read_meta(p)
    e = info.value
    assert e.key == key, str(e)
    assert str(e).startswith(f"{p}: key '{key}': ") and words in str(e), str(e)


@pytest.mark.parametrize("text, words", [("", "empty metadata"), ("- a\n- b\n", "mapping"),
                                         ("name: [unclosed\n", r"not valid YAML \(line")])
def test_meta_file_errors(tmp_path, text, words):
    p = write(tmp_path, text, "m.yaml")
    with pytest.raises(CampaignError, match=words):
        read_meta(p)


def test_meta_exponent_floats_and_in_memory_checks(tmp_path):
    meta = read_meta(write(tmp_path, "name: x\ntx: {a: [0, 0]}\nfrequency_hz: 2.4e9\n", "m.yaml"))
    assert meta.frequency_hz == 2.4e9
    with pytest.raises(CampaignError, match="key 'duplicates'"):
        CampaignMeta("x", {"a": (0, 0)}, duplicates="median")
    with pytest.raises(CampaignError, match="key 'tx.b'"):
        CampaignMeta("x", {"a": (0, 0), "b": (0, 0, 0)})


# ------------------------------------------------------------------ round trip and schemas


def test_round_trip_is_exact_and_deterministic(tmp_path):
    rng = np.random.default_rng(11)
    n = 60
    meta = CampaignMeta("rt", {"a": (0.1, 0.2, 0.3), "b": (7.0, 7.0, 1.0)}, tx_power_dbm=17.3,
                        noise_dbm=-97.1, frequency_hz=9.15e8, censor_floor_dbm=-110.0,
                        description="round trip: with 'quotes' and unicode \u00b5", citation="c", license="CC0-1.0")
    f = pd.DataFrame({"x_m": rng.uniform(1, 30, n), "y_m": rng.uniform(1, 30, n), "z_m": rng.uniform(0, 3, n),
                      "rssi_dbm": rng.normal(-70, 10, n) / 3.0, "tx_id": rng.choice(["a", "b"], n),
                      "t_s": rng.uniform(0, 1e9, n)})
    c = validate_frame(f, meta)
    csv1, yml1 = tmp_path / "a" / "c.csv", tmp_path / "a" / "c.yaml"
    write_campaign(c, csv1, yml1)
    back = read_campaign(csv1, yml1)
    assert back.meta == c.meta
    pd.testing.assert_frame_equal(back.frame, c.frame, check_exact=True)
    csv2, yml2 = tmp_path / "b" / "c.csv", tmp_path / "b" / "c.yaml"
    write_campaign(back, csv2, yml2)
    assert csv1.read_bytes() == csv2.read_bytes() and yml1.read_bytes() == yml2.read_bytes()
    assert not list((tmp_path / "a").glob("*.part"))


def test_write_is_atomic_on_failure(tmp_path, monkeypatch):
    meta = CampaignMeta("w", {"a": (0.0, 0.0)})
    c = validate_frame(pd.DataFrame({"x_m": [1.0], "y_m": [1.0], "rssi_dbm": [-50.0]}), meta)
    target = tmp_path / "c.csv"
    target.write_text("old\n")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_text", boom)
    with pytest.raises(OSError):
        write_campaign(c, target, tmp_path / "c.yaml")
    monkeypatch.undo()
    assert target.read_text() == "old\n"
    assert not list(tmp_path.glob("*.part"))


def test_schemas_are_the_single_source_of_truth():
    ts = table_schema()
    assert set(ts["required"]) == set(REQUIRED_COLUMNS)
    assert set(ts["properties"]) == set(REQUIRED_COLUMNS) | set(OPTIONAL_COLUMNS) | {"cnr_db"}
    for c in NUMERIC_COLUMNS:
        assert ts["properties"][c]["type"] == "number"
    ms = meta_schema()
    import dataclasses

    assert set(ms["properties"]) == {f.name for f in dataclasses.fields(CampaignMeta)}
    assert ms["properties"]["tx_power_dbm"]["default"] == CampaignMeta.tx_power_dbm == 30.0
    assert ms["properties"]["noise_dbm"]["default"] == CampaignMeta.noise_dbm == 0.0
    for f in dataclasses.fields(CampaignMeta):  # schema defaults == dataclass defaults
        if f.default is not dataclasses.MISSING:
            assert ms["properties"][f.name]["default"] == f.default, f.name
    assert ms["properties"]["duplicates"]["enum"] == ["average", "refuse", "keep"]
    # the workflow schemas only refer to the library's files
    for name in ("rssi_table.schema.yaml", "campaign_meta.schema.yaml"):
        wf = yaml.safe_load((REPO / "workflow" / "schemas" / name).read_text())
        assert (REPO / "workflow" / "schemas" / wf["$ref"]).resolve() == (SCHEMA_DIR / name).resolve()


def test_workflow_schema_validates_rows_like_the_library():
    jsonschema = pytest.importorskip("jsonschema")
    ts = table_schema()
    jsonschema.validate({"x_m": 1.0, "y_m": 2.0, "rssi_dbm": -50.0, "tx_id": "a"}, ts)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"x_m": 1.0, "rssi_dbm": -50.0}, ts)


def test_worked_example_is_valid_and_reproducible(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_example", REPO / "data" / "example" / "make_example.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    csv_path, meta_path = mod.write(tmp_path)
    # the committed files are exactly what the script writes
    assert csv_path.read_bytes() == (REPO / "data" / "example" / "example.csv").read_bytes()
    assert meta_path.read_bytes() == (REPO / "data" / "example" / "example.yaml").read_bytes()
    c = read_campaign(REPO / "data" / "example" / "example.csv", REPO / "data" / "example" / "example.yaml")
    assert c.report["rows_read"] <= 300
    assert c.report["censored_excluded"] > 0 and c.report["duplicates_merged"] > 0
    assert c.report["ignored_columns"] == ["operator"]
    links = c.links()
    assert set(links) == {"ap1", "ap2"}
    for link in links.values():  # CNR decreases with distance: negative slope vs log10 d
        slope = np.polyfit(np.log10(link.distances_m), link.y_db, 1)[0]
        assert slope < -10.0
    assert meta_to_dict(c.meta)["noise_dbm"] == -95.0
    assert MIN_DISTANCE_M > 0


def test_round_trip_property_any_finite_floats(tmp_path_factory):
    """write_campaign -> read_campaign is the identity on any finite values (shortest repr floats)."""
    hypothesis = pytest.importorskip("hypothesis")
    st = hypothesis.strategies
    floats = st.floats(allow_nan=False, allow_infinity=False, width=64, min_value=-1e12, max_value=1e12)

    @hypothesis.settings(max_examples=30, deadline=None, database=None, derandomize=True)
    @hypothesis.given(st.lists(st.tuples(floats, floats, floats, floats), min_size=1, max_size=8))
    def check(rows):
        meta = CampaignMeta("h", {"a": (1e13, 1e13)})  # far from every sample
        f = pd.DataFrame(rows, columns=["x_m", "y_m", "rssi_dbm", "t_s"])
        c = validate_frame(f, meta)
        d = tmp_path_factory.mktemp("h")
        write_campaign(c, d / "c.csv", d / "c.yaml")
        back = read_campaign(d / "c.csv", d / "c.yaml")
        pd.testing.assert_frame_equal(back.frame, c.frame, check_exact=True)
        assert back.meta == meta

    check()
