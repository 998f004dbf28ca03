"""Communication–motion co-optimization along a fixed trajectory (ch. 4.1).

The trajectory is split into N_SH sub-trajectories T_i of length d_i with predicted
channel quality E{1/Υ_i} (W, (2.13)). Problem (4.2) chooses, per sub-trajectory, the
spectral efficiency R_i (bits/s/Hz), the motion time t_mo,i and the stop time t_st,i:

    minimise  Σ_i (2^{R_i} - 1)/K · E{1/Υ_i} · (t_mo,i + t_st,i) + κ1 d_i²/t_mo,i + κ4 t_mo,i
    s.t.      Σ_i t_mo,i + t_st,i <= T_tot,   Σ_i R_i (t_mo,i + t_st,i) = Q_tot/B,
              R_i >= 0, t_st,i >= 0, t_mo,i >= d_i/v_max.                          (4.2)

With b_i = R_i T_i (bits/Hz sent along T_i) and T_i = t_mo,i + t_st,i, the communication
term T_i (2^{b_i/T_i} - 1) is the perspective of 2^b - 1 (an exponential cone), so (4.2)
is convex in (b, T, t_mo) and is solved exactly with cvxpy/Clarabel. The same change of
variables makes (4.1) (with a separate transmit time t_tr,i <= T_i) convex as well, which
is how Lemma 12 is checked numerically.

Also here: the two baselines of 4.3 (no planning; separate optimisation = constant speed
D/T_tot with water-filled rates), the closed forms of Lemma 16 (heavy load) and the
property checks of Theorem 2, Corollaries 1–2 and Lemmas 14–17 on a solution.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import cvxpy as cp
import numpy as np

from ..comm import k_coefficient
from ..motion import MotionParams

__all__ = [
    "FixedPathProblem",
    "FixedPathSolution",
    "solve_coopt",
    "solve_coopt_general",
    "no_planning",
    "separate_optimization",
    "water_filling_rates",
    "solution_from_times",
    "heavy_load_threshold",
    "heavy_load_solution",
    "LN2",
    "build_42", "finish_42", "solve_cvxpy",
]

LN2 = math.log(2.0)


def _vec(x, name: str, *, positive: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of numbers, got {x!r}") from exc
    if a.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a!r}")
    if positive and np.any(a <= 0):
        raise ValueError(f"{name} must be > 0, got {a!r}")
    return a


@dataclasses.dataclass(frozen=True)
class FixedPathProblem:
    """An instance of (4.1)/(4.2).

    Parameters
    ----------
    d_m : array_like, shape (N,)
        Sub-trajectory lengths d_i, m (finite, > 0).
    einv_w : array_like, shape (N,)
        Predicted E{1/Υ_i}, W (finite, > 0), see (2.13).
    q_bits_per_hz : float
        Q_tot/B, bits/Hz (finite, > 0).
    t_tot_s : float
        Time budget T_tot, s (finite, > 0); must be >= D/v_max (otherwise (4.1) is infeasible).
    motion : MotionParams
        Motion model (2.22): kappa1 (W s²/m²), kappa2 (W s/m), kappa4 (W), v_max (m/s);
        v_max finite when kappa1 = 0.
    p_b_th : float, default 1e-6
        Target BER (K = -1.5/ln(5 p_b,th), (2.7)), in (0, 0.2).

    Attributes
    ----------
    The parameters (arrays as float (N,) arrays); ``n``, ``length_m`` (D, m), ``k`` (K of
    (2.7)), ``t_mo_min_s`` (d_i/v_max, s), ``v_motion_opt`` (√(κ4/κ1), m/s).

    Raises
    ------
    ValueError
        ``d_m``/``einv_w`` not numbers, empty, non-finite or <= 0, or of different lengths;
        ``q_bits_per_hz`` or ``t_tot_s`` not finite and > 0; ``motion`` not a MotionParams;
        κ1 = 0 with v_max = inf; T_tot < D/v_max (footnote 2 of ch. 4); ``p_b_th`` outside
        (0, 0.2).
    """

    d_m: np.ndarray
    einv_w: np.ndarray
    q_bits_per_hz: float
    t_tot_s: float
    motion: MotionParams
    p_b_th: float = 1e-6

    def __post_init__(self) -> None:
        d = _vec(self.d_m, "d_m", positive=True)
        e = _vec(self.einv_w, "einv_w", positive=True)
        if d.shape != e.shape:
            raise ValueError(f"d_m has {d.size} sub-trajectories but einv_w has {e.size}")
        q = float(self.q_bits_per_hz)
        if not (math.isfinite(q) and q > 0):
            raise ValueError(f"q_bits_per_hz (Q_tot/B) must be finite and > 0, got {self.q_bits_per_hz!r}")
        t = float(self.t_tot_s)
        if not (math.isfinite(t) and t > 0):
            raise ValueError(f"t_tot_s must be finite and > 0, got {self.t_tot_s!r}")
        if not isinstance(self.motion, MotionParams):
            raise ValueError(f"motion must be a commaware.motion.MotionParams, got {type(self.motion).__name__}")
        if self.motion.kappa1 == 0 and math.isinf(self.motion.v_max):
            raise ValueError("motion.v_max must be finite when motion.kappa1 = 0 (else the speed is unbounded)")
        t_min = float(d.sum()) / self.motion.v_max
        if t < t_min * (1.0 - 1e-12):
            raise ValueError(
                f"t_tot_s = {t} is below D/v_max = {t_min} s: (4.1) is infeasible (footnote 2 of ch. 4)"
            )
        k_coefficient(self.p_b_th)  # validates p_b_th
        object.__setattr__(self, "d_m", d)
        object.__setattr__(self, "einv_w", e)
        object.__setattr__(self, "q_bits_per_hz", q)
        object.__setattr__(self, "t_tot_s", t)
        object.__setattr__(self, "p_b_th", float(self.p_b_th))

    @property
    def n(self) -> int:
        return int(self.d_m.size)

    @property
    def length_m(self) -> float:
        """D = Σ d_i, m."""
        return float(self.d_m.sum())

    @property
    def k(self) -> float:
        """K = -1.5/ln(5 p_b,th)."""
        return float(k_coefficient(self.p_b_th))

    @property
    def t_mo_min_s(self) -> np.ndarray:
        """d_i/v_max (0 when v_max = inf)."""
        return self.d_m / self.motion.v_max

    @property
    def v_motion_opt(self) -> float:
        """√(κ4/κ1), the speed minimising the motion energy (2.24) (inf when κ1 = 0)."""
        k1, k4 = self.motion.kappa1, self.motion.kappa4
        return math.inf if k1 == 0 else math.sqrt(k4 / k1)

    def replace(self, **changes: Any) -> "FixedPathProblem":
        return dataclasses.replace(self, **changes)


@dataclasses.dataclass(frozen=True)
class FixedPathSolution:
    """A strategy along the trajectory and its (predicted) energies.

    Parameters
    ----------
    rate : numpy.ndarray, shape (N,)
        R_i, bits/s/Hz.
    t_mo_s, t_st_s : numpy.ndarray, shape (N,)
        Motion and stop times, s.
    t_tr_s : numpy.ndarray, shape (N,)
        Transmit time, s (= t_mo + t_st for (4.2) and the baselines).
    speed_mps : numpy.ndarray, shape (N,)
        d_i/t_mo,i, m/s.
    bits_per_hz : numpy.ndarray, shape (N,)
        R_i t_tr,i, bits/Hz.
    e_comm_j : numpy.ndarray, shape (N,)
        (2^{R_i}-1)/K E{1/Υ_i} t_tr,i (average communication energy (2.9)), J.
    e_motion_j : numpy.ndarray, shape (N,)
        κ1 d_i²/t_mo,i + κ4 t_mo,i + κ2 d_i ((2.22)), J.
    objective_j : float
        J_SH of (4.2) (without the constant κ2 D), J.
    status : str
        "optimal", or the solver's word; "closed form" for the baselines; for the KKT solver
        "optimal" only when its certificate ``kkt_residual`` is below :data:`KKT_TOL`.
    method : str
        The method that produced it.
    solve_time_s : float, default 0
        Solver wall time, s.
    kkt_residual : float, optional
        KKT solver only: max of the relative duality gap and the relative primal
        infeasibilities (bits, time budget, t_mo >= d/v_max); None for the other methods.

    Raises
    ------
    None
        No validation (a plain record); build it with :func:`solution_from_times`, which checks shapes.
    """

    rate: np.ndarray
    t_mo_s: np.ndarray
    t_st_s: np.ndarray
    t_tr_s: np.ndarray
    speed_mps: np.ndarray
    bits_per_hz: np.ndarray
    e_comm_j: np.ndarray
    e_motion_j: np.ndarray
    objective_j: float
    status: str
    method: str
    solve_time_s: float = 0.0
    kkt_residual: float | None = None

    @property
    def total_energy_j(self) -> float:
        """Σ E_C,i + Σ E_M,i (including the constant κ2 D), J."""
        return float(self.e_comm_j.sum() + self.e_motion_j.sum())

    @property
    def time_s(self) -> np.ndarray:
        """t_mo,i + t_st,i, s."""
        return self.t_mo_s + self.t_st_s

    @property
    def optimal(self) -> bool:
        return self.status in ("optimal", "closed form")

    def as_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["total_energy_j"] = self.total_energy_j
        return out


def _energies(problem: FixedPathProblem, rate, t_mo, t_tr):
    k = problem.k
    m = problem.motion
    e_comm = np.expm1(rate * LN2) / k * problem.einv_w * t_tr
    e_mot = m.kappa1 * problem.d_m**2 / t_mo + m.kappa4 * t_mo + m.kappa2 * problem.d_m
    return e_comm, e_mot


def solution_from_times(
    problem: FixedPathProblem,
    rate,
    t_mo_s,
    t_st_s,
    *,
    status: str = "closed form",
    method: str = "given",
    t_tr_s=None,
    solve_time_s: float = 0.0,
) -> FixedPathSolution:
    """Wrap a strategy (R_i, t_mo,i, t_st,i[, t_tr,i]) with its energies under ``problem``'s E{1/Υ_i}.

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).
    rate : array_like, shape (N,)
        R_i, bits/s/Hz.
    t_mo_s : array_like, shape (N,)
        Motion times, s (> 0).
    t_st_s : array_like, shape (N,)
        Stop times, s.
    status : str, default "closed form"
        Recorded status.
    method : str, default "given"
        Recorded method name.
    t_tr_s : array_like, shape (N,), optional
        Transmit times, s (default t_mo + t_st).
    solve_time_s : float, default 0
        Recorded solver time, s.

    Returns
    -------
    FixedPathSolution
        With speeds (m/s), bits (bits/Hz), energies (2.9) and (2.22) (J) and J_SH (J).

    Raises
    ------
    ValueError
        An array not of N entries (or not convertible to float); a t_mo,i <= 0.
    """
    rate = np.asarray(rate, dtype=float).reshape(-1)
    t_mo = np.asarray(t_mo_s, dtype=float).reshape(-1)
    t_st = np.asarray(t_st_s, dtype=float).reshape(-1)
    t_tr = t_mo + t_st if t_tr_s is None else np.asarray(t_tr_s, dtype=float).reshape(-1)
    for name, a in (("rate", rate), ("t_mo_s", t_mo), ("t_st_s", t_st), ("t_tr_s", t_tr)):
        if a.shape != (problem.n,):
            raise ValueError(f"{name} must have {problem.n} entries, got shape {a.shape}")
    if np.any(t_mo <= 0):
        raise ValueError("t_mo_s must be > 0 for every sub-trajectory")
    e_comm, e_mot = _energies(problem, rate, t_mo, t_tr)
    obj = float(e_comm.sum() + (e_mot - problem.motion.kappa2 * problem.d_m).sum())
    return FixedPathSolution(
        rate=rate,
        t_mo_s=t_mo,
        t_st_s=t_st,
        t_tr_s=t_tr,
        speed_mps=problem.d_m / t_mo,
        bits_per_hz=rate * t_tr,
        e_comm_j=e_comm,
        e_motion_j=e_mot,
        objective_j=obj,
        status=status,
        method=method,
        solve_time_s=float(solve_time_s),
    )


# --------------------------------------------------------------------------- (4.2)
def _scale(problem: FixedPathProblem) -> float:
    """A typical energy of the instance (J), used to normalise the objective for the solver."""
    m = problem.motion
    v = problem.length_m / problem.t_tot_s
    e_mot = m.kappa1 * problem.length_m * v + m.kappa4 * problem.t_tot_s
    e_com = float(np.mean(problem.einv_w)) / problem.k * problem.t_tot_s
    return max(e_mot, e_com, 1e-12)


def _status(prob: cp.Problem, error: str | None = None) -> str:
    if error is not None:
        return f"solver_error: {error}"
    return "optimal" if prob.status == cp.OPTIMAL else str(prob.status)


def build_42(problem: FixedPathProblem, prefix_rows=None, prefix_caps=None):
    """cvxpy form of (4.2) (and of (4.12) when prefix constraints A b <= c are given).

    Variables are scaled for the solver: times in units of t_s = T_tot/N, bits in units of
    b_s = (Q_tot/B)/N, energies in units of :func:`_scale`. The returned handles (b, T, t_mo, t_s, b_s) are scaled;
    :func:`finish_42` undoes the scaling.
    """
    n = problem.n
    s = _scale(problem)
    ts = problem.t_tot_s / n
    bs = problem.q_bits_per_hz / n
    m = problem.motion
    b = cp.Variable(n, nonneg=True, name="b")  # R_i T_i / b_s
    T = cp.Variable(n, name="T")  # (t_mo + t_st) / t_s
    t_mo = cp.Variable(n, name="t_mo")  # t_mo / t_s
    u = cp.Variable(n, name="u")  # >= T 2^{b b_s/(T t_s)}
    terms = [(problem.einv_w / problem.k * ts / s) @ (u - T)]
    if m.kappa1 > 0:
        terms.append((m.kappa1 * problem.d_m**2 / (ts * s)) @ cp.inv_pos(t_mo))
    if m.kappa4 > 0:
        terms.append((m.kappa4 * ts / s) * cp.sum(t_mo))
    cons = [
        cp.constraints.ExpCone((LN2 * bs / ts) * b, T, u),
        t_mo >= problem.t_mo_min_s / ts,
        T >= t_mo,
        cp.sum(T) <= problem.t_tot_s / ts,
        cp.sum(b) == problem.q_bits_per_hz / bs,
    ]
    if m.kappa1 == 0:
        cons.append(t_mo >= 0)
    if prefix_rows is not None and len(prefix_caps):
        cons.append(prefix_rows @ b <= np.asarray(prefix_caps, dtype=float) / bs)
    prob = cp.Problem(cp.Minimize(cp.sum(terms)), cons)
    return prob, (b, T, t_mo, ts, bs)


#: Clarabel tolerances used by default: tighter than Clarabel's 1e-8 defaults, because the
#: objective of (4.2) is very flat in some directions (the split of t_mo/t_st at the stop
#: sub-trajectory, stops at non-transmitting sub-trajectories under light load), and the
#: properties of Theorem 2 are about the exact optimum.
CLARABEL_OPTS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


def solve_cvxpy(prob: cp.Problem, solver: str, tol: float | None = None, verbose: bool = False
           ) -> tuple[float, str | None]:
    """Solve; a solver failure is returned as an error string (reported in the status).

    ``tol`` overrides the Clarabel gap/feasibility tolerances of :data:`CLARABEL_OPTS`;
    ``verbose``: cvxpy's and the solver's log on the console.
    """
    t0 = time.perf_counter()
    error = None
    opts = dict(CLARABEL_OPTS) if solver.upper() == "CLARABEL" else {}
    if tol is not None and opts:
        opts = {k: float(tol) for k in opts}
    try:
        prob.solve(solver=solver, verbose=bool(verbose), **opts)
    except cp.error.SolverError as exc:
        error = str(exc)
    return time.perf_counter() - t0, error


def finish_42(problem, prob, handles, elapsed, error, method) -> FixedPathSolution:
    b, T, t_mo, ts, bs = handles
    status = _status(prob, error)
    if error is not None or b.value is None:
        nan = np.full(problem.n, np.nan)
        return FixedPathSolution(nan, nan, nan, nan, nan, nan, nan, nan, math.nan, status, method, elapsed)
    bv = np.maximum(np.asarray(b.value) * bs, 0.0)
    tm = np.maximum(np.asarray(t_mo.value) * ts, problem.t_mo_min_s)
    Tv = np.maximum(np.asarray(T.value) * ts, tm)
    st = Tv - tm
    st[st < 1e-9 * problem.t_tot_s] = 0.0
    rate = bv / (tm + st)
    return solution_from_times(problem, rate, tm, st, status=status, method=method, solve_time_s=elapsed)


def solve_coopt(problem: FixedPathProblem, *, solver: str = "CLARABEL", tol: float | None = None,
                verbose: bool = False) -> FixedPathSolution:
    """Solve (4.2) exactly (exponential-cone program; Lemma 12: same optimum as (4.1)).

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).
    solver : str, default "CLARABEL"
        cvxpy solver name.
    tol : float, optional
        Clarabel gap/feasibility tolerance (default 1e-10, see :data:`CLARABEL_OPTS`; very
        large heavy-load instances may need 1e-8, or use :func:`solve_coopt_kkt`).
    verbose : bool, default False
        The solver's log on the console.

    Returns
    -------
    FixedPathSolution
        Rates (bits/s/Hz), motion/stop times (s), speeds (m/s), energies (J) and the solver
        ``status`` (values are whatever the solver returned, or NaN, when not optimal).

    Raises
    ------
    AttributeError
        ``problem`` not a FixedPathProblem (not checked). A solver failure (including an
        unknown or uninstalled ``solver``) does not raise: it is reported in ``status`` and
        the values are NaN.
    """
    prob, handles = build_42(problem)
    elapsed, error = solve_cvxpy(prob, solver, tol, verbose)
    return finish_42(problem, prob, handles, elapsed, error, "co-optimization (4.2)")


def solve_coopt_general(problem: FixedPathProblem, *, solver: str = "CLARABEL", tol: float | None = None,
                        verbose: bool = False) -> FixedPathSolution:
    """Solve (4.1) — separate transmit times t_tr,i <= t_mo,i + t_st,i — exactly.

    With b_i = R̃_i t̃_tr,i the communication term t̃_tr (2^{b/t̃_tr} - 1) is again an
    exponential-cone perspective, so (4.1) is convex in (b, t_tr, t_mo, t_st). Lemma 12
    says its optimum equals that of (4.2).

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).
    solver : str, default "CLARABEL"
        cvxpy solver name.
    tol : float, optional
        Clarabel tolerance (default 1e-10, :data:`CLARABEL_OPTS`).
    verbose : bool, default False
        The solver's log on the console.

    Returns
    -------
    FixedPathSolution
        Method "(4.1)", with its own ``t_tr_s`` (s).

    Raises
    ------
    AttributeError
        ``problem`` not a FixedPathProblem (not checked). A solver failure (including an
        unknown or uninstalled ``solver``) does not raise: it is reported in ``status`` and
        the values are NaN.
    """
    n = problem.n
    s = _scale(problem)
    m = problem.motion
    b = cp.Variable(n, nonneg=True)
    t_tr = cp.Variable(n, nonneg=True)
    t_mo = cp.Variable(n)
    t_st = cp.Variable(n, nonneg=True)
    u = cp.Variable(n)
    obj = (problem.einv_w / problem.k / s) @ (u - t_tr) + (m.kappa4 / s) * cp.sum(t_mo)
    if m.kappa1 > 0:
        obj = obj + (m.kappa1 * problem.d_m**2 / s) @ cp.inv_pos(t_mo)
    cons = [
        cp.constraints.ExpCone(LN2 * b, t_tr, u),
        t_mo >= problem.t_mo_min_s,
        t_mo >= 0,
        t_tr <= t_mo + t_st,
        cp.sum(t_mo + t_st) <= problem.t_tot_s,
        cp.sum(b) == problem.q_bits_per_hz,
    ]
    prob = cp.Problem(cp.Minimize(obj), cons)
    elapsed, error = solve_cvxpy(prob, solver, tol, verbose)
    status = _status(prob, error)
    if error is not None or b.value is None:
        nan = np.full(n, np.nan)
        return FixedPathSolution(nan, nan, nan, nan, nan, nan, nan, nan, math.nan, status, "(4.1)", elapsed)
    tr = np.maximum(np.asarray(t_tr.value), 0.0)
    bv = np.maximum(np.asarray(b.value), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(tr > 1e-12, bv / tr, 0.0)
    tm = np.maximum(np.asarray(t_mo.value), problem.t_mo_min_s)
    st = np.maximum(np.asarray(t_st.value), 0.0)
    return solution_from_times(problem, rate, tm, st, status=status, method="(4.1)", t_tr_s=tr, solve_time_s=elapsed)


# ---------------------------------------------------------------------- baselines (4.3)
def water_filling_rates(einv_w, times_s, q_bits_per_hz) -> np.ndarray:
    """Optimal rates for fixed times: min Σ (2^{R_i}-1) E_i T_i s.t. Σ R_i T_i = Q, R >= 0.

    KKT (first line of (4.3)): R_i = max(0, log2(μ/E_i)) with the water level μ fixed by
    Σ R_i T_i = Q; solved exactly over the active sets (sorted E_i).

    Parameters
    ----------
    einv_w : array_like, shape (N,)
        E{1/Υ_i}, W (finite, > 0).
    times_s : array_like, shape (N,)
        Times T_i, s (finite, > 0).
    q_bits_per_hz : float
        Q = Q_tot/B, bits/Hz (finite, >= 0).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Rates R_i, bits/s/Hz (all 0 when Q = 0).

    Raises
    ------
    ValueError
        ``einv_w`` or ``times_s`` not numbers, empty, non-finite or <= 0, or of different
        lengths; ``q_bits_per_hz`` not finite or negative.
    """
    e = _vec(einv_w, "einv_w", positive=True)
    t = _vec(times_s, "times_s", positive=True)
    if e.shape != t.shape:
        raise ValueError(f"einv_w has {e.size} entries but times_s has {t.size}")
    q = float(q_bits_per_hz)
    if not (math.isfinite(q) and q >= 0):
        raise ValueError(f"q_bits_per_hz must be finite and >= 0, got {q_bits_per_hz!r}")
    if q == 0:
        return np.zeros_like(e)
    order = np.argsort(e, kind="stable")
    le = np.log2(e[order])
    ts = t[order]
    cum_t = np.cumsum(ts)
    cum_tl = np.cumsum(ts * le)
    log_mu = (q + cum_tl) / cum_t  # water level if the k+1 best sub-trajectories are active
    # active set k: log_mu_k > le[k] (k-th active) and (k == n-1 or log_mu_k <= le[k+1])
    nxt = np.append(le[1:], np.inf)
    ok = (log_mu > le) & (log_mu <= nxt)
    k = int(np.flatnonzero(ok)[0]) if ok.any() else len(e) - 1
    rates_sorted = np.maximum(log_mu[k] - le, 0.0)
    rates_sorted[k + 1 :] = 0.0
    rates = np.empty_like(e)
    rates[order] = rates_sorted
    return rates


def no_planning(problem: FixedPathProblem) -> FixedPathSolution:
    """Baseline 1 of 4.3: constant speed D/T_tot and constant rate Q_tot/(B T_tot).

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).

    Returns
    -------
    FixedPathSolution
        Method "no planning", status "closed form".

    Raises
    ------
    None
        Not for a valid ``problem`` (the shapes and times are consistent by construction).
    """
    v = problem.length_m / problem.t_tot_s
    t_mo = problem.d_m / v
    rate = np.full(problem.n, problem.q_bits_per_hz / problem.t_tot_s)
    return solution_from_times(problem, rate, t_mo, np.zeros(problem.n), method="no planning")


def separate_optimization(problem: FixedPathProblem) -> FixedPathSolution:
    """Baseline 2 of 4.3: constant speed D/T_tot, rates water-filled for the predicted channel.

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).

    Returns
    -------
    FixedPathSolution
        Method "separate optimization", status "closed form" (rates by
        :func:`water_filling_rates`).

    Raises
    ------
    None
        Not for a valid ``problem`` (the checks of :func:`water_filling_rates` hold by construction).
    """
    v = problem.length_m / problem.t_tot_s
    t_mo = problem.d_m / v
    rate = water_filling_rates(problem.einv_w, t_mo, problem.q_bits_per_hz)
    return solution_from_times(problem, rate, t_mo, np.zeros(problem.n), method="separate optimization")


# ------------------------------------------------------------------ Lemma 16 (heavy load)
def heavy_load_threshold(problem: FixedPathProblem) -> float:
    """The bound of Lemma 16 on Q_tot/(B T_tot): max{log2(E_worst/E_best), η/B} (4.4).

    Terms of η whose argument is not positive impose no condition (they are -inf).
    Meaningful when v_max > √(κ4/κ1) (the lemma's condition; not checked here).

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).

    Returns
    -------
    float
        The threshold, bits/s/Hz.

    Raises
    ------
    None
        Computed for any valid ``problem``.
    """
    e = problem.einv_w
    kb = int(np.argmin(e))
    eb = e[kb]
    m = problem.motion
    gap = np.log2(e) - np.log2(eb)
    with np.errstate(divide="ignore", invalid="ignore"):
        num = problem.k * m.kappa1 * m.v_max**2 - eb + e
        den = gap * eb * LN2
        arg = np.where((den > 0) & (num > 0), num / np.where(den > 0, den, 1.0), np.nan)
        eta = np.where(np.isfinite(arg), np.log2(arg), -np.inf)
    eta[kb] = -np.inf
    eta_max = float(np.max(eta)) if eta.size else -math.inf
    return max(float(gap.max()), eta_max)


def heavy_load_solution(problem: FixedPathProblem) -> dict[str, Any]:
    """Closed form of Lemma 16: v_i = v_max (i != k_best), v_best and t_st,best.

    Parameters
    ----------
    problem : FixedPathProblem
        The (4.1)/(4.2) instance (validated at construction).

    Returns
    -------
    dict
        ``k_best`` (int, index of the best E{1/Υ_i}), ``speed_mps`` (N,) m/s, ``t_st_s`` (N,) s,
        ``t_best_s`` (= t_mo + t_st at k_best, s) and ``applies`` (bool: v_max > √(κ4/κ1) and
        Q_tot/(B T_tot) above :func:`heavy_load_threshold`).

    Raises
    ------
    None
        Computed for any valid ``problem`` (check ``applies`` before using the result).
    """
    e = problem.einv_w
    kb = int(np.argmin(e))
    m = problem.motion
    v_opt = problem.v_motion_opt
    others = problem.length_m - problem.d_m[kb]
    rest = problem.t_tot_s - others / m.v_max
    v = np.full(problem.n, m.v_max)
    v[kb] = max(v_opt, problem.d_m[kb] / rest) if rest > 0 else m.v_max
    t_st = np.zeros(problem.n)
    t_st[kb] = max(rest - problem.d_m[kb] / v_opt, 0.0) if math.isfinite(v_opt) and v_opt > 0 else 0.0
    applies = bool(
        m.v_max > v_opt
        and problem.q_bits_per_hz / problem.t_tot_s > heavy_load_threshold(problem)
    )
    return {"k_best": kb, "speed_mps": v, "t_st_s": t_st, "t_best_s": float(rest), "applies": applies}
