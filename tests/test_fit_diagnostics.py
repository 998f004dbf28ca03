"""Fit sanity checks (issue 27, point 2): commaware.channel.diagnostics, the fit artifact, the report, the plans."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from commaware.channel import ChannelParams, FitFlag, LinkSamples, SamplingDesign, fit_diagnostics
from commaware.channel.diagnostics import (N_PL_SE_MAX, RHO2_MAX_DB2, XI2_MAX_DB2, flag_rows, flags_from_json,
                                           trust_label)
from commaware.channel.fit import fit_lemma1, path_loss_fit_covariance
from commaware.channel.simulate import simulate_at_points

PARAMS = ChannelParams(alpha_db=40.0, n_pl=2.3, xi2_db=9.0, beta_m=4.0, rho2_db=4.0)
#: a well-spread simulated campaign (60 m x 60 m, transmitter near a corner, 10 % of a 1 m grid)
SPREAD_SPEC = {"params": PARAMS.as_dict(), "multipath": "lognormal", "extent_m": [0.0, 60.0, 0.0, 60.0],
               "step_m": 1.0, "q_b": [5.0, 5.0], "fraction": 0.1, "seed": 3}


def _ring_frame(m: int = 200, seed: int = 0) -> pd.DataFrame:
    """Samples on a ring 9.9-10.1 m from a transmitter at the origin: the distances barely vary."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2 * np.pi, m))
    r = rng.uniform(9.9, 10.1, m)
    q = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    y = simulate_at_points(PARAMS, q, (0.0, 0.0), rng, multipath="lognormal")["total_db"]
    return pd.DataFrame({"x_m": q[:, 0], "y_m": q[:, 1], "rssi_dbm": y + 30.0 - 104.0, "tx_id": "tx"})


def _write_ring(tmp_path):
    from commaware.channel.table import CampaignMeta, validate_frame, write_campaign

    meta = CampaignMeta(name="ring", tx={"tx": (0.0, 0.0)}, tx_power_dbm=30.0, noise_dbm=-104.0)
    csv, yaml = tmp_path / "ring.csv", tmp_path / "ring.yaml"
    write_campaign(validate_frame(_ring_frame(), meta, source="ring"), csv, yaml)
    return csv, yaml


def _ring_samples() -> LinkSamples:
    f = _ring_frame()
    return LinkSamples(f[["x_m", "y_m"]].to_numpy(), f.rssi_dbm.to_numpy() - 30.0 + 104.0, (0.0, 0.0), "ring")


@pytest.fixture(scope="module")
def spread(tmp_path_factory):
    """The well-spread campaign, simulated and fitted by the workflow's steps: (csv, yaml, fit json)."""
    from commaware.channel.pipeline import fit_campaign, simulate_campaign

    d = tmp_path_factory.mktemp("spread")
    csv, yaml, truth, fit = d / "s.csv", d / "s.yaml", d / "s_truth.npz", d / "s_fit.json"
    simulate_campaign(csv, yaml, truth, "spread", SPREAD_SPEC)
    fit_campaign(csv, yaml, fit, None, "spread")
    return csv, yaml, fit


# ----------------------------------------------------------------------------- the library function
def test_ring_campaign_flags_the_log_distance_spread_and_its_n_pl_se_is_large():
    s = _ring_samples()
    design = SamplingDesign.from_samples(s)
    assert design.sd_log10_d < 0.003 and design.d_max_m / design.d_min_m < 1.03
    fit = fit_lemma1(s)
    flags = fit_diagnostics(s, fit.params)
    (flag,) = [f for f in flags if f.code == "n_pl_unidentified"]
    assert flag.parameter == "n_pl_se" and flag.severity == "severe" and flag.upper == N_PL_SE_MAX
    assert flag.value > 10 * N_PL_SE_MAX  # m = 200, sd(log10 d) ~ 0.0025, sigma of a few dB
    assert "too few distances" in flag.meaning and "ring" in flag.meaning


def test_well_spread_simulated_campaign_with_n_pl_2_3_gets_no_flag(spread):
    fit = json.loads(spread[2].read_text())
    entry = fit["links"]["tx"]
    for method in ("lemma1", "ml", "fast"):
        assert entry[method]["ok"], method
        assert entry[method]["fit_flags"] == [], (method, entry[method]["fit_flags"])
        assert 0.0 < entry[method]["n_pl_se"] < N_PL_SE_MAX
    assert entry["sampling"]["m"] == entry["n_samples"] and entry["sampling"]["sd_log10_d"] > 0.1


def test_n_pl_se_is_the_exact_ls_standard_error_for_independent_residuals():
    """sigma / (10 sd(log10 d) sqrt(m)) is sqrt([(H^T H)^-1]_nn) sigma: the exact covariance with xi² = 0."""
    rng = np.random.default_rng(4)
    q = rng.uniform(-30.0, 30.0, size=(150, 2))
    s = LinkSamples(q, np.zeros(150), (0.0, 0.0))
    iid = ChannelParams(alpha_db=0.0, n_pl=2.0, xi2_db=0.0, beta_m=1.0, rho2_db=6.25)
    exact = math.sqrt(path_loss_fit_covariance(q, (0.0, 0.0), iid)[1, 1])
    assert SamplingDesign.from_samples(s).n_pl_se(2.5) == pytest.approx(exact, rel=1e-10)


BAD = [  # (parameter changes, expected code, severity)
    ({"n_pl": 0.17}, "n_pl_below_range", "severe"),
    ({"n_pl": 6.5}, "n_pl_above_range", "severe"),
    ({"beta_m": 0.05}, "beta_below_spacing", "warning"),
    ({"beta_m": 500.0}, "beta_above_extent", "warning"),
    ({"xi2_db": 1e-4}, "xi2_below_range", "warning"),
    ({"xi2_db": XI2_MAX_DB2 + 1.0}, "xi2_above_range", "warning"),
    ({"rho2_db": 0.0}, "rho2_below_range", "warning"),
    ({"rho2_db": RHO2_MAX_DB2 + 1.0}, "rho2_above_range", "warning"),
]


@pytest.mark.parametrize("change, code, severity", BAD, ids=[b[1] for b in BAD])
def test_each_implausible_parameter_gets_its_flag(spread, change, code, severity):
    from commaware.channel import read_campaign

    (s,) = read_campaign(spread[0], spread[1]).links().values()
    assert fit_diagnostics(s, PARAMS) == []
    flags = fit_diagnostics(s, dataclasses.replace(PARAMS, **change))
    (flag,) = [f for f in flags if f.code == code]
    assert flag.severity == severity and flag.value == pytest.approx(next(iter(change.values())))
    assert not (flag.lower is not None and flag.upper is not None and flag.lower <= flag.value <= flag.upper)
    assert flag.meaning and "\n" not in flag.meaning
    assert FitFlag.from_dict(json.loads(json.dumps(flag.as_dict()))) == flag


def test_flag_helpers():
    flag = fit_diagnostics(_ring_samples(), dataclasses.replace(PARAMS, n_pl=0.17))[0]
    assert flag.code == "n_pl_below_range" and flag.range_text == "[1, 6]"
    assert trust_label(None) == "not checked" and trust_label(()) == "ok"
    assert trust_label([flag, flag]) == "flagged: n_pl_below_range"
    assert flags_from_json(None) is None and flags_from_json([]) == ()
    assert flag_rows([]) == [["", "no flags", "", "", ""]] and flag_rows(None)[0][1] == "not checked"
    assert flag_rows([flag.as_dict()])[0][:2] == ["severe", "n_pl_below_range"]
    with pytest.raises(ValueError, match=r"severity: expected one of \('severe', 'warning'\), got 'bad'"):
        dataclasses.replace(flag, severity="bad")
    with pytest.raises(TypeError, match="params: expected ChannelParams, got dict"):
        fit_diagnostics(_ring_samples(), PARAMS.as_dict())


# ----------------------------------------------------------------------------- the fit step, the report
def test_fit_step_writes_the_flags_of_a_ring_campaign(tmp_path):
    from commaware.channel.pipeline import fit_campaign

    csv, yaml = _write_ring(tmp_path)
    fit_campaign(csv, yaml, tmp_path / "fit.json", None, "ring")
    entry = json.loads((tmp_path / "fit.json").read_text())["links"]["tx"]
    assert entry["sampling"]["sd_log10_d"] < 0.003
    fitted = [m for m in ("lemma1", "ml", "fast") if entry[m]["ok"]]
    assert "lemma1" in fitted
    for m in fitted:
        codes = [f["code"] for f in entry[m]["fit_flags"]]
        assert "n_pl_unidentified" in codes and entry[m]["n_pl_se"] > 5.0, m
    # the channel page's table: one row per flag, "no flags" for a clean fit
    from commaware.channel.summary import fit_flag_table

    tab = fit_flag_table({"ring": str(tmp_path / "fit.json")})
    flag_col = tab["columns"].index("flag")
    assert {r[flag_col] for r in tab["rows"]} >= {"n_pl_unidentified"}
    assert "no flags" not in {r[flag_col] for r in tab["rows"]}


# ----------------------------------------------------------------------------- the plans
def _drive_inputs(tmp_path, name, csv, yaml, fit):
    from commaware.channel.pipeline import predict_campaign

    npz = tmp_path / f"{name}.npz"
    predict_campaign(csv, yaml, fit, npz, None, name, ["prob_plsh"], None, 20)
    return {name: {"fit": str(fit), "npz": str(npz), "meta": str(yaml), "truth": None}}


def test_plan_on_a_flagged_map_carries_its_diagnostics_and_says_so(tmp_path):
    from commaware.channel.pipeline import fit_campaign
    from commaware.plans.pipeline import run_plan, summarise

    csv, yaml = _write_ring(tmp_path)
    fit = tmp_path / "fit.json"
    fit_campaign(csv, yaml, fit, None, "ring")
    inputs = _drive_inputs(tmp_path, "ring", csv, yaml, fit)
    spec = {"task": "drive", "tx": {"campaign": "ring", "tx_id": "tx"}, "path_m": [[-8.0, -8.0], [8.0, -8.0]],
            "q_bits_per_hz": 100.0, "t_tot_s": 60.0}
    outs = (tmp_path / "p" / "plan.json", tmp_path / "p" / "plan.csv", tmp_path / "p" / "plan.png")
    run_plan(*outs, "ring_drive", spec, inputs)
    doc = json.loads(outs[0].read_text())
    diag = doc["map_diagnostics"]["tx"]
    assert diag["campaign"] == "ring" and diag["tx_id"] == "tx" and diag["fit_method"] in ("ml", "lemma1")
    assert "n_pl_unidentified" in [f["code"] for f in diag["fit_flags"]]
    assert doc["trust"].startswith("flagged: ") and "n_pl_unidentified" in doc["trust"]
    assert diag["trust"] == doc["trust"] and doc["maps"]["tx"]["fit_method"] == diag["fit_method"]
    summarise(tmp_path / "plans.json", [outs[0]], [outs[2]])
    section = json.loads((tmp_path / "plans.json").read_text())
    plans_tab, flags_tab = section["tables"][:2]  # then the check against held-out readings
    assert plans_tab["rows"][0][plans_tab["columns"].index("map fit")] == doc["trust"]
    assert "n_pl_unidentified" in [r[flags_tab["columns"].index("flag")] for r in flags_tab["rows"]]
    assert "built on a flagged map: ring_drive" in section["intro"]
    assert "Map fit flagged" in section["figures"][0]["caption"]


def test_plan_on_a_clean_map_is_ok_and_an_unchecked_fit_says_not_checked(tmp_path, spread):
    from commaware.channel import load_map
    from commaware.plans.pipeline import run_plan

    csv, yaml, fit = spread
    inputs = _drive_inputs(tmp_path, "spread", csv, yaml, fit)
    spec = {"task": "drive", "tx": {"campaign": "spread", "tx_id": "tx"}, "path_m": [[10.0, 50.0], [50.0, 50.0]],
            "q_bits_per_hz": 100.0, "t_tot_s": 80.0}
    outs = (tmp_path / "p" / "plan.json", tmp_path / "p" / "plan.csv", tmp_path / "p" / "plan.png")
    run_plan(*outs, "spread_drive", spec, inputs)
    doc = json.loads(outs[0].read_text())
    assert doc["trust"] == "ok" and doc["map_diagnostics"]["tx"]["fit_flags"] == []
    # a fit artifact without checks (written before them): the map is "not checked", not "ok"
    old = json.loads(fit.read_text())
    for m in ("lemma1", "ml", "fast"):
        old["links"]["tx"][m].pop("fit_flags")
    old_fit = tmp_path / "old_fit.json"
    old_fit.write_text(json.dumps(old))
    m = load_map(old_fit, inputs["spread"]["npz"], yaml, "tx")
    assert m.fit_flags is None and m.trust == "not checked"
