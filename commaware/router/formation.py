"""Motion of the routers: gradient law (3.21) and the obstacle-constrained step (3.25)–(3.27).

The workspace is a walled rectangle with convex polygonal obstacles (:class:`Environment`).
At each step every router computes the gradient of the objective with respect to its own
position (it needs only its neighbours' positions, (3.21)) and the wall constraints
⟨N_⊥, v_i⟩ >= 0 (3.25) of the walls it is close to; the velocities then solve the LP

    maximize ⟨∇_{q_r} J, v⟩   subject to   W_⊥ v >= 0,   |v_ik| <= κ |∂J/∂q_ik|        (3.26)–(3.27)

with HiGHS (``highspy``, one reused solver instance). The box bound is ours: (3.26)–(3.27)
alone are unbounded; with it, the LP returns exactly the gradient velocity κ∇J of (3.21)
whenever no wall constraint is active, and the most gradient-aligned admissible velocity
otherwise. Positions are integrated with a forward-Euler step whose length is capped at
``max_step_m`` and halved until the objective does not decrease and no router enters an
obstacle (a monotone discretisation of the gradient flow).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np
import functools

from ..highs import new_highs

__all__ = [
    "Environment",
    "wall_normals",
    "inside_obstacle",
    "lp_velocity",
    "LPStep",
    "Trajectory",
    "simulate_formation",
    "gradient_law_velocity",
]


def _polygon(poly, k: int) -> np.ndarray:
    p = np.asarray(poly, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"obstacles[{k}] must be a (>=3, 2) array of finite vertices, got shape {p.shape}")
    # orientation: make counter-clockwise
    area2 = np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
    if abs(area2) < 1e-12:
        raise ValueError(f"obstacles[{k}] is degenerate (zero area)")
    if area2 < 0:
        p = p[::-1].copy()
    # convexity check: all cross products of consecutive edges positive
    e = np.roll(p, -1, axis=0) - p
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    if np.any(cross < -1e-9):
        raise ValueError(f"obstacles[{k}] must be a convex polygon (split non-convex obstacles into convex pieces)")
    return p


@dataclasses.dataclass(frozen=True)
class Environment:
    """Walled rectangular workspace with convex polygonal obstacles (3.2.2).

    Parameters
    ----------
    bounds_m : sequence of 4 floats
        (x_min, x_max, y_min, y_max), m (finite, x_min < x_max, y_min < y_max).
    obstacles : sequence of array_like, default ()
        Convex polygons, each a (k >= 3, 2) vertex array in m, any orientation (stored CCW).

    Raises
    ------
    ValueError
        ``bounds_m`` not 4 finite numbers with x_min < x_max, y_min < y_max; an obstacle not a
        (>= 3, 2) finite array, of zero area, or not convex. :meth:`from_rectangles` also raises
        for a rectangle not (x0, x1, y0, y1) with x0 < x1, y0 < y1.
    """

    bounds_m: tuple
    obstacles: tuple = ()

    def __post_init__(self) -> None:
        b = tuple(float(v) for v in self.bounds_m)
        if len(b) != 4 or not all(np.isfinite(b)) or b[0] >= b[1] or b[2] >= b[3]:
            raise ValueError(f"bounds_m must be (x_min, x_max, y_min, y_max) with x_min < x_max, y_min < y_max, got {self.bounds_m}")
        object.__setattr__(self, "bounds_m", b)
        object.__setattr__(self, "obstacles", tuple(_polygon(p, k) for k, p in enumerate(self.obstacles)))

    @functools.cached_property
    def _edges(self):
        """All obstacle sides stacked: start points a (k, 2), vectors e (k, 2), squared lengths."""
        if not self.obstacles:
            return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)
        a = np.concatenate([p for p in self.obstacles])
        e = np.concatenate([np.roll(p, -1, axis=0) - p for p in self.obstacles])
        return a, e, np.sum(e * e, axis=1)

    @classmethod
    def from_rectangles(cls, bounds_m, rectangles) -> "Environment":
        """Obstacles given as axis-aligned rectangles ``(x0, x1, y0, y1)``."""
        polys = []
        for k, r in enumerate(rectangles):
            if len(r) != 4 or r[0] >= r[1] or r[2] >= r[3]:
                raise ValueError(f"rectangles[{k}] must be (x0, x1, y0, y1) with x0 < x1 and y0 < y1, got {r}")
            x0, x1, y0, y1 = map(float, r)
            polys.append([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        return cls(bounds_m=tuple(bounds_m), obstacles=tuple(polys))


def inside_obstacle(env: Environment, points, margin_m: float = 0.0) -> np.ndarray:
    """Boolean per point: inside an obstacle (inflated by ``margin_m``) or outside the walls.

    Parameters
    ----------
    env : Environment
        The workspace.
    points : array_like, shape (n, 2)
        Positions, m.
    margin_m : float, default 0
        Inflation of the obstacles, m.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True where the point is not admissible.

    Raises
    ------
    ValueError
        ``points`` not convertible to floats; IndexError for fewer than two columns.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    x0, x1, y0, y1 = env.bounds_m
    out = (p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 1] > y1)
    for poly in env.obstacles:
        a = poly
        e = np.roll(poly, -1, axis=0) - a
        nrm = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]  # outward (CCW)
        signed = np.einsum("pkj,kj->pk", p[:, None, :] - a[None], nrm)  # > 0 outside side k
        out |= np.all(signed < margin_m, axis=1)
    return out


def wall_normals(env: Environment, point, activation_m: float) -> np.ndarray:
    """Outward normals N_⊥ of the walls within ``activation_m`` of ``point`` (rows; (3.25)).

    Workspace walls give the inward normal of the boundary; an obstacle side whose nearest
    point to ``point`` is interior to the side gives its outward normal; an obstacle corner
    that is the nearest point gives the unit vector from the corner to ``point``.

    Parameters
    ----------
    env : Environment
        The workspace.
    point : array_like, shape (2,)
        Router position, m.
    activation_m : float
        Distance at which a wall becomes active, m (> 0).

    Returns
    -------
    numpy.ndarray, shape (k, 2)
        Unit normals (deduplicated; (0, 2) when none is active).

    Raises
    ------
    ValueError
        ``activation_m`` <= 0.
    """
    if activation_m <= 0:
        raise ValueError(f"activation_m must be > 0, got {activation_m}")
    p = np.asarray(point, dtype=float)
    x0, x1, y0, y1 = env.bounds_m
    rows = []
    if p[0] - x0 < activation_m:
        rows.append((1.0, 0.0))
    if x1 - p[0] < activation_m:
        rows.append((-1.0, 0.0))
    if p[1] - y0 < activation_m:
        rows.append((0.0, 1.0))
    if y1 - p[1] < activation_m:
        rows.append((0.0, -1.0))
    a, e, length2 = env._edges
    if length2.size:
        t = np.clip(np.sum((p - a) * e, axis=1) / length2, 0.0, 1.0)
        nearest = a + t[:, None] * e
        vec = p - nearest
        dist = np.sqrt(np.sum(vec * vec, axis=1))
        near = dist < activation_m
        if np.any(near):
            side = near & (t > 0.0) & (t < 1.0)
            corner = near & ~side & (dist > 1e-12)
            if np.any(side):
                es = e[side] / np.sqrt(length2[side])[:, None]
                rows.extend(map(tuple, np.column_stack([es[:, 1], -es[:, 0]])))
            if np.any(corner):
                rows.extend(map(tuple, vec[corner] / dist[corner][:, None]))
    if not rows:
        return np.zeros((0, 2))
    return np.unique(np.round(np.asarray(rows), 12), axis=0)


@dataclasses.dataclass(frozen=True)
class LPStep:
    """Result of one LP (3.26)–(3.27).

    Parameters
    ----------
    velocity : numpy.ndarray, shape (r, 2)
        Router velocities, m per unit step (zero when not optimal).
    status : int
        HiGHS status (0 = optimal).
    message : str
        HiGHS message.
    objective : float
        ⟨∇J, v⟩.
    n_constraints : int
        Number of wall constraints.

    Raises
    ------
    None
        No validation (a plain record).
    """

    velocity: np.ndarray
    status: int
    message: str
    objective: float
    n_constraints: int


def lp_velocity(gradient, normals: Sequence[np.ndarray], kappa: float = 1.0, verbose: bool = False) -> LPStep:
    """Solve (3.26)–(3.27) for all routers jointly with HiGHS.

    gradient: (r, 2) array ∇_{q_i} J; normals: per router an (n_i, 2) array of wall normals
    (:func:`wall_normals`); kappa: gain of (3.21), bounding |v_ik| <= κ|∂J/∂q_ik|;
    verbose: HiGHS' log on the console (default: silent).
    A non-optimal HiGHS status is returned as is (velocity zero), never replaced.

    Parameters
    ----------
    gradient : array_like, shape (r, 2)
        ∇_{q_i} J of the routers, 1/m (finite).
    normals : sequence of array_like
        Per router an (n_i, 2) array of wall normals (:func:`wall_normals`).
    kappa : float, default 1
        Gain κ of (3.21) (> 0).
    verbose : bool, default False
        HiGHS' log on the console.

    Returns
    -------
    LPStep
        Velocities, HiGHS status and message, objective, constraint count.

    Raises
    ------
    ValueError
        ``gradient`` not an (r, 2) finite array; ``normals`` not one entry per router;
        ``kappa`` <= 0.
    """
    g = np.asarray(gradient, dtype=float)
    if g.ndim != 2 or g.shape[1] != 2:
        raise ValueError(f"gradient must be an (r, 2) array, got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError("gradient contains non-finite values")
    if len(normals) != g.shape[0]:
        raise ValueError(f"normals must have one entry per router ({g.shape[0]}), got {len(normals)}")
    if not kappa > 0:
        raise ValueError(f"kappa must be > 0, got {kappa}")
    r = g.shape[0]
    rows, cols, vals = [], [], []
    n_con = 0
    for i, nrm in enumerate(normals):
        nrm = np.asarray(nrm, dtype=float).reshape(-1, 2)
        for row in nrm:
            rows += [n_con, n_con]
            cols += [2 * i, 2 * i + 1]
            vals += [-row[0], -row[1]]  # -<N, v_i> <= 0
            n_con += 1
    bound = kappa * np.abs(g.ravel())
    bounds = np.stack([-bound, bound], axis=1)
    if n_con == 0:
        v = np.clip(kappa * g.ravel(), -bound, bound).reshape(r, 2)
        return LPStep(v, 0, "no active wall constraint: v = kappa * grad (3.21)", float(np.sum(g * v)), 0)
    import highspy

    lp = highspy.HighsLp()
    lp.num_col_ = 2 * r
    lp.num_row_ = n_con
    lp.col_cost_ = -g.ravel()
    lp.col_lower_ = -bound
    lp.col_upper_ = bound
    lp.row_lower_ = np.full(n_con, -highspy.kHighsInf)
    lp.row_upper_ = np.zeros(n_con)
    order = np.lexsort((np.asarray(rows), np.asarray(cols)))  # column-wise
    cols_s = np.asarray(cols)[order]
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = np.searchsorted(cols_s, np.arange(2 * r + 1)).astype(np.int32)
    lp.a_matrix_.index_ = np.asarray(rows, dtype=np.int32)[order]
    lp.a_matrix_.value_ = np.asarray(vals, dtype=float)[order]
    h = _highs(bool(verbose))
    h.clearModel()
    h.passModel(lp)
    h.run()
    status = h.getModelStatus()
    message = h.modelStatusToString(status)
    if status != highspy.HighsModelStatus.kOptimal:
        return LPStep(np.zeros((r, 2)), int(status), f"HiGHS: {message}", float("nan"), n_con)
    v = np.asarray(h.getSolution().col_value, dtype=float).reshape(r, 2)
    return LPStep(v, 0, f"HiGHS: {message}", float(np.sum(g * v)), n_con)


@functools.lru_cache(maxsize=2)
def _highs(verbose: bool = False):
    """One reused HiGHS instance per verbosity (a verbose one prints its banner once). One thread, as
    every HiGHS use of the library: HiGHS keeps one global thread scheduler, and a later instance asking
    for another thread count (Pyomo's, with threads=1) then ends its solve with status "unknown"."""
    return new_highs(verbose, threads=1)


def gradient_law_velocity(q, grad_fn: Callable[[np.ndarray], np.ndarray], kappa: float) -> np.ndarray:
    """The unconstrained control law (3.21): v_i = κ ∇_{q_i} J (rows = routers)."""
    return kappa * np.asarray(grad_fn(np.asarray(q, dtype=float)))


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """The steps of :func:`simulate_formation`.

    Parameters
    ----------
    positions : numpy.ndarray, shape (n_steps + 1, m, 2)
        Node positions per step, m.
    objective : numpy.ndarray
        J per step.
    lp_status : numpy.ndarray
        HiGHS status per LP.
    n_constraints : numpy.ndarray
        Wall constraints per LP.
    converged : bool
        Whether the step fell below ``tol_m``.

    Attributes
    ----------
    final : numpy.ndarray, shape (m, 2)
        The last positions, m.

    Raises
    ------
    None
        No validation (a plain record).
    """

    positions: np.ndarray
    objective: np.ndarray
    lp_status: np.ndarray
    n_constraints: np.ndarray
    converged: bool

    @property
    def final(self) -> np.ndarray:
        return self.positions[-1]


def simulate_formation(
    q0,
    env: Environment,
    objective_fn: Callable[[np.ndarray], float],
    gradient_fn: Callable[[np.ndarray], np.ndarray],
    n_steps: int,
    max_step_m: float = 0.5,
    kappa: float = 1.0,
    activation_m: float | None = None,
    tol_m: float = 1e-4,
    max_halvings: int = 30,
    verbose: bool = False,
) -> Trajectory:
    """Drive the routers (nodes 1..m−2 of ``q0``) with the LP step (3.26)–(3.27).

    Each step solves the LP with the walls within ``activation_m``, scales the velocity so the
    fastest router moves at most ``max_step_m``, and halves the step until J does not decrease
    and no router is in an obstacle. Stops when the step is shorter than ``tol_m`` (converged)
    or after ``n_steps``.

    Parameters
    ----------
    q0 : array_like, shape (m, 2)
        Initial positions, m (m >= 3: TX, routers, RX; routers admissible).
    env : Environment
        The workspace.
    objective_fn : callable
        objective_fn(q) -> J.
    gradient_fn : callable
        gradient_fn(q) -> (m−2, 2) ∇J of the routers (TX, RX fixed).
    n_steps : int
        Step limit (>= 0).
    max_step_m : float, default 0.5
        Largest move of a router per step, m (> 0; ours).
    kappa : float, default 1
        Gain κ of (3.21) (> 0).
    activation_m : float, optional
        Wall activation distance, m (default 2 max_step_m).
    tol_m : float, default 1e-4
        Convergence step length, m.
    max_halvings : int, default 30
        Step halvings per step.
    verbose : bool, default False
        HiGHS' log of each LP.

    Returns
    -------
    Trajectory
        Positions, objective values and LP statuses per step.

    Raises
    ------
    ValueError
        ``q0`` not an (m >= 3, 2) array or a router not admissible; ``n_steps`` < 0;
        ``max_step_m`` <= 0; the checks of :func:`lp_velocity` (gradient shape or finiteness,
        ``kappa`` <= 0) and :func:`wall_normals` (``activation_m`` <= 0).
    """
    q = np.array(q0, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2 or q.shape[0] < 3:
        raise ValueError(f"q0 must be an (m, 2) array with m >= 3 (TX, routers, RX), got shape {q.shape}")
    if n_steps < 0:
        raise ValueError(f"n_steps must be >= 0, got {n_steps}")
    if not max_step_m > 0:
        raise ValueError(f"max_step_m must be > 0, got {max_step_m}")
    act = 2.0 * max_step_m if activation_m is None else float(activation_m)
    if np.any(inside_obstacle(env, q[1:-1])):
        raise ValueError("q0: a router starts inside an obstacle or outside the workspace")
    positions = [q.copy()]
    objective = [float(objective_fn(q))]
    statuses, counts = [], []
    converged = False
    for _ in range(n_steps):
        g = np.asarray(gradient_fn(q), dtype=float)
        normals = [wall_normals(env, q[i], act) for i in range(1, q.shape[0] - 1)]
        step = lp_velocity(g, normals, kappa, verbose)
        statuses.append(step.status)
        counts.append(step.n_constraints)
        if step.status != 0:
            break
        v = step.velocity
        vmax = float(np.max(np.linalg.norm(v, axis=1)))
        if vmax <= 0:
            converged = True
            break
        scale = max_step_m / vmax
        moved = False
        for _h in range(max_halvings):
            cand = q.copy()
            cand[1:-1] += scale * v
            if not np.any(inside_obstacle(env, cand[1:-1])):
                j_new = float(objective_fn(cand))
                if j_new >= objective[-1]:
                    moved = True
                    break
            scale *= 0.5
        if not moved or scale * vmax < tol_m:
            converged = True
            if moved:
                q = cand
                positions.append(q.copy())
                objective.append(j_new)
            break
        q = cand
        positions.append(q.copy())
        objective.append(j_new)
    return Trajectory(
        positions=np.asarray(positions),
        objective=np.asarray(objective),
        lp_status=np.asarray(statuses, dtype=int),
        n_constraints=np.asarray(counts, dtype=int),
        converged=converged,
    )
