"""Communication power management of the routers (3.4): Lemma 9, (3.53)–(3.62), (3.63)–(3.69).

Links k = 0..m−2 (link i−1,i of the text with i = k+2); α_PL,k linear, SNR thresholds linear.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import comm

__all__ = [
    "snr_threshold",
    "fading_snr_threshold",
    "lemma9_spacing",
    "lemma9_power",
    "total_power_closed_form",
    "solve_power_problem",
    "PowerSolution",
    "power_ratio",
    "deterministic_design_threshold",
    "fading_loss_ber",
    "comm_cost_coefficient",
    "z_matrix",
    "lemma10_inverse",
    "optimal_control_trajectory",
    "optimal_control_velocity",
    "limit_positions",
]


def _vec(x, name, positive=True):
    a = np.atleast_1d(np.asarray(x, dtype=float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a non-empty 1-D array of finite values")
    if positive and np.any(a <= 0):
        raise ValueError(f"{name} must be > 0, got {a}")
    return a


def snr_threshold(p_b_th, M):
    """Ῡ_SNR,th = −(M−1) ln(5 p_b,th)/1.5 (3.4.1), the SNR giving BER p_b,th with (2.6).

    Parameters
    ----------
    p_b_th : array_like
        Target BER, in (0, 0.2).
    M : float
        Constellation size.

    Returns
    -------
    numpy.ndarray or float
        SNR threshold, linear.

    Raises
    ------
    ValueError
        A ``p_b_th`` outside (0, 0.2).
    """
    p = np.asarray(p_b_th, dtype=float)
    if np.any(p <= 0) or np.any(p >= 0.2):
        raise ValueError(f"p_b_th must be in (0, 0.2), got {p_b_th}")
    return -(M - 1.0) * np.log(5.0 * p) / 1.5


def fading_snr_threshold(p_b_th, sigma_db, c):
    """Ῡ'_SNR,th of (3.55)/(3.57): ((5 p̄_b,th)^(−1/φ) − 1)/(c ϑ); σ = 0 gives −ln(5p)/c.

    Parameters
    ----------
    p_b_th : array_like
        Target average BER p̄_b,th, in (0, 0.2).
    sigma_db : array_like
        σ_dB, dB (>= 0).
    c : float
        c = 1.5/(M − 1) (> 0).

    Returns
    -------
    numpy.ndarray
        Mean-SNR threshold, linear.

    Raises
    ------
    ValueError
        A ``p_b_th`` outside (0, 0.2); a ``sigma_db`` < 0; ``c`` <= 0.
    """
    p = np.asarray(p_b_th, dtype=float)
    if np.any(p <= 0) or np.any(p >= 0.2):
        raise ValueError(f"p_b_th must be in (0, 0.2), got {p_b_th}")
    s = np.asarray(sigma_db, dtype=float)
    if np.any(s < 0):
        raise ValueError("sigma_db must be >= 0")
    if not c > 0:
        raise ValueError(f"c must be > 0, got {c}")
    x = (comm.A_DB * s) ** 2
    em1 = np.expm1(x)
    safe = np.where(em1 > 0, em1, 1.0)
    theta = np.exp(0.5 * x) * safe
    val = np.expm1(-np.log(5.0 * p) * safe) / (c * theta)  # φ = 1/em1
    return np.where(em1 > 0, val, -np.log(5.0 * p) / c)


def lemma9_spacing(alpha_pl, snr_th, n_pl, D_m):
    """Optimal hop lengths (3.50): d_k ∝ (α_PL,k/Ῡ_th,k)^(1/(n_PL−1)), Σ d_k = D.

    Parameters
    ----------
    alpha_pl : array_like, shape (k,)
        α_PL per link, linear (finite, > 0).
    snr_th : array_like, shape (k,) or scalar
        SNR threshold per link, linear (finite, > 0).
    n_pl : float
        Path-loss exponent.
    D_m : float
        TX–RX distance D, m (> 0). Needs n_pl > 1.

    Returns
    -------
    numpy.ndarray, shape (k,)
        Hop lengths, m.

    Raises
    ------
    ValueError
        ``alpha_pl`` or ``snr_th`` empty, not finite or <= 0 (or not broadcastable); ``n_pl`` <= 1; ``D_m`` <= 0.
    """
    a = _vec(alpha_pl, "alpha_pl")
    t = np.broadcast_to(_vec(snr_th, "snr_th"), a.shape)
    if not n_pl > 1:
        raise ValueError(f"n_pl must be > 1 for Lemma 9, got {n_pl}")
    if not D_m > 0:
        raise ValueError(f"D_m must be > 0, got {D_m}")
    w = (a / t) ** (1.0 / (n_pl - 1.0))
    return w / w.sum() * D_m


def lemma9_power(alpha_pl, snr_th, n_pl, D_m):
    """P*_C,k = Ῡ_th,k d*_k^n / α_PL,k of Lemma 9.

    Parameters
    ----------
    alpha_pl : array_like, shape (k,)
        α_PL per link, linear (finite, > 0).
    snr_th : array_like, shape (k,) or scalar
        SNR threshold per link, linear (finite, > 0).
    n_pl : float
        Path-loss exponent.
    D_m : float
        TX–RX distance D, m (> 0). Needs n_pl > 1.

    Returns
    -------
    numpy.ndarray, shape (k,)
        Transmit powers, in the reciprocal unit of α_PL (W for α_PL in 1/W at 1 m).

    Raises
    ------
    ValueError
        ``alpha_pl`` or ``snr_th`` empty, not finite or <= 0 (or not broadcastable); ``n_pl`` <= 1; ``D_m`` <= 0.
    """
    a = _vec(alpha_pl, "alpha_pl")
    t = np.broadcast_to(_vec(snr_th, "snr_th"), a.shape)
    d = lemma9_spacing(a, t, n_pl, D_m)
    return t * d**n_pl / a


def total_power_closed_form(alpha_pl, snr_th, n_pl, D_m) -> float:
    """J*_RR of (3.53): D^n / (Σ (α/Ῡ_th)^(1/(n−1)))^(n−1).

    Parameters
    ----------
    alpha_pl : array_like, shape (k,)
        α_PL per link, linear (finite, > 0).
    snr_th : array_like, shape (k,) or scalar
        SNR threshold per link, linear (finite, > 0).
    n_pl : float
        Path-loss exponent.
    D_m : float
        TX–RX distance D, m (> 0). Needs n_pl > 1.

    Returns
    -------
    float
        Total power, in the unit of :func:`lemma9_power`.

    Raises
    ------
    ValueError
        ``alpha_pl`` or ``snr_th`` empty, not finite or <= 0 (or not broadcastable). ``n_pl`` and ``D_m`` are not checked (n_pl = 1 divides by zero).
    """
    a = _vec(alpha_pl, "alpha_pl")
    t = np.broadcast_to(_vec(snr_th, "snr_th"), a.shape)
    s = np.sum((a / t) ** (1.0 / (n_pl - 1.0)))
    return float(D_m**n_pl / s ** (n_pl - 1.0))


@dataclasses.dataclass(frozen=True)
class PowerSolution:
    """Numeric solution of (3.49).

    Parameters
    ----------
    d_m : numpy.ndarray
        Hop lengths, m.
    power : numpy.ndarray
        Transmit powers per link.
    total : float
        Their sum.
    status : str
        Solver status.
    solver : str
        Solver name.

    Raises
    ------
    None
        No validation (a plain record).
    """

    d_m: np.ndarray
    power: np.ndarray
    total: float
    status: str
    solver: str


def solve_power_problem(alpha_pl, snr_th, n_pl, D_m, verbose: bool = False) -> PowerSolution:
    """Solve (3.49) numerically with cvxpy (Clarabel): min 1ᵀP s.t. Ῡ_th d^n <= α P, d >= 0, 1ᵀd = D.

    Scaled internally (d by D, P by the direct-link power scale) for conditioning.

    Parameters
    ----------
    alpha_pl : array_like, shape (k,)
        α_PL per link, linear (finite, > 0).
    snr_th : array_like, shape (k,) or scalar
        SNR threshold per link, linear (finite, > 0).
    n_pl : float
        Path-loss exponent.
    D_m : float
        TX–RX distance D, m (> 0). Needs n_pl >= 1.
    verbose : bool, default False
        The solver's log on the console.

    Returns
    -------
    PowerSolution
        Hop lengths (m), powers, total and the solver status as returned (NaN values when
        the solver returned none).

    Raises
    ------
    ValueError
        ``alpha_pl`` or ``snr_th`` empty, not finite or <= 0 (or not broadcastable); ``n_pl`` < 1.
    cvxpy.error.SolverError
        Clarabel failed (not caught).
    """
    import cvxpy as cp

    a = _vec(alpha_pl, "alpha_pl")
    t = np.broadcast_to(_vec(snr_th, "snr_th"), a.shape).astype(float)
    if not n_pl >= 1:
        raise ValueError(f"n_pl must be >= 1, got {n_pl}")
    k = a.size
    scale_p = float(np.max(t / a) * D_m**n_pl)
    x = cp.Variable(k, nonneg=True)  # d / D
    y = cp.Variable(k)  # P / scale_p
    coef = t * D_m**n_pl / (a * scale_p)
    cons = [cp.multiply(coef, cp.power(x, n_pl)) <= y, cp.sum(x) == 1]
    prob = cp.Problem(cp.Minimize(cp.sum(y)), cons)
    prob.solve(solver=cp.CLARABEL, verbose=bool(verbose), tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    if x.value is None:
        return PowerSolution(np.full(k, np.nan), np.full(k, np.nan), float("nan"), str(prob.status), "CLARABEL")
    d = np.asarray(x.value) * D_m
    p = np.asarray(y.value) * scale_p
    return PowerSolution(d, p, float(p.sum()), str(prob.status), "CLARABEL")


def power_ratio(p_b_end_th, M, n_pl, m):
    """J*_RR / P_C,DT of (3.54) (equal α and per-link BER 1 − (1 − p_b,1,m,th)^(1/(m−1))).

    Parameters
    ----------
    p_b_end_th : array_like
        End-to-end target BER, in (0, 0.2).
    M : float
        Constellation size (cancels; kept for the signature of (3.54)).
    n_pl : array_like
        Path-loss exponent.
    m : array_like
        Number of nodes (>= 2).

    Returns
    -------
    numpy.ndarray or float
        The power ratio (dimensionless).

    Raises
    ------
    ValueError
        An ``m`` < 2; a ``p_b_end_th`` outside (0, 0.2).
    """
    p = np.asarray(p_b_end_th, dtype=float)
    mm = np.asarray(m, dtype=float)
    if np.any(mm < 2):
        raise ValueError(f"m (number of nodes) must be >= 2, got {m}")
    if np.any(p <= 0) or np.any(p >= 0.2):
        raise ValueError(f"p_b_end_th must be in (0, 0.2), got {p_b_end_th}")
    per_link = -np.expm1(np.log1p(-p) / (mm - 1.0))
    return np.log(5.0 * per_link) / (np.log(5.0 * p) * (mm - 1.0) ** (np.asarray(n_pl, dtype=float) - 1.0))


def deterministic_design_threshold(alpha_pl, snr_th_fading, n_pl, D_m) -> float:
    """Ῡ*_SNR,th of (3.61): the common SNR the path-loss-only design reaches with the power J*_RR,FD.

    Parameters
    ----------
    alpha_pl : array_like, shape (k,)
        α_PL per link, linear (> 0).
    snr_th_fading : array_like
        Fading-aware thresholds Ῡ'_SNR,th (3.57), linear (> 0).
    n_pl : float
        Path-loss exponent (> 1).
    D_m : float
        TX–RX distance, m.

    Returns
    -------
    float
        The SNR, linear.

    Raises
    ------
    ValueError
        ``alpha_pl`` or ``snr_th_fading`` empty, not finite or <= 0.
    """
    a = _vec(alpha_pl, "alpha_pl")
    j_fd = total_power_closed_form(a, snr_th_fading, n_pl, D_m)
    return float(j_fd / D_m**n_pl * np.sum(a ** (-1.0 / (n_pl - 1.0))) ** (n_pl - 1.0))


def fading_loss_ber(p_b_th, sigma_db, c, alpha_pl=1.0, n_pl=2.0, D_m=1.0) -> dict:
    """Fig. 3.12 quantities (3.55)–(3.62) for links with fading σ_dB,k.

    Parameters
    ----------
    p_b_th : array_like
        Per-link target average BER, in (0, 0.2).
    sigma_db : array_like, shape (k,)
        σ_dB per link, dB (finite).
    c : float
        c = 1.5/(M − 1) (> 0).
    alpha_pl : array_like, default 1
        α_PL per link, linear (> 0).
    n_pl : float, default 2
        Path-loss exponent (> 1).
    D_m : float, default 1
        TX–RX distance, m.

    Returns
    -------
    dict
        ``snr_th_fading`` (3.57) and ``snr_star`` (3.61), linear; ``ber_fd`` p̄_b,FD(RX) of
        (3.62), the average BER of the path-loss-only design given the same total power;
        ``ber_aware``, the fading-aware end-to-end average BER.

    Raises
    ------
    ValueError
        ``sigma_db`` empty, not finite or negative; ``alpha_pl`` not > 0; ``p_b_th`` outside
        (0, 0.2); ``c`` <= 0.
    """
    s = _vec(sigma_db, "sigma_db", positive=False)
    a = np.broadcast_to(_vec(alpha_pl, "alpha_pl"), s.shape)
    pth = np.broadcast_to(np.asarray(p_b_th, dtype=float), s.shape)
    t_fd = fading_snr_threshold(pth, s, c)
    y_star = deterministic_design_threshold(a, t_fd, n_pl, D_m)
    succ = comm.expected_link_success(10 * np.log10(y_star) * np.ones_like(s), s, c)
    aware = 1.0 - np.prod(1.0 - pth)
    return {"snr_th_fading": t_fd, "snr_star": y_star, "ber_fd": float(1.0 - np.prod(succ)), "ber_aware": float(aware)}


def comm_cost_coefficient(p_b_th, M, alpha_pl):
    """C_{i−1,i} of (3.63): −(M−1) ln(5 p_b,th)/(1.5 α_PL).

    Parameters
    ----------
    p_b_th : array_like
        Target BER, in (0, 0.2).
    M : float
        Constellation size.
    alpha_pl : array_like
        α_PL per link, linear.

    Returns
    -------
    numpy.ndarray or float
        C per link, in the reciprocal unit of α_PL.

    Raises
    ------
    ValueError
        A ``p_b_th`` outside (0, 0.2).
    """
    return snr_threshold(p_b_th, M) / np.asarray(alpha_pl, dtype=float)


def z_matrix(C, varpi) -> np.ndarray:
    """The tridiagonal Z of (3.67)–(3.68) for one coordinate (without ⊗ I₂).

    Parameters
    ----------
    C : array_like, shape (m − 1,)
        Link coefficients C_{1,2} … C_{m−1,m} (finite, > 0; at least two).
    varpi : float
        Motion weight ϖ (> 0).

    Returns
    -------
    numpy.ndarray, shape (m − 2, m − 2)
        Z.

    Raises
    ------
    ValueError
        ``C`` empty, not finite, <= 0 or with fewer than two links; ``varpi`` <= 0.
    """
    c = _vec(C, "C")
    if c.size < 2:
        raise ValueError("C needs at least two links (one router)")
    if not varpi > 0:
        raise ValueError(f"varpi must be > 0, got {varpi}")
    r = c.size - 1
    Z = np.diag(c[:-1] + c[1:])
    idx = np.arange(r - 1)
    Z[idx, idx + 1] = -c[1:-1]
    Z[idx + 1, idx] = -c[1:-1]
    return Z / varpi


def lemma10_inverse(C, varpi) -> np.ndarray:
    """Closed-form Z⁻¹ of Lemma 10 (one coordinate).

    [Z⁻¹]_{jk} = ϖ S_{≤min} S_{>max} / S with S_{≤i} = Σ_{l≤i} 1/C_l (links up to router i),
    S the total.

    Parameters
    ----------
    C : array_like, shape (m − 1,)
        Link coefficients (finite, > 0).
    varpi : float
        Motion weight ϖ (> 0).

    Returns
    -------
    numpy.ndarray, shape (m − 2, m − 2)
        Z⁻¹.

    Raises
    ------
    ValueError
        ``C`` empty, not finite or <= 0; ``varpi`` <= 0.
    """
    c = _vec(C, "C")
    if not varpi > 0:
        raise ValueError(f"varpi must be > 0, got {varpi}")
    inv = 1.0 / c
    cum = np.cumsum(inv)  # cum[k] = Σ_{l<=k} 1/C_l
    total = cum[-1]
    r = c.size - 1
    j = np.arange(r)
    lo = np.minimum.outer(j, j)
    hi = np.maximum.outer(j, j)
    before = cum[lo]  # links 0..lo (router lo sits after link lo)
    after = total - cum[hi]
    return varpi * before * after / total


def _h(eps, t, T):
    """cosh(√ε(T−t))/cosh(√εT) written as in (3.68), evaluated without overflow."""
    s = np.sqrt(np.maximum(eps, 0.0))
    return (np.exp(s * (t - 2 * T)) + np.exp(-s * t)) / (np.exp(-2 * s * T) + 1.0)


def _hdot(eps, t, T):
    s = np.sqrt(np.maximum(eps, 0.0))
    return s * (np.exp(s * (t - 2 * T)) - np.exp(-s * t)) / (np.exp(-2 * s * T) + 1.0)


def _setup(q_tx, q_rx, q0, C, varpi):
    q0 = np.asarray(q0, dtype=float)
    c = _vec(C, "C")
    if q0.ndim != 2 or q0.shape[0] != c.size - 1:
        raise ValueError(f"q0 must be ({c.size - 1}, dim) router positions, got shape {q0.shape}")
    Z = z_matrix(c, varpi)
    V = np.zeros_like(q0)
    V[0] += c[0] * np.asarray(q_tx, dtype=float) / varpi
    V[-1] += c[-1] * np.asarray(q_rx, dtype=float) / varpi
    eps, P = np.linalg.eigh(Z)
    target = np.linalg.solve(Z, V)
    return q0, eps, P, target


def optimal_control_trajectory(t_s, T_s, q_tx, q_rx, q0, C, varpi) -> np.ndarray:
    """q*_r(t) of (3.68) (n_PL = 2) at the times ``t_s``.

    Parameters
    ----------
    t_s : array_like
        Times, s.
    T_s : float
        Horizon T, s.
    q_tx, q_rx : array_like, shape (2,)
        End-node positions, m.
    q0 : array_like, shape (m − 2, 2)
        Initial router positions, m.
    C : array_like, shape (m − 1,)
        Link coefficients C_{i−1,i} of (3.63) (finite, > 0).
    varpi : float
        Motion weight ϖ (> 0).

    Returns
    -------
    numpy.ndarray, shape (len(t), m − 2, 2)
        Router positions, m.

    Raises
    ------
    ValueError
        ``C`` empty, not finite or <= 0, or fewer than two links; ``varpi`` <= 0; ``q0`` not (m − 2, dim); a time outside [0, T_s].
    """
    q0, eps, P, target = _setup(q_tx, q_rx, q0, C, varpi)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    if np.any(t < 0) or np.any(t > T_s):
        raise ValueError(f"t_s must lie in [0, T_s={T_s}]")
    base = P.T @ (q0 - target)  # P^{-1} = P^T (Z symmetric)
    out = np.empty((t.size,) + q0.shape)
    for k, tk in enumerate(t):
        out[k] = target + P @ (_h(eps, tk, T_s)[:, None] * base)
    return out


def optimal_control_velocity(t_s, T_s, q_tx, q_rx, q0, C, varpi) -> np.ndarray:
    """u*(t) of (3.67) at the times ``t_s``.

    Parameters
    ----------
    t_s : array_like
        Times, s.
    T_s : float
        Horizon T, s.
    q_tx, q_rx : array_like, shape (2,)
        End-node positions, m.
    q0 : array_like, shape (m − 2, 2)
        Initial router positions, m.
    C : array_like, shape (m − 1,)
        Link coefficients C_{i−1,i} of (3.63) (finite, > 0).
    varpi : float
        Motion weight ϖ (> 0).

    Returns
    -------
    numpy.ndarray, shape (len(t), m − 2, 2)
        Router velocities, m/s.

    Raises
    ------
    ValueError
        ``C`` empty, not finite or <= 0, or fewer than two links; ``varpi`` <= 0; ``q0`` not (m − 2, dim).
    """
    q0, eps, P, target = _setup(q_tx, q_rx, q0, C, varpi)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    base = P.T @ (q0 - target)
    out = np.empty((t.size,) + q0.shape)
    for k, tk in enumerate(t):
        out[k] = P @ (_hdot(eps, tk, T_s)[:, None] * base)
    return out


def limit_positions(q_tx, q_rx, C) -> np.ndarray:
    """(3.69): the C/ϖ → ∞ limit Z⁻¹V, routers on the segment with hop ∝ 1/C.

    Parameters
    ----------
    q_tx, q_rx : array_like, shape (2,)
        End-node positions, m.
    C : array_like, shape (m − 1,)
        Link coefficients (finite, > 0).

    Returns
    -------
    numpy.ndarray, shape (m − 2, 2)
        Router positions, m.

    Raises
    ------
    ValueError
        ``C`` empty, not finite or <= 0.
    """
    c = _vec(C, "C")
    inv = 1.0 / c
    frac = np.cumsum(inv)[:-1] / inv.sum()
    return (1 - frac)[:, None] * np.asarray(q_tx, dtype=float) + frac[:, None] * np.asarray(q_rx, dtype=float)
