"""Tests of commaware.motion (dissertation 2.3, Lemma 3)."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from scipy import integrate, optimize

from commaware import motion
from commaware.motion import MotionParams

# several κ sets (W·s²/m², W·s/m, W·s⁴/m², W); the first is of the order of a Pioneer-type robot
KAPPAS = [
    MotionParams(kappa1=7.4, kappa2=0.29, kappa3=0.5, kappa4=6.1),
    MotionParams(kappa1=2.0, kappa2=1.0, kappa3=0.5, kappa4=3.0),
    MotionParams(kappa1=0.01, kappa2=5.0, kappa3=20.0, kappa4=0.2),
    MotionParams(kappa1=100.0, kappa2=0.0, kappa3=1e-3, kappa4=50.0),
    MotionParams(kappa1=0.0, kappa2=1.0, kappa3=2.0, kappa4=1.0),  # pure acceleration cost
]
T_GRID = np.logspace(-3, 4, 400)


def _e_ref(d, t, p, dps=60):
    """(2.17) evaluated literally (exp form of the text) in high precision."""
    with mp.workdps(dps):
        d, t = mp.mpf(d), mp.mpf(t)
        k1, k3 = mp.mpf(p.kappa1), mp.mpf(p.kappa3)
        om = mp.sqrt(k1 / k3)
        ex = mp.exp(om * t)
        g1 = t - 2 * mp.sqrt(k3 / k1) * (ex - 1) / (ex + 1)
        return k1 * d**2 / g1 + p.kappa2 * d + p.kappa4 * t


# ----------------------------------------------------------------------------- params
def test_params_validation_names_field():
    for f in ("kappa1", "kappa2", "kappa3", "kappa4"):
        kw = dict(kappa1=1.0, kappa2=1.0, kappa3=1.0, kappa4=1.0)
        kw[f] = -1.0
        with pytest.raises(ValueError, match=f):
            MotionParams(**kw)
        kw[f] = float("nan")
        with pytest.raises(ValueError, match=f):
            MotionParams(**kw)
    with pytest.raises(ValueError, match="v_max"):
        MotionParams(kappa1=1.0, kappa2=1.0, kappa4=1.0, v_max=0.0)
    with pytest.raises(ValueError, match="v_max"):
        MotionParams(kappa1=1.0, kappa2=1.0, kappa4=1.0, v_max=-2.0)
    p = MotionParams(1, 2, kappa4=3)
    assert p.kappa3 == 0.0 and p.v_max == math.inf and isinstance(p.kappa1, float)
    with pytest.raises(Exception):
        p.kappa1 = 3.0  # frozen


def test_bad_arguments():
    p = KAPPAS[0]
    with pytest.raises(ValueError, match="d_m"):
        motion.energy_accel(-1.0, 1.0, p)
    with pytest.raises(ValueError, match="t_s"):
        motion.energy_accel(1.0, np.nan, p)
    with pytest.raises(ValueError, match="t_s"):
        motion.energy_quadratic(1.0, -1.0, p)
    with pytest.raises(ValueError, match="d_m"):
        motion.energy_linear(np.nan, 1.0, p)
    with pytest.raises(ValueError, match="p must be a MotionParams"):
        motion.energy_accel(1.0, 1.0, {"kappa1": 1})
    with pytest.raises(ValueError, match="kappa3"):
        motion.optimal_control_accel(1.0, 1.0, MotionParams(1.0, 1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="t_s"):
        motion.optimal_control_accel(1.0, 0.0, p)
    with pytest.raises(ValueError, match="kappa1 > 0 or p.kappa3"):
        motion.optimal_time_accel(1.0, MotionParams(0.0, 1.0, 0.0, 1.0))


# ----------------------------------------------------------------------------- (2.17) accuracy
@pytest.mark.parametrize("p", KAPPAS[:4])
def test_energy_accel_matches_high_precision(p):
    for t in [1e-6, 1e-3, 0.02, 0.5, 3.0, 40.0, 1e3, 1e6]:
        for d in [0.3, 12.0]:
            ref = float(_e_ref(d, t, p))
            assert motion.energy_accel(d, t, p) == pytest.approx(ref, rel=5e-13), (t, d)


def test_small_t_asymptote_and_limits():
    p = KAPPAS[1]
    d = 2.0
    t = np.array([1e-7, 1e-5])
    # denominator ~ κ1 t³/(12κ3): E ~ 12 κ3 d²/t³
    np.testing.assert_allclose(motion.energy_accel(d, t, p), 12 * p.kappa3 * d**2 / t**3, rtol=1e-8)
    # E -> inf as t -> 0 for d > 0, E = inf at t = 0
    e = motion.energy_accel(d, np.logspace(-1, -6, 6), p)
    assert np.all(np.diff(e) > 0)
    assert motion.energy_accel(d, 0.0, p) == np.inf
    # d = 0: only the κ4 t term (0 at t = 0)
    assert motion.energy_accel(0.0, 0.0, p) == 0.0
    assert motion.energy_accel(0.0, 3.0, p) == pytest.approx(p.kappa4 * 3.0)
    # large t: -> κ1 d²/(t - 2√(κ3/κ1)) + κ2 d + κ4 t
    tl = 1e5
    assert motion.energy_accel(d, tl, p) == pytest.approx(
        p.kappa1 * d**2 / (tl - 2 * math.sqrt(p.kappa3 / p.kappa1)) + p.kappa2 * d + p.kappa4 * tl,
        rel=1e-14,
    )


def test_kappa3_to_zero_gives_quadratic_model():
    base = dict(kappa1=3.0, kappa2=0.7, kappa4=2.0)
    d, t = 5.0, np.array([0.5, 2.0, 10.0])
    quad = motion.energy_quadratic(d, t, MotionParams(**base))
    exact0 = motion.energy_accel(d, t, MotionParams(**base, kappa3=0.0))
    np.testing.assert_allclose(exact0, quad, rtol=1e-15)
    errs = []
    for k3 in [1e-2, 1e-4, 1e-6, 1e-8]:
        e = motion.energy_accel(d, t, MotionParams(**base, kappa3=k3))
        assert np.all(e >= quad)  # acceleration only adds cost
        errs.append(np.max(np.abs(e - quad) / quad))
    # g1 = t - 2√(κ3/κ1) + O(e^{-ωt}): the gap closes like √κ3 (x10 per x100 in κ3)
    assert np.all(np.diff(errs) < 0) and errs[-1] < 3e-4
    np.testing.assert_allclose(np.array(errs[1:-1]) / np.array(errs[2:]), 10.0, rtol=0.05)
    k3 = 1e-8
    e = motion.energy_accel(d, t, MotionParams(**base, kappa3=k3))
    first_order = base["kappa1"] * d**2 * 2 * math.sqrt(k3 / base["kappa1"]) / t**2
    np.testing.assert_allclose(e - quad, first_order, rtol=1e-3)


def test_stability_extreme_times():
    d = np.array([0.0, 1e-3, 1.0, 100.0])
    for p in KAPPAS:
        for t in (1e-6, 1e6):
            for f in (motion.energy_accel, motion.energy_accel_d2t):
                v = f(d, t, p)
                assert np.all(np.isfinite(v)) and np.all(v >= 0), (f.__name__, p, t, v)
            g = motion.energy_accel_dt(d, t, p)
            assert np.all(np.isfinite(g))
        for t in (1e-6, 1e6):
            for f in (motion.energy_quadratic, motion.energy_linear):
                v = f(d, t, p)
                assert np.all(np.isfinite(v)) and np.all(v >= 0)


# ----------------------------------------------------------------------------- Lemma 3
@pytest.mark.parametrize("p", KAPPAS)
@pytest.mark.parametrize("d", [0.05, 1.0, 30.0])
def test_lemma3_convexity(p, d):
    # second differences on a log-spaced (non-uniform) grid: divided differences of a convex f > 0
    t = T_GRID
    e = motion.energy_accel(d, t, p)
    s1 = np.diff(e) / np.diff(t)
    dd2 = np.diff(s1) / (t[2:] - t[:-2])
    # rounding noise of E (relative 1e-15) in a second divided difference
    noise = 1e-13 * np.abs(e[1:-1]) / np.minimum(np.diff(t)[1:], np.diff(t)[:-1]) ** 2
    assert np.all(dd2 > -noise)
    # strictly positive wherever the curvature is resolvable above that noise
    d2_exact = motion.energy_accel_d2t(d, t[1:-1], p)
    resolvable = d2_exact > 100 * noise
    assert resolvable.sum() > 0.3 * resolvable.size
    assert np.all(dd2[resolvable] > 0)
    # the same test without κ2 d + κ4 t (affine in t, so it does not change convexity):
    # strictly positive on the whole grid
    p1 = MotionParams(kappa1=p.kappa1, kappa2=0.0, kappa3=p.kappa3, kappa4=0.0)
    e1 = motion.energy_accel(d, t, p1)
    dd2_1 = np.diff(np.diff(e1) / np.diff(t)) / (t[2:] - t[:-2])
    assert np.all(dd2_1 > 0)
    # the analytic second derivative (2.18) is strictly positive
    d2 = motion.energy_accel_d2t(d, t, p)
    assert np.all(d2 > 0)


@pytest.mark.parametrize("p", KAPPAS[:4])
def test_derivatives_match_high_precision(p):
    d = 3.0
    for t in [1e-3, 0.05, 0.7, 9.0, 500.0]:
        with mp.workdps(60):
            f = lambda s: _e_ref(d, s, p, dps=60)  # noqa: E731
            d1 = float(mp.diff(f, mp.mpf(t), 1, h=mp.mpf(t) * mp.mpf("1e-15")))
            d2 = float(mp.diff(f, mp.mpf(t), 2, h=mp.mpf(t) * mp.mpf("1e-15")))
        assert motion.energy_accel_dt(d, t, p) == pytest.approx(d1, rel=1e-10, abs=1e-12)
        assert motion.energy_accel_d2t(d, t, p) == pytest.approx(d2, rel=1e-10)
        # the text's form of the numerator: 2 g2 (e^x - 1)/(e^x + 1)^3, x = ωt
        om = math.sqrt(p.kappa1 / p.kappa3)
        x = om * t
        if x < 50:
            with mp.workdps(60):
                omm = mp.sqrt(mp.mpf(p.kappa1) / mp.mpf(p.kappa3))
                xm = omm * mp.mpf(t)
                g2 = mp.exp(2 * xm) - 2 * xm * mp.exp(xm) - 1
                num = 2 * g2 * (mp.exp(xm) - 1) / (mp.exp(xm) + 1) ** 3
                g1 = mp.mpf(t) - 2 / omm * (mp.exp(xm) - 1) / (mp.exp(xm) + 1)
                d2_text = float(p.kappa1 * d**2 * num / g1**3)
            assert motion.energy_accel_d2t(d, t, p) == pytest.approx(d2_text, rel=1e-10)


# ----------------------------------------------------------------------------- optimal control (2.16)
@pytest.mark.parametrize("p", KAPPAS)
@pytest.mark.parametrize("d,t", [(4.0, 2.5), (1.0, 0.08), (10.0, 30.0)])
def test_optimal_control_boundary_conditions_and_cost(p, d, t):
    ctl = motion.optimal_control_accel(d, t, p)
    # integrate u* numerically: v(t) = 0, q(t) = d
    tau = np.linspace(0.0, t, 201)
    sol = integrate.solve_ivp(
        lambda s, x: [float(ctl.u(s)), x[0]], (0.0, t), [0.0, 0.0],
        method="DOP853", rtol=1e-12, atol=1e-14 * d, t_eval=tau,
    )
    assert sol.success
    v_num, q_num = sol.y
    scale_v = d / t
    assert abs(v_num[-1]) <= 1e-7 * scale_v
    assert q_num[-1] == pytest.approx(d, rel=1e-7)
    np.testing.assert_allclose(ctl.v(tau), v_num, atol=1e-7 * scale_v)
    np.testing.assert_allclose(ctl.q(tau), q_num, atol=1e-7 * d)
    assert ctl.q(0.0) == 0.0 or abs(ctl.q(0.0)) < 1e-12 * d
    assert abs(ctl.v(0.0)) < 1e-12 * scale_v and abs(ctl.v(t)) < 1e-12 * scale_v
    # cost integral of (2.15) equals (2.17)
    cost, _ = integrate.quad(
        lambda s: p.kappa1 * ctl.v(s) ** 2 + p.kappa2 * ctl.v(s) + p.kappa3 * ctl.u(s) ** 2 + p.kappa4,
        0.0,
        t,
        limit=200,
        epsrel=1e-12,
    )
    assert cost == pytest.approx(motion.energy_accel(d, t, p), rel=1e-9)
    assert ctl.v_peak > d / t  # rest-to-rest: the peak exceeds the mean speed
    assert np.all(ctl.v(tau[1:-1]) > 0)


def test_optimal_control_theta_corrected_exponent():
    p = KAPPAS[1]
    d, t = 4.0, 1.5
    ctl = motion.optimal_control_accel(d, t, p)
    om = math.sqrt(p.kappa1 / p.kappa3)
    th1 = om * d / ((2 / om - t) * math.exp(om * t) - 2 / om - t)  # θ1 as printed
    assert ctl.theta1 == pytest.approx(th1, rel=1e-13)
    assert ctl.theta2 == pytest.approx(-th1 * math.exp(om * t), rel=1e-13)
    tau = np.linspace(0, t, 7)
    np.testing.assert_allclose(
        ctl.u(tau), ctl.theta1 * np.exp(om * tau) + ctl.theta2 * np.exp(-om * tau), rtol=1e-10, atol=1e-12
    )
    # the printed θ2 = -θ1 exp((κ1/κ3) t) violates v(t) = 0 (κ1/κ3 = 4 ≠ ω = 2 here)
    th2_text = -th1 * math.exp(p.kappa1 / p.kappa3 * t)
    v_end_text = th1 * (math.exp(om * t) - 1) / om + th2_text * (1 - math.exp(-om * t)) / om
    assert abs(v_end_text) > 1.0


def test_optimal_control_pure_acceleration_polynomial():
    # κ1 = 0: u = 6d/t² (1 - 2τ/t)
    p = MotionParams(kappa1=0.0, kappa2=0.0, kappa3=1.0, kappa4=0.0)
    ctl = motion.optimal_control_accel(2.0, 4.0, p)
    tau = np.linspace(0, 4.0, 9)
    np.testing.assert_allclose(ctl.u(tau), 6 * 2.0 / 16 * (1 - 2 * tau / 4.0), atol=1e-14)
    assert motion.energy_accel(2.0, 4.0, p) == pytest.approx(12 * 4.0 / 64)


def test_optimal_control_large_omega_t_no_overflow():
    p = MotionParams(kappa1=100.0, kappa2=0.0, kappa3=1e-4, kappa4=1.0)  # ω = 1000 1/s
    ctl = motion.optimal_control_accel(10.0, 5.0, p)  # ωt = 5000
    tau = np.linspace(0, 5.0, 11)
    assert np.all(np.isfinite(ctl.u(tau))) and np.all(np.isfinite(ctl.v(tau)))
    assert ctl.q(5.0) == pytest.approx(10.0, rel=1e-12)
    assert ctl.v(2.5) == pytest.approx(10.0 / (5.0 - 2e-3), rel=1e-9)  # cruise ≈ d/(t - 2/ω)


# ----------------------------------------------------------------------------- optimal time of (2.17)
@pytest.mark.parametrize("p", KAPPAS)
def test_optimal_time_accel_is_minimiser(p):
    d = np.array([0.5, 3.0, 40.0])
    ts = motion.optimal_time_accel(d, p)
    for di, ti in zip(d, ts):
        res = optimize.minimize_scalar(
            lambda lt: float(motion.energy_accel(di, math.exp(lt), p)),
            bounds=(math.log(ti) - 5, math.log(ti) + 5),
            method="bounded",
            options={"xatol": 1e-10},
        )
        assert math.exp(res.x) == pytest.approx(ti, rel=1e-4)
        assert motion.energy_accel(di, ti, p) <= res.fun * (1 + 1e-12)
        assert abs(motion.energy_accel_dt(di, ti, p)) <= 1e-8 * p.kappa4
    # clipping and degenerate cases
    assert motion.optimal_time_accel(0.0, p) == 0.0
    np.testing.assert_allclose(motion.optimal_time_accel(d, p, t_max=ts[1]), np.minimum(ts, ts[1]))


def test_optimal_time_accel_kappa4_zero_and_quadratic_limit():
    p0 = MotionParams(kappa1=1.0, kappa2=1.0, kappa3=1.0, kappa4=0.0)
    assert motion.optimal_time_accel(2.0, p0) == math.inf
    assert motion.optimal_time_accel(2.0, p0, t_max=7.0) == 7.0
    # tiny κ3: optimum -> (2.23) √(κ1/κ4) d
    p = MotionParams(kappa1=4.0, kappa2=1.0, kappa3=1e-10, kappa4=1.0)
    assert motion.optimal_time_accel(3.0, p) == pytest.approx(math.sqrt(4.0) * 3.0, rel=1e-4)


# ----------------------------------------------------------------------------- (2.22)–(2.26)
@pytest.mark.parametrize("v_max", [math.inf, 5.0, 0.6, 0.1])
@pytest.mark.parametrize("k1,k4", [(7.4, 6.1), (1.0, 0.25), (0.2, 3.0)])
def test_quadratic_optimum_2_23_2_24(v_max, k1, k4):
    p = MotionParams(kappa1=k1, kappa2=0.3, kappa4=k4, v_max=v_max)
    v_star = motion.optimal_speed_quadratic(p)
    unconstrained = math.sqrt(k4 / k1)
    if v_max > unconstrained:
        assert v_star == pytest.approx(unconstrained)
    else:
        assert v_star == v_max
    for d in (0.5, 12.0):
        t_star = motion.optimal_time_quadratic(d, p)
        assert t_star == pytest.approx(d / v_star)
        res = optimize.minimize_scalar(
            lambda t: float(motion.energy_quadratic(d, t, p)),
            bounds=(d / v_max if math.isfinite(v_max) else 1e-6, 1e4),
            method="bounded",
            options={"xatol": 1e-10},
        )
        assert motion.energy_quadratic(d, t_star, p) <= res.fun * (1 + 1e-12)
        assert res.x == pytest.approx(t_star, rel=1e-4, abs=1e-6)
    assert motion.optimal_time_quadratic(0.0, p) == 0.0


def test_quadratic_infeasible_speed_is_inf():
    p = MotionParams(kappa1=1.0, kappa2=1.0, kappa4=1.0, v_max=2.0)
    e = motion.energy_quadratic(10.0, [4.0, 5.0, 6.0], p)
    assert e[0] == np.inf and np.isfinite(e[1]) and np.isfinite(e[2])
    assert e[1] == pytest.approx(1.0 * 100 / 5 + 5 + 10)
    assert motion.energy_quadratic(10.0, 0.0, MotionParams(1.0, 1.0, kappa4=1.0)) == np.inf
    assert motion.energy_quadratic(0.0, 0.0, p) == 0.0
    # degenerate parameter cases of (2.23)
    assert motion.optimal_time_quadratic(3.0, MotionParams(1.0, 1.0, kappa4=0.0)) == math.inf
    assert motion.optimal_time_quadratic(3.0, MotionParams(0.0, 1.0, kappa4=1.0, v_max=1.5)) == 2.0


@pytest.mark.parametrize("v_max", [0.9, 2.0, math.inf])
def test_linear_model_minimum_2_26(v_max):
    p = MotionParams(kappa1=0.0, kappa2=2.5, kappa4=4.0, v_max=v_max)
    d = np.array([0.0, 1.0, 17.0])
    assert motion.kappa_m(p) == pytest.approx(2.5 + 4.0 / v_max)
    emin = motion.energy_linear_min(d, p)
    np.testing.assert_allclose(emin, motion.kappa_m(p) * d)
    for di, ei in zip(d, emin):
        tmin = di / v_max
        grid = tmin + np.concatenate([[0.0], np.logspace(-6, 3, 50)])
        e = motion.energy_linear(di, grid, p)
        assert e.min() == pytest.approx(ei) and np.argmin(e) == 0
        # below d/v_max: infeasible
        if di > 0 and math.isfinite(v_max):
            assert motion.energy_linear(di, 0.99 * tmin, p) == np.inf
        # minimize_scalar over the feasible interval agrees
        if math.isfinite(v_max):
            res = optimize.minimize_scalar(
                lambda t: float(motion.energy_linear(di, t, p)), bounds=(tmin, tmin + 100), method="bounded", options={"xatol": 1e-12}
            )
            assert res.fun == pytest.approx(ei, rel=1e-6, abs=1e-6)
