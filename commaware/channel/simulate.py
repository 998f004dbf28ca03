"""Probabilistic channel simulator of (2.1) (the simulator of [68] used in Figs 3.5-3.7, 5.x).

gamma_dB(q) = alpha_PL,dB - 10 n_PL log10 ||q - q_b|| + gamma_SH(q) + gamma_MP(q):

* path loss with the distance clipped below at ``D_MIN_M`` = 1 m (the reference distance of
  alpha_PL): PL(d < 1 m) = PL(1 m), so the cell containing q_b is finite; :func:`sample_field`
  additionally never samples cells within ``exclude_radius_m`` of q_b;
* shadowing: a stationary zero-mean Gaussian field with covariance xi² exp(-d/beta), drawn
  exactly on a grid by circulant embedding (:func:`shadowing_on_grid`) or exactly at arbitrary
  points by a Cholesky factor (:func:`simulate_at_points`);
* multipath, uncorrelated from point to point:
  - ``"rician"``: 10 log10 |h|², h Rician with factor K_ric, power normalised E|h|² = 1, i.e.
    h = sqrt(K/(K+1)) + sqrt(1/(K+1)) CN(0, 1) (as in Figs 3.5-3.7).  Its dB value has mean
    below 0 and variance set by K (:func:`rician_db_moments`); with ``k_ric=None`` K is chosen
    so that the dB variance equals params.rho2_db (:func:`rician_k_for_variance`; possible for
    0 <= rho2_db < 31.0 dB², the Rayleigh (K = 0) value (10/ln 10)² pi²/6);
  - ``"lognormal"``: i.i.d. N(0, rho2_db) in dB;
  - ``"none"``: 0.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings

import numpy as np
import scipy.fft
import scipy.integrate
import scipy.linalg
import scipy.optimize
import scipy.special

from .fit import D_MIN_M, design_matrix, link_distances
from .types import ChannelError, ChannelParams, LinkSamples

__all__ = [
    "Grid",
    "make_grid",
    "SimulatedField",
    "MULTIPATH_MODELS",
    "RAYLEIGH_DB_VAR",
    "simulate_channel",
    "simulate_at_points",
    "sample_field",
    "shadowing_on_grid",
    "rician_db_moments",
    "rician_k_for_variance",
    "path_loss_db",
    "embedding_sqrt_eigs",
]

MULTIPATH_MODELS = ("rician", "lognormal", "none")
#: variance of 10 log10 |h|² for Rayleigh fading (K_ric = 0), dB²: (10/ln10)² pi²/6.
RAYLEIGH_DB_VAR = (10.0 / math.log(10.0)) ** 2 * math.pi**2 / 6.0
#: largest number of points simulate_at_points factorises densely (also the grid-size limit of
#: the exact dense fallback of shadowing_on_grid).
MAX_DENSE_POINTS = 6000
#: padding factors tried by the circulant embedding, and its eigenvalue tolerance (relative).
PADDING_FACTORS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0)
EIG_TOL = 1e-10


@dataclasses.dataclass(frozen=True, eq=False)
class Grid:
    """A regular 2-D grid: 1-D axes x_m (nx,) and y_m (ny,), m.

    Arrays on the grid have shape (ny, nx) (row = y index); ``points`` lists the cells in the
    same C order: points[k] = (x_m[k % nx], y_m[k // nx]).

    Parameters
    ----------
    x_m : array_like, shape (nx,)
        x axis, m: at least one finite coordinate, strictly increasing with regular spacing.
    y_m : array_like, shape (ny,)
        y axis, m: the same.

    Raises
    ------
    ValueError
        An axis empty or non-finite, or not strictly increasing with regular spacing
        (relative 1e-6).
    """

    x_m: np.ndarray
    y_m: np.ndarray

    def __post_init__(self) -> None:
        x = np.asarray(self.x_m, dtype=float).reshape(-1)
        y = np.asarray(self.y_m, dtype=float).reshape(-1)
        for nm, a in (("x_m", x), ("y_m", y)):
            if a.size == 0 or not np.all(np.isfinite(a)):
                raise ValueError(f"{nm}: needs at least one finite coordinate")
            if a.size > 1:
                st = np.diff(a)
                if not (np.all(st > 0) and np.allclose(st, st[0], rtol=1e-6, atol=0)):
                    raise ValueError(f"{nm}: grid axis must be strictly increasing with regular spacing")
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "y_m", y)

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx)."""
        return (self.y_m.size, self.x_m.size)

    @property
    def step_m(self) -> tuple[float, float]:
        """(dx, dy); an axis of a single cell has step 0."""
        dx = float(self.x_m[1] - self.x_m[0]) if self.x_m.size > 1 else 0.0
        dy = float(self.y_m[1] - self.y_m[0]) if self.y_m.size > 1 else 0.0
        return dx, dy

    @property
    def points(self) -> np.ndarray:
        """(nx*ny, 2) cell positions, C order of the (ny, nx) arrays."""
        X, Y = np.meshgrid(self.x_m, self.y_m)
        return np.column_stack([X.ravel(), Y.ravel()])


def make_grid(x_min: float, x_max: float, y_min: float, y_max: float, step_m: float) -> Grid:
    """Regular grid from x_min to x_max and y_min to y_max with spacing ``step_m``.

    Parameters
    ----------
    x_min, x_max, y_min, y_max : float
        Bounds of the grid, m (finite, max >= min).
    step_m : float
        Spacing of both axes, m (finite, > 0).

    Returns
    -------
    Grid
        Axes x_min + step_m·k, k = 0..floor((x_max − x_min)/step_m) (and likewise for y): the
        upper bound is included when the range is a multiple of ``step_m`` (to 1e-9 steps).

    Raises
    ------
    ValueError
        ``step_m`` not finite and > 0; a bound not finite or max < min.
    """
    if not (np.isfinite(step_m) and step_m > 0):
        raise ValueError(f"step_m: must be positive, got {step_m}")
    for lo, hi, nm in ((x_min, x_max, "x"), (y_min, y_max, "y")):
        if not (np.isfinite(lo) and np.isfinite(hi) and hi >= lo):
            raise ValueError(f"{nm}_max: must be >= {nm}_min, got [{lo}, {hi}]")
    nx = int(math.floor((x_max - x_min) / step_m + 1e-9)) + 1
    ny = int(math.floor((y_max - y_min) / step_m + 1e-9)) + 1
    return Grid(x_min + step_m * np.arange(nx), y_min + step_m * np.arange(ny))


@dataclasses.dataclass(frozen=True, eq=False)
class SimulatedField:
    """One draw of the channel (2.1) on a grid; every map has shape grid.shape = (ny, nx), dB.

    Parameters
    ----------
    grid : Grid
        The grid.
    q_b : numpy.ndarray, shape (2,)
        Transmitter position, m.
    params : ChannelParams
        The parameters drawn from.
    multipath : str
        The multipath model used.
    k_ric : float or None
        The Rician factor used (None unless multipath == "rician"; inf means no multipath).
    path_loss_db, shadowing_db, multipath_db : numpy.ndarray, shape (ny, nx)
        The three terms of (2.1), dB.
    total_db : numpy.ndarray, shape (ny, nx)
        path_loss_db + shadowing_db + multipath_db, the CNR, dB.

    Raises
    ------
    None
        No validation (built by :func:`simulate_channel`).
    """

    grid: Grid
    q_b: np.ndarray
    params: ChannelParams
    multipath: str
    k_ric: float | None
    path_loss_db: np.ndarray
    shadowing_db: np.ndarray
    multipath_db: np.ndarray
    total_db: np.ndarray


# --------------------------------------------------------------------------- pieces


def _check_params(params: ChannelParams) -> None:
    if not isinstance(params, ChannelParams):
        raise TypeError(f"params: expected ChannelParams, got {type(params).__name__}")
    for nm in ("alpha_db", "n_pl", "xi2_db", "beta_m", "rho2_db"):
        v = getattr(params, nm)
        if not np.isfinite(v):
            raise ChannelError(f"params.{nm}: must be finite, got {v}")
    if params.xi2_db < 0:
        raise ChannelError(f"params.xi2_db: must be >= 0, got {params.xi2_db}")
    if params.rho2_db < 0:
        raise ChannelError(f"params.rho2_db: must be >= 0, got {params.rho2_db}")
    if params.beta_m <= 0:
        raise ChannelError(f"params.beta_m: must be > 0, got {params.beta_m}")


def path_loss_db(params: ChannelParams, points, q_b) -> np.ndarray:
    """H_q theta_PL = alpha_PL,dB - 10 n_PL log10 max(||q - q_b||, D_MIN_M), dB (2.1), (3.1)."""
    H = design_matrix(link_distances(points, q_b))
    return H @ np.array([params.alpha_db, params.n_pl])


@functools.lru_cache(maxsize=256)
def rician_db_moments(k_ric: float) -> tuple[float, float]:
    """Mean and variance of 10 log10 |h|² for Rician h with factor K, E|h|² = 1.

    |h|² (K+1) = |sqrt(K) + n|², n ~ CN(0,1): a scaled non-central chi-square with 2 degrees of
    freedom.  Exact for K = 0 (Rayleigh: mean -10 gamma_E/ln10, variance (10/ln10)² pi²/6);
    otherwise by adaptive quadrature of its density.

    Parameters
    ----------
    k_ric : float
        Rician factor K (>= 0; inf: no fading).

    Returns
    -------
    mean_db : float
        Mean, dB (<= 0).
    var_db : float
        Variance, dB².

    Raises
    ------
    ValueError
        ``k_ric`` negative or NaN.
    """
    k = float(k_ric)
    if not (k >= 0):
        raise ValueError(f"k_ric: must be >= 0, got {k_ric}")
    c = 10.0 / math.log(10.0)
    if math.isinf(k):
        return 0.0, 0.0
    if k == 0.0:
        return -c * np.euler_gamma, RAYLEIGH_DB_VAR
    # density of x = |sqrt(K) + n|² (n ~ CN(0,1)): exp(-(x + K)) I0(2 sqrt(K x)); use the
    # scaled Bessel function for stability: exp(-(sqrt x - sqrt K)²) i0e(2 sqrt(K x)).
    sk = math.sqrt(k)

    def pdf(x):
        sx = math.sqrt(x)
        return math.exp(-((sx - sk) ** 2)) * scipy.special.i0e(2.0 * sk * sx)

    # integrate over u = ln x (smooth integrand, no log singularity at x = 0)
    hi = math.log((sk + 12.0) ** 2)

    def w(u):
        x = math.exp(u)
        return pdf(x) * x

    mid = math.log(max(k, 1e-12))
    kw = {"points": [mid], "limit": 400, "epsabs": 0.0, "epsrel": 1e-10}
    m0 = scipy.integrate.quad(w, -60.0, hi, **kw)[0]
    m1 = scipy.integrate.quad(lambda u: u * w(u), -60.0, hi, **kw)[0] / m0
    m2 = scipy.integrate.quad(lambda u: u * u * w(u), -60.0, hi, **kw)[0] / m0
    mean_ln = m1 - math.log(k + 1.0)
    var_ln = max(m2 - m1 * m1, 0.0)
    return c * mean_ln, c * c * var_ln


@functools.lru_cache(maxsize=256)
def rician_k_for_variance(rho2_db: float) -> float:
    """The Rician factor K whose dB fading variance Var[10 log10 |h|²] equals rho2_db.

    The variance decreases from RAYLEIGH_DB_VAR (K = 0) to 0 (K -> inf).

    Parameters
    ----------
    rho2_db : float
        Target variance, dB² (finite, 0 <= rho2_db < RAYLEIGH_DB_VAR ≈ 31.0 dB²).

    Returns
    -------
    float
        K (inf for rho2_db = 0; 0 when numerically indistinguishable from Rayleigh).

    Raises
    ------
    ChannelError
        (a ValueError) ``rho2_db`` negative or not finite, or >= RAYLEIGH_DB_VAR.
    """
    v = float(rho2_db)
    if v < 0 or not np.isfinite(v):
        raise ChannelError(f"params.rho2_db: must be finite and >= 0, got {rho2_db}")
    if v == 0.0:
        return math.inf
    if v >= RAYLEIGH_DB_VAR:
        raise ChannelError(
            f"params.rho2_db = {v:.3g} dB²: Rician multipath cannot exceed the Rayleigh variance "
            f"{RAYLEIGH_DB_VAR:.3f} dB²; pass k_ric or use multipath='lognormal'"
        )

    def g(logk):
        return math.log(rician_db_moments(math.exp(logk))[1]) - math.log(v)

    lo, hi = -20.0, 25.0
    if g(lo) <= 0:  # numerically indistinguishable from Rayleigh
        return 0.0
    return math.exp(scipy.optimize.brentq(g, lo, hi, xtol=1e-10))


def _multipath(n: int, multipath: str, params: ChannelParams, k_ric, rng) -> tuple[np.ndarray, float | None]:
    if multipath == "none":
        return np.zeros(n), None
    if multipath == "lognormal":
        return rng.standard_normal(n) * math.sqrt(params.rho2_db), None
    if multipath == "rician":
        k = rician_k_for_variance(params.rho2_db) if k_ric is None else float(k_ric)
        if not (k >= 0):
            raise ValueError(f"k_ric: must be >= 0, got {k_ric}")
        if math.isinf(k):
            return np.zeros(n), k
        los = math.sqrt(k / (k + 1.0))
        sc = math.sqrt(1.0 / (2.0 * (k + 1.0)))
        re = los + sc * rng.standard_normal(n)
        im = sc * rng.standard_normal(n)
        p = re * re + im * im
        return 10.0 * np.log10(np.maximum(p, 1e-300)), k
    raise ValueError(f"multipath: expected one of {MULTIPATH_MODELS}, got {multipath!r}")


# --------------------------------------------------------------------------- shadowing


@functools.lru_cache(maxsize=32)
def embedding_sqrt_eigs(nx: int, ny: int, dx: float, dy: float, beta_m: float) -> tuple[np.ndarray, int, float]:
    """sqrt(eigenvalues / M) of the circulant embedding of exp(-d/beta) (unit variance).

    The (ny, nx) grid is embedded in a (My, Mx) torus, M >= 2(n - 1); the base of the block
    circulant matrix is the correlation at the wrapped lags min(i, M - i) * step.  If the
    embedding has negative eigenvalues (possible in 2-D when beta is not small relative to the
    grid), the torus is enlarged (padding factor 1, 1.5, 2, 3, 4, 6, 8, 12, 16) until the most
    negative eigenvalue is above -1e-10 of the largest (round-off, set to 0).  Returns
    (sqrt(max(lambda, 0) / (Mx My)), padding index used, min lambda / max lambda).
    """
    last = None
    for i, f in enumerate(PADDING_FACTORS):
        Mx = 1 if nx == 1 else scipy.fft.next_fast_len(int(math.ceil(2 * (nx - 1) * f)))
        My = 1 if ny == 1 else scipy.fft.next_fast_len(int(math.ceil(2 * (ny - 1) * f)))
        ix = np.arange(Mx)
        iy = np.arange(My)
        lx = np.minimum(ix, Mx - ix) * dx
        ly = np.minimum(iy, My - iy) * dy
        base = np.exp(-np.hypot(ly[:, None], lx[None, :]) / beta_m)
        lam = scipy.fft.fft2(base).real
        rel = float(lam.min()) / float(lam.max())
        last = (lam, i, rel)
        if rel >= -EIG_TOL or (nx == 1 and ny == 1):
            break
    lam, i, rel = last
    lam = np.maximum(lam, 0.0)
    return np.sqrt(lam / lam.size), i, min(rel, 0.0)


@functools.lru_cache(maxsize=8)
def _dense_grid_factor(nx: int, ny: int, dx: float, dy: float, beta_m: float) -> np.ndarray:
    """Cholesky factor of the unit-variance grid correlation (fallback for small grids)."""
    X, Y = np.meshgrid(np.arange(nx) * dx, np.arange(ny) * dy)
    p = np.column_stack([X.ravel(), Y.ravel()])
    C = np.exp(-np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1) / beta_m)
    C.flat[:: C.shape[0] + 1] += 1e-12
    return scipy.linalg.cholesky(C, lower=True, check_finite=False)


def shadowing_on_grid(grid: Grid, xi2_db: float, beta_m: float, rng: np.random.Generator) -> np.ndarray:
    """Exact stationary Gaussian field with covariance xi² exp(-d/beta) on ``grid``, shape (ny, nx).

    Circulant embedding (Dietrich & Newsam 1997; Wood & Chan 1994): the covariance of the grid
    is the top-left block of a block-circulant covariance on a padded torus, diagonalised by the
    2-D FFT; with lambda its eigenvalues and Z = Z1 + i Z2 complex white noise,
    X = FFT2(sqrt(lambda / M) Z) has real part with exactly the wanted covariance.  O(M log M),
    no Cholesky of the grid.  Eigenvalues are cached per (grid, beta), so Monte Carlo draws
    on the same grid cost one FFT each.

    Negative eigenvalues (the embedding is not guaranteed non-negative definite in 2-D): the
    torus is enlarged step by step up to 16x (``embedding_sqrt_eigs``), which suffices unless
    beta is several times the grid extent.  If even 16x is not enough, grids of at most
    MAX_DENSE_POINTS cells are drawn exactly with a Cholesky factor of the grid covariance
    (they are small); larger grids keep the embedding with the negative eigenvalues set to 0
    and a RuntimeWarning saying so (the covariance is then approximate).

    Parameters
    ----------
    grid : Grid
        The grid (m).
    xi2_db : float
        Shadowing variance ξ², dB² (finite, >= 0; 0 gives zeros).
    beta_m : float
        Decorrelation distance β, m (finite, > 0).
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    numpy.ndarray, shape (ny, nx)
        Shadowing, dB.

    Raises
    ------
    ChannelError
        (a ValueError) ``xi2_db`` not finite and >= 0; ``beta_m`` not finite and > 0.
    """
    if not (np.isfinite(xi2_db) and xi2_db >= 0):
        raise ChannelError(f"xi2_db: must be finite and >= 0, got {xi2_db}")
    if not (np.isfinite(beta_m) and beta_m > 0):
        raise ChannelError(f"beta_m: must be finite and > 0, got {beta_m}")
    ny, nx = grid.shape
    if xi2_db == 0.0:
        return np.zeros((ny, nx))
    dx, dy = grid.step_m
    s, _, rel = embedding_sqrt_eigs(nx, ny, float(dx), float(dy), float(beta_m))
    if rel < -EIG_TOL:
        if nx * ny <= MAX_DENSE_POINTS:
            L = _dense_grid_factor(nx, ny, float(dx), float(dy), float(beta_m))
            return math.sqrt(xi2_db) * (L @ rng.standard_normal(nx * ny)).reshape(ny, nx)
        warnings.warn(
            f"shadowing_on_grid: circulant embedding has negative eigenvalues (min/max = {rel:.2e}) even "
            "with 16x padding; set to 0, the field covariance is approximate",
            RuntimeWarning,
            stacklevel=2,
        )
    z = rng.standard_normal(s.shape) + 1j * rng.standard_normal(s.shape)
    field = scipy.fft.fft2(s * z).real[:ny, :nx]
    return math.sqrt(xi2_db) * field


# --------------------------------------------------------------------------- simulators


def simulate_channel(
    params: ChannelParams,
    grid: Grid,
    q_b,
    rng: np.random.Generator,
    multipath: str = "rician",
    k_ric: float | None = None,
) -> SimulatedField:
    """One draw of the CNR (2.1) on ``grid`` for a transmitter at ``q_b`` (2-D), dB.

    Path loss clipped at D_MIN_M (see module doc), shadowing by :func:`shadowing_on_grid`,
    multipath per ``multipath``.

    Parameters
    ----------
    params : ChannelParams
        Parameters of (2.1) (α dB, n_PL, ξ² dB², β m, ρ² dB²).
    grid : Grid
        The grid, m.
    q_b : array_like, shape (2,)
        Transmitter position, m (finite).
    rng : numpy.random.Generator
        Random source.
    multipath : {"rician", "lognormal", "none"}, default "rician"
        Multipath model (module docstring; "rician" as in Figs 3.5-3.7).
    k_ric : float, optional
        Rician factor K (>= 0); None: the K whose dB variance is ``params.rho2_db``
        (:func:`rician_k_for_variance`).

    Returns
    -------
    SimulatedField
        The three terms of (2.1) and their sum, dB, shape (ny, nx).

    Raises
    ------
    TypeError
        ``params`` not a ChannelParams.
    ChannelError
        (a ValueError) a parameter not finite, ξ² or ρ² negative, β <= 0; ``q_b`` not a finite 2-D position;
        ``rho2_db`` >= RAYLEIGH_DB_VAR with "rician" and no ``k_ric``.
    TypeError
        ``grid`` not a Grid.
    ValueError
        ``multipath`` unknown; ``k_ric`` negative.
    """
    _check_params(params)
    if not isinstance(grid, Grid):
        raise TypeError(f"grid: expected Grid, got {type(grid).__name__}")
    qb = np.asarray(q_b, dtype=float).reshape(-1)
    if qb.shape != (2,) or not np.all(np.isfinite(qb)):
        raise ChannelError(f"q_b: expected a finite 2-D position for a 2-D grid, got {q_b!r}")
    if multipath not in MULTIPATH_MODELS:
        raise ValueError(f"multipath: expected one of {MULTIPATH_MODELS}, got {multipath!r}")
    shape = grid.shape
    pl = path_loss_db(params, grid.points, qb).reshape(shape)
    sh = shadowing_on_grid(grid, params.xi2_db, params.beta_m, rng)
    mp, k = _multipath(pl.size, multipath, params, k_ric, rng)
    mp = mp.reshape(shape)
    return SimulatedField(grid, qb, params, multipath, k, pl, sh, mp, pl + sh + mp)


def simulate_at_points(
    params: ChannelParams,
    points,
    q_b,
    rng: np.random.Generator,
    multipath: str = "rician",
    k_ric: float | None = None,
) -> dict[str, np.ndarray]:
    """One draw of the CNR (2.1) at arbitrary points (a path, a sample set), exactly.

    The shadowing is drawn from N(0, xi² exp(-D/beta)) by a Cholesky factor of the points'
    covariance (with a 1e-10 xi² jitter on the diagonal so coincident points are allowed), so
    up to MAX_DENSE_POINTS points; points may be 2-D or 3-D (matching q_b).

    Parameters
    ----------
    params : ChannelParams
        Parameters of (2.1) (α dB, n_PL, ξ² dB², β m, ρ² dB²).
    points : array_like, shape (n, d)
        Positions, m (finite; n <= MAX_DENSE_POINTS = 6000).
    q_b : array_like, shape (d,)
        Transmitter position, m.
    rng : numpy.random.Generator
        Random source.
    multipath : {"rician", "lognormal", "none"}, default "rician"
        Multipath model (module docstring; "rician" as in Figs 3.5-3.7).
    k_ric : float, optional
        Rician factor K (>= 0); None: the K whose dB variance is ``params.rho2_db``
        (:func:`rician_k_for_variance`).

    Returns
    -------
    dict
        "points" (n, d) m, "distance_m" (n,) (unclipped) m, "path_loss_db", "shadowing_db",
        "multipath_db", "total_db" (n,) dB, and "k_ric" (0-d array; nan unless rician).

    Raises
    ------
    TypeError
        ``params`` not a ChannelParams.
    ChannelError
        (a ValueError) a parameter not finite, ξ² or ρ² negative, β <= 0; ``points`` and ``q_b`` of different
        dimensions; a non-finite position; more than MAX_DENSE_POINTS points; ``rho2_db`` >=
        RAYLEIGH_DB_VAR with "rician" and no ``k_ric``.
    ValueError
        ``multipath`` unknown; ``k_ric`` negative.
    """
    _check_params(params)
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    qb = np.asarray(q_b, dtype=float).reshape(-1)
    if pts.shape[1] != qb.shape[0]:
        raise ChannelError(f"points: {pts.shape[1]}-D but q_b is {qb.shape[0]}-D")
    if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(qb))):
        raise ChannelError("points: non-finite position")
    n = pts.shape[0]
    if n > MAX_DENSE_POINTS:
        raise ChannelError(
            f"points: {n} points exceed the dense limit {MAX_DENSE_POINTS}; use simulate_channel on a grid"
        )
    if multipath not in MULTIPATH_MODELS:
        raise ValueError(f"multipath: expected one of {MULTIPATH_MODELS}, got {multipath!r}")
    pl = path_loss_db(params, pts, qb)
    if params.xi2_db > 0:
        diff = pts[:, None, :] - pts[None, :, :]
        C = params.xi2_db * np.exp(-np.sqrt(np.einsum("ijk,ijk->ij", diff, diff)) / params.beta_m)
        C.flat[:: n + 1] += 1e-10 * params.xi2_db
        L = scipy.linalg.cholesky(C, lower=True, check_finite=False)
        sh = L @ rng.standard_normal(n)
    else:
        sh = np.zeros(n)
    mp, k = _multipath(n, multipath, params, k_ric, rng)
    return {
        "points": pts,
        "distance_m": np.linalg.norm(pts - qb, axis=1),
        "path_loss_db": pl,
        "shadowing_db": sh,
        "multipath_db": mp,
        "total_db": pl + sh + mp,
        "k_ric": np.array(np.nan if k is None else k),
    }


def sample_field(
    field: SimulatedField,
    fraction: float,
    rng: np.random.Generator,
    exclude_radius_m: float = D_MIN_M,
    name: str = "simulated",
) -> tuple[LinkSamples, np.ndarray]:
    """A priori samples at a random ``fraction`` of the grid cells (the dissertation uses 5 %, 10 %).

    round(fraction * nx * ny) distinct cells are drawn uniformly without replacement among the
    cells at distance >= exclude_radius_m from q_b (so the clipped path loss near the
    transmitter is never sampled).

    Parameters
    ----------
    field : SimulatedField
        The draw to sample.
    fraction : float
        Fraction of the cells, in (0, 1].
    rng : numpy.random.Generator
        Random source.
    exclude_radius_m : float, default D_MIN_M = 1 m
        Cells nearer q_b than this are never sampled, m (>= 0).
    name : str, default "simulated"
        Name of the samples (messages).

    Returns
    -------
    samples : LinkSamples
        Positions (m) and CNR (dB) of the drawn cells.
    index : numpy.ndarray of int
        Flat indices into the (ny, nx) maps, sorted ascending (rows of grid.points).

    Raises
    ------
    TypeError
        ``field`` not a SimulatedField.
    ValueError
        ``fraction`` not in (0, 1] or giving less than one sample; ``exclude_radius_m`` not
        finite and >= 0; more samples requested than eligible cells.
    """
    if not isinstance(field, SimulatedField):
        raise TypeError(f"field: expected SimulatedField, got {type(field).__name__}")
    if not (np.isfinite(fraction) and 0 < fraction <= 1):
        raise ValueError(f"fraction: must be in (0, 1], got {fraction}")
    if not (np.isfinite(exclude_radius_m) and exclude_radius_m >= 0):
        raise ValueError(f"exclude_radius_m: must be >= 0, got {exclude_radius_m}")
    pts = field.grid.points
    eligible = np.flatnonzero(np.linalg.norm(pts - field.q_b, axis=1) >= exclude_radius_m)
    n = int(round(fraction * pts.shape[0]))
    if n < 1:
        raise ValueError(f"fraction: {fraction} of {pts.shape[0]} cells is less than one sample")
    if n > eligible.size:
        raise ValueError(
            f"fraction: {n} samples requested but only {eligible.size} cells lie outside "
            f"exclude_radius_m = {exclude_radius_m} m of q_b"
        )
    idx = np.sort(rng.choice(eligible, size=n, replace=False))
    samples = LinkSamples(pts[idx], field.total_db.ravel()[idx], field.q_b, name)
    return samples, idx
