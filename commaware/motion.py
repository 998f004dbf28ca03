"""Motion energy models of the dissertation (ch. 2.3).

Power model (2.14) without the terms κ5 u, κ6 u v (zero net contribution for rest-to-rest
motion):  P_M = κ1 v² + κ2 v + κ3 u² + κ4 (v: speed in m/s, u: acceleration in m/s²).

Units: κ1 in W·s²/m², κ2 in W·s/m, κ3 in W·s⁴/m², κ4 in W, v_max in m/s; distances ``d_m``
in m, times ``t_s`` in s, energies in J.

Models
------
- :func:`energy_accel` — (2.17), the optimal rest-to-rest energy with acceleration cost
  (optimal control (2.15)–(2.16), :func:`optimal_control_accel`); convex in t (Lemma 3).
- :func:`energy_quadratic` — (2.22), constant speed, no acceleration cost (κ3 = 0),
  with optimal time/speed (2.23)/(2.24).
- :func:`energy_linear` — (2.25) κ2 d + κ4 t, minimised at full speed: (2.26) κ_M d.

The velocity bound v_max belongs to the constant-speed models (2.21)–(2.26). The
acceleration model (2.15)–(2.17) has no velocity bound in the dissertation; the functions
for it (``energy_accel``, ``optimal_time_accel``, ``optimal_control_accel``) ignore
``v_max`` (the peak speed of the optimal profile is returned by ``AccelControl.v_peak``
so a caller can check it).

Conventions at d = 0 (the robot does not move): the d-dependent term is 0 at every t, so
E = κ4 t (= κ2·d = 0 at t = 0); the optimal time is 0. For d > 0 and t = 0 the energy is
+inf (definition below (2.17)). All functions are numpy-vectorised over d and t.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = [
    "MotionParams",
    "AccelControl",
    "energy_accel",
    "energy_accel_dt",
    "energy_accel_d2t",
    "optimal_control_accel",
    "optimal_time_accel",
    "energy_quadratic",
    "optimal_time_quadratic",
    "optimal_speed_quadratic",
    "energy_linear",
    "kappa_m",
    "energy_linear_min",
]


@dataclasses.dataclass(frozen=True)
class MotionParams:
    """Coefficients of the motion power model (2.14)/(2.21)/(2.25).

    All must be >= 0 (v_max > 0), not NaN; κ1..κ4 finite. Values are stored as floats.

    Parameters
    ----------
    kappa1 : float
        κ1, W·s²/m² (v² term).
    kappa2 : float
        κ2, W·s/m (v term).
    kappa3 : float, default 0
        κ3, W·s⁴/m² (u² term; 0 = no acceleration cost).
    kappa4 : float, default 0
        κ4, W (constant power while moving).
    v_max : float, default inf
        Speed bound of the constant-speed models, m/s (> 0; inf = none).

    Raises
    ------
    ValueError
        A field not convertible to float, NaN or negative; κ1..κ4 infinite; v_max <= 0.
    """

    kappa1: float
    kappa2: float
    kappa3: float = 0.0
    kappa4: float = 0.0
    v_max: float = math.inf

    def __post_init__(self) -> None:
        for f in ("kappa1", "kappa2", "kappa3", "kappa4", "v_max"):
            val = getattr(self, f)
            try:
                x = float(val)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"MotionParams.{f} must be a number, got {val!r}") from exc
            if math.isnan(x) or x < 0:
                raise ValueError(f"MotionParams.{f} must be >= 0, got {val!r}")
            if f != "v_max" and math.isinf(x):
                raise ValueError(f"MotionParams.{f} must be finite, got {val!r}")
            object.__setattr__(self, f, x)
        if self.v_max <= 0:
            raise ValueError(f"MotionParams.v_max must be > 0, got {self.v_max!r}")

    @property
    def omega(self) -> float:
        """√(κ1/κ3) in 1/s (inf when κ3 = 0)."""
        if self.kappa3 == 0.0:
            return math.inf
        return math.sqrt(self.kappa1 / self.kappa3)


# ----------------------------------------------------------------------------- helpers
def _arr(x, name: str, *, allow_inf: bool = False) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {x!r}") from exc
    if np.any(np.isnan(a)):
        raise ValueError(f"{name} contains NaN")
    if not allow_inf and np.any(np.isinf(a)):
        raise ValueError(f"{name} must be finite")
    if np.any(a < 0):
        raise ValueError(f"{name} must be >= 0 (min given: {np.min(a)!r})")
    return a


def _out(a):
    a = np.asarray(a, dtype=float)
    return a[()] if a.ndim == 0 else a


def _check_p(p) -> MotionParams:
    if not isinstance(p, MotionParams):
        raise ValueError(f"p must be a MotionParams, got {type(p).__name__}")
    return p


# Taylor coefficients of tanh y = Σ_k C[k] y^(2k+1) (k = 0..7).
_TANH_C = np.array(
    [
        1.0,
        -1.0 / 3.0,
        2.0 / 15.0,
        -17.0 / 315.0,
        62.0 / 2835.0,
        -1382.0 / 155925.0,
        21844.0 / 6081075.0,
        -929569.0 / 638512875.0,
    ]
)
_K = np.arange(_TANH_C.size)
# Below this y = ω t / 2 the cancelling differences are evaluated by their series
# (truncation error < 1e-16 relative; the direct forms lose ~3e-14 relative at y = 0.1).
_Y_SERIES = 0.1


def _poly_y2(coef: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Σ_j coef[j] y^(2j) (Horner in y²)."""
    y2 = y * y
    acc = np.zeros_like(y)
    for c in coef[::-1]:
        acc = acc * y2 + c
    return acc


# s(y) = 3 (y - tanh y) / y³ = -3 Σ_{k>=1} C[k] y^(2k-2)         (-> 1 as y -> 0)
_S_COEF = -3.0 * _TANH_C[1:]
# r(y) = 3 (tanh y - y sech² y) / (2 y³) = -3 Σ_{k>=1} k C[k] y^(2k-2)   (-> 1)
_R_COEF = -3.0 * _K[1:] * _TANH_C[1:]
# tanh(y)/y = Σ_k C[k] y^(2k)
_TQ_COEF = _TANH_C.copy()


def _small_y_factors(y):
    """(s, r, tq) of the series above, valid for 0 <= y < _Y_SERIES."""
    return _poly_y2(_S_COEF, y), _poly_y2(_R_COEF, y), _poly_y2(_TQ_COEF, y)


def _sech2(y):
    """sech² y for y >= 0 without overflow."""
    e = np.exp(-2.0 * y)
    return 4.0 * e / (1.0 + e) ** 2


def _accel_terms(d, t, p: MotionParams, order: int):
    """The d-dependent term E1(d, t) = κ1 d²/g1 of (2.17) and its t-derivatives.

    g1 = t - 2√(κ3/κ1) tanh(ωt/2), ω = √(κ1/κ3). Two exact rewritings are used:
    for y = ωt/2 >= 0.1,  E1 = κ1 d²/g1, E1' = -κ1 d² tanh²y/g1², E1'' = 2κ1 d² tanh y
    (tanh y - y sech²y)/g1³ (2.18); for y < 0.1 the same quantities as
    E1 = 12κ3d²/(t³ s), E1' = -36κ3d² tq²/(t⁴ s²), E1'' = 144κ3d² tq r/(t⁵ s³) with the
    series s, r, tq -> 1 (so κ1 = 0 gives the pure-acceleration cost 12κ3 d²/t³).
    Returns a list [E1, E1', E1''][:order+1]; entries at t = 0 are (+inf, -inf, +inf) for
    d > 0 and 0 for d = 0.
    """
    d, t = np.broadcast_arrays(np.asarray(d, float), np.asarray(t, float))
    shape = d.shape
    d = d.ravel()
    t = t.ravel()
    res = [np.zeros(d.shape) for _ in range(order + 1)]
    k1, k3 = p.kappa1, p.kappa3
    move = d > 0
    zero_t = move & (t == 0)
    ok = move & (t > 0)
    signs = (np.inf, -np.inf, np.inf)
    for j in range(order + 1):
        res[j][zero_t] = signs[j]
    if np.any(ok):
        dd, tt = d[ok], t[ok]
        if k3 == 0.0:  # (2.22): κ1 d²/t
            vals = [k1 * dd**2 / tt, -k1 * dd**2 / tt**2, 2.0 * k1 * dd**2 / tt**3]
        else:
            om = math.sqrt(k1 / k3)
            y = 0.5 * om * tt
            small = y < _Y_SERIES
            vals = [np.empty_like(tt) for _ in range(3)]
            if np.any(small):
                ds, ts, ys = dd[small], tt[small], y[small]
                s, r, tq = _small_y_factors(ys)
                vals[0][small] = 12.0 * k3 * ds**2 / (ts**3 * s)
                vals[1][small] = -36.0 * k3 * ds**2 * tq**2 / (ts**4 * s**2)
                vals[2][small] = 144.0 * k3 * ds**2 * tq * r / (ts**5 * s**3)
            big = ~small
            if np.any(big):
                db_, tb, yb = dd[big], tt[big], y[big]
                th = np.tanh(yb)
                g1 = tb - (2.0 / om) * th
                vals[0][big] = k1 * db_**2 / g1
                vals[1][big] = -k1 * db_**2 * th**2 / g1**2
                vals[2][big] = 2.0 * k1 * db_**2 * th * (th - yb * _sech2(yb)) / g1**3
        for j in range(order + 1):
            res[j][ok] = vals[j]
    return [r_.reshape(shape) for r_ in res]


# ----------------------------------------------------------------------------- (2.17)
def energy_accel(d_m, t_s, p: MotionParams):
    """Optimal rest-to-rest motion energy with acceleration cost (2.17).

    E_M(d, t) = κ1 d² / (t - 2√(κ3/κ1) (e^{ωt} - 1)/(e^{ωt} + 1)) + κ2 d + κ4 t,
    ω = √(κ1/κ3); (e^x - 1)/(e^x + 1) = tanh(x/2) is used, and for ωt/2 < 0.1 the
    denominator (which behaves like κ1 t³/(12 κ3)) is evaluated by its series, so the
    result is accurate from t ~ 1e-9 s to t ~ 1e9 s. Limits: t -> 0 with d > 0 gives +inf
    (returned at t = 0, definition below (2.17)); κ3 = 0 gives (2.22) κ1 d²/t + κ2 d + κ4 t;
    κ1 = 0 gives 12 κ3 d²/t³ + κ2 d + κ4 t. d = 0 gives κ4 t. ``v_max`` is ignored.

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    t_s : array_like
        Motion time, s (finite, >= 0), broadcast against ``d_m``.
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Energy, J (+inf at t = 0, d > 0).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    t = _arr(t_s, "t_s", allow_inf=False)
    (e1,) = _accel_terms(d, t, p, 0)
    return _out(e1 + p.kappa2 * d + p.kappa4 * t)


def energy_accel_dt(d_m, t_s, p: MotionParams):
    """∂E_M/∂t of (2.17): -κ1 d² g1'/g1² + κ4 (g1' = tanh²(ωt/2)).

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    t_s : array_like
        Motion time, s (finite, >= 0), broadcast against ``d_m``.
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Derivative, W (-inf at t = 0, d > 0).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    t = _arr(t_s, "t_s", allow_inf=False)
    _, e1p = _accel_terms(d, t, p, 1)
    return _out(e1p + p.kappa4 * np.ones_like(e1p))


def energy_accel_d2t(d_m, t_s, p: MotionParams):
    """∂²E_M/∂t² of (2.17), (2.18): κ1 d² (2 g1'² - g1'' g1)/g1³.

    With y = ωt/2: 2g1'² - g1''g1 = 2 tanh y (tanh y - y sech² y) (equal to the text's
    2 g2 (e^x - 1)/(e^x + 1)³, x = ωt); positive for t > 0, d > 0 (Lemma 3).

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    t_s : array_like
        Motion time, s (finite, >= 0), broadcast against ``d_m``.
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Second derivative, W/s (+inf at t = 0, d > 0).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    t = _arr(t_s, "t_s", allow_inf=False)
    return _out(_accel_terms(d, t, p, 2)[2])


@dataclasses.dataclass(frozen=True)
class AccelControl:
    """Optimal control (2.16) of the rest-to-rest problem (2.15) for one (d, t).

    u*(τ) = θ1 exp(ωτ) + θ2 exp(-ωτ), ω = √(κ1/κ3), with
    θ1 = ω d / ((2/ω - t) e^{ωt} - 2/ω - t) and θ2 = -θ1 exp(ω t).

    Note on the text: the dissertation prints θ2 = -θ1 exp((κ1/κ3) t). The condition
    v(t) = ∫u = 0 gives θ1 (e^{ωt} - 1) = -θ2 (1 - e^{-ωt}), i.e. θ2 = -θ1 exp(√(κ1/κ3) t);
    the printed exponent is a typo (it is not even dimensionally consistent) and the
    corrected one is implemented (verified in tests: q(t) = d, v(t) = 0, and the cost
    integral equals (2.17)).

    ``theta1``/``theta2`` are reported as numbers (they under/overflow to 0/inf for
    ωt ≳ 700); :meth:`u`, :meth:`v`, :meth:`q` are evaluated in a rescaled form that is
    stable for all ωt, including κ1 = 0 (ω = 0: the cubic minimum-acceleration profile
    u = 6d/t² (1 - 2τ/t)). Units: u in m/s², v in m/s, q in m, τ in s.

    Parameters
    ----------
    d_m : float
        Distance d, m.
    t_s : float
        Motion time t, s.
    omega : float
        ω = √(κ1/κ3), 1/s.
    theta1, theta2 : float
        θ1, θ2 of (2.16), m/s² (NaN when ω = 0).

    Raises
    ------
    None
        The constructor does not validate; build it with :func:`optimal_control_accel`, which does.
    """

    d_m: float
    t_s: float
    omega: float
    theta1: float
    theta2: float

    def _y(self) -> float:
        return 0.5 * self.omega * self.t_s

    def u(self, tau_s):
        """Acceleration u*(τ), m/s²."""
        tau = np.asarray(tau_s, dtype=float)
        d, T, om, y = self.d_m, self.t_s, self.omega, self._y()
        if d == 0.0:
            return _out(np.zeros_like(tau))
        if y < _Y_SERIES:
            s = float(_poly_y2(_S_COEF, np.array(y)))
            sig = tau - 0.5 * T
            return _out(-12.0 * d / (T**3 * s * math.cosh(y)) * sig * _shc(om * sig))
        D = -2.0 * (1.0 + math.exp(-2.0 * y)) * _h_direct(y)
        return _out(om**2 * d / D * (np.exp(om * (tau - T)) - np.exp(-om * tau)))

    def v(self, tau_s):
        """Speed v*(τ) = ∫_0^τ u*, m/s."""
        tau = np.asarray(tau_s, dtype=float)
        d, T, om, y = self.d_m, self.t_s, self.omega, self._y()
        if d == 0.0:
            return _out(np.zeros_like(tau))
        if y < _Y_SERIES:
            s = float(_poly_y2(_S_COEF, np.array(y)))
            sig = tau - 0.5 * T
            # (cosh(ωσ) - cosh y)/ω² without cancellation in ω
            core = 0.5 * sig**2 * _shc(0.5 * om * sig) ** 2 - 0.125 * T**2 * _shc(0.5 * y) ** 2
            return _out(-12.0 * d / (T**3 * s * math.cosh(y)) * core)
        D = -2.0 * (1.0 + math.exp(-2.0 * y)) * _h_direct(y)
        ex = math.exp(-2.0 * y)
        return _out(om * d / D * (np.exp(om * (tau - T)) - ex + np.exp(-om * tau) - 1.0))

    def q(self, tau_s):
        """Position q*(τ) = ∫_0^τ v*, m (q(0) = 0, q(t) = d)."""
        tau = np.asarray(tau_s, dtype=float)
        d, T, om, y = self.d_m, self.t_s, self.omega, self._y()
        if d == 0.0:
            return _out(np.zeros_like(tau))
        if y < _Y_SERIES:
            s = float(_poly_y2(_S_COEF, np.array(y)))
            sig = tau - 0.5 * T
            z2 = (om * sig) ** 2
            # (shc(z) - 1)/ω² = σ² (1/6 + z²/120 + z⁴/5040 + z⁶/362880), |z| <= y < 0.1
            a = sig**2 * (1 / 6 + z2 * (1 / 120 + z2 * (1 / 5040 + z2 / 362880)))
            b = 0.125 * T**2 * _shc(0.5 * y) ** 2  # (cosh y - 1)/ω²
            return _out(0.5 * d - 12.0 * d / (T**3 * s * math.cosh(y)) * sig * (a - b))
        D = -2.0 * (1.0 + math.exp(-2.0 * y)) * _h_direct(y)
        ex = math.exp(-2.0 * y)
        x_tau = om * tau
        return _out(
            d / D * (np.exp(om * (tau - T)) - ex - x_tau * ex + 1.0 - np.exp(-x_tau) - x_tau)
        )

    @property
    def v_peak(self) -> float:
        """Peak speed v*(t/2), m/s."""
        return float(self.v(0.5 * self.t_s))


def _shc(z):
    """sinh(z)/z, = 1 at z = 0."""
    z = np.asarray(z, dtype=float)
    az = np.abs(z)
    small = az < 1e-4
    safe = np.where(small, 1.0, z)
    return np.where(small, 1.0 + z * z / 6.0, np.sinh(safe) / safe)


def _h_direct(y: float) -> float:
    """y - tanh y (direct; used only for y >= 0.1)."""
    return y - math.tanh(y)


def optimal_control_accel(d_m: float, t_s: float, p: MotionParams) -> AccelControl:
    """θ1, θ2 of (2.16) and the optimal profile u*(τ), v*(τ), q*(τ) for scalar d >= 0, t > 0.

    Requires κ3 > 0 (with κ3 = 0 there is no acceleration cost and the optimum (2.22) is the
    constant-speed, impulsive-acceleration profile). See :class:`AccelControl` for the
    corrected θ2 (the text's exp((κ1/κ3)t) is a typo for exp(√(κ1/κ3) t)).

    Parameters
    ----------
    d_m : float
        Distance d, m (finite, >= 0).
    t_s : float
        Motion time t, s (finite, > 0).
    p : MotionParams
        Motion coefficients; κ3 > 0.

    Returns
    -------
    AccelControl
        θ1, θ2 (m/s²; NaN when κ1 = 0) and the profiles u (m/s²), v (m/s), q (m).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        ``t_s`` = 0; ``p.kappa3`` = 0.
    TypeError
        ``d_m`` or ``t_s`` not a scalar (more than one element).
    """
    p = _check_p(p)
    d = float(_arr(d_m, "d_m"))
    t = float(_arr(t_s, "t_s"))
    if t <= 0:
        raise ValueError(f"t_s must be > 0 for the optimal control, got {t_s!r}")
    if p.kappa3 == 0.0:
        raise ValueError("optimal_control_accel needs p.kappa3 > 0 (acceleration cost)")
    om = p.omega
    if om == 0.0:  # κ1 = 0: u = θ1 + θ2 e^0 form degenerates; report the polynomial limit
        theta1 = math.nan
        theta2 = math.nan
    else:
        x = om * t
        with np.errstate(over="ignore"):
            ex = float(np.exp(np.float64(x)))
        den = (2.0 / om - t) * ex - 2.0 / om - t
        theta1 = om * d / den if np.isfinite(den) else 0.0
        theta2 = -theta1 * ex if np.isfinite(ex) else -(om**2) * d / (
            -2.0 * (1.0 + math.exp(-x)) * _h_direct(0.5 * x)
        )
    return AccelControl(d_m=d, t_s=t, omega=om, theta1=theta1, theta2=theta2)


def optimal_time_accel(d_m, p: MotionParams, t_max=None):
    """Motion time minimising (2.17) for each d (convex in t by Lemma 3).

    Solves ∂E_M/∂t = 0 (the derivative is increasing) by a vectorised bracket expansion and
    bisection in log t (to ~1e-15 relative), then clips to ``t_max``. κ4 = 0 makes E_M
    decreasing in t: the result is ``t_max`` (inf if None). d = 0 gives 0. ``v_max`` is
    ignored (see module docstring).

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max); needs κ1 > 0 or κ3 > 0 (otherwise
        E_M = κ2 d + κ4 t has no minimiser for d > 0).
    t_max : array_like, optional
        Upper bound on the time, s (>= 0, inf allowed; broadcast against ``d_m``; None = unbounded).

    Returns
    -------
    float or numpy.ndarray
        Optimal time, s.

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; κ1 = κ3 = 0; ``d_m`` not numeric, NaN, infinite or negative;
        ``t_max`` not numeric, NaN or negative; shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    if p.kappa1 == 0.0 and p.kappa3 == 0.0:
        raise ValueError("optimal_time_accel needs p.kappa1 > 0 or p.kappa3 > 0")
    tmax = np.inf if t_max is None else _arr(t_max, "t_max", allow_inf=True)
    d, tmax = np.broadcast_arrays(d, np.asarray(tmax, float))
    out = np.where(d > 0, tmax, 0.0).astype(float)  # d = 0 -> 0; κ4 = 0 -> t_max
    act = d > 0
    if p.kappa4 == 0.0 or not np.any(act):
        return _out(out)
    da = d[act]

    def f(logt):  # ∂E/∂t at t = exp(logt), increasing in logt (Lemma 3)
        return _accel_terms(da, np.exp(logt), p, 1)[1] + p.kappa4

    # initial guess: the larger of the two pure regimes, (2.23) and 12κ3d²/t³ + κ4 t
    g = np.maximum(
        math.sqrt(p.kappa1 / p.kappa4) * da if p.kappa1 > 0 else 0.0,
        (36.0 * p.kappa3 * da**2 / p.kappa4) ** 0.25 if p.kappa3 > 0 else 0.0,
    )
    lo = np.log(g)
    hi = lo.copy()
    while True:  # expand the bracket (vectorised; terminates since f -> -inf / κ4 > 0)
        m = f(lo) > 0
        if not m.any():
            break
        lo[m] -= 2.0
    while True:
        m = f(hi) < 0
        if not m.any():
            break
        hi[m] += 2.0
    for _ in range(200):  # vectorised bisection in log t, down to adjacent floats
        mid = 0.5 * (lo + hi)
        pos = f(mid) > 0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
        if np.all(hi - lo <= 4e-16 * np.maximum(1.0, np.abs(lo))):
            break
    tstar = np.exp(0.5 * (lo + hi))
    out[act] = np.minimum(tstar, tmax[act])
    return _out(out)


# ----------------------------------------------------------------------------- (2.21)–(2.26)
def _t_min(d, p: MotionParams):
    return d / p.v_max  # 0 when v_max = inf


_RTOL_VMAX = 1e-12  # t >= d/v_max is checked with this relative slack (rounding)


def energy_quadratic(d_m, t_s, p: MotionParams):
    """Constant-speed motion energy (2.22): κ1 d²/t + κ4 t + κ2 d.

    Defined for t >= d/v_max; for t < d/v_max (speed above v_max, infeasible) the result is
    +inf rather than an error, so the function can be used directly as a cost with the
    bound as an implicit constraint (a relative slack of 1e-12 absorbs rounding of d/v_max).
    d > 0, t = 0 gives +inf; d = 0 gives κ4 t. ``kappa3`` is ignored.

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    t_s : array_like
        Motion time, s (finite, >= 0), broadcast against ``d_m``.
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Energy, J (+inf where infeasible).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    t = _arr(t_s, "t_s", allow_inf=False)
    d, t = np.broadcast_arrays(d, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(d > 0, p.kappa1 * d**2 / np.where(t > 0, t, 1.0), 0.0)
    first = np.where((d > 0) & (t == 0), np.inf, first)
    e = first + p.kappa4 * t + p.kappa2 * d
    infeasible = t < _t_min(d, p) * (1.0 - _RTOL_VMAX)
    return _out(np.where(infeasible, np.inf, e))


def optimal_speed_quadratic(p: MotionParams) -> float:
    """Speed minimising (2.22) (2.24): √(κ4/κ1) if v_max > √(κ4/κ1), else v_max.

    κ1 = 0 gives v_max (inf if unbounded); κ4 = 0 (and κ1 > 0) gives 0 (move as slowly as
    possible, t -> inf); κ1 = κ4 = 0 (E independent of speed) returns v_max by convention.

    Parameters
    ----------
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float
        Speed, m/s.

    Raises
    ------
    ValueError
        ``p`` not a MotionParams.
    """
    p = _check_p(p)
    if p.kappa1 == 0.0:
        return p.v_max
    v_star = math.sqrt(p.kappa4 / p.kappa1)
    return v_star if p.v_max > v_star else p.v_max


def optimal_time_quadratic(d_m, p: MotionParams):
    """Motion time minimising (2.22) (2.23): √(κ1/κ4) d if v_max > √(κ4/κ1), else d/v_max.

    Equals d / optimal_speed_quadratic(p) (κ4 = 0: inf for d > 0; d = 0: 0).

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Time, s.

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` not numeric, NaN, infinite or negative.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    v = optimal_speed_quadratic(p)
    with np.errstate(divide="ignore"):
        t = np.where(d > 0, d / v if v > 0 else np.inf, 0.0)
    return _out(t)


def energy_linear(d_m, t_s, p: MotionParams):
    """Linear-model motion energy (2.25): κ2 d + κ4 t for t >= d/v_max.

    +inf for t < d/v_max (speed above v_max), with the same rounding slack as
    :func:`energy_quadratic`. ``kappa1``/``kappa3`` are ignored.

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    t_s : array_like
        Motion time, s (finite, >= 0), broadcast against ``d_m``.
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Energy, J (+inf where infeasible).

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` or ``t_s`` not numeric, NaN, infinite or negative;
        shapes that do not broadcast.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    t = _arr(t_s, "t_s", allow_inf=False)
    d, t = np.broadcast_arrays(d, t)
    e = p.kappa2 * d + p.kappa4 * t
    infeasible = t < _t_min(d, p) * (1.0 - _RTOL_VMAX)
    return _out(np.where(infeasible, np.inf, e))


def kappa_m(p: MotionParams) -> float:
    """κ_M = κ2 + κ4/v_max of (2.26) (κ2 when v_max = inf).

    Parameters
    ----------
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float
        κ_M, J/m.

    Raises
    ------
    ValueError
        ``p`` not a MotionParams.
    """
    p = _check_p(p)
    return p.kappa2 + p.kappa4 / p.v_max


def energy_linear_min(d_m, p: MotionParams):
    """Minimum over t of (2.25), reached at t = d/v_max (2.26): κ_M d.

    Parameters
    ----------
    d_m : array_like
        Distance, m (finite, >= 0).
    p : MotionParams
        Motion coefficients (κ1..κ4, v_max).

    Returns
    -------
    float or numpy.ndarray
        Energy, J.

    Raises
    ------
    ValueError
        ``p`` not a MotionParams; ``d_m`` not numeric, NaN, infinite or negative.
    """
    p = _check_p(p)
    d = _arr(d_m, "d_m")
    return _out(kappa_m(p) * d)
