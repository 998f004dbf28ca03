"""Motion: LP step (3.25)–(3.27), gradient flow, Lemmas 5–6, Fiedler baseline (3.29)."""

import numpy as np
import pytest

from commaware import router as R

C = 0.5


def _flow(q0, env, alpha=2500.0, n=2.0, steps=1500, sigma=0.0):
    return R.simulate_formation(
        q0, env,
        lambda q: R.chain_objective(q, alpha, n, C, sigma),
        lambda q: R.chain_gradient(q, alpha, n, C, sigma),
        n_steps=steps, max_step_m=0.5, tol_m=1e-6,
    )


def test_lp_without_constraints_is_gradient_law():
    g = np.array([[1.0, -2.0], [0.5, 0.25]])
    step = R.lp_velocity(g, [np.zeros((0, 2)), np.zeros((0, 2))], kappa=3.0)
    np.testing.assert_allclose(step.velocity, 3.0 * g)


def test_lp_respects_walls_and_slides():
    g = np.array([[1.0, 0.5]])
    step = R.lp_velocity(g, [np.array([[-1.0, 0.0]])])  # wall in +x: <(-1,0), v> >= 0
    assert step.status == 0
    assert step.velocity[0, 0] <= 1e-12
    assert step.velocity[0, 1] == pytest.approx(0.5)
    diag = R.lp_velocity(np.array([[-1.0, -0.5]]), [np.array([[1.0, 1.0]]) / np.sqrt(2)])
    v = diag.velocity[0]
    assert v @ np.array([1.0, 1.0]) >= -1e-12 and v @ np.array([-1.0, -0.5]) > 0


def test_lp_errors():
    with pytest.raises(ValueError, match="gradient"):
        R.lp_velocity(np.zeros((2, 3)), [np.zeros((0, 2))] * 2)
    with pytest.raises(ValueError, match="normals"):
        R.lp_velocity(np.zeros((2, 2)), [np.zeros((0, 2))])


def test_environment_validation_and_inside():
    env = R.Environment.from_rectangles((0, 10, 0, 10), [(2, 4, 2, 4)])
    assert R.inside_obstacle(env, [[3, 3]])[0]
    assert not R.inside_obstacle(env, [[5, 5]])[0]
    assert R.inside_obstacle(env, [[-1, 5]])[0]
    with pytest.raises(ValueError, match="convex"):
        R.Environment((0, 10, 0, 10), ([(0, 0), (4, 0), (1, 1), (0, 4)],))
    with pytest.raises(ValueError, match="bounds_m"):
        R.Environment((0, -1, 0, 1))
    n = R.wall_normals(env, [4.2, 3.0], 0.5)
    np.testing.assert_allclose(n, [[1.0, 0.0]])
    corner = R.wall_normals(env, [4.3, 4.3], 0.5)
    np.testing.assert_allclose(corner, [[np.sqrt(0.5), np.sqrt(0.5)]], atol=1e-9)


def test_lemma5_collinear_and_lemma6_equal_spacing():
    env = R.Environment((-100, 100, -100, 100))
    rng = np.random.default_rng(0)
    q0 = np.vstack([[0, 0], rng.uniform(-10, 40, size=(3, 2)), [40, 0]])
    tr = _flow(q0, env)
    qf = tr.final
    assert tr.objective[-1] >= tr.objective[0]
    assert np.all(np.diff(tr.objective) >= -1e-15)  # monotone
    assert np.max(np.abs(qf[1:-1, 1])) < 0.05  # Lemma 5: on the segment
    d = R.link_distances(qf)
    np.testing.assert_allclose(d, 10.0, atol=0.1)  # Lemma 6 part 2


def test_lemma6_larger_alpha_longer_hop():
    env = R.Environment((-100, 100, -100, 100))
    q0 = np.array([[0, 0], [5, 5], [20, -3], [40, 0]], float)
    alpha = np.array([2500.0, 1200.0, 4000.0])
    tr = _flow(q0, env, alpha=alpha)
    d = R.link_distances(tr.final)
    assert d[2] > d[0] > d[1]
    # KKT (3.24): equal marginal objective per hop
    y = alpha / d**2
    marg = R.dlog_link_success_dsnr(y, 0.0, C) * (-2 * y / d)
    assert np.ptp(marg) < 0.05 * np.abs(marg).mean()


def test_obstacles_never_entered_and_objective_improves():
    env = R.Environment.from_rectangles((0, 50, -20, 20), [(18, 30, -6, 20), (8, 14, -20, -13)])
    q0 = np.array([[0, 0], [4, -10], [16, -16], [26, -14], [36, -12], [50, 0]], float)
    tr = _flow(q0, env, steps=200)
    for q in tr.positions:
        assert not np.any(R.inside_obstacle(env, q[1:-1]))
    assert tr.objective[-1] > tr.objective[0]
    assert np.all(tr.lp_status == 0)


def test_fiedler_value_and_gradient():
    fp = R.FiedlerParams()
    rng = np.random.default_rng(1)
    q = rng.uniform(0, 20, size=(5, 2))
    lam, u = R.fiedler(q, fp)
    L = R.laplacian(q, fp)
    assert lam == pytest.approx(np.linalg.eigvalsh(L)[1])
    np.testing.assert_allclose(L @ u, lam * u, atol=1e-10)
    g = R.fiedler_gradient(q, fp)
    h = 1e-6
    for i in range(1, 4):
        for k in range(2):
            qp, qm = q.copy(), q.copy()
            qp[i, k] += h
            qm[i, k] -= h
            num = (R.fiedler(qp, fp)[0] - R.fiedler(qm, fp)[0]) / (2 * h)
            assert g[i - 1, k] == pytest.approx(num, rel=1e-4, abs=1e-10)


def test_fiedler_weights_329():
    fp = R.FiedlerParams(r_sat_m=1.0, r_cut_m=35.4, n_pl=2.0, alpha_snr=2500.0)
    np.testing.assert_allclose(R.link_weights([0.5, 2.0, 10.0, 40.0], fp), [1.0, 0.25, 0.01, 0.0])
    np.testing.assert_allclose(R.cutoff_snr([0.5, 10.0, 40.0], fp), [2500.0, 25.0, 0.0])
    with pytest.raises(ValueError, match="r_sat_m"):
        R.FiedlerParams(r_sat_m=5.0, r_cut_m=1.0)


def test_simulate_formation_errors():
    env = R.Environment.from_rectangles((0, 10, 0, 10), [(4, 6, 4, 6)])
    f = lambda q: 0.0
    g = lambda q: np.zeros((q.shape[0] - 2, 2))
    with pytest.raises(ValueError, match="inside an obstacle"):
        R.simulate_formation(np.array([[0, 0], [5, 5], [9, 9]], float), env, f, g, n_steps=3)
    with pytest.raises(ValueError, match="q0"):
        R.simulate_formation(np.array([[0, 0], [9, 9]], float), env, f, g, n_steps=3)
    with pytest.raises(ValueError, match="max_step_m"):
        R.simulate_formation(np.array([[0, 0], [1, 1], [9, 9]], float), env, f, g, n_steps=3, max_step_m=0.0)
    tr = R.simulate_formation(np.array([[0, 0], [1, 1], [9, 9]], float), env, f, g, n_steps=3)
    assert tr.converged and tr.positions.shape[0] == 1  # zero gradient: stays put
