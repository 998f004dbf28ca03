"""(4.2) solved through its KKT conditions (4.3), with a certificate (duality gap, feasibility).

Exact up to floating point; cross-checks and polishes the conic solution of
:func:`commaware.fixed_path.coopt.solve_coopt`. A result is labelled "optimal" only when its
certificate :func:`kkt_residual` is below :data:`KKT_TOL` (issue 12: every solver call surfaces
its status).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .coopt import LN2, FixedPathProblem, FixedPathSolution, solution_from_times

__all__ = ["KKT_TOL", "kkt_residual", "solve_coopt_kkt", "kkt_primal", "bisect_increasing"]


# ------------------------------------------------------------- (4.2) through its KKT (4.3)
def bisect_increasing(f, lo: float, hi: float, n_iter: int = 200) -> float:
    """Root of an increasing function f on [lo, hi] (f(lo) <= 0 <= f(hi)) by bisection."""
    for _ in range(n_iter):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def kkt_primal(problem: FixedPathProblem, lam: float):
    """Primal point minimising the Lagrangian of (4.2) for multiplier λ (rate constraint), with
    ν (time budget) chosen so that the time budget holds (stop only at k_best, Theorem 2)."""
    e = problem.einv_w
    k = problem.k
    m = problem.motion
    d = problem.d_m
    t_min = problem.t_mo_min_s
    # per-second communication term of the Lagrangian, minimised over R >= 0 (first line of (4.3))
    rate = np.maximum(np.log2(np.maximum(lam * k / (e * LN2), 1e-300)), 0.0)
    g = e / k * np.expm1(rate * LN2) - lam * rate  # <= 0
    kb = int(np.argmin(e))
    nu0 = max(-float(g.min()), 0.0)

    def t_mo(nu: float) -> np.ndarray:
        a = m.kappa4 + nu + g
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(a > 0, d * np.sqrt(m.kappa1 / np.where(a > 0, a, 1.0)), np.inf)
        if m.kappa1 == 0:
            t = np.zeros_like(d)
        return np.maximum(t, t_min)

    tm = t_mo(nu0)
    t_st = np.zeros_like(d)
    nu = nu0
    if tm.sum() <= problem.t_tot_s:
        t_st[kb] = problem.t_tot_s - tm.sum()  # ν = -g_best: the slack is a stop at k_best
    else:
        hi = max(1.0, nu0)
        while t_mo(nu0 + hi).sum() > problem.t_tot_s * (1 + 1e-13) and hi < 1e300:
            hi *= 2.0
        dnu = bisect_increasing(lambda x: problem.t_tot_s - t_mo(nu0 + x).sum(), 0.0, hi)
        nu = nu0 + dnu
        tm = t_mo(nu)
        tm *= min(1.0, problem.t_tot_s / tm.sum())  # remove the bisection residue
        tm = np.maximum(tm, t_min)
    return rate, tm, t_st, nu, g


#: A KKT solution is labelled "optimal" when its certificate (:func:`kkt_residual`) is below this.
KKT_TOL = 1e-6


def kkt_residual(problem: FixedPathProblem, sol: "FixedPathSolution", lam: float, nu: float, g) -> dict[str, float]:
    """Certificate of a KKT point of (4.2): relative duality gap and primal infeasibilities.

    The Lagrangian of (4.2) with multipliers λ (bits, Σ R_i T_i = Q_tot/B) and ν >= 0 (time,
    Σ T_i <= T_tot) separates (first line of (4.3)): with g_i = min_R (2^R − 1)E_i/K − λR, the
    dual function is d(λ, ν) = λ Q_tot/B − ν T_tot + Σ_i min_{t >= d_i/v_max} [κ1 d_i²/t +
    (κ4 + ν + g_i) t], finite only if ν + g_i >= 0 for every i (t_st,i >= 0). Weak duality gives
    J(primal) >= d(λ, ν), so ``gap = (J − d)/|J|`` bounds the suboptimality of a feasible point.
    """
    m = problem.motion
    d = problem.d_m
    g = np.asarray(g, dtype=float)
    a = m.kappa4 + nu + g
    if np.any(nu + g < -1e-12 * max(1.0, abs(nu))) or nu < 0:
        dual = -math.inf
    else:
        t_min = problem.t_mo_min_s
        if m.kappa1 > 0:
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(a > 0, d * np.sqrt(m.kappa1 / np.where(a > 0, a, 1.0)), np.inf)
            t = np.maximum(t, t_min)
            h = np.where(np.isfinite(t), m.kappa1 * d**2 / t + np.maximum(a, 0.0) * t, 0.0)
        else:
            h = np.maximum(a, 0.0) * t_min
        dual = float(lam * problem.q_bits_per_hz - nu * problem.t_tot_s + h.sum())
    obj = float(sol.objective_j)
    scale = max(abs(obj), 1e-12)
    gap = (obj - dual) / scale if math.isfinite(dual) else math.inf
    sent = float(np.sum(sol.rate * sol.time_s))
    bits = abs(sent - problem.q_bits_per_hz) / problem.q_bits_per_hz
    time_over = max(float(sol.time_s.sum()) - problem.t_tot_s, 0.0) / problem.t_tot_s
    t_low = float(np.max(np.maximum(problem.t_mo_min_s - sol.t_mo_s, 0.0) / np.maximum(sol.t_mo_s, 1e-300)))
    neg = float(max(0.0, -float(np.min(sol.rate)), -float(np.min(sol.t_st_s)) / problem.t_tot_s))
    return {"duality_gap": float(gap), "bits": float(bits), "time": float(time_over), "t_mo_min": t_low,
            "negative": neg, "max": float(max(abs(gap), bits, time_over, t_low, neg))}


def solve_coopt_kkt(problem: FixedPathProblem) -> FixedPathSolution:
    """Solve (4.2) through its KKT conditions (4.3): bisection on λ, inner bisection on ν.

    For a multiplier λ of the rate constraint the Lagrangian separates over sub-trajectories:
    R_i = max(0, log2(λK/(ln2 E{1/Υ_i}))), t_mo,i = max(d_i √(κ1/(κ4 + ν + g_i)), d_i/v_max)
    with g_i = (2^{R_i}-1)E_i/K - λ R_i, and ν >= -min_i g_i fixed by the time budget (a stop
    at k_best absorbs the slack when ν = -g_best, Theorem 2). λ is then set so that Σ R_i T_i =
    Q_tot/B. Exact up to floating point; used to cross-check and to polish the conic solution.

    The result is labelled "optimal" only if its certificate (:func:`kkt_residual`: duality
    gap and primal feasibility) is below :data:`KKT_TOL`, else "inaccurate (KKT residual …)".

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.2) instance.

    Returns
    -------
    FixedPathSolution
        Method "co-optimization (4.2), KKT", with rates (bits/s/Hz), times (s), energies (J),
        ``status`` and ``kkt_residual``.

    Raises
    ------
    ValueError
        The rate multiplier λ could not be bracketed (the cross-check of
        :func:`solve_coopt_checked` catches it and keeps the conic solution).
    """
    t0 = time.perf_counter()
    e = problem.einv_w
    lam_lo = float(e.min()) * LN2 / problem.k  # below this nothing is sent

    def bits(lam: float) -> float:
        r, tm, st, _, _ = kkt_primal(problem, lam)
        return float(np.sum(r * (tm + st)))

    hi = lam_lo * 2.0
    while bits(hi) < problem.q_bits_per_hz:
        hi *= 2.0
        if hi > 1e300:
            raise ValueError("solve_coopt_kkt: could not bracket the rate multiplier λ")
    lg = bisect_increasing(lambda x: bits(math.exp(x)) - problem.q_bits_per_hz, math.log(lam_lo), math.log(hi), 300)
    lam = math.exp(lg)
    rate, tm, st, nu, g = kkt_primal(problem, lam)
    T = tm + st
    sent = float(np.sum(rate * T))
    if sent > 0:
        rate = rate * (problem.q_bits_per_hz / sent)  # remove the bisection residue (~1e-15)
    sol = solution_from_times(problem, rate, tm, st, method="co-optimization (4.2), KKT")
    res = kkt_residual(problem, sol, lam, nu, g)
    status = "optimal" if res["max"] <= KKT_TOL else f"inaccurate (KKT residual {res['max']:.2e})"
    return dataclasses.replace(sol, status=status, kkt_residual=res["max"], solve_time_s=time.perf_counter() - t0)
