"""End-to-end reception objectives of ch. 3 and their gradients.

Chain convention: ``q`` is an ``(m, 2)`` array of node positions in metres, node 0 the
transmitter (TX, node 1 of the dissertation), node ``m-1`` the receiver (RX, node m),
and nodes ``1..m-2`` the robotic routers. Link ``k`` (``k = 0..m-2``) joins nodes
``k`` and ``k+1`` (link ``i-1,i`` of the text with ``i = k+2``).

- Deterministic path loss (3.9): Ῡ_SNR,k = α_SNR,PL,k / d_k^n_PL.
- Probability of correct end-to-end reception (3.10)–(3.11):
  p_c(RX) = Π_k (1 − 0.2 exp(−c Υ_k)), c = 1.5/(M − 1).
- Log objective (3.14): J = Σ_k ln(1 − 0.2 exp(−c Ῡ_k)); with Remark 3, a link of
  zero length contributes 0 and has zero derivative.
- Fading (3.36)–(3.38): J̄ = Σ_k ln(1 − 0.2 (1 + c ϑ_k Ῡ_k)^(−φ_k)), with the gamma
  approximation (3.35) (φ, ϑ from :func:`commaware.comm.gamma_match`); σ_k = 0
  reduces exactly to (3.14).

All functions are numpy-vectorised and take linear SNRs (not dB) unless the name says ``_db``.
"""

from __future__ import annotations

import numpy as np

from .. import comm

__all__ = [
    "A_DB",
    "c_of_m",
    "link_distances",
    "mean_snr_det_pl",
    "log_link_success",
    "dlog_link_success_dsnr",
    "chain_objective",
    "chain_gradient",
    "end_to_end_ber",
    "expected_end_to_end_ber",
    "remark4_threshold_db",
    "lemma7_sigma_bound_db",
    "lemma7_threshold",
    "lemma8_threshold",
    "remark6_thresholds_db",
    "lemma8_f",
    "lemma8_exact_threshold_db",
    "lognormal_link_success",
    "dlognormal_link_success_dsnr",
]

A_DB = comm.A_DB


def c_of_m(M) -> float:
    """c = 1.5/(M − 1) of (3.11).

    Parameters
    ----------
    M : int
        M-QAM constellation size (finite, > 1).

    Returns
    -------
    float
        c, dimensionless.

    Raises
    ------
    ValueError
        ``M`` not numeric, NaN, infinite or <= 1 (:func:`commaware.comm.c_coefficient`).
    """
    return float(comm.c_coefficient(M))


def _positions(q, name: str = "q") -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2:
        raise ValueError(f"{name} must be an (m, 2) array of node positions with m >= 2, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite positions")
    return arr


def _link_param(value, n_links: int, name: str, *, positive: bool = False, nonneg: bool = False) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_links, float(arr))
    elif arr.shape != (n_links,):
        raise ValueError(f"{name} must be a scalar or have one value per link ({n_links}), got shape {arr.shape}")
    lo = arr.min()
    if not np.isfinite(lo + arr.max()):
        raise ValueError(f"{name} must be finite")
    if positive and lo <= 0:
        raise ValueError(f"{name} must be > 0, got {arr}")
    if nonneg and lo < 0:
        raise ValueError(f"{name} must be >= 0, got {arr}")
    return arr


def _check_scalar(value, name: str, *, positive: bool = True) -> float:
    v = float(value)
    if not np.isfinite(v) or (positive and v <= 0):
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return v


def link_distances(q) -> np.ndarray:
    """Hop lengths d_k = ‖q_{k+1} − q_k‖ of the chain ``q``.

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Chain positions, m (m >= 2, finite).

    Returns
    -------
    numpy.ndarray, shape (m − 1,)
        Hop lengths, m.

    Raises
    ------
    ValueError
        ``q`` not an (m >= 2, 2) array of finite positions.
    """
    p = _positions(q)
    return np.linalg.norm(np.diff(p, axis=0), axis=1)


def mean_snr_det_pl(d_m, alpha_snr, n_pl):
    """Deterministic path-loss SNR (3.9): α_SNR,PL / d^n_PL.

    Parameters
    ----------
    d_m : array_like
        Hop lengths, m (finite, >= 0).
    alpha_snr : array_like
        α_SNR,PL, linear (> 0), broadcast against ``d_m``.
    n_pl : float
        Path-loss exponent (finite, > 0).

    Returns
    -------
    numpy.ndarray
        Mean SNR, linear (+inf at d = 0).

    Raises
    ------
    ValueError
        ``d_m`` negative or not finite; ``alpha_snr`` not > 0; ``n_pl`` not finite and > 0.
    """
    d = np.asarray(d_m, dtype=float)
    if d.size and not (d.min() >= 0 and np.isfinite(d.max())):
        raise ValueError("d_m must be finite and >= 0")
    a = np.asarray(alpha_snr, dtype=float)
    if a.size and not a.min() > 0:
        raise ValueError("alpha_snr must be > 0")
    n = _check_scalar(n_pl, "n_pl")
    with np.errstate(divide="ignore"):
        return a / d**n


def _gamma(sigma_db):
    s = np.asarray(sigma_db, dtype=float)
    if s.size and not (s.min() >= 0 and np.isfinite(s.max())):
        raise ValueError("sigma_db must be finite and >= 0")
    x = (A_DB * s) ** 2
    em1 = np.expm1(x)
    return s, x, em1


def _neg_log_mgf(snr, sigma_db, c):
    """-ln E{exp(-cΥ)}: φ ln(1 + cϑῩ) (gamma law, 3.35–3.36), cῩ when σ = 0; +inf for Ῡ = inf."""
    s, x, em1 = _gamma(sigma_db)
    snr = np.asarray(snr, dtype=float)
    cy = c * snr
    pos = em1 > 0
    safe = np.where(pos, em1, 1.0)
    with np.errstate(invalid="ignore", over="ignore"):
        val = np.log1p(cy * np.exp(0.5 * x) * safe) / safe
    return np.where(pos, val, cy)


def log_link_success(snr, sigma_db, c):
    """ln E{1 − 0.2 exp(−cΥ)} of one link (3.14 term; 3.37 term when σ_dB > 0).

    Parameters
    ----------
    snr : array_like
        Mean received SNR Ῡ, linear (>= 0; +inf allowed, giving 0 per Remark 3).
    sigma_db : array_like
        σ_dB of the SNR, dB (finite, >= 0; 0 = deterministic predictor).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).

    Returns
    -------
    numpy.ndarray
        The log success probability (<= 0), broadcast shape.

    Raises
    ------
    ValueError
        ``snr`` negative or NaN; ``sigma_db`` negative or not finite; ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    snr = np.asarray(snr, dtype=float)
    if snr.size and not snr.min() >= 0:  # also catches NaN
        raise ValueError("snr must be >= 0 (linear)")
    return np.log1p(-0.2 * np.exp(-_neg_log_mgf(snr, sigma_db, cc)))


def dlog_link_success_dsnr(snr, sigma_db, c):
    """∂/∂Ῡ of :func:`log_link_success` (used in the gradient law (3.21)).

    σ = 0: 0.2c e^{−cῩ}/(1 − 0.2e^{−cῩ}); σ > 0: 0.2φcϑ(1+cϑῩ)^{−φ−1}/(1 − 0.2(1+cϑῩ)^{−φ}).
    Zero at Ῡ = inf (Remark 3).

    Parameters
    ----------
    snr : array_like
        Mean received SNR Ῡ, linear.
    sigma_db : array_like
        σ_dB of the SNR, dB (finite, >= 0; 0 = deterministic predictor).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).

    Returns
    -------
    numpy.ndarray
        The derivative, per unit of linear SNR.

    Raises
    ------
    ValueError
        ``sigma_db`` negative or not finite; ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    snr = np.asarray(snr, dtype=float)
    s, x, em1 = _gamma(sigma_db)
    e = np.exp(-_neg_log_mgf(snr, sigma_db, cc))  # E{exp(-cΥ)}
    pos = em1 > 0
    safe = np.where(pos, em1, 1.0)
    theta = np.exp(0.5 * x) * safe
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        # d/dY of (1+cϑY)^(-φ) = -φcϑ (1+cϑY)^(-φ-1) = -cϑφ e / (1 + cϑY); φϑ = e^{0.5x}
        deriv_fading = cc * np.exp(0.5 * x) * e / (1.0 + cc * theta * snr)
    deriv = np.where(pos, deriv_fading, cc * e)
    out = 0.2 * deriv / (1.0 - 0.2 * e)
    return np.where(np.isinf(snr), 0.0, out)


def _check_law(law: str) -> str:
    if law not in ("gamma", "lognormal"):
        raise ValueError(f"law must be 'gamma' (3.37) or 'lognormal' (3.31), got {law!r}")
    return law


def chain_objective(q, alpha_snr, n_pl, c, sigma_db=0.0, law: str = "gamma") -> float:
    """J(q_r) of (3.14) (σ_dB = 0) or J̄(q_r) of (3.37)/(3.38) (σ_dB > 0, per link or scalar).

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Chain positions, m (m >= 2, finite; node 0 TX, node m−1 RX).
    alpha_snr : float or array_like, shape (m − 1,)
        α_SNR,PL per link (3.9), linear (> 0).
    n_pl : float
        Path-loss exponent (finite, > 0).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    sigma_db : float or array_like, shape (m − 1,), default 0
        σ_dB per link, dB (finite, >= 0).
    law : {"gamma", "lognormal"}, default "gamma"
        The gamma approximation (3.36)–(3.37), or the exact log-normal average of (3.31) with
        independent links (Gauss–Hermite quadrature).

    Returns
    -------
    float
        ln E{p_c(RX)} (<= 0).

    Raises
    ------
    ValueError
        ``law`` unknown; ``q`` not an (m >= 2, 2) finite array; ``alpha_snr``/``sigma_db`` not
        a scalar or one finite value per link, ``alpha_snr`` <= 0, ``sigma_db`` < 0; ``n_pl``
        or ``c`` not finite and > 0.
    """
    _check_law(law)
    d = link_distances(q)
    alpha = _link_param(alpha_snr, d.size, "alpha_snr", positive=True)
    sig = _link_param(sigma_db, d.size, "sigma_db", nonneg=True)
    snr = mean_snr_det_pl(d, alpha, n_pl)
    if law == "lognormal":
        fin = np.isfinite(snr)
        val = np.zeros(d.size)
        val[fin] = np.log(lognormal_link_success(snr[fin], sig[fin], c))
        return float(np.sum(val))
    return float(np.sum(log_link_success(snr, sig, c)))


def chain_gradient(q, alpha_snr, n_pl, c, sigma_db=0.0, law: str = "gamma") -> np.ndarray:
    """∇_{q_i} J for the routers i = 1..m−2 (rows), the bracket of the control law (3.21).

    ∇_{q_i} J = ∂J_i/∂d_{i−1,i} (q_i − q_{i−1})/d_{i−1,i} + ∂J_{i+1}/∂d_{i,i+1} (q_i − q_{i+1})/d_{i,i+1},
    where ∂J_k/∂d_k = (∂J_k/∂Ῡ_k)(−n_PL Ῡ_k/d_k); each router needs only its two neighbours.
    A zero-length link contributes zero (Remark 3).

    Parameters
    ----------
    q : array_like, shape (m, 2)
        Chain positions, m (m >= 2, finite; node 0 TX, node m−1 RX).
    alpha_snr : float or array_like, shape (m − 1,)
        α_SNR,PL per link (3.9), linear (> 0).
    n_pl : float
        Path-loss exponent (finite, > 0).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    sigma_db : float or array_like, shape (m − 1,), default 0
        σ_dB per link, dB (finite, >= 0).
    law : {"gamma", "lognormal"}, default "gamma"
        The gamma approximation (3.36)–(3.37), or the exact log-normal average of (3.31) with
        independent links (Gauss–Hermite quadrature).

    Returns
    -------
    numpy.ndarray, shape (m − 2, 2)
        The gradient, 1/m.

    Raises
    ------
    ValueError
        ``law`` unknown; ``q`` not an (m >= 2, 2) finite array; ``alpha_snr``/``sigma_db`` not
        a scalar or one finite value per link, ``alpha_snr`` <= 0, ``sigma_db`` < 0; ``n_pl``
        or ``c`` not finite and > 0.
    """
    _check_law(law)
    p = _positions(q)
    diff = np.diff(p, axis=0)  # q_{k+1} - q_k
    d = np.linalg.norm(diff, axis=1)
    alpha = _link_param(alpha_snr, d.size, "alpha_snr", positive=True)
    sig = _link_param(sigma_db, d.size, "sigma_db", nonneg=True)
    n = _check_scalar(n_pl, "n_pl")
    snr = mean_snr_det_pl(d, alpha, n)
    if law == "lognormal":
        fin = np.isfinite(snr)
        dj_dsnr = np.zeros(d.size)
        dj_dsnr[fin] = dlognormal_link_success_dsnr(snr[fin], sig[fin], c) / lognormal_link_success(snr[fin], sig[fin], c)
    else:
        dj_dsnr = dlog_link_success_dsnr(snr, sig, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        dj_dd = np.where(d > 0, dj_dsnr * (-n * snr / np.where(d > 0, d, 1.0)), 0.0)
        unit = np.where(d[:, None] > 0, diff / np.where(d > 0, d, 1.0)[:, None], 0.0)  # (q_{k+1}-q_k)/d_k
    # router j (node j): link j-1 (nodes j-1 -> j) has (q_j - q_{j-1})/d = +unit[j-1];
    # link j (nodes j -> j+1) has (q_j - q_{j+1})/d = -unit[j]
    return dj_dd[:-1, None] * unit[:-1] - dj_dd[1:, None] * unit[1:]


def end_to_end_ber(snr, c, axis: int = -1):
    """1 − p_c(RX) of (3.10)–(3.11) for instantaneous link SNRs along ``axis``.

    Parameters
    ----------
    snr : array_like
        Link SNRs, linear (>= 0).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    axis : int, default -1
        The axis of the links.

    Returns
    -------
    numpy.ndarray or float
        End-to-end error probability.

    Raises
    ------
    ValueError
        ``snr`` negative or NaN; ``c`` not a finite positive number; numpy's AxisError (a ValueError) for a bad ``axis``.
    """
    cc = _check_scalar(c, "c")
    s = np.asarray(snr, dtype=float)
    if np.any(s < 0) or np.any(np.isnan(s)):
        raise ValueError("snr must be >= 0 (linear)")
    return -np.expm1(np.sum(np.log1p(-0.2 * np.exp(-cc * s)), axis=axis))


def expected_end_to_end_ber(mean_snr, sigma_db, c, axis: int = -1):
    """1 − E{p_c(RX)} with the gamma approximation (3.36); links along ``axis``.

    Parameters
    ----------
    mean_snr : array_like
        Mean link SNRs Ῡ, linear (>= 0).
    sigma_db : array_like
        σ_dB of the SNR, dB (finite, >= 0; 0 = deterministic predictor).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    axis : int, default -1
        The axis of the links.

    Returns
    -------
    numpy.ndarray or float
        Expected end-to-end error probability.

    Raises
    ------
    ValueError
        As :func:`log_link_success`; numpy's AxisError for a bad ``axis``.
    """
    return -np.expm1(np.sum(log_link_success(mean_snr, sigma_db, c), axis=axis))


def remark4_threshold_db(n_pl, M) -> float:
    """Sufficient SNR of Remark 4 (3.20): (n_PL + 1)/(n_PL c) = (M−1)(n_PL+1)/(1.5 n_PL).

    Parameters
    ----------
    n_pl : float
        Path-loss exponent (finite, > 0).
    M : int
        Constellation size (> 1).

    Returns
    -------
    float
        The threshold, dB.

    Raises
    ------
    ValueError
        ``n_pl`` not finite and > 0; ``M`` <= 1 or not finite.
    """
    n = _check_scalar(n_pl, "n_pl")
    return float(10.0 * np.log10((n + 1.0) / (n * c_of_m(M))))


def lemma7_sigma_bound_db(n_pl) -> float:
    """First condition of Lemma 7: σ_dB < sqrt(ln(n_PL + 1))/a.

    Parameters
    ----------
    n_pl : float
        Path-loss exponent (finite, > 0).

    Returns
    -------
    float
        The bound on σ_dB, dB.

    Raises
    ------
    ValueError
        ``n_pl`` not finite and > 0.
    """
    n = _check_scalar(n_pl, "n_pl")
    return float(np.sqrt(np.log(n + 1.0)) / A_DB)


def lemma7_threshold(n_pl, sigma_db, c):
    """Second condition of Lemma 7 (3.39)/(3.41): Ῡ >= (n+1)/(n c) (φϑ − ϑ/n)^{−1}.

    Parameters
    ----------
    n_pl : float
        Path-loss exponent (finite, > 0).
    sigma_db : array_like
        σ_dB, dB, in (0, :func:`lemma7_sigma_bound_db`).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).

    Returns
    -------
    numpy.ndarray or float
        The SNR threshold, linear.

    Raises
    ------
    ValueError
        ``n_pl`` or ``c`` not finite and > 0; a ``sigma_db`` outside (0, lemma7_sigma_bound_db(n_pl)).
    """
    n = _check_scalar(n_pl, "n_pl")
    cc = _check_scalar(c, "c")
    s = np.asarray(sigma_db, dtype=float)
    if np.any(s <= 0) or np.any(s >= lemma7_sigma_bound_db(n)):
        raise ValueError(f"sigma_db must lie in (0, {lemma7_sigma_bound_db(n):.4g}) dB for Lemma 7, got {sigma_db}")
    phi, theta = comm.gamma_match(s)
    return (n + 1.0) / (n * cc) / (phi * theta - theta / n)


def lemma8_threshold(sigma_db, c):
    """Condition (3.43)/(3.48) of Lemma 8 part 2: Ῡ >= (exp(1.5 exp((aσ)²) − 0.5) − 1)/(c ϑ).

    Parameters
    ----------
    sigma_db : array_like
        σ_dB, dB (> 0).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).

    Returns
    -------
    numpy.ndarray or float
        The SNR threshold, linear.

    Raises
    ------
    ValueError
        A ``sigma_db`` <= 0; ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    s = np.asarray(sigma_db, dtype=float)
    if np.any(s <= 0):
        raise ValueError(f"sigma_db must be > 0 for Lemma 8, got {sigma_db}")
    x = (A_DB * s) ** 2
    _, theta = comm.gamma_match(s)
    return (np.exp(1.5 * np.exp(x) - 0.5) - 1.0) / (cc * theta)


def lemma8_f(sigma_db, snr, c):
    """f of (3.46): exp(−0.5(aσ)²)((1 + cϑῩ)^{φ+1} − 0.2(1 + cϑῩ)), with ∂J̄_i/∂Ῡ = 0.2c/f.

    Parameters
    ----------
    sigma_db : array_like
        σ_dB, dB (> 0).
    snr : array_like
        Mean SNR Ῡ, linear.
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).

    Returns
    -------
    numpy.ndarray or float
        f (dimensionless), broadcast shape.

    Raises
    ------
    ValueError
        A ``sigma_db`` <= 0; ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    s = np.asarray(sigma_db, dtype=float)
    if np.any(s <= 0):
        raise ValueError(f"sigma_db must be > 0 for Lemma 8, got {sigma_db}")
    x = (A_DB * s) ** 2
    phi, theta = comm.gamma_match(s)
    u = 1.0 + cc * theta * np.asarray(snr, dtype=float)
    return np.exp(-0.5 * x) * (u ** (phi + 1.0) - 0.2 * u)


def lemma8_exact_threshold_db(sigma_db: float, c: float, lo_db: float = -20.0, hi_db: float = 60.0) -> float:
    """The exact mean SNR above which ∂f/∂σ < 0 holds, f of (3.46), at ``sigma_db``.

    (3.43)/(3.48) is a sufficient condition derived from the bound (3.47); this is the condition
    itself, solved numerically: ∂f/∂σ by a central difference (relative step 1e-5), the largest
    sign change from + to − on a 0.25 dB scan of [lo_db, hi_db], refined by Brent's method.

    Parameters
    ----------
    sigma_db : float
        σ_dB, dB (> 0).
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    lo_db, hi_db : float, default -20, 60
        The scanned range of mean SNR, dB (ours).

    Returns
    -------
    float
        The threshold, dB (``lo_db`` if ∂f/∂σ < 0 on the whole range).

    Raises
    ------
    ValueError
        ``sigma_db`` <= 0; ``c`` not a finite positive number; ∂f/∂σ not negative at ``hi_db``.
    """
    from scipy.optimize import brentq

    s = float(sigma_db)
    cc = _check_scalar(c, "c")
    if not s > 0:
        raise ValueError(f"sigma_db must be > 0 for Lemma 8, got {sigma_db}")
    h = 1e-5 * s

    def dfds(y_db):
        y = 10.0 ** (np.asarray(y_db, dtype=float) / 10.0)
        return (lemma8_f(s + h, y, cc) - lemma8_f(s - h, y, cc)) / (2.0 * h)

    grid = np.arange(lo_db, hi_db + 0.125, 0.25)
    vals = dfds(grid)
    if not vals[-1] < 0:
        raise ValueError(f"d f/d sigma is not negative at {hi_db} dB (sigma_db = {s}); widen hi_db")
    pos = np.nonzero(vals >= 0)[0]
    if pos.size == 0:
        return float(lo_db)
    k = int(pos[-1])
    return float(brentq(lambda y: float(dfds(y)), grid[k], grid[k + 1], xtol=1e-10))


def remark6_thresholds_db(n_pl, sigma_db, M) -> dict:
    """The SNR thresholds discussed in Remark 6.

    Parameters
    ----------
    n_pl : float
        Path-loss exponent (finite, > 0).
    sigma_db : float
        σ_dB, dB, in (0, :func:`lemma7_sigma_bound_db`).
    M : int
        Constellation size (> 1).

    Returns
    -------
    dict
        ``lemma7_db`` (3.41), ``lemma8_db`` (3.43) as printed, ``binding_db`` (their max),
        ``lemma8_exact_db`` (the exact threshold (3.43) bounds; informative), ``sigma_db``,
        ``sigma_bound_db``; all dB.

    Raises
    ------
    ValueError
        As :func:`lemma7_threshold`, :func:`lemma8_threshold` and :func:`lemma8_exact_threshold_db`.
    """
    c = c_of_m(M)
    t7 = float(10 * np.log10(lemma7_threshold(n_pl, sigma_db, c)))
    t8 = float(10 * np.log10(lemma8_threshold(sigma_db, c)))
    return {"lemma7_db": t7, "lemma8_db": t8, "binding_db": max(t7, t8),
            "lemma8_exact_db": lemma8_exact_threshold_db(float(sigma_db), c), "sigma_db": float(sigma_db),
            "sigma_bound_db": lemma7_sigma_bound_db(n_pl)}


def lognormal_link_success(snr, sigma_db, c, n_nodes: int = 64):
    """E{1 − 0.2 exp(−cΥ)} under the exact log-normal law (3.32) (Gauss–Hermite quadrature).

    The reference against which the gamma approximation (3.36) is checked.

    Parameters
    ----------
    snr : array_like
        Median Ῡ = 10^(Ῡ_dB/10), linear.
    sigma_db : array_like
        σ_dB, dB (>= 0), broadcast against ``snr``.
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    n_nodes : int, default 64
        Gauss–Hermite nodes (ours).

    Returns
    -------
    numpy.ndarray
        Expected link success probability.

    Raises
    ------
    ValueError
        A ``sigma_db`` < 0; ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    snr = np.asarray(snr, dtype=float)
    s = np.asarray(sigma_db, dtype=float)
    if np.any(s < 0):
        raise ValueError("sigma_db must be >= 0")
    x, w = np.polynomial.hermite_e.hermegauss(n_nodes)  # ∫ f(z) φ(z) dz with weight e^{-z²/2}
    w = w / np.sqrt(2 * np.pi)
    y = snr[..., None] * np.exp(A_DB * s[..., None] * x)
    return 1.0 - 0.2 * np.sum(w * np.exp(-cc * y), axis=-1)


def dlognormal_link_success_dsnr(snr, sigma_db, c, n_nodes: int = 64):
    """∂/∂Ῡ of :func:`lognormal_link_success`: 0.2 c E{e^{aσz} exp(−cῩe^{aσz})} (Gauss–Hermite).

    Parameters
    ----------
    snr : array_like
        Median Ῡ, linear.
    sigma_db : array_like
        σ_dB, dB.
    c : float
        c = 1.5/(M − 1) of (3.11) (finite, > 0).
    n_nodes : int, default 64
        Gauss–Hermite nodes.

    Returns
    -------
    numpy.ndarray
        The derivative, per unit of linear SNR.

    Raises
    ------
    ValueError
        ``c`` not a finite positive number.
    """
    cc = _check_scalar(c, "c")
    snr = np.asarray(snr, dtype=float)
    s = np.asarray(sigma_db, dtype=float)
    x, w = np.polynomial.hermite_e.hermegauss(n_nodes)
    w = w / np.sqrt(2 * np.pi)
    g = np.exp(A_DB * s[..., None] * x)
    return 0.2 * cc * np.sum(w * g * np.exp(-cc * snr[..., None] * g), axis=-1)
