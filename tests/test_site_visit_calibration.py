"""Calibration of alpha_PL,dB and the minimum station distance (issue 13.2)."""

import numpy as np
import pytest

from commaware.site_visit.calibration import (calibration_objective_m, choose_calibration, grid_points,
                                              shift_workspace)
from commaware.site_visit.scenario import channel_params, simulate_workspace


def _ws(alpha_db):
    rng = np.random.default_rng(7)
    prm = channel_params(alpha_db, 4.4, 2.6, 22.6, 3.9)
    return simulate_workspace(prm, [0.0, 16.0, 0.0, 16.0], 1.0, [0.0, 0.0], 0.3, 3.9, rng, "prob_plsh")


def test_shift_equals_resimulation_at_the_other_intercept():
    a, b = _ws(75.0), _ws(60.0)
    s = shift_workspace(a, 75.0, 60.0)
    np.testing.assert_allclose(s.true_db, b.true_db, atol=1e-9)
    np.testing.assert_allclose(s.large_scale_db, b.large_scale_db, atol=1e-9)
    np.testing.assert_allclose(s.mean_db, b.mean_db, atol=1e-6)
    np.testing.assert_allclose(s.var_db, b.var_db, atol=1e-6)
    np.testing.assert_allclose(s.einv, b.einv, rtol=1e-6)
    assert s.fitted.alpha_db == pytest.approx(b.fitted.alpha_db, abs=1e-6)
    # a lower intercept makes every link costlier by exactly 15 dB
    np.testing.assert_allclose(s.einv / a.einv, 10 ** 1.5)


def test_shift_rejects_non_finite_intercept():
    with pytest.raises(ValueError, match="alpha_db"):
        shift_workspace(_ws(75.0), 75.0, float("nan"))


def test_objective_is_the_larger_length_mismatch():
    assert calibration_objective_m(0.0, 14.8) == pytest.approx(0.0)
    assert calibration_objective_m(3.0, 14.8) == pytest.approx(3.0)
    assert calibration_objective_m(0.0, 10.8) == pytest.approx(4.0)
    assert calibration_objective_m(1.0, 20.8) == pytest.approx(6.0)


def _row(a, d, obj, solved=True):
    return {"alpha_db": a, "min_station_dist_m": d, "objective_m": obj, "solved": solved}


def test_choose_takes_the_argmin_and_reports_the_near_points():
    rows = [_row(60, 1, 0.5), _row(65, 1, 0.9), _row(65, 3, 0.4), _row(70, 1, 1.2), _row(75, 1, 5.0),
            _row(55, 1, 0.0, solved=False)]
    c = choose_calibration(rows, tol_m=1.0)
    assert (c["alpha_db"], c["min_station_dist_m"]) == (65, 3)
    # near: 60, 65, 65, 70 (objective <= 0.4 + 1.0)
    assert c["n_near"] == 4 and c["near_alpha_db"] == [60, 70]
    # the unsolved point with objective 0 is never chosen
    assert c["best_objective_m"] == pytest.approx(0.4)


def test_choose_breaks_ties_towards_the_larger_intercept():
    rows = [_row(60, 2, 1.0), _row(70, 3, 1.0), _row(70, 1, 1.0)]
    c = choose_calibration(rows, 0.0)
    assert (c["alpha_db"], c["min_station_dist_m"]) == (70, 1)


def test_choose_with_zero_tolerance_is_the_argmin():
    rows = [_row(60, 1, 2.0), _row(65, 2, 0.3), _row(70, 1, 1.2)]
    assert choose_calibration(rows, 0.0)["alpha_db"] == 65


def test_choose_errors():
    with pytest.raises(ValueError, match="no grid point was solved"):
        choose_calibration([_row(60, 1, 0.1, solved=False)], 1.0)
    with pytest.raises(ValueError, match="tol_m"):
        choose_calibration([_row(60, 1, 0.1)], -1.0)
    with pytest.raises(ValueError, match="min_station_dist_m"):
        grid_points([60.0], [-1.0])
    with pytest.raises(ValueError, match="at least one value"):
        grid_points([], [1.0])
    assert grid_points([60, 65], [1, 2]) == [(60.0, 1.0), (60.0, 2.0), (65.0, 1.0), (65.0, 2.0)]


def test_calibrate_step_on_a_small_workspace(tmp_path):
    import json

    from commaware.site_visit.pipeline import calibrate_step, workspace_step

    channel = {"alpha_db": 75.0, "n_pl": 4.4, "xi_db": 2.6, "beta_m": 22.6, "k_ric": 3.9}
    ws = {"extent_m": [0.0, 14.0, 0.0, 14.0], "step_m": 1.0, "q_b": [0.0, 0.0], "sample_fraction": 0.2,
          "predictor": "prob_plsh", "min_station_dist_m": 1.0}
    workspace_step(tmp_path / "ws.npz", tmp_path / "ws.json", 3, channel, ws)
    cases = {"low": {"q_bits_per_hz": 5.0, "t_tot_s": 100.0}, "high": {"q_bits_per_hz": 60.0, "t_tot_s": 100.0}}
    calibrate_step(tmp_path / "cal.json", tmp_path / "ws.npz", [[12.0, 12.0], [10.0, 6.0], [5.0, 8.0]], 0.0, cases,
                   {"alpha_db": [55.0, 75.0], "min_station_dist_m": [1.0, 2.0]}, channel,
                   motion={"kappa2": 7.4, "kappa4": 0.29, "v_max": 1.0}, max_sub_m=3.0)
    cal = json.loads((tmp_path / "cal.json").read_text())
    assert cal["n_total"] == 4 and cal["alpha_ref_db"] == 75.0 and cal["tol_m"] == 1.5
    solved = [r for r in cal["grid"] if r["solved"]]
    assert cal["objective_m"] == pytest.approx(min(r["objective_m"] for r in solved))
    for r in cal["grid"]:
        assert r["low"]["status"] in ("optimal", "time_limit") and r["high"]["status"] in ("optimal", "time_limit")
        assert r["objective_m"] == pytest.approx(calibration_objective_m(r["low"]["excess_m"], r["high"]["excess_m"]))
        assert np.hypot(*r["best_point_m"]) >= r["min_station_dist_m"] - 1e-9
    # a costlier channel (lower intercept) never shortens the high-demand trajectory at the same S_i
    by = {(r["alpha_db"], r["min_station_dist_m"]): r for r in cal["grid"]}
    for d in (1.0, 2.0):
        assert by[(55.0, d)]["high"]["length_m"] >= by[(75.0, d)]["high"]["length_m"] - 1e-9
