"""Tours over points: space-filling-curve tours (6.1), 2-opt, exact (python-tsp) and OR-Tools references."""

from __future__ import annotations

import numpy as np

from .sfc import Workspace, sf_inverse

__all__ = ["tour_legs_m", "tour_length_m", "curve_tour", "two_opt", "exact_tour", "ortools_tour", "BHH_CONSTANT"]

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
    """Leg lengths of the closed tour visiting ``points_m[order]`` (leg i: stop i -> stop i+1, last leg closes)."""
    p = _pts(points_m)
    if order is not None:
        p = p[_order(order, p.shape[0])]
    if p.shape[0] == 1:
        return np.zeros(1)
    return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)


def tour_length_m(points_m, order=None) -> float:
    """Length of the closed tour, m."""
    return float(tour_legs_m(points_m, order).sum())


def curve_tour(points_m, workspace: Workspace, depth: int = 40) -> np.ndarray:
    """The space-filling-curve tour of 6.1: visit the points in the order of SF^-1 (stable sort)."""
    p = _pts(points_m)
    return np.argsort(sf_inverse(p, depth, workspace), kind="stable")


def two_opt(points_m, order, max_passes: int = 100) -> np.ndarray:
    """2-opt improvement of a closed tour (first-improvement per position, vectorised over the partner edge)."""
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
    """Optimal closed tour by dynamic programming (python-tsp; practical for n <= ~13). Returns (order, length)."""
    from python_tsp.exact import solve_tsp_dynamic_programming

    p = _pts(points_m)
    if p.shape[0] > 16:
        raise ValueError(f"exact_tour is exponential; n = {p.shape[0]} > 16 points")
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    perm, length = solve_tsp_dynamic_programming(dist)
    return np.asarray(perm, dtype=int), float(length)


def ortools_tour(points_m, time_limit_s: float = 2.0, solution_limit: int | None = None, scale: float = 1000.0):
    """A strong heuristic tour (OR-Tools routing, guided local search). Returns (order, length, status).

    Distances are rounded to 1/scale m for the solver; the reported length is recomputed exactly.
    ``solution_limit`` bounds the search deterministically; ``time_limit_s`` is a safety stop.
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
    return order, tour_length_m(p, order), str(routing.status())
