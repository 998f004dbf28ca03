"""The canonical RSSI table: reading, validating and writing measured campaigns (2.1).

A *campaign* is a set of a priori channel samples (the set Q of 2.1) measured for one or
more transmitter/receiver links: a CSV table plus a metadata YAML.

CSV (UTF-8, comma-separated, one header line), columns (schema:
``commaware/channel/schemas/rssi_table.schema.yaml``)::

    x_m, y_m[, z_m], rssi_dbm[, tx_id, t_s]

- ``x_m, y_m, z_m``: sample (receiver) position, m; ``z_m`` present for 3-D campaigns;
- ``rssi_dbm``: received signal strength, dBm;
- ``tx_id``: which transmitter of the metadata (optional when the metadata lists one);
- ``t_s``: measurement time, s (optional).

Other columns are ignored and listed in ``Campaign.report["ignored_columns"]``.

Metadata YAML (schema: ``commaware/channel/schemas/campaign_meta.schema.yaml``; read and checked
by :mod:`.campaign_meta`, re-exported here): ``name``,
``tx`` (tx_id -> [x, y] or [x, y, z], m), ``tx_power_dbm`` (default 30 = 1 W, as in 4.3),
``noise_dbm`` (receiver noise power; default 0 when unknown, so that CNR = rssi - tx power),
``frequency_hz``, ``censor_floor_dbm``, ``duplicates``, ``description``, ``citation``,
``license``.

The channel-to-noise ratio the dissertation works with (2.1; received SNR = CNR x transmit
power, 2.2) is::

    cnr_db = rssi_dbm - tx_power_dbm - noise_dbm.

Validation (all failures raise :class:`CampaignError`, never a raw pandas traceback):

- file not found, empty file, non-UTF-8 bytes, malformed CSV, duplicate or empty header
  names, a data row with the wrong number of fields, no data rows;
- missing required columns (``x_m``, ``y_m``, ``rssi_dbm``; ``tx_id`` when the metadata lists
  more than one transmitter); a 3-D table with 2-D transmitter positions or vice versa;
- non-numeric, empty, NaN or infinite values in a numeric column (row and column named);
- an empty ``tx_id`` or one that the metadata does not list;
- a position closer than :data:`MIN_DISTANCE_M` to its transmitter (log-distance path loss
  is undefined at d = 0);
- with ``duplicates: refuse``, two rows with the same ``tx_id`` and position;
- no usable reading left (everything censored).

Not errors, but counted in ``Campaign.report``:

- censored readings (``rssi_dbm <= censor_floor_dbm``): excluded *before* duplicates are
  merged (averaging a floor value into a real reading would bias it);
- duplicates (same ``tx_id`` and exact same position): with ``duplicates: average`` (the
  default) merged into one row whose ``rssi_dbm`` is the arithmetic mean of the readings in
  dB (i.e. a geometric mean of the powers, the estimator of the mean of the log-normal
  fading terms of 2.1) and whose ``t_s`` is the earliest; with ``keep`` left as they are
  (e.g. a raw time series at a stationary position).

Row numbers in messages (convention): ``row n`` is the line of the CSV file as a user sees
it in an editor or spreadsheet: the header is row 1, the first data row is row 2. For an
in-memory table (:func:`validate_frame`) the same convention applies to the frame as
``frame.to_csv(index=False)`` would write it (position i -> row i + 2), unless explicit
``row_numbers`` are given (the adapters pass the rows of the upstream file).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..io import atomic_path
from .campaign_meta import (  # noqa: F401 - re-exported: the metadata half of the campaign format
    SCHEMA_DIR,
    CampaignError,
    CampaignMeta,
    campaign_error,
    decode_text,
    meta_schema,
    meta_to_dict,
    read_meta,
    table_schema,
)
from .types import LinkSamples

__all__ = [
    "CampaignError",
    "CampaignMeta",
    "Campaign",
    "read_meta",
    "read_campaign",
    "validate_frame",
    "write_campaign",
    "meta_to_dict",
    "table_schema",
    "meta_schema",
    "SCHEMA_DIR",
    "REQUIRED_COLUMNS",
    "OPTIONAL_COLUMNS",
    "NUMERIC_COLUMNS",
    "MIN_DISTANCE_M",
    "DUPLICATE_MODES",
    "canonical_csv_text",
]

REQUIRED_COLUMNS = ("x_m", "y_m", "rssi_dbm")
OPTIONAL_COLUMNS = ("z_m", "tx_id", "t_s")
NUMERIC_COLUMNS = ("x_m", "y_m", "z_m", "rssi_dbm", "t_s")
#: Smallest accepted sample-to-transmitter distance, m (log10(d) of (2.1) needs d > 0).
MIN_DISTANCE_M = 1e-3
DUPLICATE_MODES = ("average", "refuse", "keep")
_NAN_WORDS = {"nan", "na", "n/a", "null", "none", "#n/a"}


# ----------------------------------------------------------------------------- campaign


@dataclasses.dataclass(frozen=True, eq=False)
class Campaign:
    """A validated campaign: metadata, canonical table and what validation did.

    Attributes
    ----------
    meta: the campaign's :class:`CampaignMeta`.
    frame: canonical table, columns ``x_m, y_m[, z_m], rssi_dbm, tx_id[, t_s], cnr_db``
        (float64 except ``tx_id``; ``tx_id`` always present), censored rows excluded,
        duplicates handled per ``meta.duplicates``, sorted by ``tx_id`` then ``t_s`` (if
        present) then position then ``rssi_dbm``, index 0..n-1.
    report: counts: ``rows_read``, ``censored_excluded``, ``duplicate_rows`` (rows repeating
        an earlier tx_id and position), ``duplicates_merged`` (rows removed by averaging),
        ``samples`` (rows of ``frame``), ``ignored_columns``, ``source`` and ``per_tx``
        (tx_id -> the same counts); adapters add dataset-specific entries.

    Compared by identity (a DataFrame has no truth value); compare ``meta`` and ``frame``.

    Raises
    ------
    None
        No validation here: build it with :func:`read_campaign` or :func:`validate_frame`.
    """

    meta: CampaignMeta
    frame: pd.DataFrame
    report: dict

    @property
    def dim(self) -> int:
        """2 or 3: dimension of positions."""
        return 3 if "z_m" in self.frame.columns else 2

    @property
    def position_columns(self) -> list[str]:
        return ["x_m", "y_m", "z_m"] if self.dim == 3 else ["x_m", "y_m"]

    def links(self) -> dict[str, LinkSamples]:
        """One :class:`LinkSamples` per transmitter that has samples, keyed by tx_id (sorted).

        ``q`` = sample positions (3-D if ``z_m`` is present), ``y_db`` = CNR dB, ``q_b`` =
        the transmitter position from the metadata, ``name`` = ``"<campaign>/<tx_id>"``.
        Transmitters without any uncensored reading are left out.
        """
        out: dict[str, LinkSamples] = {}
        cols = self.position_columns
        for tx_id, sub in self.frame.groupby("tx_id", sort=True):
            out[str(tx_id)] = LinkSamples(
                q=sub[cols].to_numpy(dtype=float),
                y_db=sub["cnr_db"].to_numpy(dtype=float),
                q_b=np.asarray(self.meta.tx[str(tx_id)], dtype=float),
                name=f"{self.meta.name}/{tx_id}",
            )
        return out


_ASCII_SPACE = np.zeros(256, dtype=bool)
_ASCII_SPACE[[9, 10, 11, 12, 13, 28, 29, 30, 31, 32]] = True  # what str.strip() removes in ASCII


def _read_csv_fast(raw: bytes) -> tuple[pd.DataFrame, np.ndarray] | None:
    """The plain-file path of :func:`_read_csv_strings` (same frame and line numbers), or None.

    Plain: ASCII, no '"', no NUL, every carriage return followed by a line feed, a header line,
    data lines with exactly the header's number of fields and no data line made of only blanks
    and commas (an empty line is fine).  Then every record is one line (line n = the nth
    '\\n'-terminated line, as csv.reader counts them) and fields are the comma-separated
    pieces.  Numeric columns (NUMERIC_COLUMNS) come back as float64 when the C parser reads
    every value as a finite number (it accepts what ``pd.to_numeric`` accepts, rounding
    correctly); anything else (a bad field count, a bad value, a quote) returns None so that
    the record-by-record reader reports it.
    """
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    if not raw.isascii() or b'"' in raw or b"\x00" in raw or raw.count(b"\r") != raw.count(b"\r\n"):
        return None
    b = np.frombuffer(raw, dtype=np.uint8)
    ends = np.flatnonzero(b == 10)
    if b.size and b[-1] != 10:
        ends = np.append(ends, b.size)
    n_lines = ends.size
    if n_lines < 2:
        return None
    starts = np.concatenate([[0], ends[:-1] + 1])  # every line's bytes: [starts[i], starts[i + 1])
    is_comma = b == 44
    n_fields = np.add.reduceat(is_comma, starts, dtype=np.int64) + 1
    nonblank = np.logical_or.reduceat(~(_ASCII_SPACE[b] | is_comma), starts)
    lines_nb = np.flatnonzero(nonblank)
    if lines_nb.size < 2:
        return None  # no header or no data rows: the csv path words the message
    h = int(lines_nb[0])
    header = [f.strip() for f in next(csv.reader([raw[starts[h]:ends[h]].decode("ascii")]))]
    data = lines_nb[1:]
    if np.any(n_fields[data] != len(header)):
        return None
    after = np.arange(h + 1, n_lines)
    blank_after = after[~nonblank[after]]
    width = ends[blank_after] - starts[blank_after]
    if np.any(width > 1) or np.any((width == 1) & (b[np.minimum(starts[blank_after], b.size - 1)] != 13)):
        return None  # a blank line with blanks or commas in it (pandas would read it as a row)
    if len(set(header)) != len(header) or not all(header):
        return None
    numeric = [i for i, c in enumerate(header) if c in NUMERIC_COLUMNS]
    body = raw[starts[h + 1]:] if h + 1 < n_lines else b""
    try:
        frame = pd.read_csv(
            io.BytesIO(body), header=None, names=list(range(len(header))), index_col=False,
            dtype={i: (np.float64 if i in numeric else "category") for i in range(len(header))},
            na_filter=False, skip_blank_lines=True, quoting=csv.QUOTE_NONE, engine="c",
            skipinitialspace=False, encoding="ascii",
        )
    except (ValueError, pd.errors.ParserError):
        return None
    if len(frame) != data.size:
        return None
    for i in numeric:
        if not np.isfinite(frame[i].to_numpy()).all():
            return None
    frame.columns = header
    return frame, (data + 1).astype(np.int64)


def _read_csv_strings(path: str | os.PathLike) -> tuple[pd.DataFrame, np.ndarray]:
    """Read a CSV as strings, with the line number of every data record.

    A plain file (:func:`_read_csv_fast`: ASCII, no quotes, no NUL, no lone carriage return,
    no blank-but-not-empty data line) is read by pandas' C parser, its numeric columns parsed
    as float64 when every value is a finite number; any other file, or a plain file with a
    problem, is read record by record with :mod:`csv` (the messages of the module docstring).
    """
    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise campaign_error(source, "table file not found") from None
    except IsADirectoryError:
        raise campaign_error(source, "is a directory, not a CSV file") from None
    except OSError as exc:
        raise campaign_error(source, f"cannot read table file ({exc.strerror})") from None
    fast = _read_csv_fast(raw)
    if fast is not None:
        return fast
    text = decode_text(raw, source)
    if not text.strip():
        raise campaign_error(source, "empty file (expected a header line 'x_m,y_m,rssi_dbm,...' and data rows)")
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    header: list[str] | None = None
    records: list[list[str]] = []
    lines: list[int] = []
    try:
        for rec in reader:
            if not rec or all(not f.strip() for f in rec):
                continue  # blank line
            if header is None:
                header = [h.strip() for h in rec]
                header_line = reader.line_num
                continue
            if len(rec) != len(header):
                raise campaign_error(source, f"expected {len(header)} fields as in the header, found {len(rec)}",
                            row=reader.line_num)
            records.append(rec)
            lines.append(reader.line_num)
    except csv.Error as exc:
        raise campaign_error(source, f"malformed CSV ({exc})", row=reader.line_num) from None
    assert header is not None
    seen: dict[str, int] = {}
    for i, h in enumerate(header):
        if not h:
            raise campaign_error(source, f"header field {i + 1} is empty", row=header_line)
        if h in seen:
            raise campaign_error(source, f"duplicate header name (fields {seen[h] + 1} and {i + 1})",
                        row=header_line, column=h)
        seen[h] = i
    if not records:
        raise campaign_error(source, "the file has a header but no data rows", row=header_line)
    cols = list(zip(*records))
    frame = pd.DataFrame({h: pd.Series(c, dtype=object) for h, c in zip(header, cols)})
    return frame, np.asarray(lines, dtype=np.int64)


def _numeric(series: pd.Series, col: str, rows: np.ndarray, source: str) -> np.ndarray:
    """A column as float64; the first bad value is reported by row and column."""
    if series.dtype == object or pd.api.types.is_string_dtype(series.dtype):
        values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)  # tolerates spaces
        bad = ~np.isfinite(values)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            v = str(series.iloc[i]).strip()
            if v == "":
                what = "missing value"
            elif v.lower() in _NAN_WORDS:
                what = f"'{v}' (NaN / missing value) is not allowed"
            elif np.isinf(values[i]):
                what = f"'{v}' is infinite"
            else:
                what = f"'{v}' is not a number"
            more = int(bad.sum()) - 1
            if more:
                what += f" (and {more} more bad value{'s' if more > 1 else ''} in this column)"
            raise campaign_error(source, what, row=int(rows[i]), column=col)
        return values
    if pd.api.types.is_bool_dtype(series.dtype) or not pd.api.types.is_numeric_dtype(series.dtype):
        raise campaign_error(source, f"values must be numbers, got dtype {series.dtype}", column=col)
    values = series.to_numpy(dtype=float, na_value=np.nan)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        what = "infinite value" if np.isinf(values[i]) else "NaN / missing value"
        more = int(bad.sum()) - 1
        if more:
            what += f" (and {more} more bad value{'s' if more > 1 else ''} in this column)"
        raise campaign_error(source, f"{what} is not allowed", row=int(rows[i]), column=col)
    return values


def _tx_index_counts(known: Sequence[str], tx_index: np.ndarray, mask: np.ndarray) -> dict[str, int]:
    """Number of True entries of ``mask`` per transmitter of ``known`` (tx_index: row -> known)."""
    counts = np.bincount(tx_index, weights=np.asarray(mask, dtype=float), minlength=len(known))
    return {str(t): int(round(v)) for t, v in zip(known, counts)}


def validate_frame(frame: pd.DataFrame, meta: CampaignMeta, source: str = "<frame>", *,
                   row_numbers: Sequence[int] | None = None) -> Campaign:
    """Validate an in-memory table against its metadata and build the :class:`Campaign`.

    The same checks as :func:`read_campaign` (module docstring). ``row_numbers`` gives the
    row number to report for each frame row (default: position i -> row i + 2, the row
    ``frame.to_csv(index=False)`` would put it on, header = row 1).

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (columns ``x_m, y_m[, z_m]`` m, ``rssi_dbm`` dBm, ``tx_id``, optional ``t_s`` s).
    meta : CampaignMeta
        Its metadata.
    source : str, default "<frame>"
        Name used in messages.
    row_numbers : sequence of int, optional
        Row number to report per frame row.

    Returns
    -------
    Campaign
        As :func:`read_campaign`.

    Raises
    ------
    TypeError
        ``meta`` not a CampaignMeta or ``frame`` not a DataFrame.
    CampaignError
        (a ChannelError, a ValueError) every table check of :func:`read_campaign`.
    """
    if not isinstance(meta, CampaignMeta):
        raise TypeError(f"meta must be a CampaignMeta, got {type(meta).__name__}")
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas DataFrame, got {type(frame).__name__}")
    source = str(source)
    n = len(frame)
    rows = np.arange(2, n + 2, dtype=np.int64) if row_numbers is None else np.asarray(row_numbers, dtype=np.int64)
    if rows.shape != (n,):
        raise ValueError(f"row_numbers: expected {n} row numbers, got {rows.shape}")
    names = [str(c).strip() for c in frame.columns]
    dup = pd.Index(names)[pd.Index(names).duplicated()]
    if len(dup):
        raise campaign_error(source, "duplicate column name", row=1, column=dup[0])
    frame = frame.set_axis(names, axis=1)
    for col in REQUIRED_COLUMNS:
        if col not in frame.columns:
            raise campaign_error(source, f"required column is missing (found: {', '.join(names) or 'none'}; "
                        f"required: {', '.join(REQUIRED_COLUMNS)})", row=1, column=col)
    if n == 0:
        raise campaign_error(source, "the table has no data rows")
    dim = 3 if "z_m" in frame.columns else 2
    if dim != meta.dim:
        tx0 = next(iter(meta.tx))
        if dim == 3:
            raise campaign_error(source, f"the table is 3-D but the metadata's transmitter positions are 2-D "
                        f"(tx '{tx0}': {list(meta.tx[tx0])}); give [x, y, z] in the metadata", column="z_m")
        raise campaign_error(source, f"required column is missing: the metadata's transmitter positions are 3-D "
                    f"(tx '{tx0}': {list(meta.tx[tx0])}) but the table has no z_m", row=1, column="z_m")
    pos_cols = ["x_m", "y_m", "z_m"][:dim]
    has_t = "t_s" in frame.columns
    numeric_cols = pos_cols + ["rssi_dbm"] + (["t_s"] if has_t else [])
    data: dict[str, Any] = {c: _numeric(frame[c], c, rows, source) for c in numeric_cols}

    # transmitter ids
    known = list(meta.tx)
    if "tx_id" in frame.columns:
        # per distinct value (pd.factorize; NaN -> code -1): str(v).strip(), as
        # tx_raw.astype(str).str.strip() would give row by row, without a string op per row
        codes, uniq = pd.factorize(frame["tx_id"])
        uniq_ids = np.array([str(u).strip() for u in uniq] + [""], dtype=object)  # code -1 -> ""
        missing = uniq_ids[codes] == ""
        if missing.any():
            i = int(np.flatnonzero(missing)[0])
            raise campaign_error(source, "missing tx_id", row=int(rows[i]), column="tx_id")
        uniq_index = pd.Index(known).get_indexer(uniq_ids)
        tx_index = uniq_index[codes]
        unknown = tx_index < 0
        if unknown.any():
            i = int(np.flatnonzero(unknown)[0])
            raise campaign_error(source, f"tx_id '{uniq_ids[codes[i]]}' is not in the metadata (known: {', '.join(known)})",
                        row=int(rows[i]), column="tx_id")
    else:
        if len(known) != 1:
            raise campaign_error(source, f"required column is missing: the metadata lists {len(known)} transmitters "
                        f"({', '.join(known)}), so every row must say which (tx_id)", row=1, column="tx_id")
        tx_index = np.zeros(n, dtype=np.intp)
    tx_ids = np.asarray(known, dtype=object)[tx_index]

    # distance to the transmitter
    pos = np.column_stack([data[c] for c in pos_cols])
    tx_pos = np.asarray([meta.tx[t] for t in known], dtype=float)
    with np.errstate(over="ignore"):
        dist = np.linalg.norm(pos - tx_pos[tx_index], axis=1)
    if not np.isfinite(dist).all():  # guard: finite coordinates whose distance overflows float64
        i = int(np.flatnonzero(~np.isfinite(dist))[0])
        raise campaign_error(source, f"position {pos[i].tolist()} is too far from transmitter '{tx_ids[i]}' "
                    "(the distance overflows float64)", row=int(rows[i]), column=",".join(pos_cols))
    close = dist < MIN_DISTANCE_M
    if close.any():
        i = int(np.flatnonzero(close)[0])
        raise campaign_error(source, f"position {pos[i].tolist()} is {dist[i]:.3g} m from transmitter '{tx_ids[i]}' "
                    f"at {tx_pos[tx_index[i]].tolist()}; samples must be at least {MIN_DISTANCE_M} m away "
                    "(path loss 10 n log10(d) is undefined at d = 0)", row=int(rows[i]), column=",".join(pos_cols))

    rows_read = _tx_index_counts(known, tx_index, np.ones(n, dtype=bool))

    # censoring
    rssi = data["rssi_dbm"]
    with np.errstate(over="ignore"):  # guard: rssi - tx power - noise may overflow for huge finite values
        cnr_ok = np.isfinite(rssi - meta.tx_power_dbm - meta.noise_dbm)
    if not cnr_ok.all():
        i = int(np.flatnonzero(~cnr_ok)[0])
        raise campaign_error(source, f"rssi_dbm {rssi[i]!r} minus tx_power_dbm and noise_dbm overflows (CNR not finite)",
                    row=int(rows[i]), column="rssi_dbm")
    censored = np.zeros(n, dtype=bool) if meta.censor_floor_dbm is None else rssi <= meta.censor_floor_dbm
    cens_tx = _tx_index_counts(known, tx_index, censored)
    keep = ~censored
    if not keep.any():
        raise campaign_error(source, f"no usable reading: all {n} rows are censored (rssi_dbm <= "
                    f"{meta.censor_floor_dbm} dBm, the metadata's censor_floor_dbm)", column="rssi_dbm")

    table = pd.DataFrame({c: data[c][keep] for c in pos_cols + ["rssi_dbm"]})
    table["tx_id"] = pd.Series(tx_ids[keep], dtype=object)
    if has_t:
        table["t_s"] = data["t_s"][keep]
    kept_rows = rows[keep]

    # duplicates (same tx_id and position)
    key = ["tx_id"] + pos_cols
    dup_mask = table.duplicated(subset=key, keep="first").to_numpy()
    dup_tx = _tx_index_counts(known, tx_index[keep], dup_mask)
    merged_tx = {t: 0 for t in known}
    if dup_mask.any():
        if meta.duplicates == "refuse":
            i = int(np.flatnonzero(dup_mask)[0])
            first = table.index[(table[key] == table.loc[table.index[i], key]).all(axis=1)][0]
            raise campaign_error(source, f"same tx_id and position as row {int(kept_rows[first])} "
                        "(the metadata says duplicates: refuse; use 'average' to merge them)",
                        row=int(kept_rows[i]), column=",".join(pos_cols))
        if meta.duplicates == "average":
            agg = {"rssi_dbm": "mean"}
            if has_t:
                agg["t_s"] = "min"
            table = table.groupby(key, sort=False, as_index=False).agg(agg)
            merged_tx = dict(dup_tx)

    # canonical order and columns
    order = ["tx_id"] + (["t_s"] if has_t else []) + pos_cols + ["rssi_dbm"]
    # = table.sort_values(order, kind="mergesort"): a stable lexicographic sort, tx_id by its
    # rank among the sorted transmitter ids (np.lexsort takes the primary key last)
    tx_rank = pd.Index(sorted(set(known))).get_indexer(table["tx_id"].to_numpy(dtype=object))
    perm = np.lexsort([table[c].to_numpy() for c in order[:0:-1]] + [tx_rank])
    table = table.take(perm).reset_index(drop=True)
    table["cnr_db"] = table["rssi_dbm"] - meta.tx_power_dbm - meta.noise_dbm
    cols = pos_cols + ["rssi_dbm", "tx_id"] + (["t_s"] if has_t else []) + ["cnr_db"]
    table = table[cols]
    for c in cols:
        if c != "tx_id":
            table[c] = table[c].astype(np.float64)
    table["tx_id"] = table["tx_id"].astype(object)

    samples_tx = {t: 0 for t in known}
    samples_tx.update({str(k): int(v) for k, v in table.groupby("tx_id", sort=True).size().items()})
    ignored = [c for c in frame.columns if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    report = {
        "source": source,
        "rows_read": int(n),
        "censored_excluded": int(censored.sum()),
        "duplicate_rows": int(dup_mask.sum()),
        "duplicates_merged": int(sum(merged_tx.values())),
        "duplicates_mode": meta.duplicates,
        "samples": int(len(table)),
        "ignored_columns": ignored,
        "per_tx": {
            t: {
                "rows_read": rows_read[t],
                "censored_excluded": cens_tx[t],
                "duplicate_rows": dup_tx[t],
                "duplicates_merged": merged_tx[t],
                "samples": samples_tx[t],
            }
            for t in known
        },
    }
    return Campaign(meta=meta, frame=table, report=report)


def read_campaign(csv_path: str | os.PathLike, meta_path: str | os.PathLike | CampaignMeta) -> Campaign:
    """Read, validate and canonicalise a campaign CSV with its metadata YAML.

    Parameters
    ----------
    csv_path : path-like
        The campaign table (data/README.md section 2: columns ``x_m, y_m[, z_m]`` in m,
        ``rssi_dbm`` in dBm, ``tx_id``, optional ``t_s`` in s).
    meta_path : path-like or CampaignMeta
        The metadata YAML (transmitter positions m, tx power and noise dBm, ...), or an
        already built :class:`CampaignMeta`.

    Returns
    -------
    Campaign
        ``meta``, the canonical ``frame`` (with ``cnr_db`` = rssi − tx_power − noise, dB re
        1/mW; censored rows excluded, duplicates handled per ``meta.duplicates``) and the
        validation ``report``.

    Raises
    ------
    CampaignError
        (a ChannelError, a ValueError) for every problem, naming the file, row (header = row 1)
        and column: a missing, unreadable or invalid metadata file (:func:`read_meta`); a table
        file missing, a directory, unreadable, empty, malformed, without data rows; empty or
        duplicate header names; a required column missing (including z_m for 3-D
        transmitters, tx_id for several); non-numeric or disallowed values; a tx_id not in the
        metadata; a position whose distance to its transmitter overflows float64 or is below
        MIN_DISTANCE_M (1 mm); a non-finite CNR; every row censored; a repeated tx_id and position when
        ``meta.duplicates`` is "refuse".
    """
    meta = meta_path if isinstance(meta_path, CampaignMeta) else read_meta(meta_path)
    frame, lines = _read_csv_strings(csv_path)
    return validate_frame(frame, meta, source=os.fspath(csv_path), row_numbers=lines)


_CSV_SPECIAL = (",", '"', "\n", "\r")


def canonical_csv_text(frame: pd.DataFrame) -> str:
    """``frame.to_csv(index=False, lineterminator="\\n")``, built column by column (about 5x
    faster) when every column is finite float64 (written as repr(float), as to_csv writes it) or
    holds non-empty strings that need no CSV quoting; otherwise by pandas itself."""

    def plain(v) -> bool:
        return isinstance(v, str) and v != "" and v == v.strip() and not any(ch in v for ch in _CSV_SPECIAL)

    names = [str(c) for c in frame.columns]
    parts = []
    for c in frame.columns:
        col = frame[c]
        if col.dtype == np.float64 and np.isfinite(col.to_numpy()).all():
            parts.append(list(map(repr, col.tolist())))
            continue
        values = col.tolist()
        if col.dtype != object or not all(plain(v) for v in set(values)):
            return frame.to_csv(index=False, lineterminator="\n")
        parts.append(values)
    if not all(plain(n) for n in names):
        return frame.to_csv(index=False, lineterminator="\n")
    lines = [",".join(names)]
    lines.extend(map(",".join, zip(*parts)))
    return "\n".join(lines) + "\n"


def write_campaign(campaign: Campaign, csv_path: str | os.PathLike, meta_path: str | os.PathLike) -> None:
    """Write a campaign as canonical CSV + metadata YAML, atomically and deterministically.

    The CSV holds the canonical columns (``cnr_db`` is derived and not written; floats are
    written with shortest round-trip repr), the YAML the metadata with sorted keys, so that
    ``read_campaign(csv_path, meta_path)`` gives back the same metadata and frame.

    Parameters
    ----------
    campaign : Campaign
        A validated campaign.
    csv_path, meta_path : path-like
        Where to write the table and the metadata.

    Returns
    -------
    None

    Raises
    ------
    TypeError
        ``campaign`` not a Campaign.
    OSError
        A file cannot be written.
    """
    import yaml

    if not isinstance(campaign, Campaign):
        raise TypeError(f"campaign must be a Campaign, got {type(campaign).__name__}")
    cols = [c for c in campaign.frame.columns if c != "cnr_db"]
    text = canonical_csv_text(campaign.frame[cols])
    meta_text = yaml.safe_dump(meta_to_dict(campaign.meta), sort_keys=True, allow_unicode=True,
                               default_flow_style=None, width=100)
    with atomic_path(csv_path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    with atomic_path(meta_path) as tmp:
        tmp.write_text(meta_text, encoding="utf-8")
