"""Optimal normalised communication cost with a discrete rate set (ch. 5.1, Lemmas 19-21).

Throughout this package bits are *normalised by the bandwidth*: ``q_norm = Q / B`` in
bits/Hz, so that ``sum_l R^l t_tr,l = Q / B`` with ``R^l`` in bits/s/Hz and times in s.
The rate set ``rates`` is ``R = {R^0 = 0 < R^1 < ... < R^{n_r}}`` (bits/s/Hz).

The communication energy of sending with the time split ``t_tr,l`` over a stretch of
constant predicted channel ``E{1/Upsilon}`` is (2.12)::

    E_C = sum_l (2^{R^l} - 1) / K * E{1/Upsilon} * t_tr,l ,

so the channel-free part ``sum_l (2^{R^l} - 1) t_tr,l`` is the normalised cost
``J_nComm`` of (5.2); Lemma 20 gives its minimum in closed form.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

__all__ = [
    "validate_rates",
    "rate_coefficients",
    "rate_index",
    "j_ncomm",
    "ncomm_times",
    "ncomm_lp",
    "fixed_average_rate",
    "lemma19_f",
]


def validate_rates(rates) -> np.ndarray:
    """Check and return the rate set R = {0 = R^0 < R^1 < ... < R^{n_r}} as a float array."""
    r = np.asarray(rates, dtype=float).reshape(-1)
    if r.size < 2:
        raise ValueError(f"rates: need R^0 = 0 and at least one positive rate, got {r.tolist()}")
    if r[0] != 0.0:
        raise ValueError(f"rates: the first rate R^0 must be 0 (idle), got {r[0]}")
    if not np.all(np.isfinite(r)) or np.any(np.diff(r) <= 0):
        raise ValueError(f"rates: must be finite and strictly increasing, got {r.tolist()}")
    return r


def lemma19_f(t, c):
    """f(t) = (2^t - 2^c) / (t - c), strictly increasing on t > c (Lemma 19)."""
    t = np.asarray(t, dtype=float)
    if np.any(t <= c):
        raise ValueError("t: Lemma 19 is stated for t > c")
    return (np.exp2(t) - np.exp2(c)) / (t - c)


def rate_coefficients(rates) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients a_l, b_l of (5.5)-(5.6), normalised by B (l = 0 .. n_r - 1).

    ``J_nComm*(Q, T) = a_{l*} Q/B - b_{l*} T`` with ``l* = floor(Q/(BT))_R``; because the
    points (R^l, 2^{R^l} - 1) lie on a convex curve, also
    ``J_nComm*(Q, T) = max_l (a_l Q/B - b_l T)`` for ``0 <= Q/B <= R^{n_r} T``.

    Parameters
    ----------
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.

    Returns
    -------
    a : numpy.ndarray, shape (n_r,)
        Slopes per bit/Hz (dimensionless energy per bits/Hz).
    b : numpy.ndarray, shape (n_r,)
        Intercepts per second.

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing.
    """
    r = validate_rates(rates)
    lo, hi = r[:-1], r[1:]
    a = (np.exp2(hi) - np.exp2(lo)) / (hi - lo)
    b = (lo * (np.exp2(hi) - 1.0) - hi * (np.exp2(lo) - 1.0)) / (hi - lo)
    return a, b


def rate_index(q_norm, t_s, rates) -> np.ndarray:
    """l* = floor(Q/(BT))_R of Lemma 20, clipped to n_r - 1 (so l*+1 exists)."""
    r = validate_rates(rates)
    q = np.asarray(q_norm, dtype=float)
    t = np.asarray(t_s, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(t > 0, q / np.where(t > 0, t, 1.0), np.inf)
    idx = np.searchsorted(r, x, side="right") - 1
    return np.clip(idx, 0, r.size - 2)


def j_ncomm(q_norm, t_s, rates) -> np.ndarray:
    """J_nComm*(Q, T) of Lemma 20 (5.3)-(5.6): minimum of (5.2), vectorised.

    With T = inf it returns the limit (the cheapest energy per bit, no time pressure).

    Parameters
    ----------
    q_norm : array_like
        Q/B, bits/Hz (finite, >= 0).
    t_s : array_like
        Transmission-time budget T, s (>= 0, inf allowed).
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.

    Returns
    -------
    float or numpy.ndarray
        J_nComm*, s (normalised energy: multiply by E{1/Υ}/K for J); ``inf`` where the demand
        is infeasible (Q/B > R^{n_r} T), 0 for Q = 0.

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing; ``q_norm`` not finite or negative; ``t_s`` NaN or negative; shapes
        that do not broadcast.
    """
    r = validate_rates(rates)
    q = np.asarray(q_norm, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if np.any(~np.isfinite(q)) or np.any(q < 0):
        raise ValueError("q_norm: number of bits Q/B must be finite and >= 0")
    if np.any(np.isnan(t)) or np.any(t < 0):
        raise ValueError("t_s: time budget T must be >= 0 (it may be inf)")
    a, b = rate_coefficients(r)
    q, t = np.broadcast_arrays(q, t)
    bt = b[:, None] * t.reshape(-1)[None, :]
    bt = np.where(b[:, None] == 0, 0.0, bt)  # T = inf: the b = 0 line stays finite (no 0 * inf)
    val = np.max(a[:, None] * q.reshape(-1)[None, :] - bt, axis=0)
    val = val.reshape(q.shape)
    feasible = q <= r[-1] * t * (1 + 1e-7) + 1e-7  # the LPs' primal feasibility tolerance
    out = np.where(feasible, np.maximum(val, 0.0), np.inf)
    out = np.where(q == 0, 0.0, out)
    return out if out.ndim else float(out)


def ncomm_times(q_norm: float, t_s: float, rates) -> np.ndarray:
    """Optimal transmission times t_tr,l (l = 0..n_r, l = 0 idle) of Lemma 20, (5.3)-(5.4).

    Parameters
    ----------
    q_norm : float
        Q/B, bits/Hz (>= 0).
    t_s : float
        Time budget T, s (> 0).
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.

    Returns
    -------
    numpy.ndarray, shape (n_r + 1,)
        Times at each rate, s (two adjacent rates are used).

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing; ``q_norm`` < 0; ``t_s`` <= 0; Q/B > R^{n_r} T ((5.2) infeasible).
    """
    r = validate_rates(rates)
    q, t = float(q_norm), float(t_s)
    if q < 0:
        raise ValueError("q_norm: number of bits Q/B must be >= 0")
    if t <= 0:
        raise ValueError("t_s: time budget T must be > 0")
    if q > r[-1] * t * (1 + 1e-12):
        raise ValueError(f"q_norm: Q/B = {q} exceeds R^n_r T = {r[-1] * t}; (5.2) is infeasible")
    l = int(rate_index(q, t, r))
    out = np.zeros(r.size)
    out[l] = (r[l + 1] * t - q) / (r[l + 1] - r[l])
    out[l + 1] = (q - r[l] * t) / (r[l + 1] - r[l])
    return np.clip(out, 0.0, None)


def ncomm_lp(q_norm: float, t_s: float, rates) -> tuple[float, np.ndarray]:
    """Solve the LP (5.2) numerically (HiGHS via scipy), to check the closed form of Lemma 20.

    Parameters
    ----------
    q_norm : float
        Q/B, bits/Hz.
    t_s : float
        Time budget T, s.
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.

    Returns
    -------
    j_star : float
        The optimal J_nComm, s.
    t_tr : numpy.ndarray, shape (n_r + 1,)
        Times at each rate, s.

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing; the LP not solved (e.g. infeasible), with scipy's message.
    """
    r = validate_rates(rates)
    c = np.exp2(r) - 1.0
    res = linprog(c, A_eq=np.vstack([r, np.ones_like(r)]), b_eq=[float(q_norm), float(t_s)],
                  bounds=[(0, None)] * r.size, method="highs")
    if res.status != 0:
        raise ValueError(f"(5.2) LP not solved: {res.message}")
    return float(res.fun), res.x


def fixed_average_rate(d_m, v_max: float, final_index: int, q_tot_norm: float, t_tot_s: float,
                       rates) -> tuple[np.ndarray, np.ndarray]:
    """The fixed average-rate strategy of Lemma 21, (5.16)-(5.19).

    Parameters
    ----------
    d_m : array_like, shape (n,)
        Sub-route lengths d_i, m.
    v_max : float
        Speed, m/s (finite, > 0).
    final_index : int
        0-based index of the final sub-route N_j, in [0, n - 1].
    q_tot_norm : float
        Q_tot/B, bits/Hz (>= 0).
    t_tot_s : float
        Time budget T, s (> 0).
    rates : array_like
        The rate set R = {0 = R^0 < R^1 < ... < R^{n_r}}, bits/s/Hz.

    Returns
    -------
    t_tr : numpy.ndarray, shape (final_index + 1, n_r + 1)
        Transmission times, s (column 0 is idle time).
    ncost : numpy.ndarray, shape (final_index + 1,)
        sum_l (2^{R^l} - 1) t_tr,i,l, s; equals (d_i/(v T)) J* for i < N_j and
        (1 - sum_{i<N_j} d_i/(v T)) J* at N_j.

    Raises
    ------
    ValueError
        ``rates`` with fewer than two entries, R^0 != 0, not finite or not strictly increasing; ``final_index`` out of range; ``v_max`` not finite and > 0; the budget
        not covering the motion to N_j; the checks of :func:`ncomm_times`.
    """
    r = validate_rates(rates)
    d = np.asarray(d_m, dtype=float).reshape(-1)
    if not 0 <= final_index < d.size:
        raise ValueError(f"final_index: must be in [0, {d.size - 1}], got {final_index}")
    if v_max <= 0 or not np.isfinite(v_max):
        raise ValueError("v_max: must be a positive finite speed")
    durations = np.append(d[:final_index] / v_max, t_tot_s - np.sum(d[:final_index]) / v_max)
    if durations[-1] < 0:
        raise ValueError("t_tot_s: the time budget does not cover the motion to the final sub-route")
    share = ncomm_times(q_tot_norm, t_tot_s, r) / t_tot_s  # fraction of time at each rate
    t_tr = durations[:, None] * share[None, :]
    ncost = t_tr @ (np.exp2(r) - 1.0)
    return t_tr, ncost
