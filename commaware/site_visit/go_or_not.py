"""The "To Go or Not to Go" problem (ch. 5.1): problem (5.1), its Theorem-4 reduction,
the sufficient conditions of Theorem 5 and Lemma 22.

A route T is discretised into n_T sub-routes T_i of length d_i with predicted
``E{1/Upsilon_i}``; the robot starts at the first point of T_1 and may move to the first
point of any T_i and stop there ("final sub-route"). Motion uses the linear model (2.25):
``E_M = kappa2 d + kappa4 t_mo`` (written kappa1 d + kappa2 t_mo in (5.1)), i.e.
``kappa_M d`` at full speed (2.26). All indices in this module are 0-based (sub-route
T_1 is index 0).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .ncomm import j_ncomm, rate_coefficients, validate_rates

__all__ = [
    "LinearMotion",
    "CommSetup",
    "FinalRouteProblem",
    "FinalRouteSolution",
    "acceptable_indices",
    "ber_k",
    "greedy_comm",
    "solve_final_route",
    "solve_final_route_milp",
    "cost_stay",
    "theorem5_stay",
    "theorem5_move",
    "m_eq_ch",
    "lemma22_move_closer",
    "lemma22_threshold",
    "varpi",
    "solve_pyomo",
]

#: (ln 10 / 10)^2 / 2: E{1/Upsilon} = exp(varpi sigma_dB^2) / Upsilon_bar (2.13)
varpi = (math.log(10.0) / 10.0) ** 2 / 2.0


def ber_k(p_b_th: float) -> float:
    """K = -1.5 / ln(5 p_b,th) of (2.7).

    Parameters
    ----------
    p_b_th : float
        Target BER, in (0, 0.2).

    Returns
    -------
    float
        K, dimensionless, > 0.

    Raises
    ------
    ValueError
        ``p_b_th`` outside (0, 0.2).
    """
    if not 0 < p_b_th < 0.2:
        raise ValueError(f"p_b_th: target BER must be in (0, 0.2), got {p_b_th}")
    return -1.5 / math.log(5.0 * p_b_th)


@dataclasses.dataclass(frozen=True)
class LinearMotion:
    """Linear motion power (2.25) P_M = kappa2 v + kappa4 for v <= v_max.

    (5.1) and (5.26) write these coefficients as kappa1, kappa2.

    Parameters
    ----------
    kappa2 : float
        κ2, W s/m (finite, >= 0).
    kappa4 : float
        κ4, W (finite, >= 0).
    v_max : float
        Speed, m/s (finite, > 0).

    Attributes
    ----------
    kappa_m : float
        κ_M = κ2 + κ4/v_max (2.26), J/m.

    Raises
    ------
    ValueError
        κ2 or κ4 negative, NaN or infinite; v_max not finite and > 0.
    """

    kappa2: float
    kappa4: float
    v_max: float

    def __post_init__(self) -> None:
        for name in ("kappa2", "kappa4"):
            if not (getattr(self, name) >= 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name}: must be a finite non-negative motion coefficient")
        if not (self.v_max > 0 and math.isfinite(self.v_max)):
            raise ValueError("v_max: must be a positive finite speed (m/s)")

    @property
    def kappa_m(self) -> float:
        """kappa_M = kappa2 + kappa4 / v_max (2.26), J/m."""
        return self.kappa2 + self.kappa4 / self.v_max


@dataclasses.dataclass(frozen=True)
class CommSetup:
    """Rate set R (bits/s/Hz, R^0 = 0) and the BER constant K of (2.7).

    Parameters
    ----------
    rates : sequence of float
        R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz (stored as a tuple of floats).
    k : float
        K of (2.7) (finite, > 0; e.g. :func:`ber_k`).

    Attributes
    ----------
    r : numpy.ndarray
        The rates as an array, bits/s/Hz.
    c : numpy.ndarray
        2^{R^l} - 1 for l = 0..n_r.

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing; ``k`` not finite and > 0.
    """

    rates: tuple
    k: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "rates", tuple(float(x) for x in validate_rates(self.rates)))
        if not (self.k > 0 and math.isfinite(self.k)):
            raise ValueError("k: the BER constant K must be positive")

    @property
    def r(self) -> np.ndarray:
        return np.asarray(self.rates)

    @property
    def c(self) -> np.ndarray:
        """2^{R^l} - 1 for l = 0..n_r."""
        return np.exp2(self.r) - 1.0


@dataclasses.dataclass(frozen=True)
class FinalRouteProblem:
    """Data of (5.1).

    Parameters
    ----------
    d_m : array_like, shape (n,)
        Sub-route lengths d_i, m (finite, > 0).
    einv : array_like, shape (n,)
        Predicted E{1/Υ_i} (2.13), W (finite, > 0).
    q_tot_norm : float
        Demand Q_tot/B, bits/Hz (> 0).
    t_tot_s : float
        Time budget, s (> 0).
    comm : CommSetup
        Rate set and K.
    motion : LinearMotion
        Motion model (2.25).

    Raises
    ------
    ValueError
        ``d_m``/``einv`` empty or of different lengths, or not finite and > 0; ``q_tot_norm``
        or ``t_tot_s`` not > 0.
    """

    d_m: np.ndarray
    einv: np.ndarray
    q_tot_norm: float
    t_tot_s: float
    comm: CommSetup
    motion: LinearMotion

    def __post_init__(self) -> None:
        d = np.asarray(self.d_m, dtype=float).reshape(-1)
        e = np.asarray(self.einv, dtype=float).reshape(-1)
        if d.size == 0 or d.size != e.size:
            raise ValueError(f"d_m/einv: need equal non-zero lengths, got {d.size} and {e.size}")
        if np.any(d <= 0) or not np.all(np.isfinite(d)):
            raise ValueError("d_m: sub-route lengths must be positive and finite")
        if np.any(e <= 0) or not np.all(np.isfinite(e)):
            raise ValueError("einv: E{1/Upsilon} must be positive and finite")
        if not self.q_tot_norm > 0:
            raise ValueError("q_tot_norm: Q_tot/B must be > 0")
        if not self.t_tot_s > 0:
            raise ValueError("t_tot_s: the time budget must be > 0")
        object.__setattr__(self, "d_m", d)
        object.__setattr__(self, "einv", e)

    @property
    def n(self) -> int:
        return int(self.d_m.size)


@dataclasses.dataclass(frozen=True)
class FinalRouteSolution:
    """Solution of (5.1).

    Parameters
    ----------
    final_index : int
        i*, the final sub-route (0-based).
    energy_j, comm_energy_j, motion_energy_j : float
        Total, communication and motion energies, J.
    t_tr : numpy.ndarray, shape (n, n_r + 1)
        Transmission time per sub-route and rate, s (column 0 unused: idle).
    t_mo, t_st : numpy.ndarray, shape (n,)
        Motion and stop times, s.
    status : str
        Solver status.
    gap : float
        Relative MIP gap (0 for the exact enumeration).
    solve_time_s : float
        Wall time, s.
    method : str
        The method that produced it.

    Raises
    ------
    None
        No validation (a plain record).
    """

    final_index: int
    energy_j: float
    comm_energy_j: float
    motion_energy_j: float
    t_tr: np.ndarray
    t_mo: np.ndarray
    t_st: np.ndarray
    status: str
    gap: float
    solve_time_s: float
    method: str

    @property
    def moved(self) -> bool:
        return self.final_index > 0

    def avg_rate(self, rates) -> np.ndarray:
        """Average spectral efficiency per sub-route (Theorem 4.4), NaN where not reached."""
        r = np.asarray(rates, dtype=float)
        span = self.t_mo + self.t_st
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(span > 1e-12, (self.t_tr @ r) / np.where(span > 1e-12, span, 1.0), np.nan)


def acceptable_indices(einv) -> np.ndarray:
    """N_acpt(T) of 5.1.1 (0-based): the prefix minima of E{1/Υ}.

    Index 0 and every index whose E{1/Υ} is strictly smaller than that of all sub-routes
    before it.

    Parameters
    ----------
    einv : array_like, shape (n,)
        E{1/Υ_i} along the route, W.

    Returns
    -------
    numpy.ndarray of int
        The acceptable indices, increasing, starting with 0.

    Raises
    ------
    ValueError
        ``einv`` empty (or not convertible to floats).
    """
    e = np.asarray(einv, dtype=float).reshape(-1)
    if e.size == 0:
        raise ValueError("einv: empty route")
    prev = np.minimum.accumulate(e)
    mask = np.ones(e.size, dtype=bool)
    mask[1:] = e[1:] < prev[:-1]
    return np.flatnonzero(mask)


def greedy_comm(einv_over_k, durations_s, q_norm: float, rates, cost_only: bool = False
                ) -> tuple[float, np.ndarray | None]:
    """Exact minimum of sum_i einv_i/K * J(q_i, tau_i) s.t. sum_i q_i = q (fixed durations).

    The objective is separable, convex and piecewise linear (Lemma 20: J = max_l a_l q - b_l T),
    so filling the pieces (i, l) of capacity tau_i (R^{l+1} - R^l) in order of increasing
    marginal cost einv_i a_l / K is optimal.

    Parameters
    ----------
    einv_over_k : array_like, shape (n,)
        E{1/Υ_i}/K per stretch, W.
    durations_s : array_like, shape (n,)
        Duration τ_i of each stretch, s.
    q_norm : float
        Demand Q/B, bits/Hz (<= 0: nothing to send).
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.
    cost_only : bool, default False
        Skip the time split.

    Returns
    -------
    cost : float
        Minimum energy, J; ``inf`` if the demand does not fit in the durations.
    t_tr : numpy.ndarray, shape (n, n_r + 1), or None
        Transmission times per stretch and rate, s (None with ``cost_only``).

    Raises
    ------
    ValueError
        ``einv_over_k`` and ``durations_s`` of different lengths (numpy broadcasting). The
        rate set is not validated here.
    """
    r = np.asarray(rates, dtype=float)
    w = np.asarray(einv_over_k, dtype=float).reshape(-1)
    tau = np.asarray(durations_s, dtype=float).reshape(-1)
    dr = np.diff(r)
    a = np.diff(np.exp2(r)) / dr
    n, nr = w.size, r.size - 1
    if q_norm <= 0:
        return 0.0, (None if cost_only else np.zeros((n, nr + 1)))
    if q_norm > r[-1] * tau.sum() * (1 + 1e-12):
        return math.inf, (None if cost_only else np.zeros((n, nr + 1)))
    marg = (w[:, None] * a[None, :]).ravel()
    cap = (tau[:, None] * dr[None, :]).ravel()
    order = np.argsort(marg, kind="stable")  # ties: lower rate piece first (a_l increasing)
    cum = np.cumsum(cap[order])
    k = int(np.searchsorted(cum, q_norm, side="left"))
    fill = np.zeros(marg.size)
    fill[order[:k]] = cap[order[:k]]
    if k < order.size:
        fill[order[k]] = q_norm - (cum[k - 1] if k > 0 else 0.0)
    cost = float(fill @ marg)
    if cost_only:
        return cost, None
    # per sub-route bits -> Lemma 20 time split (5.3)-(5.4)
    q_i = fill.reshape(n, nr).sum(axis=1)
    t_tr = np.zeros((n, nr + 1))
    pos = tau > 0
    x = np.where(pos, q_i / np.where(pos, tau, 1.0), 0.0)
    l = np.clip(np.searchsorted(r, x, side="right") - 1, 0, nr - 1)
    rows = np.flatnonzero(q_i > 0)
    lo, hi = r[l[rows]], r[l[rows] + 1]
    t_tr[rows, l[rows]] = (hi * tau[rows] - q_i[rows]) / (hi - lo)
    t_tr[rows, l[rows] + 1] = (q_i[rows] - lo * tau[rows]) / (hi - lo)
    t_tr[:, 0] = 0.0
    return cost, np.clip(t_tr, 0.0, None)


def _assemble(p: FinalRouteProblem, final: int, t_tr, t_st, status, gap, elapsed, method):
    v = p.motion.v_max
    t_mo = np.zeros(p.n)
    t_mo[:final] = p.d_m[:final] / v
    comm = float(np.sum(t_tr @ p.comm.c * p.einv) / p.comm.k)
    motion = float(p.motion.kappa2 * p.d_m[:final].sum() + p.motion.kappa4 * t_mo.sum())
    return FinalRouteSolution(int(final), comm + motion, comm, motion, np.asarray(t_tr, float), t_mo,
                              np.asarray(t_st, float), status, float(gap), float(elapsed), method)


def solve_final_route(p: FinalRouteProblem) -> FinalRouteSolution:
    """Exact solution of (5.1) by the Theorem-4 reduction.

    Enumerate the final sub-route over N_acpt (Thm 4.1), move at v_max (Thm 4.2), stop only
    there (Thm 4.3), and solve the remaining convex piecewise-linear allocation exactly with
    :func:`greedy_comm`.

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.

    Returns
    -------
    FinalRouteSolution
        Status "optimal", method "theorem4_enumeration".

    Raises
    ------
    ValueError
        The demand cannot be sent within ``t_tot_s`` at the highest rate from any acceptable
        sub-route.
    """
    t0 = time.perf_counter()
    v = p.motion.v_max
    best = None
    for i in acceptable_indices(p.einv):
        t_move = p.d_m[:i].sum() / v
        if t_move > p.t_tot_s:
            break
        dur = np.append(p.d_m[:i] / v, p.t_tot_s - t_move)
        cost, t_tr = greedy_comm(p.einv[: i + 1] / p.comm.k, dur, p.q_tot_norm, p.comm.rates)
        total = cost + p.motion.kappa_m * p.d_m[:i].sum()
        if best is None or total < best[0] - 1e-12 * max(1.0, abs(total)):
            best = (total, i, t_tr)
    if best is None or not math.isfinite(best[0]):
        raise ValueError("q_tot_norm: the demand cannot be sent within t_tot_s at the highest rate")
    _, i, t_tr_i = best
    t_tr = np.zeros((p.n, len(p.comm.rates)))
    t_tr[: i + 1] = t_tr_i
    t_st = np.zeros(p.n)
    t_st[i] = p.t_tot_s - p.d_m[:i].sum() / v
    return _assemble(p, i, t_tr, t_st, "optimal", 0.0, time.perf_counter() - t0, "theorem4_enumeration")


def solve_final_route_milp(p: FinalRouteProblem, reduced: bool = False, solver: str = "appsi_highs",
                           mip_rel_gap: float = 1e-6, time_limit_s: float = 120.0,
                           verbose: bool = False) -> FinalRouteSolution:
    """(5.1) as a Pyomo MILP solved by HiGHS.

    ``reduced=False``: the full (5.1), constraints 1-9, with variables t_tr,i,l, t_mo,i,
    t_st,i, y_i for every sub-route. ``reduced=True``: the form Theorem 4 allows — binaries
    and stop times only on N_acpt, t_mo fixed at d_i/v_max, transmission only up to the
    last acceptable index (n_r N_last + 2|N_acpt| variables).

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.
    reduced : bool, default False
        Solve the Theorem-4 reduced form.
    solver : {"appsi_highs", "highs"}, default "appsi_highs"
        Pyomo interface to HiGHS.
    mip_rel_gap : float, default 1e-6
        Relative MIP gap at which HiGHS stops.
    time_limit_s : float, default 120
        HiGHS time limit, s.
    verbose : bool, default False
        HiGHS' log on the console.

    Returns
    -------
    FinalRouteSolution
        Method "milp_5.1_full" or "milp_5.1_reduced"; ``status`` and ``gap`` from HiGHS.

    Raises
    ------
    ValueError
        ``solver`` not "appsi_highs"/"highs".
    RuntimeError
        ("appsi_highs") HiGHS found no feasible solution.
    """
    import pyomo.environ as pe

    t0 = time.perf_counter()
    n, T, v = p.n, p.t_tot_s, p.motion.v_max
    r, c = p.comm.r, p.comm.c
    L = range(1, r.size)
    w = p.einv / p.comm.k
    m = pe.ConcreteModel()
    if not reduced:
        I = range(n)
        m.t = pe.Var(I, L, within=pe.NonNegativeReals)
        m.tmo = pe.Var(range(n - 1), within=pe.NonNegativeReals)
        m.tst = pe.Var(I, within=pe.NonNegativeReals)
        m.y = pe.Var(I, within=pe.Binary)
        m.obj = pe.Objective(expr=sum(w[i] * c[l] * m.t[i, l] for i in I for l in L)
                             + sum(p.motion.kappa2 * p.d_m[i] * m.y[i + 1] + p.motion.kappa4 * m.tmo[i]
                                   for i in range(n - 1)))
        m.c1 = pe.Constraint(expr=sum(m.tmo[i] for i in range(n - 1)) + sum(m.tst[i] for i in I) <= T)
        m.c2 = pe.Constraint(expr=sum(r[l] * m.t[i, l] for i in I for l in L) >= p.q_tot_norm)
        m.c3 = pe.Constraint(range(n - 1), rule=lambda m, i: sum(m.t[i, l] for l in L) <= m.tmo[i] + m.tst[i])
        m.c4 = pe.Constraint(expr=sum(m.t[n - 1, l] for l in L) <= m.tst[n - 1])
        m.c5 = pe.Constraint(I, rule=lambda m, i: m.tst[i] <= T * m.y[i])
        m.c7a = pe.Constraint(range(n - 1), rule=lambda m, i: m.tmo[i] <= T * m.y[i + 1])
        m.c7b = pe.Constraint(range(n - 1), rule=lambda m, i: m.tmo[i] >= p.d_m[i] / v * m.y[i + 1])
        m.c8 = pe.Constraint(range(n - 1), rule=lambda m, i: m.y[i] >= m.y[i + 1])
        # the robot starts on T_1 (y_1 = 1 is implied by c8 whenever it moves; fixing it is w.l.o.g.)
        m.y[0].fix(1)
    else:
        N = [int(k) for k in acceptable_indices(p.einv)]
        last = N[-1]
        I = range(last + 1)
        K = range(len(N))
        m.t = pe.Var(I, L, within=pe.NonNegativeReals)
        m.tst = pe.Var(K, within=pe.NonNegativeReals)
        m.y = pe.Var(K, within=pe.Binary)
        seg = [0.0] + [float(p.d_m[N[k - 1]:N[k]].sum()) for k in range(1, len(N))]
        m.obj = pe.Objective(expr=sum(w[i] * c[l] * m.t[i, l] for i in I for l in L)
                             + sum(p.motion.kappa_m * seg[k] * m.y[k] for k in K if k > 0))
        m.c1 = pe.Constraint(expr=sum(seg[k] / v * m.y[k] for k in K if k > 0) + sum(m.tst[k] for k in K) <= T)
        m.c2 = pe.Constraint(expr=sum(r[l] * m.t[i, l] for i in I for l in L) >= p.q_tot_norm)
        # sub-routes strictly between N_{k-1} and N_k: only motion time, when T_{N_k} is reached
        pairs = [(k, h) for k in range(1, len(N)) for h in range(N[k - 1] + 1, N[k])]
        m.c8 = pe.Constraint(pairs, rule=lambda m, k, h: sum(m.t[h, l] for l in L) <= p.d_m[h] / v * m.y[k])
        m.c9 = pe.Constraint(range(len(N) - 1), rule=lambda m, k: sum(m.t[N[k], l] for l in L)
                             <= p.d_m[N[k]] / v * m.y[k + 1] + m.tst[k])
        m.c10 = pe.Constraint(expr=sum(m.t[last, l] for l in L) <= m.tst[len(N) - 1])
        m.c11 = pe.Constraint(range(len(N) - 1), rule=lambda m, k: m.y[k] >= m.y[k + 1])
        m.c12 = pe.Constraint(K, rule=lambda m, k: m.tst[k] <= T * m.y[k])
        m.y[0].fix(1)
    status, gap = solve_pyomo(m, solver, mip_rel_gap, time_limit_s, verbose)
    y = np.array([round(pe.value(m.y[k])) for k in m.y])
    final_pos = int(np.flatnonzero(y > 0.5)[-1])
    t_tr = np.zeros((n, r.size))
    for (i, l) in m.t:
        t_tr[i, l] = max(pe.value(m.t[i, l]), 0.0)
    t_st = np.zeros(n)
    if reduced:
        for k in m.tst:
            t_st[N[k]] = pe.value(m.tst[k])
        final = N[final_pos]
    else:
        for i in m.tst:
            t_st[i] = pe.value(m.tst[i])
        final = final_pos
    sol = _assemble(p, final, t_tr, t_st, status, gap, time.perf_counter() - t0,
                    "milp_5.1_reduced" if reduced else "milp_5.1_full")
    if not reduced:  # report the solver's own motion times (may exceed d/v only by slack)
        t_mo = np.zeros(n)
        for i in m.tmo:
            t_mo[i] = pe.value(m.tmo[i])
        sol = dataclasses.replace(sol, t_mo=t_mo, energy_j=float(pe.value(m.obj)),
                                  motion_energy_j=float(pe.value(m.obj)) - sol.comm_energy_j)
    return sol


def solve_pyomo(model, solver: str, mip_rel_gap: float, time_limit_s: float,
                 verbose: bool = False) -> tuple[str, float]:
    """Solve a Pyomo model with HiGHS; return (termination status, relative MIP gap). ``verbose``: HiGHS'
    log on the console (off by default)."""
    import pyomo.environ as pe

    if solver == "appsi_highs":
        from pyomo.contrib.appsi.solvers import Highs

        opt = Highs()
        opt.config.load_solution = False
        opt.config.time_limit = time_limit_s
        opt.config.mip_gap = mip_rel_gap
        opt.config.stream_solver = bool(verbose)
        opt.highs_options = {"threads": 1, "output_flag": bool(verbose)}
        res = opt.solve(model)
        status = str(res.termination_condition).split(".")[-1]
        if res.best_feasible_objective is None:
            raise RuntimeError(f"HiGHS found no feasible solution (status {status})")
        res.solution_loader.load_vars()
        bf, bb = res.best_feasible_objective, res.best_objective_bound
        gap = abs(bf - bb) / max(abs(bf), 1e-12) if bb is not None and math.isfinite(bb) else math.inf
    elif solver == "highs":
        opt = pe.SolverFactory("highs")
        res = opt.solve(model, load_solutions=True, tee=bool(verbose),
                        options={"mip_rel_gap": mip_rel_gap, "time_limit": time_limit_s, "threads": 1})
        status = str(res.solver.termination_condition)
        lb, ub = res.problem.lower_bound, res.problem.upper_bound
        gap = abs(ub - lb) / max(abs(ub), 1e-12) if lb is not None and ub is not None else math.inf
    else:
        raise ValueError(f"solver: expected 'appsi_highs' or 'highs', got {solver!r}")
    return status, float(max(gap, 0.0))


def cost_stay(p: FinalRouteProblem) -> float:
    """Energy of sending everything at the initial position: E{1/Υ_1} J*(Q, T) / K.

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.

    Returns
    -------
    float
        Energy, J (inf if Q/B > R^{n_r} T).

    Raises
    ------
    None
        Inputs are validated by :class:`FinalRouteProblem`.
    """
    return float(p.einv[0] * j_ncomm(p.q_tot_norm, p.t_tot_s, p.comm.rates) / p.comm.k)


def theorem5_stay(p: FinalRouteProblem) -> bool:
    """Sufficient condition (5.21) of Theorem 5.1 for staying at the initial position.

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.

    Returns
    -------
    bool
        True if (5.21) holds (or no sub-route is better than the first, Theorem 4.1).

    Raises
    ------
    None
        Inputs are validated by :class:`FinalRouteProblem`.
    """
    n_acpt = acceptable_indices(p.einv)
    if n_acpt.size < 2:
        return True  # no better sub-route anywhere (Theorem 4.1): staying is optimal
    return bool(cost_stay(p) <= p.motion.kappa_m * p.d_m[: n_acpt[1]].sum())


def m_eq_ch(p: FinalRouteProblem, j: int, k: int) -> float:
    """M_eq,ch(T_{N_j}, T_{N_k}) of (5.23).

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.
    j, k : int
        0-based positions in N_acpt.

    Returns
    -------
    float
        M_eq,ch, W (a difference of E{1/Υ} values).

    Raises
    ------
    IndexError
        ``j`` or ``k`` not a position in N_acpt.
    """
    n_acpt = acceptable_indices(p.einv)
    nj, nk = int(n_acpt[j]), int(n_acpt[k])
    e = p.einv
    frac = p.d_m[:nj] / (p.t_tot_s * p.motion.v_max)
    return float((e[nk] - e[nj]) + np.sum((e[nj] - e[:nj]) * frac))


def theorem5_move(p: FinalRouteProblem) -> np.ndarray:
    """Theorem 5.2: the positions j (>= 1) in N_acpt for which (5.22) holds for every k < j.

    I.e. the robot should move at least to T_{N_j}.

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.

    Returns
    -------
    numpy.ndarray of int
        The 0-based positions j in N_acpt (possibly empty).

    Raises
    ------
    None
        Inputs are validated by :class:`FinalRouteProblem`.
    """
    n_acpt = acceptable_indices(p.einv)
    jn = float(j_ncomm(p.q_tot_norm, p.t_tot_s, p.comm.rates))
    out = []
    for j in range(1, n_acpt.size):
        ok = True
        for k in range(j):
            motion = p.motion.kappa_m * p.d_m[n_acpt[k]:n_acpt[j]].sum()
            if not motion <= m_eq_ch(p, j, k) * jn / p.comm.k:
                ok = False
                break
        if ok:
            out.append(j)
    return np.asarray(out, dtype=int)


def lemma22_threshold(p: FinalRouteProblem, j: int) -> float:
    """Right-hand side of (5.24) written with the predicted channel.

    (e_j - e_{j+1}) η_1 / d_j with η_1 = (1/K)(1 - sum_{i<=j} d_i/(T v)) J*(Q, T).

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.
    j : int
        0-based sub-route index, in [0, n - 2].

    Returns
    -------
    float
        The threshold on κ_M, J/m.

    Raises
    ------
    ValueError
        ``j`` outside [0, n - 2].
    """
    if not 0 <= j < p.n - 1:
        raise ValueError(f"j: must be in [0, {p.n - 2}]")
    eta1 = (1.0 - p.d_m[: j + 1].sum() / (p.t_tot_s * p.motion.v_max)) \
        * float(j_ncomm(p.q_tot_norm, p.t_tot_s, p.comm.rates)) / p.comm.k
    return float((p.einv[j] - p.einv[j + 1]) * eta1 / p.d_m[j])


def lemma22_move_closer(p: FinalRouteProblem, j: int) -> bool:
    """Lemma 22: with the fixed average-rate strategy, moving from T_j to T_{j+1} pays iff κ_M < (5.24).

    On the path-loss-only channel of 5.1.3 (β -> 0, route towards the station),
    e_j - e_{j+1} = ((sum_{i>=j} d_i)^n_PL - (sum_{i>j} d_i)^n_PL) exp(ϖ χ²)/α_PL, which is
    exactly (5.24); see :func:`pathloss_einv`.

    Parameters
    ----------
    p : FinalRouteProblem
        The (5.1) instance.
    j : int
        0-based sub-route index, in [0, n - 2].

    Returns
    -------
    bool
        Whether κ_M < :func:`lemma22_threshold`.

    Raises
    ------
    ValueError
        ``j`` outside [0, n - 2].
    """
    return bool(p.motion.kappa_m < lemma22_threshold(p, j))


def pathloss_einv(dist_m, alpha_pl_db: float, n_pl: float, chi2_db: float) -> np.ndarray:
    """E{1/Υ} = exp(ϖ χ²) ||q - q_b||^n_PL / α_PL for the uncorrelated channel (2.4)-(2.5), (2.13).

    Parameters
    ----------
    dist_m : array_like
        Distances to the station, m (> 0).
    alpha_pl_db : float
        α_PL,dB, dB re 1/W.
    n_pl : float
        Path-loss exponent n_PL.
    chi2_db : float
        χ² = ξ² + ρ², dB².

    Returns
    -------
    numpy.ndarray
        E{1/Υ}, W, shape of ``dist_m``.

    Raises
    ------
    ValueError
        A distance <= 0.
    """
    d = np.asarray(dist_m, dtype=float)
    if np.any(d <= 0):
        raise ValueError("dist_m: distances to the station must be > 0")
    return np.exp(varpi * chi2_db) * d ** n_pl / 10 ** (alpha_pl_db / 10.0)


__all__.append("pathloss_einv")
