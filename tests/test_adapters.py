"""Adapters for the real datasets (commaware.channel.adapters) and the lat/lon -> metres conversion."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from commaware.channel.adapters import (
    DANIS_DIR,
    POWDER_DIR,
    WGS84_A_M,
    WGS84_F,
    danis_link_ids,
    danis_track_ids,
    latlon_to_local_m,
    load_danis,
    load_danis_tracks,
    load_powder,
    powder_link_ids,
    powder_origin,
    powder_receivers,
)
from commaware.channel.table import Campaign, CampaignError, read_campaign, write_campaign

REAL = Path(__file__).parents[1] / ".." / "shared" / "data" / "real"


def _need(name: str) -> Path:
    folder = REAL / name
    if not folder.is_dir():
        pytest.skip(f"real dataset {name} not found at {REAL.resolve()} (../shared/data/real beside the repo)")
    return REAL


# ------------------------------------------------------------------ lat/lon -> metres


def haversine_m(lat1, lon1, lat2, lon2, r_m=6371008.8):
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * r_m * math.asin(math.sqrt(a))


def vincenty_m(lat1, lon1, lat2, lon2):
    """Vincenty's inverse formula on WGS-84 (reference geodesic distance)."""
    a, f = WGS84_A_M, WGS84_F
    b = a * (1 - f)
    u1, u2 = math.atan((1 - f) * math.tan(math.radians(lat1))), math.atan((1 - f) * math.tan(math.radians(lat2)))
    L = math.radians(lon2 - lon1)
    lam = L
    for _ in range(200):
        sl, cl = math.sin(lam), math.cos(lam)
        ss = math.hypot(math.cos(u2) * sl, math.cos(u1) * math.sin(u2) - math.sin(u1) * math.cos(u2) * cl)
        cs = math.sin(u1) * math.sin(u2) + math.cos(u1) * math.cos(u2) * cl
        sig = math.atan2(ss, cs)
        sa = math.cos(u1) * math.cos(u2) * sl / ss
        c2a = 1 - sa**2
        c2m = cs - 2 * math.sin(u1) * math.sin(u2) / c2a
        C = f / 16 * c2a * (4 + f * (4 - 3 * c2a))
        lam_new = L + (1 - C) * f * sa * (sig + C * ss * (c2m + C * cs * (-1 + 2 * c2m**2)))
        if abs(lam_new - lam) < 1e-13:
            lam = lam_new
            break
        lam = lam_new
    u_sq = c2a * (a**2 - b**2) / b**2
    A = 1 + u_sq / 16384 * (4096 + u_sq * (-768 + u_sq * (320 - 175 * u_sq)))
    B = u_sq / 1024 * (256 + u_sq * (-128 + u_sq * (74 - 47 * u_sq)))
    ds = B * ss * (c2m + B / 4 * (cs * (-1 + 2 * c2m**2) - B / 6 * c2m * (-3 + 4 * ss**2) * (-3 + 4 * c2m**2)))
    return b * A * (sig - ds)


def test_latlon_origin_maps_to_zero_and_axes_point_east_north():
    x, y = latlon_to_local_m([40.765, 40.775, 40.765], [-111.84, -111.84, -111.83], 40.765, -111.84)
    assert abs(x[0]) < 1e-6 and abs(y[0]) < 1e-6
    assert y[1] > 1000 and abs(x[1]) < 1.0  # north
    assert x[2] > 800 and abs(y[2]) < 1.0  # east


def test_latlon_known_degree_lengths():
    """Length of 0.01 deg of latitude / longitude at 40.76 N vs the standard WGS-84 series."""
    phi = math.radians(40.76)
    m_per_deg_lat = 111132.954 - 559.822 * math.cos(2 * phi) + 1.175 * math.cos(4 * phi)
    m_per_deg_lon = 111412.84 * math.cos(phi) - 93.5 * math.cos(3 * phi) + 0.118 * math.cos(5 * phi)
    x, y = latlon_to_local_m([40.755, 40.765], [-111.84, -111.84], 40.76, -111.84)
    assert abs(y[1] - y[0]) == pytest.approx(0.01 * m_per_deg_lat, rel=2e-4)
    x, y = latlon_to_local_m([40.76, 40.76], [-111.845, -111.835], 40.76, -111.84)
    assert abs(x[1] - x[0]) == pytest.approx(0.01 * m_per_deg_lon, rel=2e-4)


@pytest.mark.parametrize(
    "p1, p2",
    [((40.7516, -111.8532), (40.7736, -111.8306)),  # ~3 km diagonal across the campus
     ((40.7579, -111.8363), (40.7728, -111.8409)),
     ((40.7610, -111.8500), (40.7612, -111.8498))],  # ~30 m
)
def test_latlon_distance_vs_geodesic_and_haversine(p1, p2):
    lat0, lon0 = 40.7647, -111.8418
    x, y = latlon_to_local_m([p1[0], p2[0]], [p1[1], p2[1]], lat0, lon0)
    d_plane = math.hypot(x[1] - x[0], y[1] - y[0])
    d_geo = vincenty_m(*p1, *p2)
    assert d_plane == pytest.approx(d_geo, rel=1e-3)  # the < 0.1 % accuracy target
    assert d_plane == pytest.approx(d_geo, rel=1e-5)  # what the ENU plane actually achieves
    # the spherical haversine differs from the ellipsoid by up to ~0.5 %
    assert d_plane == pytest.approx(haversine_m(*p1, *p2), rel=5e-3)


def test_latlon_rejects_bad_latitude():
    with pytest.raises(ValueError, match="lat_deg"):
        latlon_to_local_m([91.0], [0.0], 0.0, 0.0)


def test_missing_root_is_a_campaign_error(tmp_path):
    with pytest.raises(CampaignError, match="dataset 'danis_ble_tetam' not found"):
        danis_link_ids(tmp_path)
    with pytest.raises(CampaignError, match="dataset 'powder_frs_outdoor' not found"):
        load_powder(tmp_path)


def test_powder_coordinate_conflict_is_refused(tmp_path):
    d = tmp_path / POWDER_DIR
    d.mkdir()
    (d / "location_coordinates.json").write_text('{"a": (40.0, -111.0),\n "bus-1": None,\n "a": (40.1, -111.0)}\n')
    with pytest.raises(CampaignError, match="'a' appears twice with different coordinates"):
        powder_receivers(tmp_path)
    (d / "location_coordinates.json").write_text('{"a": (40.0, -111.0), "bus-1": None, "a": (40.0, -111.0)}')
    assert powder_receivers(tmp_path) == {"a": (40.0, -111.0)}


def test_powder_on_a_small_synthetic_copy(tmp_path):
    """The adapter's logic on a 4-row file with the upstream layout (no real data needed)."""
    d = tmp_path / POWDER_DIR
    d.mkdir()
    (d / "location_coordinates.json").write_text('{"bus-1": None, "r1": (40.76, -111.84), "r2": (40.77, -111.84)}')
    (d / "single_tx.csv").write_text(
        "timestamp,bus-1_rss,bus-1_x,bus-1_y,r1,r2,tx_x_coord,tx_y_coord\n"
        "2022-11-23 13:24:40,-101,-1,-1,-70.5,-101,40.765,-111.84\n"
        "2022-11-23 13:24:44,-101,-1,-1,-80.0,-90.0,40.765,-111.84\n"
        "2022-11-23 13:24:48,-101,-1,-1,-101,-95.0,40.766,-111.84\n"
        "2022-11-23 13:24:52,-101,-1,-1,-75.0,-97.0,40.767,-111.84\n"
    )
    assert powder_link_ids(tmp_path) == ["powder_r1", "powder_r2"]
    camps = load_powder(tmp_path, min_samples=1)
    r1 = camps["powder_r1"]
    assert r1.report["censored_excluded"] == 1 and r1.report["duplicates_merged"] == 1
    assert r1.report["samples"] == 2
    assert r1.frame["rssi_dbm"].iloc[0] == pytest.approx(-75.25)  # mean in dB of the repeated position
    assert r1.frame["t_s"].iloc[0] == pd.Timestamp("2022-11-23 13:24:40", tz="UTC").timestamp()
    link = r1.links()["r1"]
    np.testing.assert_allclose(link.distances_m, [vincenty_m(40.76, -111.84, 40.765, -111.84),
                                                  vincenty_m(40.76, -111.84, 40.767, -111.84)], rtol=1e-5)
    assert camps["powder_r2"].report["censored_excluded"] == 1
    assert load_powder(tmp_path, min_samples=3).keys() == {"powder_r2"}
    assert powder_link_ids(tmp_path, min_samples=3) == ["powder_r2"]
    # a bad GPS value names the upstream row and column
    text = (d / "single_tx.csv").read_text().replace("40.766", "abc")
    (d / "single_tx.csv").write_text(text)
    with pytest.raises(CampaignError, match=r"row 4, column 'tx_x_coord'"):
        load_powder(tmp_path)


# ------------------------------------------------------------------ real data: danis


@pytest.fixture(scope="module")
def danis():
    root = _need(DANIS_DIR)
    return load_danis(root)


@pytest.mark.realdata
def test_danis_link_ids_and_campaigns(danis):
    ids = danis_link_ids(REAL)
    assert len(ids) == 12 and ids[0] == "danis_sensor10" and ids == sorted(ids)
    assert list(danis) == ids
    for name, camp in danis.items():
        assert isinstance(camp, Campaign)
        assert camp.dim == 3 and camp.meta.dim == 3
        assert camp.report["rows_read"] == 81 + 45 and camp.report["samples"] == 126
        (link,) = camp.links().values()
        assert link.q.shape == (126, 3) and link.q_b.shape == (3,)
        d3 = link.distances_m
        d2 = np.linalg.norm(link.q[:, :2] - link.q_b[:2], axis=1)
        assert np.all(d3 > 0)
        # 3-D distances: the beacon/sensor height difference counts
        dz = link.q[:, 2] - link.q_b[2]
        np.testing.assert_allclose(d3**2 - d2**2, dz**2, atol=1e-9)
        assert np.any(np.abs(dz) > 0.2)
        assert np.all(np.isfinite(link.y_db))
        np.testing.assert_allclose(link.y_db, camp.frame["rssi_dbm"] - 30.0)
        assert np.corrcoef(np.log10(d3), link.y_db)[0, 1] < 0  # weaker further away
    assert danis["danis_sensor10"].meta.tx["sensor10"] == (7.0, 7.09, 1.22)
    for camp in danis.values():  # PROVENANCE: median per-point temporal std 2.4-3.7 dB
        assert 2.0 < camp.report["point_std_db_median"] < 4.5 and camp.report["raw_samples"] > 100_000


@pytest.mark.realdata
def test_danis_set_selection_and_unknown_set():
    root = _need(DANIS_DIR)
    one = load_danis(root, sets=("set_2",))
    assert all(c.report["samples"] == 45 for c in one.values())
    with pytest.raises(CampaignError, match="set 'set_9' not in the file"):
        load_danis(root, sets=("set_9",))


@pytest.mark.realdata
def test_danis_round_trip_through_the_canonical_files(danis, tmp_path):
    camp = danis["danis_sensor31"]
    write_campaign(camp, tmp_path / "s.csv", tmp_path / "s.yaml")
    back = read_campaign(tmp_path / "s.csv", tmp_path / "s.yaml")
    pd.testing.assert_frame_equal(back.frame, camp.frame, check_exact=True)
    assert back.meta == camp.meta


@pytest.mark.realdata
def test_danis_tracks():
    root = _need(DANIS_DIR)
    ids = danis_track_ids(root)
    assert len(ids) == 9 and "danis_track_straight_01" in ids
    tracks = load_danis_tracks(root, tracks=["straight_04"])
    (camp,) = tracks.values()
    assert camp.report["rows_read"] == 558 == camp.report["samples"]  # duplicates kept
    assert "t_s" in camp.frame and camp.dim == 3
    links = camp.links()
    assert 1 < len(links) <= 12 and all(k.startswith("sensor") for k in links)
    for link in links.values():
        assert np.all(link.distances_m > 0)
    for _, sub in camp.frame.groupby("tx_id"):
        assert sub["t_s"].is_monotonic_increasing
    with pytest.raises(CampaignError, match="track 'nope' not found"):
        load_danis_tracks(root, tracks=["nope"])


# ------------------------------------------------------------------ real data: powder


@pytest.fixture(scope="module")
def powder():
    root = _need(POWDER_DIR)
    return load_powder(root, min_samples=0)


@pytest.mark.realdata
def test_powder_link_ids_deduplicated_each_receiver_its_own_link():
    root = _need(POWDER_DIR)
    ids = powder_link_ids(root)
    assert len(ids) == len(set(ids)) == 29
    assert ids.count("powder_cbrssdr1-hospital-comp") == 1
    assert not any("bus" in i for i in ids)
    rx = powder_receivers(root)
    # co-located receivers (same coordinates) stay separate links
    assert rx["law73-nuc1-b210"] == rx["law73-nuc2-b210"]
    assert {"powder_law73-nuc1-b210", "powder_law73-nuc2-b210"} <= set(ids)


@pytest.mark.realdata
def test_powder_campaigns(powder):
    root = REAL
    ids = powder_link_ids(root)
    assert list(powder) == ids
    lat0, lon0 = powder_origin(root)
    assert 40.75 < lat0 < 40.78 and -111.86 < lon0 < -111.82
    total_censored = 0
    for name, camp in powder.items():
        rx = name[len("powder_"):]
        assert camp.meta.tx_power_dbm == 30.0 and camp.meta.noise_dbm == 0.0
        assert camp.meta.censor_floor_dbm == -101.0 and camp.dim == 2
        r = camp.report
        assert r["rows_read"] == 5006
        assert r["samples"] + r["censored_excluded"] + r["duplicates_merged"] == r["rows_read"]
        assert (camp.frame["rssi_dbm"] > -101.0).all()
        total_censored += r["censored_excluded"]
        link = camp.links()[rx]
        assert np.all(link.distances_m > 0) and link.distances_m.max() < 4000.0
        assert r["origin_lat_deg"] == lat0
    assert total_censored > 0
    assert powder["powder_sagepoint-nuc1-b210"].report["censored_excluded"] > 4000
    # well-covered receivers: RSS falls with distance
    link = powder["powder_cbrssdr1-honors-comp"].links()["cbrssdr1-honors-comp"]
    assert np.corrcoef(np.log10(link.distances_m), link.y_db)[0, 1] < -0.5


@pytest.mark.realdata
def test_powder_min_samples_filters_consistently_with_link_ids():
    root = _need(POWDER_DIR)
    camps = load_powder(root, min_samples=500)
    assert "powder_sagepoint-nuc1-b210" not in camps
    assert all(c.report["samples"] >= 500 for c in camps.values())
    assert sorted(camps) == powder_link_ids(root, min_samples=500)
