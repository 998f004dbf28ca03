"""Costs of ch. 6: the communication cost over Voronoi cells (6.2)-(6.4), (6.21) and the total (6.3)/(6.11).

The sensors are i.i.d. with density p(x) on the square W. The robot, stopped at q_i,
receives from every sensor of its Voronoi cell W_i (Lemma 23). With the uncorrelated
channel of 6.2, E{1/Upsilon(x, q)} = alpha ||x - q||^n_PL with
alpha = exp((ln10/10)^2 chi^2_dB / 2) / alpha_PL (6.2), so the average communication power
is P_C(x, q) = ((2^R - 1)/K) alpha ||x - q||^n_PL (2.9), and the total communication energy
per period is

    E_C,tot = m sum_i int_{W_i} p(x) P_C(x, q_i) rho T_tot / (B R) dx.          (6.3)

The integral is evaluated on a :class:`Demand`: weighted points (x_j, w_j) with
sum_j w_j = 1, either a midpoint quadrature rule of the density p(x) over W (the planning
cost of the text, where the robot knows only p(x)), or the m realised sensor positions with
w_j = 1/m (the realised cost of one draw). The Voronoi cells are implicit: every point goes to
its nearest stop.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..comm import average_comm_power
from ..motion import MotionParams
from .sfc import Workspace

__all__ = [
    "ClusteringParams",
    "Demand",
    "uniform_density",
    "gaussian_mixture_density",
    "density_demand",
    "sensor_demand",
    "sample_sensors",
    "comm_cost_j",
    "assign_cells",
    "c1_constant",
    "no_clustering_cost_uniform_j",
]


@dataclasses.dataclass(frozen=True)
class ClusteringParams:
    """Parameters of the data-collection problem (6.3) (defaults: none; see 6.6 for the paper's values).

    Attributes
    ----------
    workspace: the workspace W (the square of side S, m, of the text, or a rectangle).
    m_sensors: number of sensors m.
    n_pl: path-loss exponent n_PL.
    chi2_db: total fading variance chi^2_dB = xi^2 + rho^2, dB^2 (uncorrelated channel, 6.2).
    alpha_pl_db: path-loss intercept alpha_PL,dB = CNR at 1 m, dB (CNR in 1/W: channel gain / noise power).
    rate_bits: spectral efficiency R, bits/s/Hz.
    p_b_th: target BER.
    bandwidth_hz: B, Hz.
    sensing_rate_bps: rho, bits/s per sensor.
    t_tot_s: period T_tot, s.
    varpi: weight of the motion cost in (6.3).
    motion: motion parameters kappa1..kappa4 of (2.17).

    Raises
    ------
    ValueError
        ``workspace`` not a Workspace or ``motion`` not a MotionParams; ``m_sensors`` not a
        positive integer; n_pl, rate_bits, bandwidth_hz, sensing_rate_bps, t_tot_s or varpi not
        finite and > 0; chi2_db not finite and >= 0; alpha_pl_db not finite; p_b_th outside
        (0, 0.2); m rho >= B R (6.2).
    """

    workspace: Workspace
    m_sensors: int
    n_pl: float
    chi2_db: float
    alpha_pl_db: float
    rate_bits: float
    p_b_th: float
    bandwidth_hz: float
    sensing_rate_bps: float
    t_tot_s: float
    varpi: float
    motion: MotionParams

    def __post_init__(self) -> None:
        if not isinstance(self.workspace, Workspace):
            raise ValueError("workspace must be a commaware.clustering.Workspace")
        if not isinstance(self.motion, MotionParams):
            raise ValueError("motion must be a commaware.motion.MotionParams")
        if isinstance(self.m_sensors, bool) or int(self.m_sensors) != self.m_sensors or self.m_sensors < 1:
            raise ValueError(f"m_sensors must be a positive integer, got {self.m_sensors!r}")
        for name in ("n_pl", "rate_bits", "bandwidth_hz", "sensing_rate_bps", "t_tot_s", "varpi"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.chi2_db) and self.chi2_db >= 0):
            raise ValueError(f"chi2_db must be finite and >= 0, got {self.chi2_db!r}")
        if not math.isfinite(self.alpha_pl_db):
            raise ValueError(f"alpha_pl_db must be finite, got {self.alpha_pl_db!r}")
        if not 0 < self.p_b_th < 0.2:
            raise ValueError(f"p_b_th must be in (0, 0.2), got {self.p_b_th!r}")
        if self.m_sensors * self.sensing_rate_bps >= self.bandwidth_hz * self.rate_bits:
            raise ValueError(
                "infeasible: m_sensors * sensing_rate_bps must be < bandwidth_hz * rate_bits (B R > m rho, 6.2); "
                f"got {self.m_sensors * self.sensing_rate_bps:g} >= {self.bandwidth_hz * self.rate_bits:g}"
            )

    def replace(self, **changes) -> "ClusteringParams":
        return dataclasses.replace(self, **changes)

    @property
    def side_m(self) -> float:
        """S of 6.3.2: the side of the square W; max(S, H) for a rectangle (:attr:`Workspace.extent_m`)."""
        return float(self.workspace.extent_m)

    @property
    def power_at_1m_w(self) -> float:
        """((2^R - 1)/K) alpha: average communication power at 1 m, W (2.9) with (6.2) at ||x - q|| = 1."""
        return float(average_comm_power(self.alpha_pl_db, self.chi2_db, self.rate_bits, self.p_b_th))

    @property
    def comm_coeff_j(self) -> float:
        """alpha (2^R - 1) rho T_tot / (K B R): energy per sensor per m^n_PL of distance, J/m^n (6.4)."""
        return self.power_at_1m_w * self.sensing_rate_bps * self.t_tot_s / (self.bandwidth_hz * self.rate_bits)

    @property
    def motion_budget_s(self) -> float:
        """T_mo = T_tot (1 - m rho/(B R)): time left for motion (constraint 4 of (6.3))."""
        return self.t_tot_s * (1.0 - self.m_sensors * self.sensing_rate_bps / (self.bandwidth_hz * self.rate_bits))


@dataclasses.dataclass(frozen=True)
class Demand:
    """Weighted points (x_j, w_j), sum w_j = 1, representing p(x) (quadrature) or realised sensors.

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Points, m (finite).
    weights : array_like, shape (n,)
        Weights (finite, >= 0, summing to 1 within 1e-9).
    kind : {"density", "sensors"}, default "density"
        What the points represent.

    Raises
    ------
    ValueError
        ``points_m`` not (n, 2); lengths differ or are 0; non-finite values or a negative
        weight; weights not summing to 1; ``kind`` unknown.
    """

    points_m: np.ndarray
    weights: np.ndarray
    kind: str = "density"

    def __post_init__(self) -> None:
        p = np.asarray(self.points_m, dtype=float)
        w = np.asarray(self.weights, dtype=float).reshape(-1)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ValueError(f"points_m must have shape (n, 2), got {p.shape}")
        if p.shape[0] != w.shape[0] or p.shape[0] == 0:
            raise ValueError(f"points_m and weights must have the same non-zero length, got {p.shape[0]}, {w.shape[0]}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(w))) or np.any(w < 0):
            raise ValueError("points_m must be finite and weights finite and >= 0")
        if not abs(w.sum() - 1.0) < 1e-9:
            raise ValueError(f"weights must sum to 1, got {w.sum()!r}")
        if self.kind not in ("density", "sensors"):
            raise ValueError(f"kind must be 'density' or 'sensors', got {self.kind!r}")
        object.__setattr__(self, "points_m", p)
        object.__setattr__(self, "weights", w)


def uniform_density(workspace: Workspace) -> Callable[[np.ndarray], np.ndarray]:
    """p(x) = 1/S^2 on W (6.3) (1/area on a rectangle).

    Parameters
    ----------
    workspace : Workspace
        W.

    Returns
    -------
    callable
        pdf(x (n, 2)) -> (n,), 1/m².

    Raises
    ------
    None
        (The returned function does not check its input.)
    """
    area = workspace.area_m2
    return lambda x: np.full(np.asarray(x).shape[0], 1.0 / area)


def gaussian_mixture_density(means_m, sigma_m: float, weights=None) -> Callable[[np.ndarray], np.ndarray]:
    """Unnormalised p~(x) = sum_i w_i N(x; eta_i, sigma^2 I) of 6.6 (normalised over W by the quadrature).

    Parameters
    ----------
    means_m : array_like, shape (k, 2)
        Means eta_i, m.
    sigma_m : float
        Standard deviation, m (finite, > 0).
    weights : array_like, shape (k,), optional
        Mixture weights (default equal).

    Returns
    -------
    callable
        pdf(x (n, 2)) -> (n,), 1/m².

    Raises
    ------
    ValueError
        ``means_m`` not (k, 2); ``sigma_m`` not finite and > 0.
    """
    mu = np.atleast_2d(np.asarray(means_m, dtype=float))
    if mu.shape[1] != 2:
        raise ValueError(f"means_m must have shape (k, 2), got {mu.shape}")
    if not (math.isfinite(sigma_m) and sigma_m > 0):
        raise ValueError(f"sigma_m must be > 0, got {sigma_m!r}")
    w = np.full(mu.shape[0], 1.0 / mu.shape[0]) if weights is None else np.asarray(weights, dtype=float)

    def pdf(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        r2 = ((x[:, None, :] - mu[None, :, :]) ** 2).sum(-1)
        return (np.exp(-0.5 * r2 / sigma_m**2) * w).sum(-1) / (2 * math.pi * sigma_m**2)

    return pdf


def density_demand(pdf: Callable[[np.ndarray], np.ndarray], workspace: Workspace, n_grid: int) -> Demand:
    """Midpoint quadrature of p(x) on W; p is normalised over W (6.6).

    n_grid cells along the longer side of W and round(n_grid H/S) (>= 2) along the shorter, so the
    cells stay nearly square on a rectangle (n_grid x n_grid on the square of the text).

    Parameters
    ----------
    pdf : callable
        pdf(x (n, 2)) -> (n,), any positive scale.
    workspace : Workspace
        W.
    n_grid : int
        Cells along the longer side (integer >= 2).

    Returns
    -------
    Demand
        kind "density".

    Raises
    ------
    ValueError
        ``n_grid`` not an integer >= 2; ``pdf`` values not finite and >= 0 with a positive sum.
    """
    if isinstance(n_grid, bool) or int(n_grid) != n_grid or n_grid < 2:
        raise ValueError(f"n_grid must be an integer >= 2, got {n_grid!r}")
    n = int(n_grid)
    w_m, h_m = workspace.side_m, workspace.height_m
    nx = n if w_m >= h_m else max(2, int(round(n * w_m / h_m)))
    ny = n if h_m >= w_m else max(2, int(round(n * h_m / w_m)))
    cx = (np.arange(nx) + 0.5) * (w_m / nx)
    cy = (np.arange(ny) + 0.5) * (h_m / ny)
    xx, yy = np.meshgrid(workspace.x0_m + cx, workspace.y0_m + cy)
    pts = np.column_stack([xx.ravel(), yy.ravel()])
    w = np.asarray(pdf(pts), dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("pdf must return finite, non-negative values with a positive integral over W")
    return Demand(pts, w / w.sum(), "density")


def sensor_demand(sensors_m) -> Demand:
    """The m realised sensor positions with weight 1/m each.

    Parameters
    ----------
    sensors_m : array_like, shape (m, 2)
        Sensor positions, m (m >= 1).

    Returns
    -------
    Demand
        kind "sensors".

    Raises
    ------
    ValueError
        ``sensors_m`` not (m >= 1, 2) or not finite.
    """
    s = np.asarray(sensors_m, dtype=float)
    if s.ndim != 2 or s.shape[0] == 0:
        raise ValueError(f"sensors_m must have shape (m, 2) with m >= 1, got {s.shape}")
    return Demand(s, np.full(s.shape[0], 1.0 / s.shape[0]), "sensors")


def sample_sensors(
    rng: np.random.Generator,
    m: int,
    workspace: Workspace,
    means_m=None,
    sigma_m: float | None = None,
) -> np.ndarray:
    """Draw m i.i.d. sensors: uniform on W, or from the equal-weight Gaussian mixture truncated to W (6.6).

    Parameters
    ----------
    rng : numpy.random.Generator
        Random source.
    m : int
        Number of sensors (positive integer).
    workspace : Workspace
        W.
    means_m : array_like, shape (k, 2), optional
        Mixture means, m (None: uniform).
    sigma_m : float, optional
        Mixture standard deviation, m (required with ``means_m``).

    Returns
    -------
    numpy.ndarray, shape (m, 2)
        Positions, m.

    Raises
    ------
    ValueError
        ``rng`` not a Generator; ``m`` not a positive integer.
    TypeError
        ``means_m`` given without ``sigma_m``.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    if int(m) != m or m < 1:
        raise ValueError(f"m must be a positive integer, got {m!r}")
    if means_m is None:
        return workspace.from_unit(rng.random((int(m), 2)))
    mu = np.atleast_2d(np.asarray(means_m, dtype=float))
    out = np.empty((0, 2))
    while out.shape[0] < m:
        k = rng.integers(0, mu.shape[0], size=2 * int(m))
        pts = mu[k] + sigma_m * rng.standard_normal((2 * int(m), 2))
        pts = pts[workspace.contains(pts)]
        out = np.vstack([out, pts])
    return out[: int(m)]


def assign_cells(demand: Demand, stops_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Voronoi assignment (Lemma 23): the nearest stop of every demand point.

    Parameters
    ----------
    demand : Demand
        Weighted points representing p(x) or the sensors.
    stops_m : array_like, shape (N, 2)
        Stops, m.

    Returns
    -------
    index : numpy.ndarray of int, shape (n,)
        Nearest stop.
    distance : numpy.ndarray, shape (n,)
        Distance to it, m.

    Raises
    ------
    ValueError
        ``stops_m`` not convertible to a finite (N, 2) array (scipy's k-d tree errors).
    """
    stops = np.atleast_2d(np.asarray(stops_m, dtype=float))
    if stops.shape[0] == 1:
        return np.zeros(demand.points_m.shape[0], dtype=int), np.linalg.norm(demand.points_m - stops[0], axis=1)
    dist, idx = cKDTree(stops).query(demand.points_m)
    return idx.astype(int), dist


def comm_cost_j(params: ClusteringParams, demand: Demand, stops_m: np.ndarray, cells=None) -> float:
    """E_C,tot of (6.3): m (alpha (2^R-1)/K) (rho T/(B R)) sum_i int_{W_i} p(x) ||x - q_i||^n dx.

    Parameters
    ----------
    params : ClusteringParams
        The problem.
    demand : Demand
        Weighted points representing p(x) or the sensors.
    stops_m : array_like, shape (N, 2)
        Stops q_i, m.
    cells : array_like of int, optional
        Fixed assignment of the demand points to stops (default: the Voronoi cells).

    Returns
    -------
    float
        Energy per period, J.

    Raises
    ------
    IndexError
        A ``cells`` entry not a stop index.
    ValueError
        ``stops_m`` not a valid (N, 2) array.
    """
    stops = np.atleast_2d(np.asarray(stops_m, dtype=float))
    if cells is None:
        _, dist = assign_cells(demand, stops)
    else:
        dist = np.linalg.norm(demand.points_m - stops[np.asarray(cells)], axis=1)
    return float(params.m_sensors * params.comm_coeff_j * np.dot(demand.weights, dist**params.n_pl))


def c1_constant(n_pl: float, n_gauss: int = 200) -> float:
    """C_1 = int_{[-1/2, 1/2]^2} ||x||^n_PL dx of (6.4) (Gauss-Legendre on the four quadrant squares).

    Parameters
    ----------
    n_pl : float
        Path-loss exponent.
    n_gauss : int, default 200
        Gauss-Legendre nodes per axis (ours).

    Returns
    -------
    float
        C_1 (dimensionless).

    Raises
    ------
    ValueError
        ``n_gauss`` < 1 (numpy's leggauss).
    """
    g, wg = np.polynomial.legendre.leggauss(n_gauss)
    u = 0.25 * (g + 1.0)  # nodes on [0, 1/2]
    wu = 0.25 * wg
    xx, yy = np.meshgrid(u, u)
    return float(4.0 * np.einsum("i,j,ij->", wu, wu, (xx**2 + yy**2) ** (0.5 * n_pl)))


def no_clustering_cost_uniform_j(params: ClusteringParams, n_gauss: int = 200) -> float:
    """E_tot,noCl,unif of (6.4): m alpha S^n (2^R - 1) rho T C_1/(K B R) (stop at the centre of W).

    On a rectangle S x H the factor S^n C_1 becomes the mean of ||x - centre||^n over W (the same
    Gauss-Legendre rule, on [0, S/2] x [0, H/2]); it equals S^n C_1 when H = S.

    Parameters
    ----------
    params : ClusteringParams
        The problem.
    n_gauss : int, default 200
        Gauss-Legendre nodes per axis.

    Returns
    -------
    float
        Energy per period, J.

    Raises
    ------
    ValueError
        ``n_gauss`` < 1.
    """
    ws = params.workspace
    if ws.is_square:
        moment = ws.side_m**params.n_pl * c1_constant(params.n_pl, n_gauss)
    else:
        g, wg = np.polynomial.legendre.leggauss(n_gauss)
        ux = 0.25 * ws.side_m * (g + 1.0)
        uy = 0.25 * ws.height_m * (g + 1.0)
        xx, yy = np.meshgrid(ux, uy, indexing="ij")
        moment = float(np.einsum("i,j,ij->", 0.5 * wg, 0.5 * wg, (xx**2 + yy**2) ** (0.5 * params.n_pl)))
    return float(params.m_sensors * params.comm_coeff_j * moment)
