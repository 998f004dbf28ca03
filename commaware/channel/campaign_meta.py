"""The metadata half of a measured campaign (:mod:`.table` holds the CSV half): the
:class:`CampaignMeta` record, its YAML reader :func:`read_meta` (JSON Schema
``schemas/campaign_meta.schema.yaml``, then the semantic checks), the schemas themselves and the
:class:`CampaignError` every campaign input error raises (``"<file>: row <n>, column '<col>': <what>"``,
``"<file>: key 'tx.a': <what>"``).  Everything here is re-exported by :mod:`.table`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from pathlib import Path
from typing import Any, Mapping

from .types import ChannelError

__all__ = ["CampaignError", "CampaignMeta", "read_meta", "meta_to_dict", "table_schema", "meta_schema", "SCHEMA_DIR", "decode_text", "campaign_error"]

#: Package data: the JSON Schemas (as YAML) of the table row and of the metadata.
SCHEMA_DIR = Path(__file__).with_name("schemas")


class CampaignError(ChannelError):
    """Bad campaign input. ``str(err)`` is ``"<file>: row <n>, column '<col>': <what>"``.

    Parts that do not apply are left out (``"<file>: column 'tx_id': ..."``,
    ``"<file>: row 7: ..."``, ``"<file>: key 'tx.a': ..."`` for metadata, ``"<file>: ..."``).
    ``row`` is the CSV line number (header = row 1, first data row = row 2). The parts are
    also available as attributes ``source``, ``row``, ``column``, ``key`` and ``what``.

    Parameters
    ----------
    message : str
        The full message.
    source, row, column, key, what : optional
        Its parts (file, CSV row, column, metadata key, the problem; ``what`` defaults to
        ``message``).

    Raises
    ------
    None
        It is the exception raised for bad campaign input (a ChannelError, a ValueError).
    """

    def __init__(self, message: str, *, source: str | None = None, row: int | None = None,
                 column: str | None = None, key: str | None = None, what: str | None = None) -> None:
        super().__init__(message)
        self.what = message if what is None else what
        self.source = source
        self.row = row
        self.column = column
        self.key = key


def campaign_error(source: Any, what: str, *, row: int | None = None, column: str | None = None,
          key: str | None = None) -> CampaignError:
    parts = []
    if row is not None:
        parts.append(f"row {row}")
    if column is not None:
        parts.append(f"column '{column}'")
    if key is not None:
        parts.append(f"key '{key}'")
    where = ", ".join(parts)
    msg = f"{source}: {where}: {what}" if where else f"{source}: {what}"
    return CampaignError(msg, source=str(source), row=row, column=column, key=key, what=what)


# ----------------------------------------------------------------------------- schemas


@functools.lru_cache(maxsize=None)
def _load_schema(name: str) -> dict:
    import yaml

    with open(SCHEMA_DIR / name, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def table_schema() -> dict:
    """JSON Schema of one canonical table row (a copy)."""
    import copy

    return copy.deepcopy(_load_schema("rssi_table.schema.yaml"))


def meta_schema() -> dict:
    """JSON Schema of the campaign metadata (a copy)."""
    import copy

    return copy.deepcopy(_load_schema("campaign_meta.schema.yaml"))


@functools.lru_cache(maxsize=None)
def _meta_validator():
    import jsonschema

    schema = _load_schema("campaign_meta.schema.yaml")
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _schema_check(doc: Any, source: str) -> None:
    """Validate a metadata mapping against the schema; raise the first error, naming the key."""
    validator = _meta_validator()
    errors = sorted(validator.iter_errors(doc), key=lambda e: (list(map(str, e.absolute_path)), e.message))
    if not errors:
        return
    err = errors[0]
    path = [str(p) for p in err.absolute_path]
    if err.validator == "required" and isinstance(err.instance, dict):
        missing = [k for k in err.validator_value if k not in err.instance]
        key = ".".join(path + missing[:1])
        what = "required key is missing"
    elif err.validator == "additionalProperties" and isinstance(err.instance, dict):
        allowed = set(err.schema.get("properties", {}))
        extra = sorted(str(k) for k in err.instance if k not in allowed)
        key = ".".join(path + extra[:1])
        what = f"unknown key (allowed: {', '.join(sorted(allowed))})"
    else:
        key = ".".join(path) if path else "<top level>"
        what = err.message
    raise campaign_error(source, what, key=key)


# ----------------------------------------------------------------------------- metadata


@dataclasses.dataclass(frozen=True)
class CampaignMeta:
    """Metadata of a measured campaign (one YAML per campaign).

    Attributes
    ----------
    name: campaign identifier (letters, digits, ``_ . -``).
    tx: transmitter id -> position (x, y) or (x, y, z), m. All of one dimension, which must
        match the table (``z_m`` column present iff 3-D).
    tx_power_dbm: transmit power, dBm; 30 dBm (1 W) when unknown, as assumed in 4.3.
    noise_dbm: receiver noise power, dBm; 0 when unknown, so CNR_dB = rssi - tx power (the
        unknown offset then only shifts the fitted path-loss intercept alpha, Lemma 1).
    frequency_hz: carrier frequency, Hz (informative), or None.
    censor_floor_dbm: readings with rssi_dbm <= this are censored (excluded, counted), or None.
    description, citation, license: free text carried into reports.
    duplicates: "average" (default: same tx_id and position merged, rssi averaged in dB),
        "refuse" (an error) or "keep" (raw time series).

    Raises
    ------
    CampaignError
        (a ChannelError, a ValueError) at construction, naming the key: ``tx`` not a mapping
        or a position not 2 or 3 numbers; a numeric field not a number or not finite;
        transmitters of different dimensions; a value the JSON Schema
        ``campaign_meta.schema.yaml`` refuses (e.g. a bad name or ``duplicates``).
    """

    name: str
    tx: dict[str, tuple[float, ...]]
    tx_power_dbm: float = 30.0
    noise_dbm: float = 0.0
    frequency_hz: float | None = None
    censor_floor_dbm: float | None = None
    description: str = ""
    citation: str = ""
    license: str = ""
    duplicates: str = "average"

    def __post_init__(self) -> None:
        source = f"<CampaignMeta {self.name!r}>"
        if not isinstance(self.tx, Mapping):
            raise campaign_error(source, f"must be a mapping tx_id -> position, got {type(self.tx).__name__}", key="tx")
        tx = {}
        for k, v in self.tx.items():
            try:
                tx[str(k)] = tuple(float(c) for c in v)
            except (TypeError, ValueError):
                raise campaign_error(source, f"position must be a list of 2 or 3 numbers, got {v!r}", key=f"tx.{k}") from None
        tx = dict(sorted(tx.items()))
        object.__setattr__(self, "tx", tx)
        for f in ("tx_power_dbm", "noise_dbm", "frequency_hz", "censor_floor_dbm"):
            v = getattr(self, f)
            if v is not None and not isinstance(v, bool):
                try:
                    object.__setattr__(self, f, float(v))
                except (TypeError, ValueError):
                    raise campaign_error(source, f"must be a number, got {v!r}", key=f) from None
        _schema_check(meta_to_dict(self), source)
        _semantic_meta_check(self, source)

    def __hash__(self) -> int:  # tx is a dict: hash its items
        return hash((self.name, tuple(self.tx.items()), self.tx_power_dbm, self.noise_dbm, self.frequency_hz,
                     self.censor_floor_dbm, self.description, self.citation, self.license, self.duplicates))

    @property
    def dim(self) -> int:
        """Dimension of the transmitter positions (2 or 3)."""
        return len(next(iter(self.tx.values())))


def _semantic_meta_check(meta: CampaignMeta, source: str) -> None:
    dims = {k: len(v) for k, v in meta.tx.items()}
    if len(set(dims.values())) > 1:
        first = next(iter(dims))
        other = next(k for k, d in dims.items() if d != dims[first])
        raise campaign_error(source, f"transmitter '{other}' is {dims[other]}-D but '{first}' is {dims[first]}-D; "
                    "give all positions with the same number of coordinates", key=f"tx.{other}")
    for k, v in meta.tx.items():
        if not all(math.isfinite(c) for c in v):
            raise campaign_error(source, f"non-finite coordinate in {list(v)}", key=f"tx.{k}")
    for f in ("tx_power_dbm", "noise_dbm", "frequency_hz", "censor_floor_dbm"):
        v = getattr(meta, f)
        if v is not None and not math.isfinite(v):
            raise campaign_error(source, f"must be finite, got {v}", key=f)


def meta_to_dict(meta: CampaignMeta) -> dict:
    """The metadata as the plain mapping its YAML holds (tx positions as lists)."""
    return {
        "name": meta.name,
        "tx": {k: [float(c) for c in v] for k, v in meta.tx.items()},
        "tx_power_dbm": meta.tx_power_dbm,
        "noise_dbm": meta.noise_dbm,
        "frequency_hz": meta.frequency_hz,
        "censor_floor_dbm": meta.censor_floor_dbm,
        "duplicates": meta.duplicates,
        "description": meta.description,
        "citation": meta.citation,
        "license": meta.license,
    }


@functools.lru_cache(maxsize=None)
def _yaml_loader():
    """PyYAML's SafeLoader, plus YAML 1.2 floats: ``2.4e9`` and ``1e-3`` are numbers, not strings."""
    import re

    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
        list("-+0123456789"),
    )
    return Loader


def read_meta(path: str | os.PathLike) -> CampaignMeta:
    """Read and validate a campaign metadata YAML (JSON Schema ``campaign_meta.schema.yaml``).

    Errors name the file and the offending key (``"<file>: key 'tx.a': ..."``). Numbers in
    exponent notation without a dot (``2.4e9``, ``1e-3``) are read as numbers (YAML 1.2).

    Parameters
    ----------
    path : path-like
        The YAML file.

    Returns
    -------
    CampaignMeta
        The validated metadata (positions m, powers dBm, frequency Hz).

    Raises
    ------
    CampaignError
        (a ChannelError, a ValueError) the file missing or unreadable, not UTF-8, not valid
        YAML, empty, not a mapping, refused by the schema, or any :class:`CampaignMeta` check.
    """
    import yaml

    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise campaign_error(source, "metadata file not found") from None
    except OSError as exc:
        raise campaign_error(source, f"cannot read metadata file ({exc.strerror})") from None
    text = decode_text(raw, source)
    try:
        doc = yaml.load(text, Loader=_yaml_loader())  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f" (line {line})" if line else ""
        raise campaign_error(source, f"not valid YAML{where}: {problem}") from None
    if doc is None:
        raise campaign_error(source, "empty metadata file (needs at least 'name' and 'tx')")
    if not isinstance(doc, dict):
        raise campaign_error(source, f"top level must be a mapping of keys, got {type(doc).__name__}")
    if isinstance(doc.get("tx"), dict):
        doc["tx"] = {str(k): v for k, v in doc["tx"].items()}
    _schema_check(doc, source)
    fields = {f.name for f in dataclasses.fields(CampaignMeta)}
    try:
        meta = CampaignMeta(**{k: v for k, v in doc.items() if k in fields})
    except CampaignError as exc:
        raise campaign_error(source, exc.what, key=exc.key) from None
    return meta


def decode_text(raw: bytes, source: str) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise campaign_error(source, f"not valid UTF-8 (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
                    "save the file with UTF-8 encoding", row=line) from None
