"""Tours over points: space-filling-curve tours (6.1), 2-opt, exact (python-tsp DP; DFJ integer program) and OR-Tools."""

from __future__ import annotations

import numpy as np

from .sfc import Workspace, sf_inverse

__all__ = ["tour_legs_m", "tour_length_m", "curve_tour", "two_opt", "exact_tour", "optimal_tour", "ortools_tour",
           "BHH_CONSTANT"]

BHH_CONSTANT = 0.7124
"""Beardwood-Halton-Hammersley constant: optimal tour ~ 0.7124 sqrt(N A) for N i.i.d. uniform points."""


def _pts(points_m) -> np.ndarray:
    p = np.asarray(points_m, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points_m must have shape (n, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points_m must be finite")
    return p


def _order(order, n: int) -> np.ndarray:
    o = np.asarray(order, dtype=int).reshape(-1)
    if o.shape[0] != n or not np.array_equal(np.sort(o), np.arange(n)):
        raise ValueError(f"order must be a permutation of 0..{n - 1}")
    return o


def tour_legs_m(points_m, order=None) -> np.ndarray:
    """Leg lengths of the closed tour visiting ``points_m[order]`` (leg i: stop i -> stop i+1, last leg closes).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite).
    order : array_like of int, optional
        A permutation of 0..n-1 (default the given order).

    Returns
    -------
    numpy.ndarray, shape (n,)
        Leg lengths, m (one 0 for a single stop).

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; ``order`` not a permutation of 0..n-1.
    """
    p = _pts(points_m)
    if order is not None:
        p = p[_order(order, p.shape[0])]
    if p.shape[0] == 1:
        return np.zeros(1)
    return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def tour_length_m(points_m, order=None) -> float:
    """Length of the closed tour.

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite).
    order : array_like of int, optional
        A permutation of 0..n-1.

    Returns
    -------
    float
        Length, m.

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; ``order`` not a permutation.
    """
    return float(tour_legs_m(points_m, order).sum())


def curve_tour(points_m, workspace: Workspace, depth: int = 40) -> np.ndarray:
    """The space-filling-curve tour of 6.1: visit the points in the order of SF^-1 (stable sort).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite). inside ``workspace``.
    workspace : Workspace
        W.
    depth : int, default 40
        Curve depth (1..52).

    Returns
    -------
    numpy.ndarray of int, shape (n,)
        The visiting order.

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; a point outside W; ``depth`` not an integer in 1..52.
    """
    p = _pts(points_m)
    return np.argsort(sf_inverse(p, depth, workspace), kind="stable")


def two_opt(points_m, order, max_passes: int = 100) -> np.ndarray:
    """2-opt improvement of a closed tour (first-improvement per position, vectorised over the partner edge).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite).
    order : array_like of int
        A permutation of 0..n-1.
    max_passes : int, default 100
        Pass limit (ours).

    Returns
    -------
    numpy.ndarray of int, shape (n,)
        The improved order (unchanged for n < 4).

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; ``order`` not a permutation.
    """
    p = _pts(points_m)
    n = p.shape[0]
    o = _order(order, n).copy()
    if n < 4:
        return o
    for _ in range(max_passes):
        improved = False
        for i in range(n - 2):
            a = p[o[i]]
            b = p[o[i + 1]]
            j = np.arange(i + 2, n if i > 0 else n - 1)
            if j.size == 0:
                continue
            c = p[o[j]]
            d = p[o[(j + 1) % n]]
            gain = (
                np.linalg.norm(b - a)
                + np.linalg.norm(d - c, axis=1)
                - np.linalg.norm(c - a, axis=1)
                - np.linalg.norm(d - b, axis=1)
            )
            k = int(np.argmax(gain))
            if gain[k] > 1e-9 * (1.0 + np.linalg.norm(b - a)):
                jj = int(j[k])
                o[i + 1 : jj + 1] = o[i + 1 : jj + 1][::-1]
                improved = True
        if not improved:
            break
    return o


def exact_tour(points_m) -> tuple[np.ndarray, float]:
    """Optimal closed tour by dynamic programming (python-tsp; practical for n <= ~13).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite). (n <= 16).

    Returns
    -------
    order : numpy.ndarray of int
        The tour.
    length : float
        Its length, m.

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; n > 16.
    """
    from python_tsp.exact import solve_tsp_dynamic_programming

    p = _pts(points_m)
    if p.shape[0] > 16:
        raise ValueError(f"exact_tour is exponential; n = {p.shape[0]} > 16 points")
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    perm, length = solve_tsp_dynamic_programming(dist)
    return np.asarray(perm, dtype=int), float(length)


def ortools_tour(points_m, time_limit_s: float = 2.0, solution_limit: int | None = None, scale: float = 1000.0):
    """A strong heuristic tour (OR-Tools routing, guided local search).

    Not used by the workflow (its search is slow here and, with a wall-clock limit, not deterministic);
    kept for comparisons. ``status`` is OR-Tools' own (e.g. "ROUTING_SUCCESS"; a time-limit stop is
    "ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED" or similar), so a caller can count it.

    Distances are rounded to 1/scale m for the solver; the reported length is recomputed exactly.

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite).
    time_limit_s : float, default 2
        Safety stop, s.
    solution_limit : int, optional
        Bounds the search deterministically.
    scale : float, default 1000
        Distances are rounded to 1/scale m.

    Returns
    -------
    order : numpy.ndarray of int
        The tour.
    length : float
        Its exact length, m.
    status : str
        OR-Tools' status name.

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array.
    RuntimeError
        OR-Tools found no tour.
    ImportError
        OR-Tools not installed.
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    p = _pts(points_m)
    n = p.shape[0]
    if n < 3:
        o = np.arange(n)
        return o, tour_length_m(p, o), "trivial"
    dist = np.rint(np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1) * scale).astype(np.int64)
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    dl = dist.tolist()

    def cb(i, j):
        return dl[manager.IndexToNode(i)][manager.IndexToNode(j)]

    transit = routing.RegisterTransitCallback(cb)
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(1000 * time_limit_s))
    if solution_limit is not None:
        params.solution_limit = int(solution_limit)
    sol = routing.SolveWithParameters(params)
    if sol is None:
        raise RuntimeError(f"OR-Tools found no tour (status {routing.status()})")
    idx = routing.Start(0)
    order = []
    while not routing.IsEnd(idx):
        order.append(manager.IndexToNode(idx))
        idx = sol.Value(routing.NextVar(idx))
    order = np.asarray(order, dtype=int)
    code = int(routing.status())
    try:
        name = routing_enums_pb2.RoutingSearchStatus.Value.Name(code)
    except (AttributeError, ValueError):
        name = str(code)
    return order, tour_length_m(p, order), name


def optimal_tour(points_m, max_rounds: int = 200, time_limit_s: float | None = None, mip_rel_gap: float = 1e-9):
    """A closed tour proven optimal: the Dantzig-Fulkerson-Johnson integer program, solved by HiGHS.

    minimise sum_{i<j} d_ij x_ij  s.t.  sum_j x_ij = 2 (every point has degree 2), x binary, and
    sum_{i<j in S} x_ij <= |S| - 1 for the subtours S found so far (subtour elimination, added
    lazily). Phase 1 solves the LP relaxation and adds a cut for every connected component of its
    support until the support is connected; phase 2 solves the integer program and adds a cut for
    every subtour of its solution until the solution is one tour. The last integer solve is
    optimal (HiGHS status "Optimal", relative gap <= ``mip_rel_gap``) for a relaxation of the TSP
    whose optimum is a tour, hence optimal for the TSP: no Concorde, no heuristic.
    Deterministic (HiGHS is run single-threaded on a fixed model).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Stops, m (finite). (n <= 400).
    max_rounds : int, default 200
        Cut rounds (ours).
    time_limit_s : float, optional
        HiGHS time limit per solve, s.
    mip_rel_gap : float, default 1e-9
        HiGHS relative MIP gap.

    Returns
    -------
    order : numpy.ndarray of int
        The tour.
    length_m : float
        Its length, m.
    info : dict
        ``status`` ("optimal" or "not proven": round or time limit hit, or a solve HiGHS did not
        report optimal), ``rounds``, ``cuts``, ``lp_bound_m``, ``message``, ``objective_m``.

    Raises
    ------
    ValueError
        ``points_m`` not a finite (n, 2) array; n > 400.
    RuntimeError
        HiGHS found no solution.
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix, csr_matrix, vstack
    from scipy.sparse.csgraph import connected_components

    p = _pts(points_m)
    n = p.shape[0]
    if n < 3:
        o = np.arange(n)
        return o, tour_length_m(p, o) if n else 0.0, {"status": "optimal", "rounds": 0, "cuts": 0,
                                                       "lp_bound_m": float("nan"), "message": "trivial"}
    if n > 400:
        raise ValueError(f"optimal_tour builds a dense integer program; n = {n} > 400 points")
    iu, ju = np.triu_indices(n, 1)
    cost = np.linalg.norm(p[iu] - p[ju], axis=1)
    m = cost.size
    a_deg = coo_matrix((np.ones(2 * m), (np.r_[iu, ju], np.r_[np.arange(m), np.arange(m)])), shape=(n, m)).tocsr()
    cuts: list = []
    ub: list = []

    def components(x, thr):
        s = x > thr
        g = coo_matrix((np.ones(int(s.sum())), (iu[s], ju[s])), shape=(n, n))
        return connected_components(g, directed=False)

    def add_cuts(k, lab):
        for comp in range(k):
            s = lab == comp
            cuts.append(csr_matrix((s[iu] & s[ju]).astype(float)))
            ub.append(float(s.sum() - 1))

    def solve(integer: bool):
        a = vstack([a_deg] + cuts).tocsr() if cuts else a_deg
        lo = np.r_[np.full(n, 2.0), np.full(len(cuts), -np.inf)]
        hi = np.r_[np.full(n, 2.0), np.asarray(ub, dtype=float)]
        opts = {"mip_rel_gap": float(mip_rel_gap)} if integer else {}
        if time_limit_s is not None:
            opts["time_limit"] = float(time_limit_s)
        return milp(cost, integrality=np.full(m, 1 if integer else 0), bounds=Bounds(0, 1),
                    constraints=[LinearConstraint(a, lo, hi)], options=opts)

    rounds = 0
    lp_bound = float("nan")
    for _ in range(max_rounds):
        rounds += 1
        res = solve(False)
        if res.status != 0:
            break
        lp_bound = float(res.fun)
        k, lab = components(res.x, 1e-9)
        if k == 1:
            break
        add_cuts(k, lab)
    status = "not proven"
    message = ""
    x = None
    for _ in range(max_rounds):
        rounds += 1
        res = solve(True)
        message = str(res.message)
        if res.status != 0 or res.x is None:
            break
        x = res.x > 0.5
        k, lab = components(res.x, 0.5)
        if k == 1:
            status = "optimal"
            break
        add_cuts(k, lab)
    if x is None:
        raise RuntimeError(f"optimal_tour: HiGHS found no solution ({message})")
    # walk the tour (or, if not proven, the first subtour and then the rest in index order)
    nbr = [[] for _ in range(n)]
    for i, j in zip(iu[x], ju[x]):
        nbr[i].append(j)
        nbr[j].append(i)
    order, seen, cur, prev = [], np.zeros(n, bool), 0, -1
    while not seen[cur]:
        order.append(cur)
        seen[cur] = True
        nxt = [v for v in nbr[cur] if v != prev and not seen[v]]
        prev, cur = cur, (nxt[0] if nxt else cur)
    order += [i for i in range(n) if not seen[i]]
    order = np.asarray(order, dtype=int)
    return order, tour_length_m(p, order), {"status": status, "rounds": rounds, "cuts": len(cuts),
                                            "lp_bound_m": lp_bound, "message": message,
                                            "objective_m": float(res.fun) if res.x is not None else float("nan")}
