"""Window search (3.3.3), jitter, localization, objective maps."""

import numpy as np
import pytest

from commaware import router as R

C = 0.5


def _bumps(shape=(41, 41)):
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    big = 2.0 * np.exp(-((x - 30) ** 2 + (y - 30) ** 2) / 40.0)
    small = 1.0 * np.exp(-((x - 8) ** 2 + (y - 8) ** 2) / 10.0)
    return big + small


def test_window_search_reaches_window_optimum_and_is_monotone_on_unimodal():
    y, x = np.mgrid[0:30, 0:30]
    obj = -((x - 20) ** 2 + (y - 7) ** 2).astype(float)
    wp = R.window_search(obj, (2, 3), half_cells=3, max_steps=100)
    assert wp.converged and wp.final == (7, 20)
    vals = obj[wp.cells[:, 0], wp.cells[:, 1]]
    assert np.all(np.diff(vals) > 0)
    assert np.all(np.abs(np.diff(wp.cells, axis=0)) <= 1)  # one grid step at a time


def test_larger_window_escapes_local_optimum():
    obj = _bumps()
    small = R.window_search(obj, (6, 6), half_cells=2, max_steps=200)
    large = R.window_search(obj, (6, 6), half_cells=20, max_steps=200)
    assert small.final == (8, 8)
    assert large.final == (30, 30)


def test_window_search_respects_valid_mask():
    obj = _bumps()
    valid = np.ones_like(obj, dtype=bool)
    valid[25:36, 25:36] = False
    wp = R.window_search(obj, (10, 10), half_cells=20, max_steps=200, valid=valid)
    assert all(valid[r, c] for r, c in wp.cells)


def test_jitter_selects_best_measured_cell():
    meas = np.zeros((10, 10))
    meas[5, 6] = 1.0
    meas[0, 0] = 5.0  # outside the jitter square
    assert R.jitter_select(meas, (5, 5), 1) == (5, 6)
    assert R.jitter_select(meas, (5, 5), 0) == (5, 5)


def test_localization_perturb_statistics():
    rng = np.random.default_rng(0)
    cells = np.array([R.localization_perturb((50, 50), 1.2, 0.4, (101, 101), rng) for _ in range(4000)])
    err_m = (cells - 50) * 0.4
    assert np.std(err_m[:, 0]) == pytest.approx(1.2, rel=0.08)
    assert abs(np.mean(err_m)) < 0.1
    assert R.localization_perturb((3, 4), 0.0, 0.4, (10, 10), rng) == (3, 4)


def test_objective_map_det_and_prob_consistent():
    mean = np.full((3, 3), 12.0)
    zero = np.zeros((3, 3))
    det = R.objective_map(mean, zero, mean, zero, C)
    snr = 10 ** 1.2
    np.testing.assert_allclose(det, 2 * np.log1p(-0.2 * np.exp(-C * snr)))
    prob = R.objective_map(mean, zero + 16.0, mean, zero + 16.0, C)
    assert np.all(prob < det)  # fading lowers the expected success (3.36)
    ber = R.true_ber_map(mean, mean, C)
    np.testing.assert_allclose(ber, -np.expm1(det))


def test_window_errors():
    with pytest.raises(ValueError, match="start"):
        R.window_search(np.zeros((4, 4)), (5, 0), 1, 3)
    with pytest.raises(ValueError, match="half_cells"):
        R.window_search(np.zeros((4, 4)), (0, 0), 0, 3)
    with pytest.raises(ValueError, match="shape"):
        R.objective_map(np.zeros((2, 2)), np.zeros((2, 3)), np.zeros((2, 2)), np.zeros((2, 2)), C)
    with pytest.raises(ValueError, match="predictor"):
        R.Strategy("x", "kriging", 16.0)


def test_objective_map_lognormal_law():
    mean = np.full((2, 2), 10.0)
    small = np.full((2, 2), 0.25)  # σ = 0.5 dB
    big = np.full((2, 2), 36.0)  # σ = 6 dB
    g_s = R.objective_map(mean, small, mean, small, C)
    l_s = R.objective_map(mean, small, mean, small, C, law="lognormal")
    np.testing.assert_allclose(l_s, g_s, rtol=0.05)
    g_b = R.objective_map(mean, big, mean, big, C)
    l_b = R.objective_map(mean, big, mean, big, C, law="lognormal")
    assert np.all(l_b > g_b)  # the gamma law (3.36) is pessimistic (conservative)
    with pytest.raises(ValueError, match="law"):
        R.objective_map(mean, small, mean, small, C, law="rayleigh")


def test_rician_readings_match_the_closed_form_moments():
    from commaware.channel.simulate import rician_db_moments

    x = R.rician_db_draw(2.0, 200_000, np.random.default_rng(0))
    mean, var = rician_db_moments(2.0)
    assert abs(x.mean() - mean) < 0.02 and abs(x.var() - var) / var < 0.02
    np.testing.assert_array_equal(R.rician_db_draw(np.inf, 5, np.random.default_rng(0)), np.zeros(5))
    with pytest.raises(ValueError, match="k_ric"):
        R.rician_db_draw(-1.0, 3, np.random.default_rng(0))


def test_jitter_reading_is_persistent_part_plus_fresh_multipath():
    pers = np.arange(100.0).reshape(10, 10)
    corner, read = R.jitter_reading_db(pers, (0, 5), 1, np.inf, np.random.default_rng(1))
    assert corner == (0, 4) and read.shape == (2, 3)  # clipped at the map edge
    np.testing.assert_array_equal(read, pers[0:2, 4:7])  # K = inf: no multipath, the reading is the persistent part
    _, r1 = R.jitter_reading_db(pers, (5, 5), 2, 1.0, np.random.default_rng(1))
    _, r2 = R.jitter_reading_db(pers, (5, 5), 2, 1.0, np.random.default_rng(2))
    assert r1.shape == (5, 5) and not np.allclose(r1, r2)  # a fresh draw per reading
    with pytest.raises(ValueError, match="half_cells"):
        R.jitter_reading_db(pers, (5, 5), -1, 1.0, np.random.default_rng(1))
