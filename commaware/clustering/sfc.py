"""The Sierpinski space-filling curve SF: C = [0, 1) -> W and its inverse SF^-1 (ch. 6.1).

Construction (Platzman & Bartholdi 1989, triangle bisection): the square is cut by its
diagonal into two right isosceles triangles; a triangle traversed from vertex ``P`` to
vertex ``Q`` (the ends of its hypotenuse, right angle at ``C``) is bisected through the
midpoint ``M = (P + Q)/2`` of the hypotenuse into the two halves ``(P, M, C)`` (traversed
``P -> C``, first half of the parameter interval) and ``(C, M, Q)`` (traversed ``C -> Q``,
second half). The curve is closed: the two top-level triangles are traversed
``(0,0) -> (1,1)`` (below the diagonal) and ``(1,1) -> (0,0)`` (above it), so ``C`` is the
unit *circle* of the text, and every parameter interval of length ``2^-k`` aligned to
``2^-k`` maps onto one triangle of area ``2^-k`` of the unit square (measure-preserving,
Lemma 24).

At recursion depth ``L`` the parameter is resolved into ``L`` binary digits; the
forward map returns the point ``P + r (Q - P)`` of the depth-``L`` triangle, with ``r`` the
remaining fraction of the parameter (the depth-``L`` polygonal curve, which passes
through every triangle end point exactly: for parameters with at most ``L`` binary
digits SF is exact up to floating-point rounding of the workspace scaling). The inverse
locates the depth-``L`` triangle containing the point with exact sign tests (vertices
are dyadic rationals, represented exactly in float64) and refines the parameter by the
projection of the point onto that triangle's hypotenuse. ``L <= 52`` keeps every digit
inside a float64 parameter; then ``|SF(SF^-1(x)) - x| <= 2^(1 - L/2) S`` (half the
hypotenuse of a depth-``L`` triangle).

Everything is vectorised over arrays of parameters/points (a Python loop over the
``L`` levels only).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = [
    "Workspace",
    "MAX_DEPTH",
    "C_SF_SIERPINSKI",
    "sf",
    "sf_inverse",
    "curve_mu",
    "locality_ratio",
    "curve_polyline",
]

MAX_DEPTH = 52
"""Largest recursion depth whose digits all fit into a float64 parameter."""

C_SF_SIERPINSKI = 2.0
"""The locality constant C_SF of (6.1) for the Sierpinski curve [104, 126]."""


@dataclasses.dataclass(frozen=True)
class Workspace:
    """The rectangular workspace W = [x0, x0 + S] x [y0, y0 + H] of ch. 6 (a square when H = S).

    The dissertation's W is a square of side S; a rectangle (e.g. a 40 m x 30 m yard, or the extent
    of a measured campaign, :meth:`from_bounds`) carries the Sierpinski curve of the unit square by
    the affine map (x, y) -> (x0 + S x, y0 + H y). That map preserves uniform densities (Lemma 24
    holds unchanged) and stretches distances by at most max(S, H), so (6.1) holds with S replaced
    by :attr:`extent_m` = max(S, H), and so do the bounds built on it ((6.6), (6.12)-(6.20)).

    Attributes
    ----------
    side_m: side length S along x, m (> 0) (the square's side).
    x0_m, y0_m: lower-left corner, m.
    height_m: side length H along y, m (> 0); ``None`` (default) gives the square H = S.

    Raises
    ------
    ValueError
        ``side_m`` or ``height_m`` not a finite positive length; ``x0_m``/``y0_m`` not finite;
        :meth:`from_bounds` with non-finite bounds or x_max <= x_min or y_max <= y_min.
    """

    side_m: float
    x0_m: float = 0.0
    y0_m: float = 0.0
    height_m: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.side_m) and self.side_m > 0):
            raise ValueError(f"side_m must be a finite positive length in m, got {self.side_m!r}")
        if not (np.isfinite(self.x0_m) and np.isfinite(self.y0_m)):
            raise ValueError(f"x0_m, y0_m must be finite, got {self.x0_m!r}, {self.y0_m!r}")
        if self.height_m is None:
            object.__setattr__(self, "height_m", float(self.side_m))
        elif not (np.isfinite(self.height_m) and self.height_m > 0):
            raise ValueError(f"height_m must be a finite positive length in m, got {self.height_m!r}")

    @classmethod
    def from_bounds(cls, x_min_m: float, x_max_m: float, y_min_m: float, y_max_m: float) -> "Workspace":
        """The rectangle [x_min, x_max] x [y_min, y_max] (e.g. a campaign's extent), m."""
        vals = [float(v) for v in (x_min_m, x_max_m, y_min_m, y_max_m)]
        if not all(np.isfinite(vals)):
            raise ValueError(f"workspace bounds must be finite, got {vals!r}")
        if not (vals[1] > vals[0] and vals[3] > vals[2]):
            raise ValueError(f"workspace bounds need x_max > x_min and y_max > y_min, got {vals!r}")
        return cls(vals[1] - vals[0], vals[0], vals[2], vals[3] - vals[2])

    @property
    def width_m(self) -> float:
        return float(self.side_m)

    @property
    def extent_m(self) -> float:
        """max(S, H): the length that replaces S in (6.1) and the bounds of 6.3.2 (S for the square)."""
        return float(max(self.side_m, self.height_m))

    @property
    def is_square(self) -> bool:
        return bool(self.side_m == self.height_m)

    @property
    def area_m2(self) -> float:
        return float(self.side_m) * float(self.height_m)

    @property
    def center_m(self) -> np.ndarray:
        return np.array([self.x0_m + 0.5 * self.side_m, self.y0_m + 0.5 * self.height_m])

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return ((self.x0_m, self.x0_m + self.side_m), (self.y0_m, self.y0_m + self.height_m))

    def _scale(self) -> np.ndarray:
        return np.array([self.side_m, self.height_m], dtype=float)

    def to_unit(self, points_m: np.ndarray) -> np.ndarray:
        return (np.asarray(points_m, dtype=float) - [self.x0_m, self.y0_m]) / self._scale()

    def from_unit(self, unit: np.ndarray) -> np.ndarray:
        return np.asarray(unit, dtype=float) * self._scale() + [self.x0_m, self.y0_m]

    def contains(self, points_m: np.ndarray, tol_m: float = 0.0) -> np.ndarray:
        p = np.atleast_2d(np.asarray(points_m, dtype=float))
        (xa, xb), (ya, yb) = self.bounds
        return (
            (p[:, 0] >= xa - tol_m) & (p[:, 0] <= xb + tol_m) & (p[:, 1] >= ya - tol_m) & (p[:, 1] <= yb + tol_m)
        )


UNIT = Workspace(1.0)


def _check_depth(depth: int) -> int:
    if isinstance(depth, bool) or not isinstance(depth, (int, np.integer)):
        raise ValueError(f"depth must be an integer, got {depth!r}")
    if not 1 <= int(depth) <= MAX_DEPTH:
        raise ValueError(f"depth must be in 1..{MAX_DEPTH}, got {depth}")
    return int(depth)


def _top_level(bit: np.ndarray):
    """Vertices (P, C, Q) of the two top-level triangles, per element of ``bit``."""
    n = bit.shape[0]
    px = np.where(bit, 1.0, 0.0)
    py = px.copy()
    qx = 1.0 - px
    qy = qx.copy()
    cx = np.where(bit, 0.0, 1.0)
    cy = np.where(bit, 1.0, 0.0)
    del n
    return px, py, cx, cy, qx, qy


def sf(phi, depth: int = 40, workspace: Workspace = UNIT) -> np.ndarray:
    """SF(phi): points on the Sierpinski curve for parameters ``phi`` on the unit circle C (6.1).

    SF is evaluated on the depth-L polygonal curve, exact at every parameter with at most L
    binary digits.

    Parameters
    ----------
    phi : array_like
        Parameters, taken modulo 1 (C = [0, 1) is a circle); finite.
    depth : int, default 40
        Recursion depth L (integer, 1..MAX_DEPTH = 52; ours).
    workspace : Workspace, default the unit square
        W (a rectangle carries the affinely mapped curve).

    Returns
    -------
    numpy.ndarray, shape phi.shape + (2,)
        Points in W, m.

    Raises
    ------
    ValueError
        ``depth`` not an integer in 1..52; a ``phi`` not finite.
    """
    depth = _check_depth(depth)
    phi_arr = np.asarray(phi, dtype=float)
    if not np.all(np.isfinite(phi_arr)):
        raise ValueError("phi must be finite")
    shape = phi_arr.shape
    t = np.mod(phi_arr.reshape(-1), 1.0)
    t = np.where(t >= 1.0, 0.0, t)  # mod of tiny negatives can round to 1.0
    t = t * 2.0
    bit = t >= 1.0
    t = t - bit
    px, py, cx, cy, qx, qy = _top_level(bit)
    for _ in range(depth - 1):
        t = t * 2.0
        bit = t >= 1.0
        t = t - bit
        mx = 0.5 * (px + qx)
        my = 0.5 * (py + qy)
        # bit 0 -> (P, M, C); bit 1 -> (C, M, Q)
        npx = np.where(bit, cx, px)
        npy = np.where(bit, cy, py)
        nqx = np.where(bit, qx, cx)
        nqy = np.where(bit, qy, cy)
        px, py, qx, qy, cx, cy = npx, npy, nqx, nqy, mx, my
    x = px + t * (qx - px)
    y = py + t * (qy - py)
    unit = np.stack([x, y], axis=-1).reshape(shape + (2,))
    return workspace.from_unit(unit) if workspace is not UNIT else unit


def sf_inverse(points, depth: int = 40, workspace: Workspace = UNIT) -> np.ndarray:
    """SF^-1(x): curve parameters in [0, 1) of points of W (6.1).

    The result has L binary digits plus the projection of the point on the hypotenuse of its
    depth-L triangle, so SF(SF^-1(x)) is within 2^(1-L/2) S of x. Where SF is not one-to-one
    (triangle edges), one of the pre-images is returned.

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Points in W, m.
    depth : int, default 40
        Recursion depth L (integer, 1..MAX_DEPTH = 52; ours).
    workspace : Workspace, default the unit square
        W (a rectangle carries the affinely mapped curve).

    Returns
    -------
    numpy.ndarray, shape points.shape[:-1]
        Parameters in [0, 1).

    Raises
    ------
    ValueError
        ``depth`` not an integer in 1..52; ``points`` not numbers of shape (..., 2), not finite,
        or outside W.
    """
    depth = _check_depth(depth)
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"points must be an array of numbers of shape (..., 2), got {type(points).__name__} "
                         "with non-numeric entries") from exc
    if p.shape[-1:] != (2,):
        raise ValueError(f"points must have shape (..., 2), got {p.shape}")
    shape = p.shape[:-1]
    u = workspace.to_unit(p.reshape(-1, 2))
    if not np.all(np.isfinite(u)):
        raise ValueError("points must be finite")
    tol = 1e-12
    if np.any((u < -tol) | (u > 1.0 + tol)):
        raise ValueError("points must lie inside the workspace W")
    u = np.clip(u, 0.0, 1.0)
    x = u[:, 0]
    y = u[:, 1]
    bit = y > x
    phi = np.where(bit, 0.5, 0.0)
    px, py, cx, cy, qx, qy = _top_level(bit)
    scale = 0.5
    for _ in range(depth - 1):
        mx = 0.5 * (px + qx)
        my = 0.5 * (py + qy)
        ex = mx - cx
        ey = my - cy
        side_x = ex * (y - cy) - ey * (x - cx)
        side_p = ex * (py - cy) - ey * (px - cx)
        bit = side_x * side_p < 0.0
        scale *= 0.5
        phi = phi + np.where(bit, scale, 0.0)
        npx = np.where(bit, cx, px)
        npy = np.where(bit, cy, py)
        nqx = np.where(bit, qx, cx)
        nqy = np.where(bit, qy, cy)
        px, py, qx, qy, cx, cy = npx, npy, nqx, nqy, mx, my
    hx = qx - px
    hy = qy - py
    r = ((x - px) * hx + (y - py) * hy) / (hx * hx + hy * hy)
    r = np.clip(r, 0.0, 1.0)
    phi = phi + r * scale
    phi = np.where(phi >= 1.0, np.nextafter(1.0, 0.0), phi)
    return phi.reshape(shape)


def curve_mu(phi1, phi2) -> np.ndarray:
    """mu(phi1, phi2) = min(|phi1 - phi2|, 1 - |phi1 - phi2|)^(1/2) of (6.1) (circle distance, square-rooted).

    Parameters
    ----------
    phi1, phi2 : array_like
        Curve parameters (modulo 1).

    Returns
    -------
    numpy.ndarray
        mu, broadcast shape.

    Raises
    ------
    ValueError
        Inputs not convertible to floats or not broadcastable.
    """
    d = np.abs(np.mod(np.asarray(phi1, float), 1.0) - np.mod(np.asarray(phi2, float), 1.0))
    return np.sqrt(np.minimum(d, 1.0 - d))


def locality_ratio(phi1, phi2, depth: int = 40, workspace: Workspace = UNIT) -> np.ndarray:
    """||SF(phi1) - SF(phi2)|| / (S mu(phi1, phi2)): (6.1) says this is <= C_SF (= 2 for Sierpinski).

    S is :attr:`Workspace.extent_m` (the side of the square; max(S, H) for a rectangle).

    Parameters
    ----------
    phi1, phi2 : array_like
        Curve parameters (finite).
    depth : int, default 40
        Recursion depth L (integer, 1..MAX_DEPTH = 52; ours).
    workspace : Workspace, default the unit square
        W (a rectangle carries the affinely mapped curve).

    Returns
    -------
    numpy.ndarray
        The ratio (0 where mu = 0).

    Raises
    ------
    ValueError
        As :func:`sf`.
    """
    x1 = sf(phi1, depth, workspace)
    x2 = sf(phi2, depth, workspace)
    mu = curve_mu(phi1, phi2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.linalg.norm(x1 - x2, axis=-1) / (workspace.extent_m * mu)
    return np.where(mu > 0, ratio, 0.0)


def curve_polyline(level: int, workspace: Workspace = UNIT) -> np.ndarray:
    """The level-``level`` construction curve of Fig. 6.2: centroids of the 2^level triangles in curve order.

    Parameters
    ----------
    level : int
        Construction level (integer, 1..52).
    workspace : Workspace, default the unit square
        W (a rectangle carries the affinely mapped curve).

    Returns
    -------
    numpy.ndarray, shape (2^level + 1, 2)
        Closed polyline (first point repeated at the end), m.

    Raises
    ------
    ValueError
        ``level`` not an integer in 1..52.
    """
    level = _check_depth(level)
    n = 2**level
    # the centroid of the triangle for interval [k/n, (k+1)/n) is SF of its midpoint moved to C:
    # compute vertices by evaluating SF at the interval ends and the triangle's right-angle vertex
    k = np.arange(n, dtype=float)
    a = sf(k / n, level, UNIT)
    b = sf((k + 1) / n, level, UNIT)
    # right-angle vertex: SF at the midpoint of the interval, one level deeper
    c = sf((k + 0.5) / n, min(level + 1, MAX_DEPTH), UNIT)
    cent = (a + b + c) / 3.0
    cent = np.vstack([cent, cent[:1]])
    return workspace.from_unit(cent) if workspace is not UNIT else cent
