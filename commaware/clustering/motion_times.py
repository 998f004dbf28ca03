"""Optimal motion times along a fixed tour: the convex problem in (6.11)/(6.22) and the bound (6.7)-(6.10).

For a tour with leg lengths d_e (e = 1..N, the closing leg included), the motion part of
(6.11)/(6.22) is

    minimize   sum_e E_M(d_e, t_e)        (E_M of (2.17), convex in t by Lemma 3)
    subject to sum_e t_e <= T_mo,  t_e >= 0,

with T_mo = T_tot (1 - m rho / (B R)). It is solved exactly through the single multiplier
lambda >= 0 of the time constraint (KKT): each leg satisfies
-dE_M/dt (d_e, t_e) = lambda. With c = sqrt(kappa3/kappa1), s = t/(2c) and
g1 = t - 2c tanh(s) (the denominator of (2.17)), -dE_M/dt = kappa1 d^2 tanh(s)^2 / g1^2 - kappa4,
so each leg's time solves f(s) = tanh(s)/(s - tanh(s)) = 2c sqrt((kappa4 + lambda)/kappa1) / d,
a strictly decreasing scalar equation (Newton in log-log coordinates); lambda follows from
sum_e t_e = T_mo by a safeguarded Newton iteration on log sqrt(kappa4 + lambda) when the
unconstrained optimum (lambda = 0) violates the budget. kappa3 = 0 gives t_e = d_e sqrt(kappa1/(kappa4 + lambda)).
Legs with d_e = 0 take t_e = 0 and cost nothing (the robot does not move; P_M = 0 in (2.14)).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..motion import MotionParams, energy_accel

__all__ = [
    "MotionTimes",
    "energy_accel_j",
    "energy_accel_upper_j",
    "optimal_motion_times",
    "upper_bound_times",
    "lemma25_optimal_value_j",
    "generic_motion_times",
    "MOTION_SOLVERS",
    "solve_motion_times",
    "g1_denominator",
]

MOTION_SOLVERS = ("exact", "generic")
"""``"exact"``: :func:`optimal_motion_times` (KKT multiplier); ``"generic"``: :func:`generic_motion_times` (SLSQP)."""


def _kappas(motion) -> tuple[float, float, float, float]:
    if not isinstance(motion, MotionParams):
        raise ValueError(f"motion must be a commaware.motion.MotionParams, got {type(motion).__name__}")
    k = tuple(float(getattr(motion, f"kappa{i}")) for i in (1, 2, 3, 4))
    names = ("kappa1", "kappa2", "kappa3", "kappa4")
    for name, v in zip(names, k):
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"motion.{name} must be finite and >= 0, got {v!r}")
    if k[0] <= 0:
        raise ValueError(f"motion.kappa1 must be > 0, got {k[0]!r}")
    if k[3] <= 0:
        raise ValueError(f"motion.kappa4 must be > 0, got {k[3]!r}")
    return k  # type: ignore[return-value]


def _s_minus_tanh(s: np.ndarray) -> np.ndarray:
    """s - tanh(s), accurate for small s (series) and large s."""
    small = s < 0.1
    s2 = s * s
    series = s * s2 * (1.0 / 3.0 - s2 * (2.0 / 15.0 - s2 * (17.0 / 315.0 - s2 * 62.0 / 2835.0)))
    return np.where(small, series, s - np.tanh(s))


def _numer(s: np.ndarray) -> np.ndarray:
    """s sech(s)^2 - tanh(s) (< 0), accurate for small s."""
    small = s < 0.1
    s2 = s * s
    series = s * s2 * (-2.0 / 3.0 + s2 * (8.0 / 15.0 - s2 * 34.0 / 105.0))
    sech2 = 1.0 / np.cosh(np.minimum(s, 350.0)) ** 2
    return np.where(small, series, s * sech2 - np.tanh(s))


def g1_denominator(t: np.ndarray, c: float) -> np.ndarray:
    """Denominator of (2.17): t - 2c tanh(t/(2c)) (t for c = 0)."""
    if c == 0.0:
        return np.asarray(t, dtype=float)
    s = np.asarray(t, dtype=float) / (2.0 * c)
    return 2.0 * c * _s_minus_tanh(s)


def energy_accel_j(d_m, t_s, motion) -> np.ndarray:
    """E_M(d, t) of (2.17), vectorised (delegates to :func:`commaware.motion.energy_accel`).

    E_M(0, 0) = 0 (the robot does not move) and E_M(d, 0) = +inf for d > 0.

    Parameters
    ----------
    d_m : array_like
        Leg lengths, m (>= 0).
    t_s : array_like
        Motion times, s (>= 0).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.

    Returns
    -------
    numpy.ndarray
        Energy, J.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0; a negative ``d_m`` or ``t_s`` (or non-finite, via
        :func:`commaware.motion.energy_accel`).
    """
    _kappas(motion)
    d = np.asarray(d_m, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if np.any(d < 0) or np.any(t < 0):
        raise ValueError("d_m and t_s must be >= 0")
    return np.asarray(energy_accel(d, t, motion), dtype=float)


def energy_accel_upper_j(d_m, t_s, motion) -> np.ndarray:
    """E_M,upper(d, t) of (6.7): kappa1 d^2/(t - 2 sqrt(kappa3/kappa1)) + kappa2 d + kappa4 t.

    +inf for d > 0 and t <= 2 sqrt(kappa3/kappa1).

    Parameters
    ----------
    d_m : array_like
        Leg lengths, m.
    t_s : array_like
        Motion times, s.
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.

    Returns
    -------
    numpy.ndarray
        Bound, J.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0.
    """
    k1, k2, k3, k4 = _kappas(motion)
    d = np.asarray(d_m, dtype=float)
    t = np.asarray(t_s, dtype=float)
    c2 = 2.0 * math.sqrt(k3 / k1)
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(d > 0, k1 * d * d / (t - c2), 0.0)
    first = np.where((d > 0) & (t <= c2), np.inf, first)
    return first + k2 * d + k4 * t


@dataclasses.dataclass(frozen=True)
class MotionTimes:
    """Solution of the motion-time problem of (6.11)/(6.22) for fixed legs.

    Parameters
    ----------
    times_s : numpy.ndarray
        Optimal t_e per leg, s.
    energy_j : numpy.ndarray
        E_M(d_e, t_e) per leg, J.
    total_j : float
        Their sum, J.
    multiplier : float
        λ* of the time constraint (0 when it is inactive), W.
    active : bool
        Whether the budget binds.
    budget_s : float
        T_mo, s.
    status : str
        "optimal" (KKT residual below tolerance) or "not converged".
    kkt_residual : float
        Max relative violation of the stationarity / budget conditions.

    Raises
    ------
    None
        No validation (a plain record).
    """

    times_s: np.ndarray
    energy_j: np.ndarray
    total_j: float
    multiplier: float
    active: bool
    budget_s: float
    status: str
    kkt_residual: float


def _solve_s(r: np.ndarray, s0: np.ndarray | None = None, iters: int = 40) -> np.ndarray:
    """Solve f(s) = tanh(s)/(s - tanh(s)) = r (> 0) for s > 0, vectorised Newton in log-log."""
    r = np.asarray(r, dtype=float)
    if s0 is None:
        s = np.where(r > 1.0, np.sqrt(3.0 / r), 1.0 + 1.0 / r)
    else:
        s = s0.copy()
    logr = np.log(r)
    for _ in range(iters):
        th = np.tanh(s)
        smt = _s_minus_tanh(s)
        logf = np.log(th) - np.log(smt)
        slope = s * _numer(s) / (smt * th)  # d log f / d log s, in (-2, -1)
        step = (logf - logr) / slope
        step = np.clip(step, -2.0, 2.0)
        s = s * np.exp(-step)
        if np.max(np.abs(step)) < 1e-12:
            break
    return s


def _times_for_nu(d: np.ndarray, nu: float, c: float, s0=None):
    """Leg times for sqrt((kappa4 + lambda)/kappa1) = nu; also d t/d log nu."""
    if c == 0.0:
        t = d / nu
        return t, -t, None
    s = _solve_s(2.0 * c * nu / d, s0)
    slope = s * _numer(s) / (_s_minus_tanh(s) * np.tanh(s))
    t = 2.0 * c * s
    return t, t / slope, s


def optimal_motion_times(d_m, budget_s: float, motion, rtol: float = 1e-12) -> MotionTimes:
    """Exact optimal motion times of sum_e E_M(d_e, t_e) s.t. sum_e t_e <= budget_s (6.11), (6.22).

    kappa3 = 0 reduces (2.17) to kappa1 d^2/t + kappa2 d + kappa4 t.

    Parameters
    ----------
    d_m : array_like, shape (N,)
        Leg lengths, m (finite, >= 0).
    budget_s : float
        T_mo = T_tot (1 - m rho/(B R)), s (finite; > 0 when a leg has d > 0).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.
    rtol : float, default 1e-12
        Relative tolerance of the multiplier search.

    Returns
    -------
    MotionTimes
        Times (s), energies (J), λ*, status.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0; ``d_m`` not finite or negative; ``budget_s`` not finite, or <= 0 with
        a moving leg.
    """
    k1, k2, k3, k4 = _kappas(motion)
    d = np.asarray(d_m, dtype=float).reshape(-1)
    if np.any(~np.isfinite(d)) or np.any(d < 0):
        raise ValueError("d_m must be finite and >= 0")
    if not math.isfinite(budget_s):
        raise ValueError(f"budget_s must be finite, got {budget_s!r}")
    moving = d > 0
    times = np.zeros_like(d)
    if not np.any(moving):
        return MotionTimes(times, np.zeros_like(d), 0.0, 0.0, False, float(budget_s), "optimal", 0.0)
    if budget_s <= 0:
        raise ValueError(f"budget_s must be > 0 when some leg has d > 0 (infeasible), got {budget_s!r}")
    dm = d[moving]
    c = math.sqrt(k3 / k1)
    nu0 = math.sqrt(k4 / k1)
    t, dt, s = _times_for_nu(dm, nu0, c)
    active = bool(t.sum() > budget_s)
    nu = nu0
    if active:
        # Newton on w = log nu for F(w) = log(sum t) - log(budget), with a bracket [lo, hi]
        w_lo = math.log(nu0)
        w_hi = None
        w = w_lo
        for _ in range(200):
            total = t.sum()
            F = math.log(total) - math.log(budget_s)
            if F > 0:
                w_lo = w
            else:
                w_hi = w
            if abs(F) < 1e-15:
                break
            dF = dt.sum() / total  # in [-1, -1/2]
            w_new = w - F / dF
            if w_hi is not None and not (w_lo < w_new < w_hi):
                w_new = 0.5 * (w_lo + w_hi)
            elif w_hi is None and w_new <= w_lo:
                w_new = w_lo + 1.0
            if abs(w_new - w) < 1e-16 * max(1.0, abs(w)):
                break
            w = w_new
            t, dt, s = _times_for_nu(dm, math.exp(w), c, s)
        nu = math.exp(w)
        # exact budget: rescale the tiny residual onto the largest leg share
        t = t * (budget_s / t.sum()) if t.sum() > budget_s else t
    times[moving] = t
    lam = k1 * nu * nu - k4 if active else 0.0
    energy = energy_accel_j(d, times, motion)
    # KKT residual: stationarity -dE/dt = lambda on moving legs, and the budget
    g1 = g1_denominator(t, c)
    gp = np.tanh(t / (2 * c)) ** 2 if c > 0 else np.ones_like(t)
    grad = k1 * dm * dm * gp / (g1 * g1) - k4
    scale = max(k4, lam, 1e-300)
    resid = float(np.max(np.abs(grad - lam)) / scale)
    if active:
        resid = max(resid, abs(t.sum() - budget_s) / budget_s)
    else:
        resid = max(resid, max(0.0, t.sum() - budget_s) / budget_s)
    status = "optimal" if resid < 1e-6 else "not converged"
    return MotionTimes(times, energy, float(energy.sum()), float(lam), active, float(budget_s), status, resid)


def upper_bound_times(d_m, budget_s: float, motion) -> tuple[np.ndarray, float]:
    """Optimal times and value of (6.8) (the bound E_M,upper of (6.7)) in closed form (proof of Lemma 25).

    Parameters
    ----------
    d_m : array_like, shape (N,)
        Leg lengths, m.
    budget_s : float
        T_mo, s (> 2 sqrt(kappa3/kappa1) N).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.

    Returns
    -------
    times : numpy.ndarray, shape (N,)
        Times, s.
    value : numpy.ndarray
        Optimal value (6.9) or (6.10), J.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0; ``budget_s`` <= 2 sqrt(kappa3/kappa1) N.
    """
    k1, k2, k3, k4 = _kappas(motion)
    d = np.asarray(d_m, dtype=float).reshape(-1)
    n = d.shape[0]
    c2 = 2.0 * math.sqrt(k3 / k1)
    if budget_s <= c2 * n:
        raise ValueError(f"budget_s must exceed 2 sqrt(kappa3/kappa1) N = {c2 * n!r} (Lemma 25), got {budget_s!r}")
    d_tot = float(d.sum())
    free = math.sqrt(k1 / k4) * d_tot + c2 * n
    if budget_s >= free:
        times = math.sqrt(k1 / k4) * d + c2
    else:
        times = d * (budget_s - c2 * n) / d_tot + c2
    return times, lemma25_optimal_value_j(d_tot, n, budget_s, motion)


def lemma25_optimal_value_j(d_tot_m, n_stops: int, budget_s: float, motion) -> np.ndarray:
    """Optimal value of (6.8) as a function of the tour length d_tot: (6.9) or (6.10) (Lemma 25).

    Parameters
    ----------
    d_tot_m : array_like
        Tour length, m.
    n_stops : int
        N.
    budget_s : float
        T_mo, s (> 2 sqrt(kappa3/kappa1) N).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.

    Returns
    -------
    numpy.ndarray
        Value, J.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0; ``budget_s`` <= 2 sqrt(kappa3/kappa1) N.
    """
    k1, k2, k3, k4 = _kappas(motion)
    d_tot = np.asarray(d_tot_m, dtype=float)
    c2 = 2.0 * math.sqrt(k3 / k1)
    if budget_s <= c2 * n_stops:
        raise ValueError(f"budget_s must exceed 2 sqrt(kappa3/kappa1) N = {c2 * n_stops!r}, got {budget_s!r}")
    free = math.sqrt(k1 / k4) * d_tot + c2 * n_stops
    v69 = (2.0 * math.sqrt(k1 * k4) + k2) * d_tot + 2.0 * k4 * math.sqrt(k3 / k1) * n_stops
    v610 = k1 * d_tot**2 / (budget_s - c2 * n_stops) + k2 * d_tot + k4 * budget_s
    return np.where(budget_s >= free, v69, v610)


def generic_motion_times(d_m, budget_s: float, motion, max_iter: int = 500) -> MotionTimes:
    """The motion-time problem of (6.11)/(6.22) handed to a general-purpose NLP solver (SLSQP).

    The same convex problem as :func:`optimal_motion_times` (sum_e E_M(d_e, t_e) of (2.17) s.t.
    sum_e t_e <= budget_s), solved the straightforward way a MATLAB ``fmincon`` run would solve it:
    sequential quadratic programming with finite-difference gradients from equal-share times. It
    serves as the "same formulation" reference of the run-time claim.

    Parameters
    ----------
    d_m : array_like, shape (N,)
        Leg lengths, m (finite, >= 0).
    budget_s : float
        T_mo = T_tot (1 - m rho/(B R)), s (finite; > 0 when a leg has d > 0).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.
    max_iter : int, default 500
        SLSQP iteration limit.

    Returns
    -------
    MotionTimes
        ``status`` is the solver's own verdict ("optimal" only when SLSQP reports success);
        ``kkt_residual`` is measured as in :func:`optimal_motion_times`.

    Raises
    ------
    ValueError
        ``motion`` not a MotionParams, a κ not finite and >= 0, κ1 or κ4 = 0; ``d_m`` not finite or negative; ``budget_s`` not finite and > 0 with a
        moving leg.
    """
    from scipy.optimize import minimize

    k1, k2, k3, k4 = _kappas(motion)
    d = np.asarray(d_m, dtype=float).reshape(-1)
    if np.any(~np.isfinite(d)) or np.any(d < 0):
        raise ValueError("d_m must be finite and >= 0")
    moving = d > 0
    times = np.zeros_like(d)
    if not np.any(moving):
        return MotionTimes(times, np.zeros_like(d), 0.0, 0.0, False, float(budget_s), "optimal", 0.0)
    if not (math.isfinite(budget_s) and budget_s > 0):
        raise ValueError(f"budget_s must be finite and > 0 when some leg has d > 0, got {budget_s!r}")
    dm = d[moving]
    scale = float(np.sum(energy_accel_j(dm, np.full(dm.size, budget_s / dm.size), motion))) or 1.0
    t0 = np.minimum(dm * math.sqrt(k1 / k4), budget_s * dm / dm.sum())  # feasible start
    lo = 1e-9 * budget_s

    def f(t):
        return float(np.sum(energy_accel_j(dm, np.maximum(t, lo), motion))) / scale

    res = minimize(f, t0, method="SLSQP", bounds=[(lo, budget_s)] * dm.size,
                   constraints=[{"type": "ineq", "fun": lambda t: (budget_s - t.sum()) / budget_s}],
                   options={"maxiter": int(max_iter), "ftol": 1e-12})
    t = np.clip(np.asarray(res.x, dtype=float), lo, budget_s)
    if t.sum() > budget_s:
        t = t * (budget_s / t.sum())
    times[moving] = t
    energy = energy_accel_j(d, times, motion)
    c = math.sqrt(k3 / k1)
    g1 = g1_denominator(t, c)
    gp = np.tanh(t / (2 * c)) ** 2 if c > 0 else np.ones_like(t)
    grad = k1 * dm * dm * gp / (g1 * g1) - k4  # -dE/dt per leg
    active = bool(t.sum() >= budget_s * (1 - 1e-6))
    lam = float(np.median(grad)) if active else 0.0
    resid = float(np.max(np.abs(grad - max(lam, 0.0))) / max(k4, abs(lam), 1e-300))
    status = "optimal" if res.success else "not converged"
    return MotionTimes(times, energy, float(energy.sum()), max(lam, 0.0), active, float(budget_s), status, resid)


def solve_motion_times(d_m, budget_s: float, motion, solver: str = "exact") -> MotionTimes:
    """Dispatch the motion-time problem of (6.11)/(6.22) to one of :data:`MOTION_SOLVERS`.

    Parameters
    ----------
    d_m : array_like, shape (N,)
        Leg lengths, m (finite, >= 0).
    budget_s : float
        T_mo = T_tot (1 - m rho/(B R)), s (finite; > 0 when a leg has d > 0).
    motion : MotionParams
        κ1 (> 0), κ2, κ3, κ4 (> 0) of (2.17), each finite and >= 0.
    solver : {"exact", "generic"}, default "exact"
        :func:`optimal_motion_times` or :func:`generic_motion_times`.

    Returns
    -------
    MotionTimes
        The solver's result.

    Raises
    ------
    ValueError
        ``solver`` unknown, or the checks of the chosen solver.
    """
    if solver == "exact":
        return optimal_motion_times(d_m, budget_s, motion)
    if solver == "generic":
        return generic_motion_times(d_m, budget_s, motion)
    raise ValueError(f"motion_solver must be one of {MOTION_SOLVERS}, got {solver!r}")
