"""Ingestion adapters: the two public RSSI datasets as canonical campaigns (2.1).

Both datasets are read at run time from the folder given as ``root`` (normally
``../shared/data/real`` relative to the project root; either that folder or the dataset's own
folder is accepted). Nothing is copied. By reciprocity, a fixed receiver with a moving
transmitter is a transmitter at a known position measured at many points: each fixed
receiver therefore becomes the ``tx`` of one campaign (one campaign per link).

``danis_ble_tetam`` (Danis et al., IEEE Access 9:37022, 2021; CC0 1.0): indoor BLE, 12 fixed
sensors at known 3-D positions (``tetam.dev``), a beacon parked at 81 + 45 reference points.
:func:`load_danis` reads ``fingerprint_point_stats_DERIVED.csv`` (per point and sensor the
mean of ~3,400 dBm samples): one 3-D campaign per sensor, samples at the beacon positions
(x, y, z), the sensor as transmitter at its (x, y, z) — distances are 3-D.
:func:`load_danis_tracks` reads the moving-beacon tracks ``trk/*_all_sensors.mbd`` (raw
samples with time stamps): one campaign per track with all 12 sensors as ``tx_id``.
Transmit power and noise unknown: 30 dBm (1 W) and 0 dBm (CNR = rssi - 30).

``powder_frs_outdoor`` (POWDER testbed, U. of Utah; MIT): a 1 W, 462.7 MHz handheld carried
to 5,005 GPS positions; ~29 stationary receivers at known lat/lon. :func:`load_powder` gives
one 2-D campaign per stationary receiver; lat/lon become local metres on the WGS-84 local
tangent plane (:func:`latlon_to_local_m`, x east, y north) about a fixed origin, by default
the mean position of the stationary receivers (:func:`powder_origin`). -101 marks "not
received": censored (excluded, counted). Bus-mounted receivers (coordinates ``None`` in
``location_coordinates.json``; columns ``<bus>_rss, _x, _y``) move with the bus and are
ignored. RSS is uncalibrated per receiver: tx power 30 dBm (the handheld's 1 W), noise
unknown (0 dBm), so the fitted alpha absorbs each receiver's gain. Receivers that share
coordinates (co-located radios) stay separate links.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import os
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from .campaign_meta import campaign_error
from .table import Campaign, CampaignError, CampaignMeta, validate_frame

__all__ = [
    "DANIS_DIR",
    "POWDER_DIR",
    "danis_link_ids",
    "load_danis",
    "load_danis_tracks",
    "danis_track_ids",
    "powder_link_ids",
    "load_powder",
    "powder_receivers",
    "powder_origin",
    "latlon_to_local_m",
    "WGS84_A_M",
    "WGS84_F",
]

DANIS_DIR = "danis_ble_tetam"
POWDER_DIR = "powder_frs_outdoor"
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563

DANIS_CITATION = (
    "Danis, F. S., Cemgil, A. T., Ersoy, C., 'Adaptive sequential Monte Carlo filter for indoor "
    "positioning and tracking with Bluetooth Low Energy beacons', IEEE Access 9:37022-37038 (2021), "
    "doi:10.1109/ACCESS.2021.3062818; data: github.com/philotuxo/Position-Annotated-BLE-RSSI-Dataset "
    "@77474b69dc7d73fc5b07b74d7b4b65f3235a663e"
)
POWDER_CITATION = (
    "University of Utah POWDER testbed, FRS outdoor localization dataset, "
    "github.com/mhrafi66/wireless_localization_frs_uofu @44ff59206a7e2399ab3f0261be0cd4b4456f9f45 "
    "(MIT, Copyright (c) 2024 University of Utah)"
)
#: BLE advertising channels 37-39 span 2402-2480 MHz; the nominal 2.44 GHz is informative only.
DANIS_FREQUENCY_HZ = 2.44e9
POWDER_FREQUENCY_HZ = 462.7e6
POWDER_CENSOR_DBM = -101.0


def _dataset_dir(root: str | os.PathLike, name: str, marker: str) -> Path:
    root = Path(root)
    for cand in (root / name, root):
        if (cand / marker).is_file():
            return cand
    raise CampaignError(f"{root}: dataset '{name}' not found (expected {root / name / marker})",
                        source=str(root))


# ----------------------------------------------------------------------------- danis


def _danis_sensors(folder: Path) -> tuple[dict[str, tuple[str, tuple[float, float, float]]], dict[str, str]]:
    """tetam.dev -> ({sensor MAC: (alias, (x, y, z))}, {beacon MAC: alias})."""
    path = folder / "tetam.dev"
    sensors: dict[str, tuple[str, tuple[float, float, float]]] = {}
    beacons: dict[str, str] = {}
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise campaign_error(path, f"cannot read ({exc})") from None
    for lineno, line in enumerate(text.splitlines(), start=1):
        label, sep, body = line.partition(":")
        if not sep or label.strip() not in ("Dongles", "Beacons"):
            continue
        try:
            doc = json.loads(body)
        except json.JSONDecodeError as exc:
            raise campaign_error(path, f"malformed {label.strip()} mapping ({exc.msg})", row=lineno) from None
        for mac, entry in doc.items():
            try:
                pos, _color, alias = entry
            except (TypeError, ValueError):
                raise campaign_error(path, f"entry {mac!r} is not [position, color, alias]", row=lineno) from None
            if label.strip() == "Beacons":
                beacons[str(mac)] = str(alias)
                continue
            if len(pos) != 3:
                raise campaign_error(path, f"sensor {alias!r} position {pos!r} is not [x, y, z]", row=lineno)
            sensors[str(mac)] = (str(alias), tuple(float(c) for c in pos))
    if not sensors:
        raise campaign_error(path, "no 'Dongles:' sensor mapping found")
    return sensors, beacons


def danis_link_ids(root: str | os.PathLike) -> list[str]:
    """Campaign ids of the danis sensors (``"danis_sensor10"``, ...), sorted; reads tetam.dev only."""
    folder = _dataset_dir(root, DANIS_DIR, "tetam.dev")
    sensors, _ = _danis_sensors(folder)
    return sorted(f"danis_{alias}" for alias, _ in sensors.values())


def _danis_meta(name: str, tx: dict[str, tuple[float, ...]], what: str, duplicates: str) -> CampaignMeta:
    return CampaignMeta(
        name=name,
        tx=tx,
        tx_power_dbm=30.0,
        noise_dbm=0.0,
        frequency_hz=DANIS_FREQUENCY_HZ,
        censor_floor_dbm=None,
        description=(
            f"Danis BLE indoor dataset (20.7 x 17.6 m hall), {what}. By reciprocity the fixed sensor is "
            "the transmitter; 3-D positions in the dataset's metres. Transmit power and noise unknown: "
            "30 dBm (1 W) and 0 dBm assumed, so CNR = RSSI - 30 dB."
        ),
        citation=DANIS_CITATION,
        license="CC0-1.0",
        duplicates=duplicates,
    )


def load_danis(root: str | os.PathLike, sets: Sequence[str] = ("set_1", "set_2")) -> dict[str, Campaign]:
    """One 3-D campaign per danis sensor from ``fingerprint_point_stats_DERIVED.csv``.

    Samples: ``rssi_dbm`` = ``mean_dBm`` (arithmetic mean in dBm of ~3,400 raw samples at a
    parked beacon position) at the beacon position (bx, by, bz); transmitter: the sensor at its
    tetam.dev position (checked against the file's sx, sy, sz to 1 cm). ``sets`` selects the
    measurement days (set_1: 81 points, set_2: 45 points). Keys: ``"danis_<sensor>"``, sorted.
    The report adds ``raw_samples`` (sum of n) and ``point_std_db_median`` (median over points
    of the temporal std of the raw samples, dB: an estimate of the multipath spread rho_dB).
    """
    folder = _dataset_dir(root, DANIS_DIR, "tetam.dev")
    sensors, _ = _danis_sensors(folder)
    by_alias = {alias: pos for alias, pos in sensors.values()}
    path = folder / "fingerprint_point_stats_DERIVED.csv"
    need = ["set", "sensor", "sx", "sy", "sz", "bx", "by", "bz", "n", "mean_dBm", "std_dB"]
    table = _read_upstream_csv(path, need)
    if isinstance(sets, str):
        sets = (sets,)
    available = sorted(table["set"].astype(str).unique())
    for s in sets:
        if s not in available:
            raise campaign_error(path, f"set {s!r} not in the file (available: {', '.join(available)})", column="set")
    rows = np.arange(2, len(table) + 2)
    sel = table["set"].astype(str).isin(list(sets)).to_numpy()
    out: dict[str, Campaign] = {}
    for alias in sorted(by_alias):
        mask = sel & (table["sensor"].astype(str) == alias).to_numpy()
        if not mask.any():
            continue
        sub = table[mask]
        for c, ref in zip(("sx", "sy", "sz"), by_alias[alias]):
            vals = pd.to_numeric(sub[c], errors="coerce").to_numpy(dtype=float)
            off = ~(np.abs(vals - ref) <= 0.01)
            if off.any():
                i = int(np.flatnonzero(off)[0])
                raise campaign_error(path, f"sensor {alias} position {sub[c].iloc[i]!r} differs from tetam.dev ({ref})",
                            row=int(rows[mask][i]), column=c)
        frame = pd.DataFrame({"x_m": sub["bx"].to_numpy(), "y_m": sub["by"].to_numpy(),
                              "z_m": sub["bz"].to_numpy(), "rssi_dbm": sub["mean_dBm"].to_numpy()})
        name = f"danis_{alias}"
        meta = _danis_meta(name, {alias: by_alias[alias]},
                           f"sensor {alias}, mean RSSI per reference point ({', '.join(sets)})", "average")
        camp = validate_frame(frame, meta, source=f"{path} [sensor {alias}]", row_numbers=rows[mask])
        std = pd.to_numeric(sub["std_dB"], errors="coerce").to_numpy(dtype=float)
        n_raw = pd.to_numeric(sub["n"], errors="coerce").to_numpy(dtype=float)
        out[name] = _with_report(
            camp, sets=list(sets), dataset=DANIS_DIR,
            raw_samples=int(np.nansum(n_raw)),
            # temporal spread of the raw samples at a parked position: a direct estimate of the
            # multipath (fast-fading) standard deviation rho_dB of 2.1
            point_std_db_median=float(np.nanmedian(std)) if np.isfinite(std).any() else None,
        )
    return out


def danis_track_ids(root: str | os.PathLike) -> list[str]:
    """Campaign ids of the danis moving-beacon tracks (``"danis_track_straight_01"``, ...), sorted."""
    folder = _dataset_dir(root, DANIS_DIR, "tetam.dev")
    return sorted(f"danis_track_{_track_name(p)}" for p in (folder / "trk").glob("*.mbd"))


def _track_name(path: Path) -> str:
    stem = path.stem
    return stem[: -len("_all_sensors")] if stem.endswith("_all_sensors") else stem


def load_danis_tracks(root: str | os.PathLike, tracks: Iterable[str] | None = None) -> dict[str, Campaign]:
    """The danis moving-beacon tracks ``trk/*.mbd``: one campaign per track, raw samples.

    Each line ``timestamp, sensor MAC, beacon MAC, RSSI dBm, x, y, z, 9 orientation numbers``
    becomes a row ``x_m, y_m, z_m`` (beacon position), ``rssi_dbm``, ``tx_id`` (the sensor's
    alias, e.g. ``sensor10``; its tetam.dev position is the transmitter), ``t_s`` (POSIX
    seconds). ``duplicates: keep`` (a raw time series, positions may repeat). ``tracks``
    selects by name (``"straight_01"``); keys ``"danis_track_<name>"``, sorted.
    """
    folder = _dataset_dir(root, DANIS_DIR, "tetam.dev")
    sensors, beacons = _danis_sensors(folder)
    files = sorted((folder / "trk").glob("*.mbd"))
    if tracks is not None:
        wanted = list(tracks)
        have = {_track_name(p): p for p in files}
        for t in wanted:
            if t not in have:
                raise CampaignError(f"{folder / 'trk'}: track {t!r} not found (available: {', '.join(sorted(have))})",
                                    source=str(folder / "trk"))
        files = [have[t] for t in sorted(wanted)]
    tx = {alias: pos for alias, pos in sensors.values()}
    out: dict[str, Campaign] = {}
    for path in files:
        names = ["t_s", "sensor_mac", "beacon_mac", "rssi_dbm", "x_m", "y_m", "z_m"] + [f"r{i}" for i in range(9)]
        raw = _read_upstream_csv(path, None, header=None, names=names)
        rows = np.arange(1, len(raw) + 1)  # no header: row = line number
        macs = raw["sensor_mac"].astype(str).str.strip()
        unknown = ~macs.isin(list(sensors)).to_numpy()
        if unknown.any():
            i = int(np.flatnonzero(unknown)[0])
            raise campaign_error(path, f"sensor MAC {macs.iloc[i]!r} is not in tetam.dev", row=int(rows[i]), column="sensor")
        if beacons:
            bad = ~raw["beacon_mac"].astype(str).str.strip().isin(list(beacons)).to_numpy()
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise campaign_error(path, f"beacon MAC {raw['beacon_mac'].iloc[i]!r} is not in tetam.dev",
                            row=int(rows[i]), column="beacon")
        frame = pd.DataFrame({"x_m": raw["x_m"], "y_m": raw["y_m"], "z_m": raw["z_m"], "rssi_dbm": raw["rssi_dbm"],
                              "tx_id": macs.map(lambda m: sensors[m][0]), "t_s": raw["t_s"]})
        name = f"danis_track_{_track_name(path)}"
        meta = _danis_meta(name, tx, f"moving-beacon track {_track_name(path)}, raw samples of all sensors", "keep")
        camp = validate_frame(frame, meta, source=str(path), row_numbers=rows)
        out[name] = _with_report(camp, dataset=DANIS_DIR)
    return out


# ----------------------------------------------------------------------------- lat/lon


def latlon_to_local_m(lat_deg, lon_deg, lat0_deg: float, lon0_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """WGS-84 latitude/longitude (deg) -> local tangent-plane metres (x east, y north).

    Exact ECEF -> ENU rotation about the origin (lat0, lon0) on the ellipsoid (height 0),
    keeping the east and north components. Over a few km, distances in the plane equal the
    geodesic distances to better than 1e-4 relative (the dropped "up" component is
    ~d²/2R, its effect on horizontal distances of order (d/R)²).
    """
    lat = np.radians(np.asarray(lat_deg, dtype=float))
    lon = np.radians(np.asarray(lon_deg, dtype=float))
    lat0, lon0 = np.radians(float(lat0_deg)), np.radians(float(lon0_deg))
    if not (np.all(np.abs(lat) <= np.pi / 2) and abs(lat0) <= np.pi / 2):
        raise ValueError("lat_deg: latitudes must lie in [-90, 90] degrees")
    e2 = WGS84_F * (2.0 - WGS84_F)

    def ecef(phi, lam):
        n = WGS84_A_M / np.sqrt(1.0 - e2 * np.sin(phi) ** 2)
        return (n * np.cos(phi) * np.cos(lam), n * np.cos(phi) * np.sin(lam), n * (1.0 - e2) * np.sin(phi))

    x, y, z = ecef(lat, lon)
    x0, y0, z0 = ecef(lat0, lon0)
    dx, dy, dz = x - x0, y - y0, z - z0
    east = -np.sin(lon0) * dx + np.cos(lon0) * dy
    north = -np.sin(lat0) * np.cos(lon0) * dx - np.sin(lat0) * np.sin(lon0) * dy + np.cos(lat0) * dz
    return east, north


# ----------------------------------------------------------------------------- powder


def powder_receivers(root: str | os.PathLike) -> dict[str, tuple[float, float]]:
    """Stationary POWDER receivers with coordinates: name -> (lat, lon) deg, sorted by name.

    ``location_coordinates.json`` is a Python literal (``None``, tuples); it is parsed with
    :mod:`ast` so that repeated keys are seen: a repeat with the same coordinates (e.g.
    ``cbrssdr1-hospital-comp``) is dropped, one with different coordinates is an error.
    Entries with ``None`` (bus-mounted receivers) are left out.
    """
    folder = _dataset_dir(root, POWDER_DIR, "location_coordinates.json")
    path = folder / "location_coordinates.json"
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), mode="eval")
    except (OSError, UnicodeDecodeError, SyntaxError) as exc:
        raise campaign_error(path, f"cannot parse as a Python/JSON literal ({exc})") from None
    if not isinstance(tree.body, ast.Dict):
        raise campaign_error(path, "expected a mapping receiver -> (lat, lon) or None")
    out: dict[str, tuple[float, float]] = {}
    for knode, vnode in zip(tree.body.keys, tree.body.values):
        try:
            name = ast.literal_eval(knode)
            value = ast.literal_eval(vnode)
        except (ValueError, SyntaxError):
            raise campaign_error(path, "entry is not a literal", row=getattr(knode, "lineno", None)) from None
        if value is None:
            continue
        try:
            lat, lon = (float(v) for v in value)
        except (TypeError, ValueError):
            raise campaign_error(path, f"{name!r}: coordinates {value!r} are not (lat, lon)", row=knode.lineno) from None
        if name in out and out[name] != (lat, lon):
            raise campaign_error(path, f"{name!r} appears twice with different coordinates {out[name]} and {(lat, lon)}",
                        row=knode.lineno)
        out[str(name)] = (lat, lon)
    return dict(sorted(out.items()))


def powder_origin(root: str | os.PathLike) -> tuple[float, float]:
    """The fixed origin (lat, lon) deg of the local metres: the mean stationary-receiver position."""
    rx = powder_receivers(root)
    lat = np.mean([v[0] for v in rx.values()])
    lon = np.mean([v[1] for v in rx.values()])
    return float(lat), float(lon)


def _powder_header(path: Path) -> list[str]:
    try:
        with open(path, encoding="utf-8") as fh:
            return [h.strip() for h in fh.readline().rstrip("\r\n").split(",")]
    except (OSError, UnicodeDecodeError) as exc:
        raise campaign_error(path, f"cannot read header ({exc})") from None


def powder_link_ids(root: str | os.PathLike, min_samples: int = 0) -> list[str]:
    """Campaign ids (``"powder_<receiver>"``) of the stationary receivers with coordinates and a
    column in ``single_tx.csv``, deduplicated, sorted. Cheap (the JSON and the CSV header) when
    ``min_samples`` is 0; otherwise the readings are counted (uncensored, at distinct
    positions) so that the ids equal the keys of ``load_powder(root, min_samples)``."""
    folder = _dataset_dir(root, POWDER_DIR, "location_coordinates.json")
    rx = powder_receivers(folder)
    header = set(_powder_header(folder / "single_tx.csv"))
    names = [r for r in rx if r in header]
    if min_samples > 0:
        counts = _powder_sample_counts(folder / "single_tx.csv", names, POWDER_CENSOR_DBM)
        names = [r for r in names if counts[r] >= min_samples]
    return sorted(f"powder_{r}" for r in names)


def _powder_sample_counts(path: Path, names: list[str], floor_dbm: float) -> dict[str, int]:
    """Usable samples per receiver as :func:`load_powder` counts them (uncensored readings at
    distinct GPS positions), without building the campaigns."""
    try:
        table = pd.read_csv(path, usecols=["tx_x_coord", "tx_y_coord"] + names, encoding="utf-8")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise campaign_error(path, f"cannot read ({exc})") from None
    out = {}
    for r in names:
        ok = table[r].to_numpy(dtype=float) > floor_dbm
        out[r] = int((~table.loc[ok, ["tx_x_coord", "tx_y_coord"]].duplicated()).sum())
    return out


def load_powder(root: str | os.PathLike, min_samples: int = 30, *,
                censor_floor_dbm: float = POWDER_CENSOR_DBM,
                origin: tuple[float, float] | None = None) -> dict[str, Campaign]:
    """One 2-D campaign per stationary POWDER receiver (keys ``"powder_<receiver>"``, sorted).

    Samples: the handheld's GPS positions (``tx_x_coord`` = latitude, ``tx_y_coord`` =
    longitude) as local metres about ``origin`` (default :func:`powder_origin`, the mean
    receiver position; x east, y north), ``rssi_dbm`` = the receiver's column, ``t_s`` = the
    timestamp as POSIX seconds (the upstream naive times read as UTC; only differences
    matter). Readings <= ``censor_floor_dbm`` (-101: not received) are censored (excluded,
    counted in ``report``); repeated GPS positions are averaged in dB. Receivers with fewer
    than ``min_samples`` usable samples are left out. Bus receivers are ignored.
    The report also carries ``origin_lat_deg``, ``origin_lon_deg``, ``projection``.
    """
    folder = _dataset_dir(root, POWDER_DIR, "location_coordinates.json")
    rx = powder_receivers(folder)
    if origin is None:
        origin = powder_origin(folder)
    lat0, lon0 = float(origin[0]), float(origin[1])
    path = folder / "single_tx.csv"
    header = _powder_header(path)
    names = [r for r in rx if r in header]
    if not names:
        raise campaign_error(path, "no column matches a stationary receiver of location_coordinates.json", row=1)
    table = _read_upstream_csv(path, ["timestamp", "tx_x_coord", "tx_y_coord"] + names)
    rows = np.arange(2, len(table) + 2)
    lat = _upstream_numeric(table, "tx_x_coord", path, rows)
    lon = _upstream_numeric(table, "tx_y_coord", path, rows)
    try:
        stamp = pd.to_datetime(table["timestamp"], utc=True, format="mixed")
    except (ValueError, TypeError) as exc:
        raise campaign_error(path, f"timestamps not parseable ({exc})", column="timestamp") from None
    if stamp.isna().any():
        i = int(np.flatnonzero(stamp.isna().to_numpy())[0])
        raise campaign_error(path, "missing timestamp", row=int(rows[i]), column="timestamp")
    t_s = (stamp - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds().to_numpy()
    x, y = latlon_to_local_m(lat, lon, lat0, lon0)
    out: dict[str, Campaign] = {}
    skipped = {}
    for r in names:
        rx_x, rx_y = latlon_to_local_m(rx[r][0], rx[r][1], lat0, lon0)
        frame = pd.DataFrame({"x_m": x, "y_m": y, "rssi_dbm": table[r].to_numpy(), "t_s": t_s})
        name = f"powder_{r}"
        meta = CampaignMeta(
            name=name,
            tx={r: (float(rx_x), float(rx_y))},
            tx_power_dbm=30.0,
            noise_dbm=0.0,
            frequency_hz=POWDER_FREQUENCY_HZ,
            censor_floor_dbm=float(censor_floor_dbm),
            description=(
                f"POWDER outdoor FRS dataset, stationary receiver {r} at ({rx[r][0]}, {rx[r][1]}) deg; "
                "by reciprocity the receiver is the transmitter and the 1 W handheld's GPS positions are the "
                f"samples. Local metres: WGS-84 tangent plane (x east, y north) about ({lat0:.6f}, {lon0:.6f}) "
                "deg, the mean receiver position. RSS uncalibrated: tx power 30 dBm (1 W), noise unknown "
                f"(0 dBm); readings <= {censor_floor_dbm} dB censored."
            ),
            citation=POWDER_CITATION,
            license="MIT",
            duplicates="average",
        )
        try:
            camp = validate_frame(frame, meta, source=f"{path} [column {r}]", row_numbers=rows)
        except CampaignError as exc:
            if "no usable reading" in exc.what:
                skipped[name] = 0
                continue
            raise
        if camp.report["samples"] < min_samples:
            skipped[name] = camp.report["samples"]
            continue
        out[name] = _with_report(camp, dataset=POWDER_DIR, origin_lat_deg=lat0, origin_lon_deg=lon0,
                                 projection="WGS-84 local tangent plane (ENU), x east, y north, m",
                                 receiver_lat_lon_deg=list(rx[r]))
    return out


# ----------------------------------------------------------------------------- helpers


def _with_report(camp: Campaign, **extra) -> Campaign:
    return dataclasses.replace(camp, report={**camp.report, **extra})


def _read_upstream_csv(path: Path, need: list[str] | None, **kwargs) -> pd.DataFrame:
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, encoding="utf-8",
                            usecols=need if kwargs.get("header", 0) is not None else None, **kwargs)
    except FileNotFoundError:
        raise campaign_error(path, "file not found") from None
    except UnicodeDecodeError as exc:
        raise campaign_error(path, f"not valid UTF-8 ({exc.reason})") from None
    except pd.errors.ParserError as exc:
        raise campaign_error(path, f"malformed CSV ({exc})") from None
    except ValueError as exc:  # usecols with missing columns, malformed rows
        raise campaign_error(path, f"cannot read the expected columns ({exc})", row=1) from None
    if frame.empty:
        raise campaign_error(path, "no data rows")
    return frame


def _upstream_numeric(table: pd.DataFrame, col: str, path: Path, rows: np.ndarray) -> np.ndarray:
    vals = pd.to_numeric(table[col].str.strip(), errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(vals)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise campaign_error(path, f"{table[col].iloc[i]!r} is not a number", row=int(rows[i]), column=col)
    return vals
