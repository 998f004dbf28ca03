"""Stop-time online adaptation to multipath fading (ch. 4.2): (4.8)–(4.11), Lemma 18.

The sub-trajectory T_i that (4.2) assigns a stop time t_st,i* is cut into N_MP,i chunks of
constant CNR γ_i,j. The robot measures γ_i,j on arrival at chunk j and either spends the
whole remaining stop time there or none (Lemma 18): it stops at chunk j < N_MP if

    1/γ_i,j <= c_{N_MP - j},   c_1 = E{1/Υ_i},   c_{k+1} = E{min{1/Υ_i, c_k}}     (4.8), (4.11)

and at the last chunk otherwise. The expected stop energy is then c_{N_MP} t_st (4.9).
The same backward recursion with one lognormal law per chunk (:func:`chunk_stop_thresholds`: the
proof of Lemma 18 never uses that the chunks share a law) is what a robot uses once its map has
been conditioned on what it measured, so that the chunks of T_i are predicted one by one.
Also here: the nested expectations for a discrete distribution and the brute-force dynamic
programme (all splits of the stop time, not only all-or-nothing) used to verify Lemma 18.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.special import ndtr

from ..comm import k_coefficient

__all__ = [
    "A_DB",
    "expected_min_inverse",
    "nested_expectations",
    "stop_thresholds",
    "stop_chunk",
    "chunk_stop_thresholds",
    "expected_online_energy",
    "discrete_nested_expectations",
    "DPResult",
    "brute_force_dp",
    "threshold_decisions",
]

A_DB = math.log(10.0) / 10.0


def _check_lognormal(mean_db, var_db):
    m = float(mean_db)
    v = float(var_db)
    if not math.isfinite(m):
        raise ValueError(f"mean_db must be finite, got {mean_db!r}")
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"var_db must be finite and >= 0, got {var_db!r}")
    return m, v


def expected_min_inverse(mean_db: float, var_db: float, c) -> np.ndarray:
    """E{min{1/Υ, c}} for a lognormal Υ (Υ_dB ~ N(mean_db, var_db)) by (4.11), Θ = Q function.

    var_db = 0 (a deterministic predictor) gives min{1/Ῡ, c}.

    Parameters
    ----------
    mean_db : float
        Predicted mean Ῡ_dB of the CNR, dB re 1/W (finite).
    var_db : float
        Its variance σ²_dB, dB² (finite, >= 0).
    c : array_like
        Threshold(s), W (> 0), broadcast.

    Returns
    -------
    numpy.ndarray
        E{min{1/Υ, c}}, W, shape of ``c``.

    Raises
    ------
    ValueError
        ``mean_db`` not finite; ``var_db`` not finite or negative (TypeError/ValueError if
        not convertible to float); a ``c`` not > 0 (or NaN).
    """
    m, v = _check_lognormal(mean_db, var_db)
    c = np.asarray(c, dtype=float)
    if np.any(~(c > 0)):
        raise ValueError(f"c must be > 0, got {c!r}")
    sigma = math.sqrt(v)
    ups_bar = 10.0 ** (m / 10.0)
    if sigma == 0.0:  # deterministic channel: min{1/Ῡ, c}
        return np.minimum(1.0 / ups_bar, c)
    z = np.log(c * ups_bar) / (A_DB * sigma)
    q = lambda x: ndtr(-x)  # noqa: E731  Θ(x) = 1 - Φ(x)
    return c * q(z) + math.exp(0.5 * (A_DB * sigma) ** 2) / ups_bar * q(-z + A_DB * sigma)


def nested_expectations(mean_db: float, var_db: float, n_steps: int) -> np.ndarray:
    """[c_1, ..., c_n]: the 1..n-step nested expectations of Lemma 18, by iterating (4.11).

    c_1 = E{1/Υ} (2.13), c_{k+1} = E{min{1/Υ, c_k}} (4.8).

    Parameters
    ----------
    mean_db : float
        Predicted mean Ῡ_dB of the CNR, dB re 1/W (finite).
    var_db : float
        Its variance σ²_dB, dB² (finite, >= 0).
    n_steps : int
        n >= 1.

    Returns
    -------
    numpy.ndarray, shape (n,)
        c_1..c_n, W (non-increasing).

    Raises
    ------
    ValueError
        ``mean_db`` not finite; ``var_db`` not finite or negative (TypeError/ValueError if
        not convertible to float); ``n_steps`` not a positive integer.
    """
    m, v = _check_lognormal(mean_db, var_db)
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps must be a positive integer, got {n_steps!r}")
    c = np.empty(int(n_steps))
    c[0] = math.exp(0.5 * A_DB**2 * v - A_DB * m)  # (2.13)
    for k in range(1, int(n_steps)):
        c[k] = float(expected_min_inverse(m, v, c[k - 1]))
    return c


def stop_thresholds(nested: np.ndarray) -> np.ndarray:
    """Thresholds on 1/γ_j for chunks j = 1..N of Lemma 18: c_{N-j} for j < N, +inf at j = N.

    Parameters
    ----------
    nested : array_like
        [c_1..c_{N-1}], W (e.g. from :func:`nested_expectations`); N = len + 1.

    Returns
    -------
    numpy.ndarray, shape (N,)
        c_{N-1}, ..., c_1, +inf, W.

    Raises
    ------
    ValueError
        ``nested`` not convertible to a float array.
    """
    c = np.asarray(nested, dtype=float).reshape(-1)
    return np.append(c[::-1], np.inf)


def chunk_stop_thresholds(mean_db, var_db) -> np.ndarray:
    """Thresholds of Lemma 18 on 1/γ_i,j when chunk j has its own lognormal law, W.

    Parameters
    ----------
    mean_db, var_db : (N,) array_like
        Predicted mean Ῡ_dB,i,j (dB re 1/W) and variance σ²_dB,i,j (dB²) of the CNR of each chunk
        T_i,j of the sub-trajectory, in visiting order (independent chunks).

    Returns
    -------
    (N,) ndarray
        The expected cost (per second of stop time) of passing chunk j by: V_N-1 = E{1/Υ_N} (the last
        chunk takes what is left) and V_j = E{min{1/Υ_j+1, V_j+1}} by (4.11), so that the robot stops at
        chunk j iff 1/γ_i,j <= threshold_j; +inf at the last chunk. With one law for all chunks this is
        :func:`stop_thresholds` of :func:`nested_expectations` (the (4.8) of the dissertation).
    """
    m = np.asarray(mean_db, dtype=float).reshape(-1)
    v = np.asarray(var_db, dtype=float).reshape(-1)
    if m.shape != v.shape or m.size == 0:
        raise ValueError(f"mean_db and var_db must be non-empty and of one length, got {m.size} and {v.size}")
    out = np.full(m.size, np.inf)
    if m.size == 1:
        return out
    _check_lognormal(m[-1], v[-1])
    cont = math.exp(0.5 * A_DB**2 * v[-1] - A_DB * m[-1])  # (2.13): E{1/Υ} of the last chunk
    out[-2] = cont
    for j in range(m.size - 3, -1, -1):
        cont = float(expected_min_inverse(m[j + 1], v[j + 1], cont))
        out[j] = cont
    return out


def stop_chunk(inv_gamma, thresholds) -> int:
    """Index (0-based) of the chunk where the policy of Lemma 18 spends the stop time.

    The first chunk j with 1/γ_j <= threshold_j, else the last one.

    Parameters
    ----------
    inv_gamma : array_like, shape (N,)
        Measured 1/γ_i,j in visiting order, W.
    thresholds : array_like, shape (N,)
        From :func:`stop_thresholds` or :func:`chunk_stop_thresholds`, W.

    Returns
    -------
    int
        The chunk index, 0..N-1.

    Raises
    ------
    ValueError
        ``inv_gamma`` and ``thresholds`` of different lengths (or not convertible to floats).
    """
    x = np.asarray(inv_gamma, dtype=float).reshape(-1)
    t = np.asarray(thresholds, dtype=float).reshape(-1)
    if x.shape != t.shape:
        raise ValueError(f"inv_gamma has {x.size} chunks but thresholds has {t.size}")
    hit = np.flatnonzero(x <= t)
    return int(hit[0]) if hit.size else int(x.size - 1)


def expected_online_energy(
    rate: float, t_mo_s: float, t_st_s: float, d_m: float, mean_db: float, var_db: float,
    n_chunks: int, kappa1: float, kappa4: float, p_b_th: float,
) -> float:
    """Expected total energy along the stop sub-trajectory with Lemma 18's policy (4.9).

    (2^R-1)/K (E{1/Υ} t_mo + c_{N_MP} t_st) + κ1 d²/t_mo + κ4 t_mo (with t_mo = √(κ1/κ4) d
    this is (4.9): the motion part is 2√(κ1κ4) d).

    Parameters
    ----------
    rate : float
        R, bits/s/Hz.
    t_mo_s : float
        Motion time, s (> 0).
    t_st_s : float
        Stop time t_st, s.
    d_m : float
        Sub-trajectory length, m.
    mean_db : float
        Predicted mean Ῡ_dB of the CNR, dB re 1/W (finite).
    var_db : float
        Its variance σ²_dB, dB² (finite, >= 0).
    n_chunks : int
        N_MP >= 1, chunks of constant CNR.
    kappa1 : float
        κ1, W s²/m².
    kappa4 : float
        κ4, W.
    p_b_th : float
        Target BER, in (0, 0.2).

    Returns
    -------
    float
        Expected energy, J.

    Raises
    ------
    ValueError
        ``p_b_th`` outside (0, 0.2); ``mean_db`` not finite; ``var_db`` not finite or negative (TypeError/ValueError if
        not convertible to float); ``n_chunks`` not a positive integer.
    ZeroDivisionError
        ``t_mo_s`` = 0.
    """
    k = float(k_coefficient(p_b_th))
    c = nested_expectations(mean_db, var_db, n_chunks)
    comm = math.expm1(rate * math.log(2.0)) / k * (c[0] * t_mo_s + c[-1] * t_st_s)
    return comm + kappa1 * d_m**2 / t_mo_s + kappa4 * t_mo_s


def discrete_nested_expectations(values, probs, n_steps: int) -> np.ndarray:
    """Nested expectations c_1..c_n (4.8) for a discrete 1/Υ.

    Parameters
    ----------
    values : array_like, shape (n,)
        The values of the discrete 1/Υ, W (finite, > 0).
    probs : array_like, shape (n,)
        Their probabilities (>= 0, summing to 1 within 1e-9).
    n_steps : int
        n (>= 1).

    Returns
    -------
    numpy.ndarray, shape (n,)
        c_1..c_n, W.

    Raises
    ------
    ValueError
        ``values``/``probs`` empty or of different lengths; a value not finite and > 0; a probability negative or the sum not 1; ``n_steps`` negative.
    IndexError
        ``n_steps`` = 0.
    """
    x, p = _discrete(values, probs)
    c = np.empty(int(n_steps))
    c[0] = float(p @ x)
    for k in range(1, int(n_steps)):
        c[k] = float(p @ np.minimum(x, c[k - 1]))
    return c


def _discrete(values, probs):
    x = np.asarray(values, dtype=float).reshape(-1)
    p = np.asarray(probs, dtype=float).reshape(-1)
    if x.shape != p.shape or x.size == 0:
        raise ValueError("values and probs must be non-empty and of the same length")
    if np.any(x <= 0) or not np.all(np.isfinite(x)):
        raise ValueError("values (1/γ) must be finite and > 0")
    if np.any(p < 0) or abs(p.sum() - 1.0) > 1e-9:
        raise ValueError("probs must be >= 0 and sum to 1")
    return x, p


@dataclasses.dataclass(frozen=True)
class DPResult:
    """Brute-force dynamic programme of the stop-time allocation (4.8) on a discretised channel.

    value: (N+1, U+1) expected optimal stop cost-to-go V_j(τ) (per unit of 1/γ × time unit),
    V_N+1 = 0 only when τ = 0; decision: (N, U+1, n_values) optimal units spent at chunk j with
    τ units left and value index k observed; tie: same shape, True where more than one
    allocation is optimal (within ``tol``).
    """

    value: np.ndarray
    decision: np.ndarray
    tie: np.ndarray


def brute_force_dp(values, probs, n_chunks: int, n_units: int, tol: float = 1e-12) -> DPResult:
    """Exact DP over all integer splits of ``n_units`` stop-time units among ``n_chunks`` chunks.

    At chunk j (0-based) the robot has τ units left and observes 1/γ_j = values[k] (i.i.d.
    with ``probs``); it spends a ∈ {0..τ} units (cost values[k]·a) and the rest must be spent
    by the last chunk. V_N-1(τ) = E{1/γ} τ (the last chunk takes what is left); V_j(τ) =
    Σ_k p_k min_a [x_k a + V_{j+1}(τ - a)]. Every split is enumerated: nothing about the
    all-or-nothing structure of Lemma 18 is assumed (it verifies (4.8)).

    Parameters
    ----------
    values : array_like, shape (n,)
        The values of the discrete 1/Υ, W (finite, > 0).
    probs : array_like, shape (n,)
        Their probabilities (>= 0, summing to 1 within 1e-9).
    n_chunks : int
        N >= 1.
    n_units : int
        U >= 0 stop-time units.
    tol : float, default 1e-12
        Relative tolerance for a tie between allocations.

    Returns
    -------
    DPResult
        ``value`` (N+1, U+1), ``decision`` and ``tie`` (N, U+1, n).

    Raises
    ------
    ValueError
        ``values``/``probs`` empty or of different lengths; a value not finite and > 0; a probability negative or the sum not 1; ``n_chunks`` < 1 or ``n_units`` < 0.
    """
    x, p = _discrete(values, probs)
    n = int(n_chunks)
    u = int(n_units)
    if n < 1 or u < 0:
        raise ValueError("n_chunks must be >= 1 and n_units >= 0")
    taus = np.arange(u + 1)
    value = np.zeros((n + 1, u + 1))
    decision = np.zeros((n, u + 1, x.size), dtype=int)
    tie = np.zeros((n, u + 1, x.size), dtype=bool)
    # last chunk: forced to spend everything
    value[n - 1] = float(p @ x) * taus
    decision[n - 1] = taus[:, None]
    for j in range(n - 2, -1, -1):
        nxt = value[j + 1]
        for tau in range(u + 1):
            a = np.arange(tau + 1)
            cost = x[:, None] * a[None, :] + nxt[tau - a][None, :]  # (n_values, tau+1)
            best = cost.min(axis=1)
            decision[j, tau] = cost.argmin(axis=1)
            tie[j, tau] = (cost <= best[:, None] + tol * max(1.0, float(np.abs(best).max()))).sum(axis=1) > 1
            value[j, tau] = float(p @ best)
    return DPResult(value=value, decision=decision, tie=tie)


def threshold_decisions(values, probs, n_chunks: int, n_units: int) -> np.ndarray:
    """Lemma 18's decisions on the same discretised channel as :func:`brute_force_dp`.

    Spend all τ at chunk j iff x_k <= c_{N-1-j} (0-based j; the nested expectations of the
    discrete law), none otherwise.

    Parameters
    ----------
    values : array_like, shape (n,)
        The values of the discrete 1/Υ, W (finite, > 0).
    probs : array_like, shape (n,)
        Their probabilities (>= 0, summing to 1 within 1e-9).
    n_chunks : int
        N >= 1.
    n_units : int
        U >= 0 stop-time units.

    Returns
    -------
    numpy.ndarray of int, shape (N, U+1, n)
        Units spent at chunk j with τ units left and value index k observed.

    Raises
    ------
    ValueError
        ``values``/``probs`` empty or of different lengths; a value not finite and > 0; a probability negative or the sum not 1.
    """
    x, p = _discrete(values, probs)
    n = int(n_chunks)
    thr = stop_thresholds(discrete_nested_expectations(x, p, max(n - 1, 1))[: n - 1]) if n > 1 else np.array([np.inf])
    taus = np.arange(int(n_units) + 1)
    return np.where(x[None, None, :] <= thr[:, None, None], taus[None, :, None], 0).astype(int) * np.ones(
        (n, taus.size, x.size), dtype=int
    )
