"""Bad input, tried: malformed campaign tables/metadata and degenerate planner problems.

Contract (CONTRIBUTING.md): bad input raises ``ValueError`` (or a subclass such as
``commaware.channel.CampaignError``) whose message names the problem, or the function returns
a documented result. Never an internal traceback (IndexError, ZeroDivisionError, KeyError,
LinAlgError, TypeError, AttributeError, ...) and never a silent NaN in a result.

Every explicit case states exactly what it must give (``check(..., expect=...)``): the exception's
exact type and a fragment of its message, or a documented result with properties of that result, so
that a removed validation fails its case. The hypothesis cases (random inputs) keep the generic
contract above.

Every case tried (hypothesis examples and explicit cases) is counted; the module prints a
summary line ``bad-input cases tried: N (...)`` at the end of the run.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import string
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from commaware.channel.table import CampaignError, CampaignMeta, read_campaign, read_meta, validate_frame

COUNTS: collections.Counter = collections.Counter()
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
                    derandomize=True)

META_2TX = "name: bad\ntx:\n  a: [0.0, 0.0]\n  b: [10.0, 5.0]\ntx_power_dbm: 20\nnoise_dbm: -95\n"
META_1TX = "name: bad\ntx:\n  a: [0.0, 0.0]\n"


@pytest.fixture(scope="module", autouse=True)
def _summary(request):
    yield
    total = sum(COUNTS.values())
    line = "bad-input cases tried: %d (%s)" % (total, ", ".join(f"{k} {v}" for k, v in sorted(COUNTS.items())))
    capman = request.config.pluginmanager.get_plugin("capturemanager")
    if capman is not None:  # fixture teardown output is captured: print past the capture
        with capman.global_and_fixture_disabled():
            print("\n" + line)
    else:
        print(line)


def _has_nan(obj, depth: int = 0) -> str | None:
    """Name of the first NaN-carrying field of a result (arrays, floats, dataclasses, mappings)."""
    if depth > 4:
        return None
    if isinstance(obj, (bool, np.bool_)):
        return None
    if isinstance(obj, (float, np.floating)):
        return "value" if math.isnan(obj) else None
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and np.isnan(obj).any():
            return "array"
        return None
    if isinstance(obj, pd.DataFrame):
        num = obj.select_dtypes("number")
        return "frame" if num.isna().to_numpy().any() else None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            bad = _has_nan(getattr(obj, f.name), depth + 1)
            if bad:
                return f"{f.name}.{bad}" if bad not in ("value", "array") else f.name
        return None
    if isinstance(obj, dict):
        for k, v in obj.items():
            bad = _has_nan(v, depth + 1)
            if bad:
                return f"{k}"
        return None
    if isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            bad = _has_nan(v, depth + 1)
            if bad:
                return f"[{i}]"
    return None


#: Messages of ValueErrors raised by numpy / Python internals: they do not name the problem.
INTERNAL_MESSAGES = (
    "zero-size array to reduction operation", "operands could not be broadcast", "setting an array element",
    "could not convert string to float", "invalid literal for int", "too many values to unpack",
    "not enough values to unpack", "math domain error", "truth value of an array", "array must not contain infs",
    "cannot reshape array",
)


#: ``expect=RESULT``: the case is documented to return a result (no exception)
RESULT = "result"


def check(kind: str, fn, *args, expect=None, **kwargs):
    """Run ``fn``: a ValueError with a message, or a result without NaN; anything else fails.

    ``expect``: what this case must give, stated exactly — ``(ExceptionType, "message fragment")``
    (the exception's type must be exactly that type, not a subclass or a parent, and its message must
    contain the fragment) or ``RESULT`` (a documented result, no exception). Only the hypothesis cases,
    whose inputs are random, leave it out.
    """
    COUNTS[kind] += 1
    if expect is not None:
        out = _check(kind, fn, *args, **kwargs)
        if expect == RESULT:
            assert not isinstance(out, BaseException), f"{kind}: expected a documented result, got {out!r}"
        else:
            etype, fragment = expect
            assert type(out) is etype, f"{kind}: expected {etype.__name__}({fragment!r}), got {out!r}"
            assert fragment and fragment in str(out), f"{kind}: message {str(out)!r} lacks {fragment!r}"
        return out
    return _check(kind, fn, *args, **kwargs)


def _check(kind: str, fn, *args, **kwargs):
    try:
        out = fn(*args, **kwargs)
    except ValueError as exc:  # CampaignError, ChannelError are ValueErrors
        msg = str(exc)
        assert msg.strip(), f"{kind}: ValueError without a message"
        leaked = [m for m in INTERNAL_MESSAGES if m in msg]
        assert not leaked, f"{kind}: an internal numpy/Python ValueError leaked out instead of a clear one: {msg!r}"
        return exc
    except Exception as exc:  # noqa: BLE001 - the point of the test
        raise AssertionError(f"{kind}: internal {type(exc).__name__} instead of a clear ValueError: {exc!r}") from exc
    bad = _has_nan(out)
    assert bad is None, f"{kind}: silent NaN in the result ({bad})"
    return out


def _write(tmp: Path, name: str, data: bytes | str) -> Path:
    p = tmp / name
    p.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
    return p


# ====================================================================== ingestion: tables

COLS = ["x_m", "y_m", "z_m", "rssi_dbm", "tx_id", "t_s", "extra"]
NUM_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", " ", "nan", "NaN", "NA", "null", "inf", "-inf", "1e400", "-1e400", "1e308", "abc",
                     "1,5", "0x10", "True", "\"3\"", "  7 ", "1e-320"]),
    st.integers(min_value=-10**30, max_value=10**30).map(str),
    st.text(alphabet=string.printable, max_size=6),
)
TX_TEXT = st.sampled_from(["a", "b", "c", "", " a ", "A", "nan", "1"])


@st.composite
def tables(draw):
    header = draw(st.lists(st.sampled_from(COLS), min_size=0, max_size=7))  # may repeat / miss columns
    n_rows = draw(st.integers(min_value=0, max_value=6))
    rows = []
    for _ in range(n_rows):
        row = [draw(TX_TEXT) if h == "tx_id" else draw(NUM_TEXT) for h in header]
        if draw(st.integers(0, 9)) == 0:  # a wrong number of fields now and then
            row = row[:-1] if row else ["1"]
        rows.append(row)
    lines = [",".join(header)] + [",".join(r) for r in rows]
    sep = draw(st.sampled_from(["\n", "\r\n"]))
    return sep.join(lines) + draw(st.sampled_from(["", sep]))


@SETTINGS
@given(text=tables(), two_tx=st.booleans())
def test_random_tables_give_clear_errors_or_a_clean_campaign(text, two_tx):
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        meta = _write(tmp, "m.yaml", META_2TX if two_tx else META_1TX)
        csv = _write(tmp, "t.csv", text)
        out = check("table:hypothesis", read_campaign, csv, meta)
        if isinstance(out, CampaignError):
            assert str(csv) in str(out), f"message does not name the file: {out}"
        else:
            assert np.isfinite(out.frame["cnr_db"].to_numpy()).all()
            assert len(out.frame) > 0


@SETTINGS
@given(raw=st.binary(max_size=200))
def test_random_bytes_as_table(raw):
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        out = check("table:bytes", read_campaign, _write(tmp, "t.csv", raw), _write(tmp, "m.yaml", META_1TX))
        if not isinstance(out, ValueError):
            assert np.isfinite(out.frame["cnr_db"].to_numpy()).all()


GOOD = "x_m,y_m,rssi_dbm,tx_id\n1.0,2.0,-60.0,a\n3.0,4.0,-70.5,b\n"

EXPLICIT_TABLES = {
    "empty file": (b"", "empty file"),
    "only whitespace": (b"  \n\n \n", "empty file"),
    "header only": (b"x_m,y_m,rssi_dbm,tx_id\n", "no data rows"),
    "duplicate header": (b"x_m,y_m,x_m,rssi_dbm,tx_id\n1,2,3,-60,a\n", "duplicate header"),
    "empty header field": (b"x_m,,rssi_dbm,tx_id\n1,2,-60,a\n", "header field 2 is empty"),
    "missing rssi": (b"x_m,y_m,tx_id\n1,2,a\n", "rssi_dbm"),
    "missing tx_id with two tx": (b"x_m,y_m,rssi_dbm\n1,2,-60\n", "tx_id"),
    "nan value": (b"x_m,y_m,rssi_dbm,tx_id\n1,2,nan,a\n", "NaN"),
    "inf value": (b"x_m,y_m,rssi_dbm,tx_id\n1,inf,-60,a\n", "infinite"),
    "overflowing value": (b"x_m,y_m,rssi_dbm,tx_id\n1,1e400,-60,a\n", "infinite"),
    "text in numeric column": (b"x_m,y_m,rssi_dbm,tx_id\n1,2,strong,a\n", "not a number"),
    "empty cell": (b"x_m,y_m,rssi_dbm,tx_id\n1,,-60,a\n", "missing value"),
    "ragged row": (b"x_m,y_m,rssi_dbm,tx_id\n1,2,-60\n", "expected 4 fields"),
    "unknown tx": (b"x_m,y_m,rssi_dbm,tx_id\n1,2,-60,zz\n", "not in the metadata"),
    "empty tx": (b"x_m,y_m,rssi_dbm,tx_id\n1,2,-60,\n", "missing tx_id"),
    "transmitter at distance 0": (b"x_m,y_m,rssi_dbm,tx_id\n0,0,-60,a\n", "undefined at d = 0"),
    "at the second transmitter": (b"x_m,y_m,rssi_dbm,tx_id\n1,1,-60,a\n10,5,-50,b\n", "undefined at d = 0"),
    "latin-1 encoding": ("x_m,y_m,rssi_dbm,tx_id,note\n1,2,-60,a,caf\u00e9\n".encode("latin-1"), "UTF-8"),
    "utf-16 encoding": (GOOD.encode("utf-16"), "UTF-8"),
    "unterminated quote": (b'x_m,y_m,rssi_dbm,tx_id\n1,2,"-60,a\n', "malformed CSV"),
    "3-D table, 2-D transmitters": (b"x_m,y_m,z_m,rssi_dbm,tx_id\n1,2,3,-60,a\n", "3-D"),
}


@pytest.mark.parametrize("case", sorted(EXPLICIT_TABLES))
def test_explicit_bad_tables(tmp_path, case):
    raw, words = EXPLICIT_TABLES[case]
    csv = _write(tmp_path, "t.csv", raw)
    out = check("table:explicit", read_campaign, csv, _write(tmp_path, "m.yaml", META_2TX),
                expect=(CampaignError, words))
    assert str(csv) in str(out), f"{case}: the message does not name the file: {out}"


def test_documented_results_for_odd_tables(tmp_path):
    meta = _write(tmp_path, "m.yaml", META_2TX)
    # UTF-8 byte-order mark: documented as UTF-8, read fine
    camp = check("table:explicit", read_campaign, _write(tmp_path, "bom.csv", b"\xef\xbb\xbf" + GOOD.encode()), meta,
                 expect=RESULT)
    assert len(camp.frame) == 2
    # huge but finite positions: the distance to the transmitter overflows, refused naming the row
    huge = "x_m,y_m,rssi_dbm,tx_id\n1e300,-1e300,1e300,a\n3,4,-1e300,b\n"
    out = check("table:explicit", read_campaign, _write(tmp_path, "huge.csv", huge), meta,
                expect=(CampaignError, "is too far from transmitter"))
    assert "row 2" in str(out)
    # extra columns are ignored and reported
    camp = check("table:explicit", read_campaign,
                 _write(tmp_path, "extra.csv", "x_m,y_m,rssi_dbm,tx_id,op\n1,2,-60,a,r1\n"), meta, expect=RESULT)
    assert camp.report["ignored_columns"] == ["op"]


def test_huge_rssi_against_huge_noise_does_not_overflow(tmp_path):
    """cnr = rssi - tx power - noise: finite inputs whose difference overflows must not give inf."""
    meta = _write(tmp_path, "m.yaml", "name: x\ntx:\n  a: [0.0, 0.0]\nnoise_dbm: -1.0e308\ntx_power_dbm: 0\n")
    csv = _write(tmp_path, "t.csv", "x_m,y_m,rssi_dbm\n1,1,1e308\n")
    out = check("table:explicit", read_campaign, csv, meta, expect=(CampaignError, "minus tx_power_dbm and nois"))
    assert "row 2" in str(out) and "column 'rssi_dbm'" in str(out)
    # positions whose distance to the transmitter overflows float64
    out = check("table:explicit", read_campaign, _write(tmp_path, "far.csv", "x_m,y_m,rssi_dbm\n1e308,1e308,-60\n"),
                _write(tmp_path, "m1.yaml", META_1TX), expect=(CampaignError, "is too far from transmitter"))
    assert "overflows" in str(out) and "row 2" in str(out)


def test_frames_with_wrong_dtypes():
    meta = CampaignMeta(name="m", tx={"a": [0.0, 0.0]})
    frames = [
        (pd.DataFrame({"x_m": [1.0], "y_m": [True], "rssi_dbm": [-60.0]}), "column 'y_m': values must be numbers, got dtype bool"),
        (pd.DataFrame({"x_m": [1.0, np.nan], "y_m": [2.0, 3.0], "rssi_dbm": [-60.0, -61.0]}),
         "row 3, column 'x_m': NaN / missing value is not allowed"),
        (pd.DataFrame({"x_m": [1.0], "y_m": [np.inf], "rssi_dbm": [-60.0]}), "column 'y_m': infinite value is not allowed"),
        (pd.DataFrame({"x_m": [1.0], "y_m": [[1, 2]], "rssi_dbm": [-60.0]}), "'[1, 2]' is not a number"),
        (pd.DataFrame({"x_m": [], "y_m": [], "rssi_dbm": []}), "the table has no data rows"),
        (pd.DataFrame({"x_m": [1.0], "y_m": [2.0]}), "column 'rssi_dbm': required column is missing"),
        (pd.DataFrame({"x_m": ["1"], "y_m": [None], "rssi_dbm": ["-60"]}),
         "column 'y_m': 'None' (NaN / missing value) is not allowed"),
        (pd.DataFrame([[1.0, 2.0, -60.0, 3.0]], columns=["x_m", "y_m", "rssi_dbm", "x_m"]),
         "column 'x_m': duplicate column name"),
        (pd.DataFrame({"x_m": pd.to_datetime(["2020-01-01"]), "y_m": [2.0], "rssi_dbm": [-60.0]}),
         "column 'x_m': values must be numbers, got dtype datetime64"),
    ]
    for f, words in frames:
        check("frame:explicit", validate_frame, f, meta, expect=(CampaignError, words))


# ====================================================================== ingestion: metadata

YAML_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8), st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
)
META_KEYS = ["name", "tx", "tx_power_dbm", "noise_dbm", "frequency_hz", "censor_floor_dbm", "duplicates",
             "description", "citation", "license", "bogus"]


@st.composite
def metas(draw):
    doc = {}
    for k in draw(st.lists(st.sampled_from(META_KEYS), max_size=6, unique=True)):
        if k == "tx" and draw(st.booleans()):
            doc[k] = draw(st.dictionaries(st.one_of(st.text(max_size=3), st.integers(0, 5)),
                                          st.one_of(YAML_SCALARS, st.lists(st.floats(allow_nan=True), max_size=4)),
                                          max_size=3))
        elif k == "name" and draw(st.booleans()):
            doc[k] = draw(st.sampled_from(["ok", "a b", "<script>alert(1)</script>", "", "x" * 300]))
        else:
            doc[k] = draw(YAML_SCALARS)
    return doc


@SETTINGS
@given(doc=metas())
def test_random_metadata_gives_clear_errors(doc):
    import yaml

    with tempfile.TemporaryDirectory() as d:
        p = _write(Path(d), "m.yaml", yaml.safe_dump(doc, allow_unicode=True))
        out = check("meta:hypothesis", read_meta, p)
        if isinstance(out, ValueError):
            assert str(p) in str(out)
        else:
            assert all(math.isfinite(c) for v in out.tx.values() for c in v)
            assert math.isfinite(out.tx_power_dbm) and math.isfinite(out.noise_dbm)


@SETTINGS
@given(raw=st.binary(max_size=120))
def test_random_bytes_as_metadata(raw):
    with tempfile.TemporaryDirectory() as d:
        check("meta:bytes", read_meta, _write(Path(d), "m.yaml", raw))


EXPLICIT_METAS = {  # case: (metadata text, message fragment; None: documented result)
    "empty": ("", "empty metadata file"),
    "a list": ("- 1\n- 2\n", "top level must be a mapping of keys, got list"),
    "no tx": ("name: x\n", "key 'tx': required key is missing"),
    "tx not a mapping": ("name: x\ntx: [1, 2]\n", "key 'tx': [1, 2] is not of type 'object'"),
    "tx position text": ("name: x\ntx:\n  a: hello\n", "key 'tx.a': 'hello' is not of type 'array'"),
    "tx position 1-D": ("name: x\ntx:\n  a: [1.0]\n", "key 'tx.a': [1.0] is too short"),
    "tx position NaN": ("name: x\ntx:\n  a: [.nan, 0]\n", "key 'tx.a': non-finite coordinate"),
    "tx position inf": ("name: x\ntx:\n  a: [.inf, 0]\n", "key 'tx.a': non-finite coordinate"),
    "mixed dims": ("name: x\ntx:\n  a: [0, 0]\n  b: [0, 0, 1]\n", "transmitter 'b' is 3-D but 'a' is 2-D"),
    "power text": ("name: x\ntx:\n  a: [0, 0]\ntx_power_dbm: loud\n", "key 'tx_power_dbm': 'loud' is not of type 'number'"),
    "power NaN": ("name: x\ntx:\n  a: [0, 0]\ntx_power_dbm: .nan\n", "key 'tx_power_dbm': must be finite, got nan"),
    "noise inf": ("name: x\ntx:\n  a: [0, 0]\nnoise_dbm: -.inf\n", "key 'noise_dbm': must be finite, got -inf"),
    "power bool": ("name: x\ntx:\n  a: [0, 0]\ntx_power_dbm: true\n", "key 'tx_power_dbm': True is not of type 'number'"),
    "bad duplicates mode": ("name: x\ntx:\n  a: [0, 0]\nduplicates: sometimes\n",
                            "key 'duplicates': 'sometimes' is not one of"),
    "unknown key": ("name: x\ntx:\n  a: [0, 0]\ncolour: red\n", "key 'colour': unknown key"),
    "invalid yaml": ("name: [x\ntx: {a: [0, 0]\n", "not valid YAML (line 2)"),
    "name with markup": ("name: '<script>alert(1)</script>'\ntx:\n  a: [0, 0]\n", "key 'name': '<script>alert(1)</script>' does not match"),
    "empty tx": ("name: x\ntx: {}\n", "key 'tx': {} should be non-empty"),
    # PyYAML keeps the last value of a repeated key: documented YAML behaviour, a result
    "duplicate keys": ("name: x\nname: y\ntx:\n  a: [0, 0]\n", None),
}


@pytest.mark.parametrize("case", sorted(EXPLICIT_METAS))
def test_explicit_bad_metadata(tmp_path, case):
    text, words = EXPLICIT_METAS[case]
    p = _write(tmp_path, "m.yaml", text)
    if words is None:
        out = check("meta:explicit", read_meta, p, expect=RESULT)
        assert out.name == "y" and out.tx == {"a": (0.0, 0.0)}
        return
    out = check("meta:explicit", read_meta, p, expect=(CampaignError, words))
    assert str(p) in str(out)


def test_metadata_in_latin1_is_refused(tmp_path):
    p = _write(tmp_path, "m.yaml", "name: x\ndescription: caf\u00e9\ntx:\n  a: [0, 0]\n".encode("latin-1"))
    check("meta:explicit", read_meta, p, expect=(CampaignError, "not valid UTF-8 (byte 0xe9"))


def test_missing_files(tmp_path):
    check("table:explicit", read_campaign, tmp_path / "nope.csv", _write(tmp_path, "m.yaml", META_1TX),
          expect=(CampaignError, "nope.csv: table file not found"))
    check("meta:explicit", read_meta, tmp_path / "nope.yaml", expect=(CampaignError, "nope.yaml: metadata file not found"))
    check("table:explicit", read_campaign, tmp_path, _write(tmp_path, "m.yaml", META_1TX),
          expect=(CampaignError, "is a directory, not a CSV file"))


# ====================================================================== chapter 4: fixed path

from commaware.motion import MotionParams  # noqa: E402

MOTION4 = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=6.0)


def _fp_problem(d_m, einv, q, t):
    from commaware.fixed_path import FixedPathProblem

    return FixedPathProblem(np.asarray(d_m, float), np.asarray(einv, float), q, t, MOTION4, 1e-6)


FP_BAD = {
    "zero time budget": ([10.0] * 4, [20.0] * 4, 100.0, 0.0),
    "negative time budget": ([10.0] * 4, [20.0] * 4, 100.0, -5.0),
    "time below the minimum motion time": ([10.0] * 4, [20.0] * 4, 100.0, 1.0),
    "NaN bits": ([10.0] * 4, [20.0] * 4, float("nan"), 100.0),
    "inf bits": ([10.0] * 4, [20.0] * 4, float("inf"), 100.0),
    "negative bits": ([10.0] * 4, [20.0] * 4, -1.0, 100.0),
    "NaN channel": ([10.0] * 4, [20.0, np.nan, 20.0, 20.0], 100.0, 100.0),
    "negative channel": ([10.0] * 4, [20.0, -1.0, 20.0, 20.0], 100.0, 100.0),
    "zero-length segment": ([10.0, 0.0, 10.0, 10.0], [20.0] * 4, 100.0, 100.0),
    "negative segment": ([10.0, -3.0, 10.0, 10.0], [20.0] * 4, 100.0, 100.0),
    "length mismatch": ([10.0] * 4, [20.0] * 3, 100.0, 100.0),
    "no segments": ([], [], 100.0, 100.0),
}


FP_EXPECT = {  # every degenerate problem is refused when it is built, naming the parameter
    "zero time budget": "t_tot_s must be finite and > 0, got 0.0",
    "negative time budget": "t_tot_s must be finite and > 0, got -5.0",
    "time below the minimum motion time": "t_tot_s = 1.0 is below D/v_max",
    "NaN bits": "q_bits_per_hz (Q_tot/B) must be finite and > 0, got nan",
    "inf bits": "q_bits_per_hz (Q_tot/B) must be finite and > 0, got inf",
    "negative bits": "q_bits_per_hz (Q_tot/B) must be finite and > 0, got -1.0",
    "NaN channel": "einv_w must be finite",
    "negative channel": "einv_w must be > 0",
    "zero-length segment": "d_m must be > 0",
    "negative segment": "d_m must be > 0",
    "length mismatch": "d_m has 4 sub-trajectories but einv_w has 3",
    "no segments": "d_m must not be empty",
}


@pytest.mark.parametrize("case", sorted(FP_BAD))
def test_fixed_path_degenerate_problems(case):
    from commaware.fixed_path import solve_coopt

    d, e, q, t = FP_BAD[case]

    def run():
        return solve_coopt(_fp_problem(d, e, q, t))

    check("fixed_path", run, expect=(ValueError, FP_EXPECT[case]))


def test_fixed_path_zero_bits_and_single_segment():
    from commaware.fixed_path import solve_coopt, solve_coopt_kkt

    for solver in (solve_coopt, solve_coopt_kkt):
        # nothing to send: refused when the problem is built (Q_tot/B must be > 0)
        check("fixed_path", lambda: solver(_fp_problem([10.0] * 4, [20.0] * 4, 0.0, 100.0)),
              expect=(ValueError, "q_bits_per_hz (Q_tot/B) must be finite and > 0, got 0.0"))
        out = check("fixed_path", lambda: solver(_fp_problem([10.0], [20.0], 50.0, 30.0)), expect=RESULT)
        assert out.status == "optimal" and abs(out.bits_per_hz.sum() - 50.0) <= 1e-4 * 50.0


# ====================================================================== chapter 5: site visiting

def _sv_setup():
    from commaware.site_visit import CommSetup, LinearMotion, ber_k

    return CommSetup((0, 2, 4, 6, 8), ber_k(1e-6)), LinearMotion(7.4, 0.29, 1.0)


def _einv(pts):
    d = np.maximum(np.linalg.norm(np.asarray(pts, float), axis=1), 1.0)
    return 10 ** ((-75.0 + 44.0 * np.log10(d)) / 10.0)


SV_BAD = {
    "zero time budget": ([[45.0, 45.0], [20.0, 20.0]], [0.0, 20.0], 0.0),
    "negative time": ([[45.0, 45.0], [20.0, 20.0]], [0.0, 20.0], -1.0),
    "NaN time": ([[45.0, 45.0], [20.0, 20.0]], [0.0, 20.0], float("nan")),
    "too little time to reach the POI": ([[45.0, 45.0], [5.0, 5.0]], [0.0, 20.0], 3.0),
    "zero bits": ([[45.0, 45.0], [20.0, 20.0]], [0.0, 0.0], 300.0),
    "negative bits": ([[45.0, 45.0], [20.0, 20.0]], [0.0, -5.0], 300.0),
    "NaN bits": ([[45.0, 45.0], [20.0, 20.0]], [0.0, float("nan")], 300.0),
    "coincident POIs": ([[45.0, 45.0], [20.0, 20.0], [20.0, 20.0]], [0.0, 20.0, 20.0], 300.0),
    "POI at the start": ([[45.0, 45.0], [45.0, 45.0]], [0.0, 20.0], 300.0),
    "single node": ([[45.0, 45.0]], [20.0], 300.0),
    "no node": (np.zeros((0, 2)), [], 300.0),
    "mismatched bits": ([[45.0, 45.0], [20.0, 20.0]], [0.0, 1.0, 2.0], 300.0),
    "NaN position": ([[45.0, 45.0], [np.nan, 20.0]], [0.0, 20.0], 300.0),
}


SV_EXPECT = {  # None: a documented result (coincident nodes are visited in turn)
    "zero time budget": "t_tot_s: the time budget must be > 0",
    "negative time": "t_tot_s: the time budget must be > 0",
    "NaN time": "t_tot_s: the time budget must be > 0",
    "too little time to reach the POI": "t_tot_s: no visiting order fits in the time budget",
    "zero bits": "q_norm: bits must be finite and >= 0 with a positive total",
    "negative bits": "q_norm: bits must be finite and >= 0 with a positive total",
    "NaN bits": "q_norm: bits must be finite and >= 0 with a positive total",
    "coincident POIs": None,
    "POI at the start": None,
    "single node": "xy_m: need an (m >= 2, 2) array of positions, got shape (1, 2)",
    "no node": "xy_m: need an (m >= 2, 2) array of positions, got shape (0, 2)",
    "mismatched bits": "q_norm: need one Q_i/B per node (2), got 3",
    "NaN position": "xy_m: positions must be finite",
}


SV_KNOWN_BUGS: dict = {}  # fixed: build_problem/j_ncomm/sf_inverse now refuse or handle these inputs


@pytest.mark.parametrize("case", [
    pytest.param(c, marks=pytest.mark.xfail(reason=SV_KNOWN_BUGS[c], strict=True)) if c in SV_KNOWN_BUGS else c
    for c in sorted(SV_BAD)
])
def test_site_visit_degenerate_problems(case):
    from commaware.site_visit import build_problem, solve_site_visit

    comm, motion = _sv_setup()
    xy, q, t = SV_BAD[case]

    def run():
        p = build_problem(np.asarray(xy, float), np.asarray(q, float), t, _einv, np.array([[1.0, 1.0]]), comm,
                          motion, 5.0)
        return solve_site_visit(p, time_limit_s=20.0)

    words = SV_EXPECT[case]
    out = check("site_visit", run, expect=RESULT if words is None else (ValueError, words))
    if words is None:  # a documented result: every node visited once
        assert sorted(out.order) == list(range(len(xy))), out.order


J_NCOMM_CASES = {
    "zero bits": (0.0, 10.0, (0, 2, 4)),
    "zero time": (5.0, 0.0, (0, 2, 4)),
    "zero bits zero time": (0.0, 0.0, (0, 2, 4)),
    "negative time": (5.0, -1.0, (0, 2, 4)),
    "NaN bits": (float("nan"), 10.0, (0, 2, 4)),
    "inf time": (5.0, float("inf"), (0, 2, 4)),
    "empty rates": (5.0, 10.0, ()),
    "single rate": (5.0, 10.0, (4,)),
    "only rate zero": (5.0, 10.0, (0,)),
    "unsorted rates": (5.0, 10.0, (4, 0, 2)),
    "more bits than the top rate carries": (500.0, 10.0, (0, 2, 4)),
    "array bits": (np.array([0.0, 5.0, 40.0]), 10.0, (0, 2, 4)),
}


J_NCOMM_EXPECT = {  # a message fragment (ValueError) or the documented value
    "zero bits": 0.0,
    "zero time": np.inf,  # bits to send and no time: no rate carries them (infinite energy)
    "zero bits zero time": 0.0,
    "negative time": "t_s: time budget T must be >= 0",
    "NaN bits": "q_norm: number of bits Q/B must be finite and >= 0",
    "inf time": 7.5,
    "empty rates": "rates: need R^0 = 0 and at least one positive rate, got []",
    "single rate": "rates: need R^0 = 0 and at least one positive rate, got [4.0]",
    "only rate zero": "rates: need R^0 = 0 and at least one positive rate, got [0.0]",
    "unsorted rates": "rates: the first rate R^0 must be 0 (idle), got 4.0",
    "more bits than the top rate carries": np.inf,
    "array bits": [0.0, 7.5, 150.0],
}


KNOWN_BUGS: dict = {}  # fixed: build_problem/j_ncomm/sf_inverse now refuse or handle these inputs


@pytest.mark.parametrize("case", [
    pytest.param(c, marks=pytest.mark.xfail(reason=KNOWN_BUGS[c], strict=True)) if c in KNOWN_BUGS else c
    for c in sorted(J_NCOMM_CASES)
])
def test_j_ncomm_degenerate(case):
    from commaware.site_visit import j_ncomm

    q, t, r = J_NCOMM_CASES[case]
    want = J_NCOMM_EXPECT[case]
    if isinstance(want, str):
        check("site_visit", j_ncomm, q, t, r, expect=(ValueError, want))
        return
    out = check("site_visit", j_ncomm, q, t, r, expect=RESULT)
    assert np.array_equal(np.asarray(out, float), np.asarray(want, float)), f"{case}: {out}"


# ====================================================================== chapter 6: clustering

def _cl_params(**kw):
    from commaware.clustering import ClusteringParams, Workspace

    mp = MotionParams(kappa1=0.77, kappa2=10.1, kappa3=5.47, kappa4=4.24)
    base = dict(workspace=Workspace(1000.0), m_sensors=500, n_pl=4.57, chi2_db=64.0, alpha_pl_db=117.0,
                rate_bits=2.0, p_b_th=1e-6, bandwidth_hz=5e8, sensing_rate_bps=8e5, t_tot_s=3600.0, varpi=0.1,
                motion=mp)
    base.update(kw)
    return ClusteringParams(**base)


CL_CASES = {
    "single sensor": (dict(m_sensors=1), [[500.0, 500.0]]),
    "two coincident sensors": (dict(m_sensors=2), [[500.0, 500.0], [500.0, 500.0]]),
    "all sensors coincident": (dict(m_sensors=20), [[300.0, 700.0]] * 20),
    "sensor at the corner": (dict(m_sensors=1), [[0.0, 0.0]]),
    "zero time budget": (dict(m_sensors=5, t_tot_s=0.0), [[100.0, 100.0], [900, 900], [500, 500], [1, 999], [2, 3]]),
    "zero sensing rate": (dict(m_sensors=3, sensing_rate_bps=0.0), [[100.0, 100.0], [900, 900], [500, 500]]),
    "negative rate": (dict(m_sensors=3, sensing_rate_bps=-1.0), [[100.0, 100.0], [900, 900], [500, 500]]),
    "zero sensors": (dict(m_sensors=0), np.zeros((0, 2))),
    "NaN path-loss exponent": (dict(m_sensors=3, n_pl=float("nan")), [[100.0, 100.0], [900, 900], [500, 500]]),
    "sensor outside the square": (dict(m_sensors=2), [[100.0, 100.0], [1500.0, 500.0]]),
    "NaN sensor": (dict(m_sensors=2), [[100.0, 100.0], [np.nan, 500.0]]),
    "tiny time budget": (dict(m_sensors=5, t_tot_s=1.0), [[100.0, 100.0], [900, 900], [500, 500], [1, 999], [2, 3]]),
}


CL_EXPECT = {  # None: a documented plan
    "single sensor": None,
    "two coincident sensors": None,
    "all sensors coincident": None,
    "sensor at the corner": None,
    "zero time budget": "t_tot_s must be finite and > 0, got 0.0",
    "zero sensing rate": "sensing_rate_bps must be finite and > 0, got 0.0",
    "negative rate": "sensing_rate_bps must be finite and > 0, got -1.0",
    "zero sensors": "m_sensors must be a positive integer, got 0",
    "NaN path-loss exponent": "n_pl must be finite and > 0, got nan",
    "sensor outside the square": None,  # reported as is: the sensor demand does not check the square
    "NaN sensor": "points_m must be finite and weights finite and >= 0",
    "tiny time budget": None,
}


@pytest.mark.parametrize("case", sorted(CL_CASES))
def test_clustering_degenerate_problems(case):
    from commaware.clustering import algorithm1, sensor_demand

    kw, sensors = CL_CASES[case]

    def run():
        return algorithm1(_cl_params(**kw), sensor_demand(np.asarray(sensors, float)), n_max=8)

    words = CL_EXPECT[case]
    out = check("clustering", run, expect=RESULT if words is None else (ValueError, words))
    if words is None:  # a documented plan: finite, non-negative energies, stops inside the square
        assert np.isfinite(out.total_j) and out.total_j >= 0 and out.comm_j >= 0 and out.motion_j >= 0
        assert np.all((out.stops_m >= 0) & (out.stops_m <= 1000.0))


SF_CASES = {
    "empty": np.zeros((0, 2)),
    "single point": np.array([[0.5, 0.5]]),
    "coincident": np.array([[0.25, 0.25]] * 5),
    "corners": np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]),
    "outside": np.array([[1.5, 0.5]]),
    "negative": np.array([[-0.1, 0.5]]),
    "NaN": np.array([[np.nan, 0.5]]),
    "inf": np.array([[np.inf, 0.5]]),
    "1-D": np.array([0.5, 0.5]),
    "3 columns": np.array([[0.5, 0.5, 0.5]]),
    "text": [["a", "b"]],
}


SF_EXPECT = {  # None: a documented result (one curve parameter in [0, 1] per point)
    "empty": None,
    "single point": None,
    "coincident": None,
    "corners": None,
    "outside": "points must lie inside the workspace",
    "negative": "points must lie inside the workspace",
    "NaN": "points must be finite",
    "inf": "points must be finite",
    "1-D": None,  # one point given as a flat pair
    "3 columns": "points must have shape (..., 2), got (1, 3)",
    "text": "points must be an array of numbers of shape (..., 2), got list with non-numeric entries",
}


SF_KNOWN_BUGS: dict = {}  # fixed: build_problem/j_ncomm/sf_inverse now refuse or handle these inputs


@pytest.mark.parametrize("case", [
    pytest.param(c, marks=pytest.mark.xfail(reason=SF_KNOWN_BUGS[c], strict=True)) if c in SF_KNOWN_BUGS else c
    for c in sorted(SF_CASES)
])
def test_sf_inverse_degenerate(case):
    from commaware.clustering import sf_inverse

    words = SF_EXPECT[case]
    out = check("clustering", sf_inverse, SF_CASES[case], expect=RESULT if words is None else (ValueError, words))
    if words is None:
        arr = np.asarray(out, float)
        assert arr.shape == np.asarray(SF_CASES[case]).shape[:-1], f"{case}: shape {arr.shape}"
        assert np.all((arr >= 0) & (arr <= 1)), f"{case}: {arr}"


@pytest.mark.parametrize("depth,words", [(0, "depth must be in 1..52, got 0"), (-1, "depth must be in 1..52, got -1"),
                                         (100, "depth must be in 1..52, got 100"),
                                         (2.5, "depth must be an integer, got 2.5")])
def test_sf_inverse_bad_depth(depth, words):
    from commaware.clustering import sf_inverse

    check("clustering", sf_inverse, np.array([[0.5, 0.5]]), depth=depth, expect=(ValueError, words))


# ====================================================================== chapter 3: router objectives

ROUTER_Q = {
    "coincident routers": np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 0.0], [10.0, 0.0]]),
    "all coincident": np.zeros((4, 2)),
    "single node": np.array([[0.0, 0.0]]),
    "two nodes": np.array([[0.0, 0.0], [10.0, 0.0]]),
    "empty": np.zeros((0, 2)),
    "NaN position": np.array([[0.0, 0.0], [np.nan, 0.0], [10.0, 0.0]]),
    "inf position": np.array([[0.0, 0.0], [np.inf, 0.0], [10.0, 0.0]]),
    "1-D": np.array([0.0, 5.0, 10.0]),
    "huge distances": np.array([[0.0, 0.0], [1e200, 0.0], [2e200, 0.0]]),
}


ROUTER_EXPECT = {  # None: a documented result
    "coincident routers": None,
    "all coincident": None,
    "single node": "q must be an (m, 2) array of node positions with m >= 2, got shape (1, 2)",
    "two nodes": None,
    "empty": "q must be an (m, 2) array of node positions with m >= 2, got shape (0, 2)",
    "NaN position": "q contains non-finite positions",
    "inf position": "q contains non-finite positions",
    "1-D": "q must be an (m, 2) array of node positions with m >= 2, got shape (3,)",
    "huge distances": "d_m must be finite and >= 0",
}


@pytest.mark.parametrize("case", sorted(ROUTER_Q))
@pytest.mark.parametrize("sigma_db,law", [(0.0, "gamma"), (8.0, "gamma"), (8.0, "lognormal")])
def test_router_objectives_degenerate(case, sigma_db, law):
    from commaware.router import chain_gradient, chain_objective

    q = ROUTER_Q[case]
    words = ROUTER_EXPECT[case]
    expect = RESULT if words is None else (ValueError, words)
    obj = check("router", chain_objective, q, 2500.0, 2.0, 0.5, sigma_db, law, expect=expect)
    grad = check("router", chain_gradient, q, 2500.0, 2.0, 0.5, sigma_db, law, expect=expect)
    if words is None:  # documented: a finite objective <= 0, one gradient row per relay (the m - 2 inner nodes)
        assert math.isfinite(obj) and obj <= 0.0
        assert np.shape(grad) == (len(q) - 2, 2) and np.all(np.isfinite(grad))


@pytest.mark.parametrize("args,words", [
    ((2500.0, 2.0, 0.0), "c must be a finite positive number, got 0.0"),
    ((2500.0, 2.0, -1.0), "c must be a finite positive number, got -1.0"),
    ((0.0, 2.0, 0.5), "alpha_snr must be > 0"),
    ((-1.0, 2.0, 0.5), "alpha_snr must be > 0"),
    ((float("nan"), 2.0, 0.5), "alpha_snr must be finite"),
    ((2500.0, 0.0, 0.5), "n_pl must be a finite positive number, got 0.0"),
    ((2500.0, float("inf"), 0.5), "n_pl must be a finite positive number, got inf"),
])
def test_router_objective_bad_parameters(args, words):
    from commaware.router import chain_objective

    q = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    check("router", chain_objective, q, *args, expect=(ValueError, words))


def test_router_bad_law():
    from commaware.router import chain_objective

    check("router", chain_objective, np.array([[0.0, 0.0], [5.0, 0.0]]), 2500.0, 2.0, 0.5, 4.0, "rayleigh",
          expect=(ValueError, "law must be 'gamma' (3.37) or 'lognormal' (3.31), got 'rayleigh'"))


MAP_EXPECT = {  # 2-D maps (ny, nx), so that each case reaches its own check; None: a documented result
    "zero variance": None,
    "NaN mean": "snr must be >= 0 (linear)",  # reported as is: the message does not say "NaN"
    "negative variance": "prediction variances must be >= 0",
    "shape mismatch": "map 2 has shape (1, 2), expected (1, 3)",
    "empty": None,
    "1-D maps": "maps must be 2-D (ny, nx), got shape (3,)",
}


@pytest.mark.parametrize("case", sorted(MAP_EXPECT))
def test_router_objective_map_degenerate(case):
    from commaware.router import objective_map

    m = np.array([[10.0, 20.0, 30.0]])
    v = np.array([[1.0, 2.0, 3.0]])
    args = {
        "zero variance": (m, np.zeros((1, 3)), m, np.zeros((1, 3))),
        "NaN mean": (np.array([[10.0, np.nan, 30.0]]), v, m, v),
        "negative variance": (m, -v, m, v),
        "shape mismatch": (m, v, m[:, :2], v[:, :2]),
        "empty": (np.zeros((0, 0)),) * 4,
        "1-D maps": (m[0], v[0], m[0], v[0]),
    }[case]
    words = MAP_EXPECT[case]
    out = check("router", objective_map, *args, 0.5, expect=RESULT if words is None else (ValueError, words))
    if words is None:
        assert np.shape(out) == np.shape(args[0]) and np.all(np.isfinite(out)) and np.all(np.asarray(out) <= 0)


# ====================================================================== wrong types into the planners

def _wrong_type_cases():
    from commaware.clustering import sensor_demand
    from commaware.router import chain_objective
    from commaware.site_visit import build_problem, j_ncomm

    return {
        "fixed_path: text lengths": lambda: _fp_problem(["a"] * 4, [20.0] * 4, 100.0, 100.0),
        "fixed_path: text bits": lambda: _fp_problem([10.0] * 4, [20.0] * 4, "many", 100.0),
        "fixed_path: None time": lambda: _fp_problem([10.0] * 4, [20.0] * 4, 100.0, None),
        "router: text positions": lambda: chain_objective([["a", "b"], [1, 2]], 2500.0, 2.0, 0.5),
        "router: ragged positions": lambda: chain_objective([[0, 0], [1]], 2500.0, 2.0, 0.5),
        "router: None alpha": lambda: chain_objective([[0, 0], [1, 1]], None, 2.0, 0.5),
        "site_visit: text bits": lambda: j_ncomm("x", 10.0, (0, 2)),
        "site_visit: shapes that do not broadcast": lambda: j_ncomm(np.ones(3), np.ones(2), (0, 2)),
        "site_visit: text positions": lambda: build_problem([["a", "b"], [1, 2]], [0, 1], 10.0, _einv, [[1.0, 1.0]],
                                                            *_sv_setup()),
        "site_visit: einv returning NaN": lambda: build_problem([[45.0, 45.0], [20.0, 20.0]], [0, 20.0], 300.0,
                                                                lambda p: np.full(len(p), np.nan), [[1.0, 1.0]],
                                                                *_sv_setup()),
        "clustering: text sensors": lambda: sensor_demand([["a", "b"]]),
    }


WRONG_TYPE_EXPECT = {  # exact type and message fragment, as they are today (see the docstring below)
    "fixed_path: text lengths": (ValueError, "could not convert string to float: 'a'"),
    "fixed_path: text bits": (ValueError, "could not convert string to float: 'many'"),
    "fixed_path: None time": (TypeError, "float() argument must be a string or a real number, not 'NoneType'"),
    "router: text positions": (ValueError, "could not convert string to float: 'a'"),
    "router: ragged positions": (ValueError, "setting an array element with a sequence"),
    "router: None alpha": (ValueError, "alpha_snr must be finite"),
    "site_visit: text bits": (ValueError, "could not convert string to float: 'x'"),
    "site_visit: shapes that do not broadcast": (ValueError, "shape mismatch: objects cannot be broadcast"),
    "site_visit: text positions": (ValueError, "could not convert string to float: 'a'"),
    "site_visit: einv returning NaN": (ValueError, "einv_fn: must return one positive finite E{1/Upsilon} per point"),
    "clustering: text sensors": (ValueError, "could not convert string to float: 'a'"),
}


@pytest.mark.parametrize("case", sorted(_wrong_type_cases()))
def test_planners_refuse_wrong_types(case):
    """Wrong types are refused with ValueError/TypeError (never IndexError & co, never a result).

    Known, reported: several of these messages are numpy's ("could not convert string to float: 'a'",
    "setting an array element with a sequence", "shape mismatch: objects cannot be broadcast") and do not
    name the parameter; the planners convert with ``np.asarray(x, float)`` before their own checks.
    """
    COUNTS["planners:wrong types"] += 1
    fn = _wrong_type_cases()[case]
    etype, words = WRONG_TYPE_EXPECT[case]
    with pytest.raises(etype) as info:
        fn()
    assert type(info.value) is etype and words in str(info.value), repr(info.value)


# ====================================================================== plans: the relay plan's keys
# The workflow validates each plan against workflow/schemas/stage_plans.schema.yaml when the DAG is built
# (the message names the plan and the key: instance['plans'][<plan>][<key>]); a value the schema lets through
# (NaN: not below the minimum) or a plan run outside the workflow is refused by plan_relay before any write,
# the message naming the plan and the key.

from conftest import REPO  # noqa: E402

PLANS_SCHEMA = str(REPO / "workflow" / "schemas" / "stage_plans.schema.yaml")
RELAY_PLAN = {"task": "relay", "tx": {"campaign": "example", "tx_id": "ap1"},
              "rx": {"campaign": "example", "tx_id": "ap2"}, "n_routers": 2}

RELAY_SCHEMA_BAD = {  # key, value -> fragment of the schema's message
    ("search", "foo"): "'foo' is not one of ['global', 'window']",
    ("search", 1): "1 is not one of ['global', 'window']",
    ("min_spacing_m", -1.0): "-1.0 is less than the minimum of 0",
    ("min_spacing_m", "one"): "'one' is not of type 'number'",
    ("n_starts", 0): "0 is less than the minimum of 1",
    ("n_starts", 2.5): "2.5 is not of type 'integer'",
    ("seed", -1): "-1 is less than the minimum of 0",
}


@pytest.mark.parametrize("key, value", sorted(RELAY_SCHEMA_BAD, key=repr))
def test_relay_plan_keys_are_refused_by_the_stage_schema(key, value):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    COUNTS["plans:schema"] += 1
    with pytest.raises(WorkflowError) as info:
        validate({"plans": {"p1": {**RELAY_PLAN, key: value}}}, PLANS_SCHEMA)
    text = str(info.value)
    assert RELAY_SCHEMA_BAD[key, value] in text and f"['plans']['p1']['{key}']" in text, text


def test_relay_plan_keys_the_schema_accepts():
    from snakemake.utils import validate

    COUNTS["plans:schema"] += 1
    validate({"plans": {"p1": {**RELAY_PLAN, "search": "window", "min_spacing_m": 0.0, "n_starts": 1, "seed": 0}}},
             PLANS_SCHEMA)


@pytest.fixture(scope="module")
def example_artifacts(tmp_path_factory):
    from commaware.channel.pipeline import fit_campaign, predict_campaign

    tmp = tmp_path_factory.mktemp("relay_keys")
    csv, meta = REPO / "data" / "example" / "example.csv", REPO / "data" / "example" / "example.yaml"
    fit, npz = tmp / "fit.json", tmp / "map.npz"
    fit_campaign(csv, meta, fit, None, "example")
    predict_campaign(csv, meta, fit, npz, None, "example", ["prob_plsh"], None, 20)
    return tmp, {"example": {"fit": str(fit), "npz": str(npz), "meta": str(meta), "truth": None}}


RELAY_RUN_BAD = {  # key, value -> what plan_relay says (the schema refuses the same values, NaN aside)
    ("search", "foo"): "plan 'p1': search must be one of 'global', 'window', got 'foo'",
    ("min_spacing_m", -1.0): "plan 'p1': min_spacing_m must be a finite distance >= 0 (m), got -1.0",
    ("min_spacing_m", float("nan")): "plan 'p1': min_spacing_m must be a finite distance >= 0 (m), got nan",
    ("min_spacing_m", "one"): "plan 'p1': min_spacing_m must be a finite distance >= 0 (m), got 'one'",
    ("n_starts", 0): "plan 'p1': n_starts must be an integer >= 1, got 0",
    ("n_starts", 2.5): "plan 'p1': n_starts must be an integer >= 1, got 2.5",
    ("seed", -1): "plan 'p1': seed must be an integer >= 0, got -1",
}


@pytest.mark.parametrize("key, value", sorted(RELAY_RUN_BAD, key=repr))
def test_relay_plan_keys_are_refused_by_the_run_before_any_write(example_artifacts, key, value):
    from commaware.plans.pipeline import run_plan

    tmp, inputs = example_artifacts
    outs = (tmp / "out" / "plan.json", tmp / "out" / "plan.csv", tmp / "out" / "plan.png")
    check("plans:relay keys", run_plan, *outs, "p1", {**RELAY_PLAN, key: value}, inputs,
          expect=(ValueError, RELAY_RUN_BAD[key, value]))
    assert not any(p.exists() for p in outs)


# ====================================================================== plans: the check against held-out readings
# plans.validation (or a plan's own validation): the stage schema refuses a bad value when the DAG is built, the
# message naming the key; run_plan refuses it before any solve or write, naming the plan and the key.

VALIDATION_SCHEMA_BAD = {  # key, value -> fragment of the schema's message
    ("folds", 1): "1 is less than the minimum of 2",
    ("folds", 2.5): "2.5 is not of type 'integer'",
    ("folds", "five"): "'five' is not of type 'integer'",
    ("folds_checked", 0): "0 is less than the minimum of 1",
    ("folds_checked", 1.5): "1.5 is not of type 'integer', 'null'",
    ("radius_m", 0.0): "0.0 is less than or equal to the minimum of 0",
    ("radius_m", -2.0): "-2.0 is less than or equal to the minimum of 0",
    ("seed", -1): "-1 is less than the minimum of 0",
    ("seed", 1.5): "1.5 is not of type 'integer'",
    ("enabled", "yes"): "'yes' is not of type 'boolean'",
}


@pytest.mark.parametrize("where", ["stage", "plan"])
@pytest.mark.parametrize("key, value", sorted(VALIDATION_SCHEMA_BAD, key=repr))
def test_validation_keys_are_refused_by_the_stage_schema(where, key, value):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    COUNTS["plans:validation schema"] += 1
    cfg = ({"validation": {key: value}, "plans": {"p1": RELAY_PLAN}} if where == "stage"
           else {"plans": {"p1": {**RELAY_PLAN, "validation": {key: value}}}})
    with pytest.raises(WorkflowError) as info:
        validate(cfg, PLANS_SCHEMA)
    text = str(info.value)
    at = "['validation']" if where == "stage" else "['plans']['p1']['validation']"
    assert VALIDATION_SCHEMA_BAD[key, value] in text and f"{at}['{key}']" in text, text


KNOWN = "(known: enabled, folds, folds_checked, radius_m, seed)"
VALIDATION_RUN_BAD = {  # key, value -> what run_plan says
    ("folds", 1): "plan 'p1': key 'validation.folds': the number of blocked folds must be an integer >= 2, got 1",
    ("folds", 2.5): "plan 'p1': key 'validation.folds': the number of blocked folds must be an integer >= 2, got 2.5",
    ("folds", False): "plan 'p1': key 'validation.folds': the number of blocked folds must be an integer >= 2, got False",
    ("folds", float("nan")): "plan 'p1': key 'validation.folds': the number of blocked folds must be an integer >= 2, got nan",
    ("folds", "five"): "plan 'p1': key 'validation.folds': the number of blocked folds must be an integer >= 2, got 'five'",
    ("folds_checked", 0): "plan 'p1': key 'validation.folds_checked': must be null (all folds) or an integer in [1, folds = 5], got 0",
    ("folds_checked", 6): "plan 'p1': key 'validation.folds_checked': must be null (all folds) or an integer in [1, folds = 5], got 6",
    ("folds_checked", 1.5): "plan 'p1': key 'validation.folds_checked': must be null (all folds) or an integer in [1, folds = 5], got 1.5",
    ("train_share", 0.8): f"plan 'p1': key 'validation.train_share': unknown key {KNOWN}; the training share is set by 'folds' now",
    ("radius_m", 0.0): "plan 'p1': key 'validation.radius_m': the radius must be a finite distance > 0 (m) or null, got 0.0",
    ("radius_m", -2.0): "plan 'p1': key 'validation.radius_m': the radius must be a finite distance > 0 (m) or null, got -2.0",
    ("radius_m", float("inf")): "plan 'p1': key 'validation.radius_m': the radius must be a finite distance > 0 (m) or null, got inf",
    ("seed", -1): "plan 'p1': key 'validation.seed': must be an integer >= 0, got -1",
    ("seed", 1.5): "plan 'p1': key 'validation.seed': must be an integer >= 0, got 1.5",
    ("enabled", "yes"): "plan 'p1': key 'validation.enabled': must be true or false, got 'yes'",
    ("radius", 2.0): f"plan 'p1': key 'validation.radius': unknown key {KNOWN}",
}


@pytest.mark.parametrize("where", ["stage", "plan"])
@pytest.mark.parametrize("key, value", sorted(VALIDATION_RUN_BAD, key=repr))
def test_validation_keys_are_refused_by_the_run_before_any_write(example_artifacts, where, key, value):
    from commaware.plans.pipeline import run_plan

    tmp, inputs = example_artifacts
    outs = (tmp / "val" / "plan.json", tmp / "val" / "plan.csv", tmp / "val" / "plan.png")
    spec = RELAY_PLAN if where == "stage" else {**RELAY_PLAN, "validation": {key: value}}
    stage = {key: value} if where == "stage" else None
    check("plans:validation keys", run_plan, *outs, "p1", spec, inputs, validation=stage,
          expect=(ValueError, VALIDATION_RUN_BAD[key, value]))
    assert not any(p.exists() for p in outs)
