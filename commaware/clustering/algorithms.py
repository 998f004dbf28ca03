"""Algorithms 1, 2 and 3 of ch. 6: curve-based initial clustering, iterative refinement, non-uniform extension.

All three minimise the total cost of (6.3)

    E_tot = E_C,tot(Q, Voronoi cells) + varpi * sum_e E_M(d_e, t_e)

with the communication cost of :mod:`.cost` evaluated on a :class:`~.cost.Demand` (the
density p(x) for planning, or realised sensors), the motion cost (2.17) along the closed tour,
and optimal motion times from :func:`.motion_times.optimal_motion_times` (6.11)/(6.22).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import minimize

from .bounds import n_c_star
from .cost import ClusteringParams, Demand, assign_cells, comm_cost_j
from .motion_times import MotionTimes, g1_denominator, solve_motion_times
from .sfc import sf, sf_inverse
from .tours import curve_tour, tour_legs_m, two_opt

__all__ = [
    "Plan",
    "evaluate_plan",
    "algorithm1",
    "algorithm2",
    "algorithm3",
    "optimal_single_stop",
    "single_stop",
    "SingleStop",
    "no_clustering_plan",
    "visit_all_plan",
    "optimize_stops",
    "TOUR_METHODS",
]

TOUR_METHODS = ("sfc", "sfc_2opt", "keep")


@dataclasses.dataclass(frozen=True)
class Plan:
    """A data-collection plan: stops in visiting order, leg times, and its cost (6.3).

    Parameters
    ----------
    stops_m : numpy.ndarray, shape (N, 2)
        Stops in tour order (leg i goes from stop i to stop i+1, the last leg closes), m.
    times_s : numpy.ndarray, shape (N,)
        Optimal motion time per leg, s.
    comm_j : float
        E_C,tot, J.
    motion_j : float
        E_M,tot (unweighted), J.
    total_j : float
        comm_j + varpi motion_j, J.
    motion : MotionTimes
        The motion-time solution.
    history : tuple, default ()
        Total cost per iteration (Algorithm 2) or per tested N (Algorithm 1).
    info : dict
        Extra diagnostics.

    Attributes
    ----------
    n_stops : int
        N.
    tour_length_m : float
        Length of the closed tour, m.

    Raises
    ------
    None
        No validation (a plain record; build it with :func:`evaluate_plan`).
    """

    stops_m: np.ndarray
    times_s: np.ndarray
    comm_j: float
    motion_j: float
    total_j: float
    motion: MotionTimes
    history: tuple = ()
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def n_stops(self) -> int:
        return int(self.stops_m.shape[0])

    @property
    def tour_length_m(self) -> float:
        return float(tour_legs_m(self.stops_m).sum())


def evaluate_plan(params: ClusteringParams, demand: Demand, stops_m, history=(), info=None,
                  motion_solver: str = "exact") -> Plan:
    """Optimal motion times for the tour through ``stops_m`` (in the given order) and the total cost (6.3).

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    stops_m : array_like, shape (N, 2)
        Stops in tour order, m.
    history : sequence, default ()
        Recorded in the plan.
    info : dict, optional
        Recorded in the plan.
    motion_solver : {"exact", "generic"}, default "exact"
        The motion-time solver of (6.11) (:func:`solve_motion_times`).

    Returns
    -------
    Plan
        The solver's status is ``plan.motion.status``.

    Raises
    ------
    ValueError
        ``params.motion`` with κ1 = 0 or κ4 = 0 (:func:`optimal_motion_times`); ``motion_solver`` unknown; ``stops_m`` not a finite (N, 2) array.
    """
    stops = np.atleast_2d(np.asarray(stops_m, dtype=float))
    legs = tour_legs_m(stops)
    mt = solve_motion_times(legs, params.motion_budget_s, params.motion, motion_solver)
    comm = comm_cost_j(params, demand, stops)
    total = comm + params.varpi * mt.total_j
    return Plan(stops, mt.times_s, comm, mt.total_j, total, mt, tuple(history), dict(info or {}))


def no_clustering_plan(params: ClusteringParams, demand: Demand, stop_m=None) -> Plan:
    """N = 1: one stop (default the centre of W, optimal for uniform sensors on W, (6.4)); no motion.

    For sensors that are not uniform on W (realised sensors, non-uniform p(x)) the centre is not
    optimal: :func:`single_stop` gives q_1* of (6.21), and :func:`algorithm2` refines a single stop too.

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    stop_m : array_like, shape (2,), optional
        The stop, m (default the centre of W).

    Returns
    -------
    Plan
        info {"algorithm": "no clustering"}.

    Raises
    ------
    ValueError
        ``params.motion`` with κ1 = 0 or κ4 = 0; ``stop_m`` not finite.
    """
    q = params.workspace.center_m if stop_m is None else np.asarray(stop_m, dtype=float)
    return evaluate_plan(params, demand, q[None, :], info={"algorithm": "no clustering"})


def algorithm1(
    params: ClusteringParams,
    demand: Demand,
    n_max: int | None = None,
    depth: int = 40,
    motion_solver: str = "exact",
) -> Plan:
    """Algorithm 1 (initial phase): N* equally spaced curve stops phi_i = (2i-1)/(2N), N in 1..N_max.

    For each N the tour is the curve order and the motion times solve (6.11); N = 1 is the
    centre of W (6.4).

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    n_max : int, optional
        N_max (positive integer); default ceil(N_c*) of (6.15).
    depth : int, default 40
        Curve depth (1..52).
    motion_solver : {"exact", "generic"}, default "exact"
        The motion-time solver of (6.11) (:func:`solve_motion_times`).

    Returns
    -------
    Plan
        The best plan; ``history`` holds (N, total_j, comm_j, motion_j) for every N tried;
        ``info['motion_status']`` counts the motion solves by status.

    Raises
    ------
    ValueError
        ``n_max`` not a positive integer; ``depth`` not in 1..52; ``params.motion`` with κ1 = 0 or κ4 = 0 (:func:`optimal_motion_times`); ``motion_solver`` unknown.
    """
    if n_max is None:
        n_max = int(math.ceil(n_c_star(params)))
    if isinstance(n_max, bool) or int(n_max) != n_max or n_max < 1:
        raise ValueError(f"n_max must be a positive integer, got {n_max!r}")
    best = no_clustering_plan(params, demand)
    hist = [(1, best.total_j, best.comm_j, best.motion_j)]
    statuses: dict = {}
    for n in range(2, int(n_max) + 1):
        phi = (2.0 * np.arange(1, n + 1) - 1.0) / (2.0 * n)
        plan = evaluate_plan(params, demand, sf(phi, depth, params.workspace), motion_solver=motion_solver)
        statuses[plan.motion.status] = statuses.get(plan.motion.status, 0) + 1
        hist.append((n, plan.total_j, plan.comm_j, plan.motion_j))
        if plan.total_j < best.total_j:
            best = plan
    info = {"algorithm": "1", "n_max": int(n_max), "n_star": best.n_stops, "motion_status": statuses}
    return dataclasses.replace(best, history=tuple(hist), info=info)


def optimize_stops(
    params: ClusteringParams,
    demand: Demand,
    stops_m: np.ndarray,
    cells: np.ndarray,
    times_s: np.ndarray,
    maxiter: int = 60,
    method: str = "newton",
) -> tuple[np.ndarray, dict]:
    """Step 3 of Algorithm 2: optimal stops for fixed cells, motion times and tour (a convex problem).

    minimise  m c sum_j w_j ||x_j - q_cell(j)||^n + varpi sum_e (kappa1 d_e^2/g1(t_e) + kappa2 d_e)
    over q in W, d_e = ||q_{e+1} - q_e||: convex (norm powers n >= 1 and nondecreasing convex
    functions of norms of affine maps). ``method="newton"``: projected Newton steps with the sparse
    (cyclic block-tridiagonal) Hessian, Levenberg damping when needed and backtracking (descent on a
    convex problem; kappa2 d smoothed by eps = 1e-6 S at d = 0; stops when the relative decrease is
    below 1e-13); ``method="lbfgsb"``: scipy's L-BFGS-B (generic check).
    The result is never worse than the start.

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    stops_m : array_like, shape (N, 2)
        Current stops in tour order, m.
    cells : array_like of int, shape (n,)
        Stop index of each demand point.
    times_s : array_like, shape (N,)
        Motion time per leg, s.
    maxiter : int, default 60
        Iteration limit.
    method : {"newton", "lbfgsb"}, default "newton"
        The solver.

    Returns
    -------
    stops : numpy.ndarray, shape (N, 2)
        The optimised stops, m.
    info : dict
        Solver report (status, ``objective_j`` (J) and the start's, ...).

    Raises
    ------
    ValueError
        ``method`` unknown.
    ZeroDivisionError
        κ1 = 0.
    """
    if method not in ("newton", "lbfgsb"):
        raise ValueError(f"method must be 'newton' or 'lbfgsb', got {method!r}")
    q0 = np.atleast_2d(np.asarray(stops_m, dtype=float))
    n = q0.shape[0]
    x = demand.points_m
    w = demand.weights * params.m_sensors * params.comm_coeff_j
    cells = np.asarray(cells, dtype=int)
    k = params.n_pl
    mo = params.motion
    c = math.sqrt(mo.kappa3 / mo.kappa1)
    g1 = g1_denominator(np.asarray(times_s, dtype=float), c)
    with np.errstate(divide="ignore"):
        a_e = np.where(g1 > 0, mo.kappa1 / np.maximum(g1, 1e-300), 1e12)
    a_e = np.minimum(a_e, 1e12)
    vp = params.varpi
    nxt = np.roll(np.arange(n), -1)
    (xa, xb), (ya, yb) = params.workspace.bounds
    lo = np.array([xa, ya])
    hi = np.array([xb, yb])

    eps = 1e-6 * params.side_m  # smoothing of kappa2 d at d = 0 (changes the objective by < kappa2 eps per leg)

    def fun(q, hess=False, smooth=False):
        diff = q[cells] - x
        r2 = np.einsum("ij,ij->i", diff, diff)
        rk2 = np.where(r2 > 0, r2 ** (0.5 * k - 1.0), 0.0)  # ||.||^(n-2)
        comm = float((w * rk2 * r2).sum())
        gcoef = (w * k) * rk2
        grad = np.zeros((n, 2))
        grad[:, 0] = np.bincount(cells, gcoef * diff[:, 0], minlength=n)
        grad[:, 1] = np.bincount(cells, gcoef * diff[:, 1], minlength=n)
        H = None
        if hess:
            rows, cols, vals = [], [], []
            beta = (w * k * (k - 2.0)) * np.where(r2 > 0, r2 ** (0.5 * k - 2.0), 0.0)
            diag = np.bincount(cells, gcoef, minlength=n)
            hxx = diag + np.bincount(cells, beta * diff[:, 0] ** 2, minlength=n)
            hyy = diag + np.bincount(cells, beta * diff[:, 1] ** 2, minlength=n)
            hxy = np.bincount(cells, beta * diff[:, 0] * diff[:, 1], minlength=n)
            i2 = 2 * np.arange(n)
            rows += [i2, i2 + 1, i2, i2 + 1]
            cols += [i2, i2 + 1, i2 + 1, i2]
            vals += [hxx, hyy, hxy, hxy]
        mot = 0.0
        if n > 1:
            e = q[nxt] - q
            d2 = np.einsum("ij,ij->i", e, e)
            d = np.sqrt(d2 + eps * eps) if smooth else np.sqrt(d2)
            mot = vp * float((a_e * d2).sum()) + vp * mo.kappa2 * float(d.sum())
            inv_d = np.where(d > 0, 1.0 / np.maximum(d, 1e-300), 0.0)
            coef = vp * (2 * a_e + mo.kappa2 * inv_d)
            ge = coef[:, None] * e  # derivative w.r.t. q[nxt]; minus for q
            np.add.at(grad, nxt, ge)
            grad -= ge
            if hess:
                u = e * inv_d[:, None]
                base = vp * (2 * a_e + mo.kappa2 * inv_d)
                tan = vp * mo.kappa2 * inv_d
                exx = base - tan * u[:, 0] ** 2
                eyy = base - tan * u[:, 1] ** 2
                exy = -tan * u[:, 0] * u[:, 1]
                ia = 2 * np.arange(n)
                ib = 2 * nxt
                for (r, cc, sign) in ((ia, ia, 1), (ib, ib, 1), (ia, ib, -1), (ib, ia, -1)):
                    rows += [r, r + 1, r, r + 1]
                    cols += [cc, cc + 1, cc + 1, cc]
                    vals += [sign * exx, sign * eyy, sign * exy, sign * exy]
        if hess:
            from scipy.sparse import coo_matrix

            H = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(2 * n, 2 * n)).tocsc()
        return comm + mot, grad, H

    f0, _, _ = fun(q0)
    if method == "lbfgsb":
        scale = max(abs(f0), 1e-300)

        def sfun(z):
            f, g, _ = fun(z.reshape(n, 2))
            return f / scale, g.ravel() / scale

        res = minimize(sfun, q0.ravel(), jac=True, method="L-BFGS-B", bounds=[(xa, xb), (ya, yb)] * n,
                       options={"maxiter": 500, "ftol": 1e-15, "gtol": 1e-12})
        q1 = res.x.reshape(n, 2)
        f1 = fun(q1)[0]
        info = {"status": "converged" if res.success else "stopped", "message": str(res.message), "nit": int(res.nit)}
    else:
        from scipy.sparse import identity
        from scipy.sparse.linalg import spsolve

        q1 = q0.copy()
        f1 = fun(q1, smooth=True)[0]
        status = "stopped"
        it = 0
        for it in range(1, maxiter + 1):
            f, g, H = fun(q1, hess=True, smooth=True)
            gv = g.ravel()
            scale_h = float(abs(H.diagonal()).max()) or 1.0
            accepted = False
            for damp in (1e-12, 1e-8, 1e-4, 1e-1):
                step = -spsolve(H + damp * scale_h * identity(2 * n, format="csc"), gv).reshape(n, 2)
                if not np.all(np.isfinite(step)) or float(np.sum(step * g)) >= 0:
                    continue
                t = 1.0
                for _ in range(30):
                    cand = np.clip(q1 + t * step, lo, hi)
                    fc = fun(cand, smooth=True)[0]
                    if fc < f:
                        accepted = True
                        break
                    t *= 0.5
                if accepted:
                    break
            if not accepted:
                status = "converged"
                break
            rel = (f - fc) / max(abs(f), 1e-300)
            q1 = cand
            if rel < 1e-13:
                status = "converged"
                break
        f1 = fun(q1)[0]
        info = {"status": status, "message": "projected sparse Newton", "nit": it}
    if not (f1 <= f0):
        return q0, {**info, "status": "no improvement", "objective_j": float(f0)}
    return q1, {**info, "objective_j": float(f1), "start_objective_j": float(f0)}


def _new_tour(params: ClusteringParams, stops: np.ndarray, method: str, depth: int) -> np.ndarray:
    if method == "keep":
        return np.arange(stops.shape[0])
    order = curve_tour(stops, params.workspace, depth)
    if method == "sfc_2opt":
        order = two_opt(stops, order)
    return order


def algorithm2(
    params: ClusteringParams,
    demand: Demand,
    initial: Plan,
    tour_method: str = "sfc_2opt",
    max_iter: int = 30,
    rtol: float = 1e-4,
    depth: int = 40,
    motion_solver: str = "exact",
    stop_method: str = "newton",
) -> Plan:
    """Algorithm 2: Lloyd-type refinement of stops, Voronoi cells, tour and motion times (fixed N).

    Each iteration: optimise the stops for the current cells/times/tour (convex, :func:`optimize_stops`),
    take the Voronoi cells of the new stops (Lemma 23), build a new tour (``tour_method``: the
    curve order of the new stops, optionally improved by 2-opt, or "keep"), solve the motion times
    (6.11); the new tour is accepted only if the total cost does not increase compared with the
    last iteration, otherwise the old tour is kept and the times are solved again. Stops when the
    total cost decreases by less than ``rtol`` (relative). ``history`` is the total cost per iteration
    (non-increasing by construction); ``info['tour_rejections']`` counts rejected tours.

    A single stop (N = 1, e.g. Algorithm 1 chose no clustering) is refined too: step 3 then
    moves the stop to the minimiser of the communication cost of its one cell (q_1* of (6.21)),
    which is cheaper than the centre of W whenever the sensors are not uniform on W.
    ``motion_solver``/``stop_method``: the solvers of steps 6 and 3 ("exact"/"newton" by default;
    "generic"/"lbfgsb" for the straightforward general-purpose re-implementation).
    ``info['stop_step_status']`` and ``info['motion_status']`` keep every solver status.

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    initial : Plan
        The start (e.g. :func:`algorithm1`); its N is kept.
    tour_method : {"sfc", "sfc_2opt", "keep"}, default "sfc_2opt"
        The tour update (ours).
    max_iter : int, default 30
        Iteration limit (ours).
    rtol : float, default 1e-4
        Relative decrease below which it stops.
    depth : int, default 40
        Curve depth (1..52).
    motion_solver : {"exact", "generic"}, default "exact"
        Solver of step 6.
    stop_method : {"newton", "lbfgsb"}, default "newton"
        Solver of step 3 (:func:`optimize_stops`).

    Returns
    -------
    Plan
        The refined plan (never costlier than ``initial``'s iterations).

    Raises
    ------
    ValueError
        ``tour_method``, ``stop_method`` or ``motion_solver`` unknown; ``depth`` not in 1..52;
        ``params.motion`` with κ1 = 0 or κ4 = 0.
    """
    if tour_method not in TOUR_METHODS:
        raise ValueError(f"tour_method must be one of {TOUR_METHODS}, got {tour_method!r}")
    cur = initial
    hist = [cur.total_j]
    rejections = 0
    stop_status = []
    motion_status = []
    it = 0
    for it in range(1, max_iter + 1):
        cells, _ = assign_cells(demand, cur.stops_m)
        q_new, st = optimize_stops(params, demand, cur.stops_m, cells, cur.times_s, method=stop_method)
        stop_status.append(st["status"])
        keep_plan = evaluate_plan(params, demand, q_new, motion_solver=motion_solver)  # old tour, new cells/times
        motion_status.append(keep_plan.motion.status)
        order = _new_tour(params, q_new, tour_method, depth)
        if np.array_equal(order, np.arange(q_new.shape[0])):
            cand = keep_plan
        else:
            new_plan = evaluate_plan(params, demand, q_new[order], motion_solver=motion_solver)
            motion_status.append(new_plan.motion.status)
            if new_plan.total_j <= cur.total_j:  # step 7: accept the new tour unless the cost increases
                cand = new_plan
            else:
                rejections += 1
                cand = keep_plan
        if cand.total_j > cur.total_j:
            break  # cannot happen for an exact step 3; guards against solver noise
        decrease = cur.total_j - cand.total_j
        cur = cand
        hist.append(cur.total_j)
        if decrease <= rtol * abs(cur.total_j):
            break
    info = {**initial.info, "algorithm": "2", "iterations": it, "tour_rejections": rejections,
            "tour_method": tour_method, "stop_step_status": stop_status, "motion_status": motion_status,
            "motion_solver": motion_solver, "stop_method": stop_method}
    return dataclasses.replace(cur, history=tuple(hist), info=info)


@dataclasses.dataclass(frozen=True)
class SingleStop:
    """q_1* of (6.21) and how the solve went.

    Parameters
    ----------
    stop_m : numpy.ndarray, shape (2,)
        The stop, m.
    status : str
        "optimal" when the projected gradient (the KKT condition on the box W) is below ``tol``
        relative to the gradient scale, else "not converged".
    kkt_residual : float
        That relative projected-gradient norm.
    solver_success : bool
        L-BFGS-B's own flag.
    message : str
        L-BFGS-B's message.
    nit : int
        L-BFGS-B's iterations.
    objective : float
        int p(x) ||x - q||^n dx at the stop, m^n.

    Raises
    ------
    None
        No validation (a plain record).
    """

    stop_m: np.ndarray
    status: str
    kkt_residual: float
    solver_success: bool
    message: str
    nit: int
    objective: float


def single_stop(params: ClusteringParams, demand: Demand, tol: float = 1e-6) -> SingleStop:
    """q_1* of (6.21): argmin_q int p(x) ||x - q||^n dx over W (convex; L-BFGS-B from the density mean).

    L-BFGS-B's ``success`` flag is kept, but the verdict is the optimality condition itself: the
    projected gradient on the box W, relative to sum_j w_j n ||x_j - q||^(n-1) (the gradient's scale),
    must be below ``tol`` (a line-search stop at the optimum is then still "optimal"; a stop far
    from it is "not converged").

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    tol : float, default 1e-6
        Relative projected-gradient tolerance.

    Returns
    -------
    SingleStop
        The stop (m) and the solver's report.

    Raises
    ------
    None
        A non-converged solve is reported in ``status``, not raised.
    """
    x = demand.points_m
    w = demand.weights
    k = params.n_pl
    (xa, xb), (ya, yb) = params.workspace.bounds
    lo = np.array([xa, ya])
    hi = np.array([xb, yb])
    q0 = np.clip(w @ x, lo, hi)
    scale = float(np.dot(w, np.linalg.norm(x - q0, axis=1) ** k)) or 1.0

    def raw(q):
        diff = q - x
        r = np.sqrt(np.einsum("ij,ij->i", diff, diff))
        f = float(np.dot(w, r**k))
        g = (w * k * np.where(r > 0, r ** (k - 2), 0.0)) @ diff
        return f, g, float(np.dot(w * k, r ** (k - 1)))

    def fun(q):
        f, g, _ = raw(q)
        return f / scale, g / scale

    res = minimize(fun, q0, jac=True, method="L-BFGS-B", bounds=[(xa, xb), (ya, yb)],
                   options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 500})
    q = np.clip(np.asarray(res.x, dtype=float), lo, hi)
    f, g, gscale = raw(q)
    # projected gradient: components pushing out of the box at an active bound do not count
    pg = np.where(((q <= lo) & (g > 0)) | ((q >= hi) & (g < 0)), 0.0, g)
    resid = float(np.linalg.norm(pg) / max(gscale, 1e-300))
    status = "optimal" if resid < tol else "not converged"
    return SingleStop(q, status, resid, bool(res.success), str(res.message), int(res.nit), f)


def optimal_single_stop(params: ClusteringParams, demand: Demand) -> np.ndarray:
    """q_1* of (6.21) as an array (see :func:`single_stop` for the solver status, which this drops).

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.

    Returns
    -------
    numpy.ndarray, shape (2,)
        The stop, m.

    Raises
    ------
    None
        As :func:`single_stop`.
    """
    return single_stop(params, demand).stop_m


def algorithm3(params: ClusteringParams, demand: Demand, depth: int = 40, max_rounds: int = 60,
               motion_solver: str = "exact") -> Plan:
    """Algorithm 3 (non-uniform sensors): add curve stops at arc centres while (6.22) does not increase.

    Starts from q_1* of (6.21) with SF^-1(q_1*) as the origin of the curve parameter; each round
    tries the centre of every arc between adjacent stops (in curve order), keeping it if the
    optimal value of (6.22) (Voronoi communication cost + varpi * optimal motion cost along the
    curve-ordered tour) does not increase, and splitting the arc. Stops when a round adds nothing.

    Parameters
    ----------
    params : ClusteringParams
        The problem (6.3).
    demand : Demand
        p(x) (quadrature) or the realised sensors.
    depth : int, default 40
        Curve depth (1..52).
    max_rounds : int, default 60
        Round limit (ours).
    motion_solver : {"exact", "generic"}, default "exact"
        The motion-time solver of (6.11) (:func:`solve_motion_times`).

    Returns
    -------
    Plan
        ``info['rounds']``, ``info['tested']`` count the work; ``history`` the accepted totals;
        ``info['q1_status']`` is the status of the (6.21) solve and ``info['motion_status']``
        counts the motion solves by status.

    Raises
    ------
    ValueError
        ``depth`` not in 1..52; ``params.motion`` with κ1 = 0 or κ4 = 0 (:func:`optimal_motion_times`); ``motion_solver`` unknown.
    """
    q1s = single_stop(params, demand)
    q1 = q1s.stop_m
    phi0 = float(sf_inverse(q1, depth, params.workspace))
    base = no_clustering_plan(params, demand, q1)
    k = params.n_pl
    wcoef = demand.weights * params.m_sensors * params.comm_coeff_j
    best_d = np.linalg.norm(demand.points_m - q1, axis=1)
    stops_phi = [0.0]  # shifted curve parameters (q1 at 0)
    stops_q = [q1]
    arcs = [(0.0, 1.0)]
    cur_total = base.total_j
    cur_plan = base
    hist = [cur_total]
    tested = 0
    rounds = 0
    statuses: dict = {}
    divide = True
    while divide and rounds < max_rounds:
        rounds += 1
        divide = False
        new_arcs = []
        for a, b in arcs:
            mid = 0.5 * (a + b)
            q_new = sf((phi0 + mid) % 1.0, depth, params.workspace)
            phis = np.array(stops_phi + [mid])
            qs = np.vstack(stops_q + [q_new])
            order = np.argsort(phis, kind="stable")
            d_new = np.linalg.norm(demand.points_m - q_new, axis=1)
            dist = np.minimum(best_d, d_new)
            comm = float(np.dot(wcoef, dist**k))
            legs = tour_legs_m(qs[order])
            mt = solve_motion_times(legs, params.motion_budget_s, params.motion, motion_solver)
            statuses[mt.status] = statuses.get(mt.status, 0) + 1
            total = comm + params.varpi * mt.total_j
            tested += 1
            if total <= cur_total:
                cur_total = total
                best_d = dist
                stops_phi.append(mid)
                stops_q.append(q_new)
                new_arcs += [(a, mid), (mid, b)]
                divide = True
                hist.append(total)
            else:
                new_arcs.append((a, b))
        arcs = new_arcs
    order = np.argsort(np.array(stops_phi), kind="stable")
    stops = np.vstack(stops_q)[order]
    plan = evaluate_plan(params, demand, stops, motion_solver=motion_solver)
    cur_plan = plan
    info = {"algorithm": "3", "rounds": rounds, "tested": tested, "q1_star_m": q1.tolist(),
            "q1_status": q1s.status, "q1_kkt_residual": q1s.kkt_residual, "q1_solver_success": q1s.solver_success,
            "phi0": phi0, "n_star": plan.n_stops, "no_clustering_j": base.total_j, "motion_status": statuses}
    return dataclasses.replace(cur_plan, history=tuple(hist), info=info)


def visit_all_plan(params: ClusteringParams, sensors_m, depth: int = 40) -> Plan:
    """Baseline of Fig. 6.6/6.7: the robot stops at every sensor (curve tour, optimal times (6.11)).

    Every sensor then transmits over distance 0, so its communication cost (6.2) is zero; the total
    is varpi times the motion cost.

    Parameters
    ----------
    params : ClusteringParams
        The problem.
    sensors_m : array_like, shape (m, 2)
        Sensor positions in W, m.
    depth : int, default 40
        Curve depth (1..52).

    Returns
    -------
    Plan
        The visit-every-sensor plan.

    Raises
    ------
    ValueError
        ``sensors_m`` not a finite (m, 2) array inside W; ``depth`` not in 1..52; κ1 or κ4 = 0.
    """
    s = np.asarray(sensors_m, dtype=float)
    order = curve_tour(s, params.workspace, depth)
    stops = s[order]
    legs = tour_legs_m(stops)
    mt = solve_motion_times(legs, params.motion_budget_s, params.motion)
    return Plan(stops, mt.times_s, 0.0, mt.total_j, params.varpi * mt.total_j, mt, (), {"algorithm": "visit all"})
