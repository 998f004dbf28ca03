"""Online adaptation LP (5.29)-(5.30)."""

import numpy as np
import pytest

from commaware.site_visit.go_or_not import ber_k
from commaware.site_visit.ncomm import j_ncomm
from commaware.site_visit.online import channel_levels, online_chunk_lp, run_online

R = (0, 2, 4, 6, 8)
K = ber_k(1e-6)


def test_levels():
    g, p, edges = channel_levels(10.0, 4.0, 5)
    assert p.sum() == pytest.approx(1.0)
    assert np.all(np.diff(g) > 0) and edges.size == 4
    assert 10 * np.log10(g[2]) == pytest.approx(10.0)  # median level
    with pytest.raises(ValueError, match="var_db"):
        channel_levels(0.0, -1.0, 3)


def test_chunk_lp_feasible_and_no_worse_than_uniform():
    g, p, _ = channel_levels(5.0, 9.0, 6)
    q_rem, t_rem, n_left, dt = 300.0, 80.0, 4, 2.0
    Q, T, obj = online_chunk_lp(q_rem, t_rem, n_left, dt, g, p, R, K)
    assert p @ Q == pytest.approx(q_rem / n_left)
    assert p @ T == pytest.approx(t_rem / n_left)
    assert np.all(Q <= 8 * T + 1e-7) and np.all(T >= dt - 1e-9)
    assert np.all(q_rem - Q <= 8 * (t_rem - T) + 1e-7)
    uniform = float(np.sum(p * j_ncomm(np.full(6, q_rem / n_left), np.full(6, t_rem / n_left), R) / (K * g)))
    assert obj <= uniform + 1e-9
    # better channel levels get more bits
    assert np.all(np.diff(Q) >= -1e-6)


def test_run_online_constant_channel_equals_offline():
    # one channel level (n_ch = 1): (5.29) forces the uniform split, so online = offline
    q_h, t_h = [20.0, 200.0], [4.0, 60.0]
    n = [4, 6]
    true = [np.full(4, 12.0), np.full(6, 20.0)]
    res = run_online(q_h, t_h, n, [12.0, 20.0], [0.0, 0.0], true, R, K, [1.0, 1.0], n_ch=1)
    assert res.online_j == pytest.approx(res.offline_j, rel=1e-6)


def test_run_online_saves_on_fading_channel():
    rng = np.random.default_rng(3)
    savings = []
    for _ in range(20):
        true = [20.0 + rng.normal(0, 3.0, 8)]
        res = run_online([300.0], [100.0], [8], [20.0], [9.0], true, R, K, [2.0])
        savings.append(res.saving)
    assert np.mean(savings) > 0


def test_a_one_chunk_stop_is_not_adapted():
    # the final stop (footnote of 5.1) is one chunk at one point: online equals offline exactly
    res = run_online([300.0], [100.0], [1], [5.0], [9.0], [[3.0]], R, K, [0.0], 6)
    assert res.n_lp == 0 and res.online_j == pytest.approx(res.offline_j) and res.saving == pytest.approx(0.0)
    assert res.offline_h_j[0] == pytest.approx(float(j_ncomm(300.0, 100.0, R)) / (K * 10 ** 0.3))


def test_a_failed_chunk_lp_is_counted_and_keeps_the_offline_share(monkeypatch):
    import commaware.site_visit.online as online

    def boom(*a, **k):
        raise RuntimeError("(5.29) LP not solved: crafted")

    monkeypatch.setattr(online, "online_chunk_lp", boom)
    true = [[0.0, 6.0, -3.0, 2.0]]
    res = online.run_online([40.0], [8.0], [4], [1.0], [9.0], true, R, K, [1.0], 6)
    assert res.n_lp == 3 and res.n_lp_failed == 3
    # every chunk kept Q/n, T/n: the online energy is the offline one
    assert res.online_j == pytest.approx(res.offline_j)


def test_online_chunks_follow_the_grid_cells():
    from commaware.site_visit.pipeline import online_chunks

    starts = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]])
    ends = np.array([[2.0, 0.0], [4.0, 0.0], [5.0, 0.0]])
    n, pts = online_chunks(starts, ends, [2.0, 2.0, 0.0], 0.5)
    assert n == [4, 4, 1]
    np.testing.assert_allclose(pts[0][:, 0], [0.25, 0.75, 1.25, 1.75])
    np.testing.assert_allclose(pts[2], [[4.0, 0.0]])  # the stop: the first point of the final sub-route
    with pytest.raises(ValueError, match="cell_m"):
        online_chunks(starts, ends, [2.0, 2.0, 0.0], 0.0)
