"""Local (neighbourhood) kriging against the exact Lemma 2 predictor."""

import numpy as np
import pytest

from commaware.channel import ChannelError, ChannelParams, ChannelPredictor, LinkSamples, make_grid, simulate_at_points
from commaware.channel.local_predict import LOCAL_PREDICTORS, LocalPredictor, make_predictor

PARAMS = ChannelParams(alpha_db=-20.0, n_pl=2.5, xi2_db=9.0, beta_m=4.0, rho2_db=3.0)
Q_B = np.array([-10.0, -5.0])


def _link(m, seed=0, extent=60.0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.0, extent, size=(m, 2))
    sim = simulate_at_points(PARAMS, q, Q_B, rng, multipath="lognormal")
    return LinkSamples(q, sim["total_db"], Q_B, name="sim/tx")


def _grid(extent=60.0, step=1.5):
    return make_grid(0.0, extent, 0.0, extent, step).points


@pytest.mark.parametrize("predictor", LOCAL_PREDICTORS)
def test_equals_exact_when_k_covers_all_samples(predictor):
    s = _link(150, seed=1)
    pts = _grid()
    exact = ChannelPredictor.from_samples(s, PARAMS).predict(pts, predictor)
    local = LocalPredictor.from_samples(s, PARAMS, k=150, tile_points=50).predict(pts, predictor)
    assert local.predictor == predictor
    np.testing.assert_allclose(local.mean_db, exact.mean_db, rtol=0, atol=1e-8)
    np.testing.assert_allclose(local.var_db, exact.var_db, rtol=0, atol=1e-8)
    # k > m behaves like k = m
    big = LocalPredictor.from_samples(s, PARAMS, k=10_000).predict(pts, predictor)
    np.testing.assert_allclose(big.mean_db, exact.mean_db, rtol=0, atol=1e-8)


def test_approximation_small_with_a_dense_neighbourhood():
    # m = 800 on 60 m x 60 m, beta = 4 m: 160 neighbours reach ~8 m = 2 beta around a tile centre,
    # the exponential kernel's screening makes the dropped weights negligible
    s = _link(800, seed=2)
    pts = _grid()
    exact = ChannelPredictor.from_samples(s, PARAMS).predict(pts, "prob_plsh")
    local = LocalPredictor.from_samples(s, PARAMS, k=160).predict(pts, "prob_plsh")
    assert np.mean(np.abs(local.mean_db - exact.mean_db)) < 0.02
    assert np.max(np.abs(local.mean_db - exact.mean_db)) < 0.3
    assert np.mean(np.abs(local.std_db - exact.std_db)) < 0.01
    # conditioning on a subset never lowers the variance (2.3)
    assert np.all(local.var_db >= exact.var_db - 1e-9)
    # a tiny neighbourhood is measurably worse: the test can fail
    crude = LocalPredictor.from_samples(s, PARAMS, k=3).predict(pts, "prob_plsh")
    assert np.mean(np.abs(crude.mean_db - exact.mean_db)) > np.mean(np.abs(local.mean_db - exact.mean_db))


def test_path_loss_predictors_are_exact_and_output_is_deterministic():
    s = _link(300, seed=3)
    pts = _grid()
    exact = ChannelPredictor.from_samples(s, PARAMS)
    local = LocalPredictor.from_samples(s, PARAMS, k=20)
    for name in ("det_pl", "prob_pl"):
        a, b = exact.predict(pts, name), local.predict(pts, name)
        np.testing.assert_array_equal(a.mean_db, b.mean_db)
        np.testing.assert_array_equal(a.var_db, b.var_db)
    p1 = local.predict(pts, "prob_plsh_uk")
    p2 = LocalPredictor.from_samples(s, PARAMS, k=20).predict(pts, "prob_plsh_uk")
    assert p1.mean_db.tobytes() == p2.mean_db.tobytes() and p1.var_db.tobytes() == p2.var_db.tobytes()
    assert np.all(local.predict(pts, "det_plsh").var_db == 0)


def test_three_d_samples_need_z():
    s2 = _link(60, seed=4)
    q3 = np.column_stack([s2.q, np.full(s2.m, 1.5)])
    s3 = LinkSamples(q3, s2.y_db, np.array([-10.0, -5.0, 2.0]), name="sim3")
    lp = LocalPredictor.from_samples(s3, PARAMS, k=30)
    with pytest.raises(ChannelError, match="z_m: the samples of sim3 are 3-D"):
        lp.predict(_grid(), "prob_plsh")
    exact = ChannelPredictor.from_samples(s3, PARAMS).predict(_grid(), "prob_plsh", z_m=1.5)
    full = LocalPredictor.from_samples(s3, PARAMS, k=60).predict(_grid(), "prob_plsh", z_m=1.5)
    np.testing.assert_allclose(full.mean_db, exact.mean_db, atol=1e-8)


def test_errors():
    s = _link(40, seed=5)
    lp = LocalPredictor.from_samples(s, PARAMS, k=10)
    with pytest.raises(ValueError, match="'prob_plsh_cq' needs the leave-one-out residuals"):
        lp.predict(_grid(), "prob_plsh_cq")
    with pytest.raises(ValueError, match="predictor: expected one of"):
        lp.predict(_grid(), "kriging")
    with pytest.raises(ValueError, match="k: must be a positive integer, got 0"):
        LocalPredictor.from_samples(s, PARAMS, k=0)
    with pytest.raises(ValueError, match="tile_points: must be a positive integer"):
        LocalPredictor.from_samples(s, PARAMS, tile_points=2.5)
    with pytest.raises(ChannelError, match="points: 3-D but the samples of sim/tx are 2-D"):
        lp.predict(np.zeros((4, 3)), "prob_plsh")
    dup = LinkSamples(np.zeros((3, 2)) + 5.0, np.zeros(3), Q_B, name="dup")
    no_nugget = ChannelParams(alpha_db=0.0, n_pl=2.0, xi2_db=1.0, beta_m=1.0, rho2_db=0.0)
    with pytest.raises(ChannelError, match="dup: Φ = Ω \\+ ρ² I of a neighbourhood is not positive definite"):
        LocalPredictor.from_samples(dup, no_nugget, k=3).predict(_grid(), "prob_plsh")
    with pytest.raises(ValueError, match="exact_max_m: must be a positive integer"):
        make_predictor(s, PARAMS, exact_max_m=0)


def test_make_predictor_switches_at_the_threshold():
    s = _link(100, seed=6)
    pred, kind = make_predictor(s, PARAMS, exact_max_m=100)
    assert kind == "exact" and isinstance(pred, ChannelPredictor)
    pred, kind = make_predictor(s, PARAMS, exact_max_m=99)
    assert kind == "local" and isinstance(pred, LocalPredictor)


def test_dense_samples_get_small_tiles_that_keep_each_points_nearest_samples():
    rng = np.random.default_rng(7)
    q = rng.uniform(0.0, 60.0, size=(20_000, 2))
    s = LinkSamples(q, rng.normal(size=q.shape[0]), Q_B, name="dense")
    lp = LocalPredictor.from_samples(s, PARAMS, k=40, tile_points=256)
    pts = _grid()
    tiles, neigh = lp.tiles(pts)
    assert sorted(np.concatenate(tiles).tolist()) == list(range(pts.shape[0]))  # a partition
    assert neigh.shape == (len(tiles), 40) and len(tiles) > pts.shape[0] // 256
    from commaware.channel.local_predict import LOCAL_COVER

    for t, nb in zip(tiles, neigh):
        c = pts[t].mean(axis=0)
        r_k = lp.tree.query(c, k=40)[0][-1]
        radius = np.sqrt(np.max(np.sum((pts[t] - c) ** 2, axis=1)))
        assert t.size == 1 or radius <= LOCAL_COVER * r_k
        # every sample within (1 - LOCAL_COVER) r_k of a point of the tile is conditioned on
        for i in t:
            near = lp.tree.query_ball_point(pts[i], (1 - LOCAL_COVER) * r_k * (1 - 1e-9))
            assert np.all(np.isin(near, nb))
    # sparse samples: the starting tiles are kept (no split needed)
    sparse = LocalPredictor.from_samples(_link(300, seed=8), PARAMS, k=160, tile_points=256)
    assert len(sparse.tiles(pts)[0]) <= 2 * len(table_blocks(pts, 256))


def table_blocks(pts, n):
    from commaware.channel.spectral_reml import spatial_block_indices

    return spatial_block_indices(pts, n)
