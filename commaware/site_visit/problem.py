"""Data of the site-visiting problem (5.26) and trajectories of a fixed visiting order (ch. 5.2).

Nodes are 0-based: node 0 is the initial position p_1, nodes 1..m-1 the POIs p_2..p_m.
The pre-defined route E_{i,j} between two nodes is the straight segment, split into
``ceil(l_ij / max_sub_m)`` equal sub-routes E_{i,j,k}; the final communication routes
L_{i,j} go from node i to the points of S_i (5.1.4), split the same way, and carry their
acceptable indices N_acpt(L_{i,j}) (0-based; index 0 is the sub-route starting at p_i).
The predicted channel of a sub-route is E{1/Upsilon} at its midpoint.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from .go_or_not import CommSetup, LinearMotion, acceptable_indices

__all__ = ["Route", "SiteVisitProblem", "Trajectory", "build_problem", "split_segment", "trajectory"]


def split_segment(a, b, max_sub_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Split segment a->b into equal sub-routes no longer than ``max_sub_m``.

    Parameters
    ----------
    a, b : array_like, shape (2,)
        End points, m.
    max_sub_m : float
        Largest sub-route length, m (finite, > 0).

    Returns
    -------
    starts, ends : numpy.ndarray, shape (n, 2)
        Sub-route end points, m; a zero-length segment gives one zero-length sub-route at ``a``.

    Raises
    ------
    ValueError
        ``max_sub_m`` not finite and > 0.
    """
    if not (max_sub_m > 0 and math.isfinite(max_sub_m)):
        raise ValueError("max_sub_m: maximum sub-route length must be positive")
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    length = float(np.linalg.norm(b - a))
    n = max(1, int(math.ceil(length / max_sub_m - 1e-9)))
    f = np.linspace(0.0, 1.0, n + 1)[:, None]
    pts = a[None, :] + f * (b - a)[None, :]
    return pts[:-1], pts[1:]


@dataclasses.dataclass(frozen=True)
class Route:
    """A discretised route (an E_{i,j} or a final route L_{i,j} of 5.1.4).

    Parameters
    ----------
    starts, ends : numpy.ndarray, shape (n, 2)
        Sub-route end points, m.
    d_m : numpy.ndarray, shape (n,)
        Sub-route lengths, m.
    einv : numpy.ndarray, shape (n,)
        Predicted E{1/Υ} (2.13) at each sub-route's midpoint, W.
    n_acpt : numpy.ndarray of int
        Acceptable indices N_acpt (0-based; :func:`acceptable_indices`).

    Raises
    ------
    None
        No validation (built by :func:`build_problem`, which checks ``einv``).
    """

    starts: np.ndarray
    ends: np.ndarray
    d_m: np.ndarray
    einv: np.ndarray
    n_acpt: np.ndarray

    @property
    def length_m(self) -> float:
        return float(self.d_m.sum())

    @property
    def n(self) -> int:
        return int(self.d_m.size)


def _route(a, b, max_sub_m, einv_fn) -> Route:
    s, e = split_segment(a, b, max_sub_m)
    d = np.linalg.norm(e - s, axis=1)
    einv = np.asarray(einv_fn(0.5 * (s + e)), dtype=float).reshape(-1)
    if einv.shape[0] != d.shape[0] or np.any(~np.isfinite(einv)) or np.any(einv <= 0):
        raise ValueError("einv_fn: must return one positive finite E{1/Upsilon} per point")
    return Route(s, e, d, einv, acceptable_indices(einv))


@dataclasses.dataclass(frozen=True)
class SiteVisitProblem:
    """Data of (5.26) (built by :func:`build_problem`).

    Parameters
    ----------
    xy_m : numpy.ndarray, shape (m, 2)
        Node positions, m (row 0 = p_1, the start).
    q_norm : numpy.ndarray, shape (m,)
        Q_i/B, bits/Hz (Q_1 on board at the start).
    t_tot_s : float
        Time budget T_tot, s.
    comm : CommSetup
        Rate set and K of (2.7).
    motion : LinearMotion
        The linear motion model (2.25).
    edges : dict
        (i, j) -> Route E_{i,j} for i != j, j != 0.
    finals : tuple
        finals[i]: tuple of final routes L_{i,1..n_s}.
    max_sub_m : float
        Largest sub-route length, m.

    Raises
    ------
    None
        No validation here (:func:`build_problem` validates its inputs).
    """

    xy_m: np.ndarray
    q_norm: np.ndarray
    t_tot_s: float
    comm: CommSetup
    motion: LinearMotion
    edges: dict
    finals: tuple
    max_sub_m: float

    @property
    def m(self) -> int:
        return int(self.xy_m.shape[0])

    @property
    def q_tot_norm(self) -> float:
        return float(self.q_norm.sum())

    def edge_length(self, i: int, j: int) -> float:
        return self.edges[(i, j)].length_m

    def length_matrix(self) -> np.ndarray:
        """(m, m) edge lengths l_ij (inf on the diagonal and into node 0)."""
        L = np.full((self.m, self.m), np.inf)
        for (i, j), r in self.edges.items():
            L[i, j] = r.length_m
        return L


def build_problem(xy_m, q_norm, t_tot_s: float, einv_fn: Callable[[np.ndarray], np.ndarray],
                  final_points, comm: CommSetup, motion: LinearMotion, max_sub_m: float = 2.0
                  ) -> SiteVisitProblem:
    """Discretise every route of (5.26) and evaluate the predicted channel on it.

    Parameters
    ----------
    xy_m : array_like, shape (m, 2)
        Node positions, m (m >= 2; row 0 = the start p_1), finite.
    q_norm : array_like, shape (m,)
        Q_i/B, bits/Hz (finite, >= 0, positive total).
    t_tot_s : float
        Time budget, s (> 0).
    einv_fn : callable
        ``einv_fn(points (n, 2)) -> (n,)``: E{1/Υ} (2.13) at points, W (positive, finite).
    final_points : array_like
        The points S_i of the final routes (5.1.4): an (n_s, 2) array (the same for every node),
        an (m, n_s, 2) array, or a sequence of m (n_s_i, 2) arrays, m.
    comm : CommSetup
        Rate set and K.
    motion : LinearMotion
        Motion model (2.25).
    max_sub_m : float, default 2
        Largest sub-route length, m (ours).

    Returns
    -------
    SiteVisitProblem
        With every E_{i,j} and L_{i,j} discretised.

    Raises
    ------
    ValueError
        ``xy_m`` not an (m >= 2, 2) finite array; ``q_norm`` not one finite value >= 0 per node
        with a positive total; ``t_tot_s`` <= 0; ``final_points`` of another shape or a node
        without points; ``max_sub_m`` not finite and > 0; ``einv_fn`` not returning one positive
        finite value per point.
    """
    xy = np.asarray(xy_m, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 2:
        raise ValueError(f"xy_m: need an (m >= 2, 2) array of positions, got shape {xy.shape}")
    if not np.all(np.isfinite(xy)):
        raise ValueError("xy_m: positions must be finite")
    q = np.asarray(q_norm, dtype=float).reshape(-1)
    if q.shape[0] != xy.shape[0]:
        raise ValueError(f"q_norm: need one Q_i/B per node ({xy.shape[0]}), got {q.shape[0]}")
    if not np.all(np.isfinite(q)) or np.any(q < 0) or q.sum() <= 0:
        raise ValueError("q_norm: bits must be finite and >= 0 with a positive total")
    if not t_tot_s > 0:
        raise ValueError("t_tot_s: the time budget must be > 0")
    m = xy.shape[0]
    try:
        fp = np.asarray(final_points, dtype=float)
    except ValueError:  # ragged: one (n_s_i, 2) set per node
        fp = None
    if fp is not None and fp.ndim == 2:
        per_node = [fp] * m
    elif fp is not None and fp.ndim == 3 and fp.shape[0] == m:
        per_node = [fp[i] for i in range(m)]
    elif fp is None and len(final_points) == m:
        per_node = [np.atleast_2d(np.asarray(final_points[i], dtype=float)) for i in range(m)]
    else:
        raise ValueError("final_points: expected an (n_s, 2) array or one (n_s_i, 2) array per node")
    for i, pts in enumerate(per_node):
        if pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ValueError(f"final_points: node {i} needs an (n_s >= 1, 2) array")
    edges = {(i, j): _route(xy[i], xy[j], max_sub_m, einv_fn)
             for i in range(m) for j in range(1, m) if i != j}
    finals = tuple(tuple(_route(xy[i], s, max_sub_m, einv_fn) for s in per_node[i]) for i in range(m))
    return SiteVisitProblem(xy, q, float(t_tot_s), comm, motion, edges, finals, float(max_sub_m))


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """The sub-routes of one visiting order plus its final route, in travel order.

    Parameters
    ----------
    order : tuple of int
        Visiting order (starts with 0).
    final_route, final_pos : int
        Final route of the last node and the acceptable position on it.
    d_m, einv, tau_mo_s : numpy.ndarray, shape (H,)
        Sub-route lengths (m), E{1/Υ} (W), motion times l/v_max (s; 0 on the final stop sub-route).
    starts, ends : numpy.ndarray, shape (H, 2)
        Sub-route end points, m.
    edge_of : numpy.ndarray of int, shape (H,)
        Leg index r (node order[r] -> order[r+1]) of each sub-route, -1 on the final route.
    leg_end : numpy.ndarray of int
        Last sub-route index of each leg.
    stop_ok : numpy.ndarray of bool, shape (H,)
        Sub-routes where (5.26) allows a stop (all E sub-routes, acceptable final indices up to N_k).
    poi_length_m, final_length_m : float
        Lengths of the POI legs and of the final route, m.

    Raises
    ------
    None
        No validation (built by :func:`trajectory`).
    """

    order: tuple
    final_route: int
    final_pos: int
    d_m: np.ndarray
    einv: np.ndarray
    tau_mo_s: np.ndarray
    starts: np.ndarray
    ends: np.ndarray
    edge_of: np.ndarray
    leg_end: np.ndarray
    stop_ok: np.ndarray
    poi_length_m: float
    final_length_m: float

    @property
    def length_m(self) -> float:
        return self.poi_length_m + self.final_length_m


def trajectory(p: SiteVisitProblem, order: Sequence[int], final_route: int = 0, final_pos: int = 0
               ) -> Trajectory:
    """Assemble the trajectory of ``order``, ending on a final route of its last node.

    Parameters
    ----------
    p : SiteVisitProblem
        The (5.26) data.
    order : sequence of int
        Visiting order: starts with 0 and visits every node once.
    final_route : int, default 0
        Index of the final route L of the last node.
    final_pos : int, default 0
        Acceptable position on it (stop at sub-route N_{final_pos}).

    Returns
    -------
    Trajectory
        The sub-routes in travel order.

    Raises
    ------
    ValueError
        ``order`` not starting at 0 or not a permutation of the nodes; ``final_pos`` outside
        [0, len(N_acpt) - 1].
    IndexError
        ``final_route`` out of range.
    """
    order = tuple(int(o) for o in order)
    if order[0] != 0 or sorted(order) != list(range(p.m)):
        raise ValueError(f"order: must start at node 0 and visit all {p.m} nodes once, got {order}")
    parts, leg_end, edge_of, stop_ok = [], [], [], []
    h = 0
    for r in range(len(order) - 1):
        e = p.edges[(order[r], order[r + 1])]
        parts.append((e.d_m, e.einv, e.d_m / p.motion.v_max, e.starts, e.ends))
        edge_of += [r] * e.n
        stop_ok += [True] * e.n
        h += e.n
        leg_end.append(h - 1)
    fr = p.finals[order[-1]][final_route]
    if not 0 <= final_pos < fr.n_acpt.size:
        raise ValueError(f"final_pos: must be in [0, {fr.n_acpt.size - 1}]")
    nk = int(fr.n_acpt[final_pos])
    tau = fr.d_m[: nk + 1] / p.motion.v_max
    tau = np.append(tau[:nk], 0.0)
    parts.append((fr.d_m[: nk + 1], fr.einv[: nk + 1], tau, fr.starts[: nk + 1], fr.ends[: nk + 1]))
    edge_of += [-1] * (nk + 1)
    acc = set(int(x) for x in fr.n_acpt[: final_pos + 1])
    stop_ok += [i in acc for i in range(nk + 1)]
    cat = [np.concatenate([pp[k] for pp in parts]) for k in range(5)]
    d = cat[0].copy()
    d[-1] = 0.0  # the final stop sub-route is reached, not traversed
    poi_len = float(sum(p.edges[(order[r], order[r + 1])].length_m for r in range(len(order) - 1)))
    return Trajectory(order, int(final_route), int(final_pos), d, cat[1], cat[2], cat[3], cat[4],
                      np.asarray(edge_of), np.asarray(leg_end, dtype=int), np.asarray(stop_ok),
                      poi_len, float(fr.d_m[:nk].sum()))
