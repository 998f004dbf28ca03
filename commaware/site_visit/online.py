"""Online adaptation to multipath fading along the planned trajectory: the LP (5.29)-(5.30).

The offline solution of (5.26) assigns to every stationary sub-trajectory T_h* a number of
(normalised) bits Q_h and a time T_h. T_h* is cut into n_MP,h equal chunks of length dl;
the CNR of a chunk is unknown in advance and is modelled (footnote 5) as log-normal with
the predicted mean and variance of T_h*, discretised into n_ch equiprobable levels
gamma_j with probabilities p_j. Arriving at chunk i, the robot solves (5.29) for the bits
Q_j and time T_j it would use at each level, observes the true CNR, and applies the
allocation of the observed level.

Reading of (5.30) constraint 5: as printed, ``R^{n_r}(T_rem - T_j) <= Q_j``; the evident
intent (the bits left after this chunk must fit in the time left) is
``Q_rem - R^{n_r}(T_rem - T_j) <= Q_j <= Q_rem``, which is what is implemented.

(5.29) prices only the chunk at hand: its constraints 2-3 hold the *expected* share of this chunk at
Q_rem/(n - i + 1), T_rem/(n - i + 1), and nothing charges what an allocation leaves to the chunks after
it (a mid level may take most of the time and leave the last chunk a costly high rate). ``guard=True``
in :func:`run_online` adds a one-step lookahead: the LP's allocation for the observed level is kept only
if it costs no more than the even share Q_rem/(n - i + 1), T_rem/(n - i + 1) once the rest is priced as
the even split would send it, E{1/Υ_h} J_nComm(Q_rem - Q, T_rem - T)/K ((2.13), Lemma 20). The even
split of what is left is a policy whose expected cost-to-go is exactly that term, so choosing between it
and the LP's proposal by this value is a policy-improvement (rollout) step: in expectation under the
sub-route's law it is never worse than sending the even share at every chunk.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import linprog
from scipy.stats import norm

from .ncomm import j_ncomm, rate_coefficients, validate_rates

__all__ = ["channel_levels", "online_chunk_lp", "OnlineResult", "run_online", "online_chunks"]


def channel_levels(mean_db: float, var_db: float, n_ch: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n_ch equiprobable levels of a N(mean_db, var_db) CNR (dB), for (5.29).

    Level j is the median of its probability bin.

    Parameters
    ----------
    mean_db : float
        Predicted mean CNR, dB re 1/W.
    var_db : float
        Its variance, dB² (>= 0).
    n_ch : int
        Number of levels (>= 1).

    Returns
    -------
    gamma_lin : numpy.ndarray, shape (n_ch,)
        Levels, linear, 1/W.
    p : numpy.ndarray, shape (n_ch,)
        Their probabilities (1/n_ch each).
    edges : numpy.ndarray, shape (n_ch - 1,)
        Inner bin edges, dB.

    Raises
    ------
    ValueError
        ``n_ch`` < 1; ``var_db`` < 0.
    """
    if n_ch < 1:
        raise ValueError("n_ch: need at least one channel level")
    if var_db < 0:
        raise ValueError("var_db: variance must be >= 0")
    sd = math.sqrt(var_db)
    u = (np.arange(n_ch) + 0.5) / n_ch
    lv_db = mean_db + sd * norm.ppf(u)
    edges = mean_db + sd * norm.ppf(np.arange(1, n_ch) / n_ch)
    return 10 ** (lv_db / 10.0), np.full(n_ch, 1.0 / n_ch), edges


def online_chunk_lp(q_rem: float, t_rem_s: float, n_left: int, dt_min_s: float, gamma_lin, p, rates,
                    k: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Solve (5.29)-(5.30) at a chunk with ``n_left`` = n_MP,h - i + 1 chunks left (this one included).

    Parameters
    ----------
    q_rem : float
        Bits left, Q/B, bits/Hz.
    t_rem_s : float
        Time left on the sub-trajectory, s.
    n_left : int
        Chunks left, this one included.
    dt_min_s : float
        Motion time of one chunk (dl/v_max), s.
    gamma_lin : array_like, shape (n,)
        Channel levels, linear, 1/W (:func:`channel_levels`).
    p : array_like, shape (n,)
        Their probabilities.
    rates : array_like
        The rate set R (bits/s/Hz, R^0 = 0).
    k : float
        K of (2.7).

    Returns
    -------
    Q : numpy.ndarray, shape (n,)
        Bits/Hz to send at this chunk for each channel level.
    T : numpy.ndarray, shape (n,)
        Time to spend, s, for each level.
    objective : float
        The LP's optimal value, J.

    Raises
    ------
    ValueError
        ``rates`` not a valid rate set (:func:`validate_rates`).
    RuntimeError
        The LP not solved (HiGHS status != 0).
    """
    r = validate_rates(rates)
    a, b = rate_coefficients(r)
    g = np.asarray(gamma_lin, dtype=float)
    p = np.asarray(p, dtype=float)
    n = g.size
    rmax = r[-1]
    # variables [pi (n), Q (n), T (n)]
    c = np.concatenate([p / (k * g), np.zeros(2 * n)])
    A, ub = [], []
    for j in range(n):
        for l in range(a.size):
            row = np.zeros(3 * n)
            row[j], row[n + j], row[2 * n + j] = -1.0, a[l], -b[l]
            A.append(row); ub.append(0.0)
        row = np.zeros(3 * n); row[n + j], row[2 * n + j] = 1.0, -rmax  # Q_j <= R T_j
        A.append(row); ub.append(1e-9 * (1.0 + q_rem))
        row = np.zeros(3 * n); row[n + j], row[2 * n + j] = -1.0, rmax  # Q_rem - R(T_rem - T_j) <= Q_j
        A.append(row); ub.append(rmax * t_rem_s - q_rem + 1e-9 * (1.0 + q_rem))  # round-off slack
    Aeq = np.zeros((2, 3 * n))
    Aeq[0, n:2 * n] = p
    Aeq[1, 2 * n:] = p
    beq = [q_rem / n_left, t_rem_s / n_left]
    dt = min(dt_min_s, t_rem_s / n_left)  # guards against round-off in the remaining time
    t_hi = max(t_rem_s - (n_left - 1) * dt, dt)
    bounds = [(None, None)] * n + [(0.0, q_rem)] * n + [(dt, t_hi)] * n
    res = linprog(c, A_ub=np.array(A), b_ub=np.array(ub), A_eq=Aeq, b_eq=beq, bounds=bounds, method="highs")
    if res.status != 0:
        raise RuntimeError(f"(5.29) LP not solved: {res.message}")
    return res.x[n:2 * n], res.x[2 * n:], float(res.fun)


@dataclasses.dataclass(frozen=True)
class OnlineResult:
    """Communication energy along the trajectory on the true channel, offline and online (5.29).

    Parameters
    ----------
    offline_j : float
        Energy of the offline plan (each chunk gets Q_h/n and T_h/n), J.
    online_j : float
        Energy with (5.29) per chunk, J.
    n_chunks : int
        Chunks visited.
    n_lp : int
        LPs (5.29) solved.
    n_lp_failed : int, default 0
        LPs that did not end optimal: such a chunk keeps the offline share Q_rem/n_left,
        T_rem/n_left (counted, never hidden).
    offline_h_j, online_h_j : tuple of float
        The same per sub-trajectory, J.
    n_guarded : int, default 0
        guard=True: chunks where the lookahead kept the even share over the LP's allocation.

    Attributes
    ----------
    saving : float
        1 - online_j/offline_j (0 when offline_j = 0).

    Raises
    ------
    None
        No validation (a plain record).
    """

    offline_j: float
    online_j: float
    n_chunks: int
    n_lp: int
    n_lp_failed: int = 0
    offline_h_j: tuple = ()
    online_h_j: tuple = ()
    n_guarded: int = 0  # guard=True: chunks where the lookahead kept the even share over the LP's allocation

    @property
    def saving(self) -> float:
        return 1.0 - self.online_j / self.offline_j if self.offline_j > 0 else 0.0


def run_online(q_h, t_h_s, n_chunks, mean_db, var_db, true_db_chunks, rates, k: float, dt_min_s,
               n_ch: int = 8, guard: bool = False) -> OnlineResult:
    """Run the online adaptation (5.29) over the sub-trajectories h.

    A sub-trajectory of one chunk (e.g. a stop at one point) observes its channel once and
    sends its Q_h in T_h: online and offline coincide there.

    Parameters
    ----------
    q_h : sequence of float
        Offline bits Q_h/B per sub-trajectory, bits/Hz.
    t_h_s : sequence of float
        Offline time per sub-trajectory, s.
    n_chunks : sequence of int
        Chunks per sub-trajectory.
    mean_db, var_db : sequence of float
        Predicted CNR per sub-trajectory, dB re 1/W and dB².
    true_db_chunks : sequence of array_like
        ``true_db_chunks[h]``: the true CNR (dB re 1/W) of its n_chunks[h] chunks.
    rates : array_like
        The rate set R (bits/s/Hz, R^0 = 0).
    k : float
        K of (2.7).
    dt_min_s : sequence of float
        ``dt_min_s[h]``: motion time of one chunk (dl/v_max), s.
    n_ch : int, default 8
        Channel levels of (5.29) (:func:`channel_levels`; ours).
    guard : bool, default False
        The one-step lookahead of the module docstring (default: (5.29) as printed).

    Returns
    -------
    OnlineResult
        Offline and online energies (J) and the LP counters.

    Raises
    ------
    ValueError
        ``rates`` not a valid rate set; ``true_db_chunks[h]`` not of ``n_chunks[h]`` values;
        a negative ``var_db`` or ``n_ch`` < 1 (:func:`channel_levels`).
    RuntimeError
        More than round-off (1e-6 (1 + Σ Q_h)) of the bits left unsent.
    """
    r = validate_rates(rates)
    off = on = dropped = 0.0
    n_lp = n_tot = n_fail = n_guard = 0
    off_h, on_h = [], []
    for h in range(len(q_h)):
        q, t, n = float(q_h[h]), float(t_h_s[h]), int(n_chunks[h])
        true = np.asarray(true_db_chunks[h], dtype=float)
        if true.size != n:
            raise ValueError(f"true_db_chunks: sub-trajectory {h} has {true.size} values for {n} chunks")
        if q <= 1e-12:
            off_h.append(0.0)
            on_h.append(0.0)
            continue
        g_true = 10 ** (true / 10.0)
        e_off = float(np.sum(j_ncomm(np.full(n, q / n), np.full(n, t / n), r) / (k * g_true)))
        e_on = 0.0
        lv, p, edges = channel_levels(float(mean_db[h]), float(var_db[h]), n_ch)
        q_rem, t_rem = q, t
        for i in range(n):
            n_left = n - i
            n_tot += 1
            if n_left == 1:
                qi, ti = q_rem, t_rem
            else:
                # numerical excess over the rate limit (<= LP tolerance) is not re-planned
                q_lp = min(q_rem, r[-1] * t_rem)
                n_lp += 1
                try:
                    Q, T, _ = online_chunk_lp(q_lp, t_rem, n_left, float(dt_min_s[h]), lv, p, r, k)
                    j = int(np.searchsorted(edges, true[i]))
                    qi, ti = float(min(max(Q[j], 0.0), q_rem)), float(min(T[j], t_rem))
                except RuntimeError:
                    n_fail += 1
                    qi, ti = q_rem / n_left, t_rem / n_left
                if guard and _lookahead(qi, ti, q_rem, t_rem, n_left, g_true[i], float(mean_db[h]), float(var_db[h]),
                                        r, k):
                    n_guard += 1
                    qi, ti = q_rem / n_left, t_rem / n_left
            # LP round-off can leave qi a hair above R^n_r ti: send at most that, carry the rest
            qs = min(qi, r[-1] * ti)
            e_on += float(j_ncomm(qs, ti, r)) / (k * g_true[i])
            if n_left == 1:
                dropped += q_rem - qs
            q_rem, t_rem = max(q_rem - qs, 0.0), max(t_rem - ti, 0.0)
        off += e_off
        on += e_on
        off_h.append(e_off)
        on_h.append(e_on)
    if dropped > 1e-6 * (1.0 + float(np.sum(q_h))):
        raise RuntimeError(f"online adaptation left {dropped} bits/Hz unsent (beyond round-off)")
    return OnlineResult(off, on, n_tot, n_lp, n_fail, tuple(off_h), tuple(on_h), n_guard)


def _lookahead(qi: float, ti: float, q_rem: float, t_rem: float, n_left: int, gamma: float, mean_db: float,
               var_db: float, r: np.ndarray, k: float) -> bool:
    """Whether the even share beats (qi, ti) at a chunk of observed CNR ``gamma`` (1/W) once the rest is
    priced by the even split's exact expected cost E{1/Υ} J_nComm(Q_rem - Q, T_rem - T)/K (module docstring)."""
    e_inv = math.exp(0.5 * (math.log(10.0) / 10.0) ** 2 * var_db - math.log(10.0) / 10.0 * mean_db)  # (2.13)

    def value(q, t):
        now = float(j_ncomm(min(q, r[-1] * t), t, r)) / (k * gamma)
        return now + e_inv * float(j_ncomm(max(q_rem - q, 0.0), max(t_rem - t, 0.0), r)) / k

    qe, te = q_rem / n_left, t_rem / n_left
    return value(qe, te) < value(qi, ti)


def online_chunks(starts, ends, geo_m, cell_m: float):
    """Chunking of the sub-trajectories for (5.29): a moving sub-trajectory of length l is cut
    into round(l / cell_m) (>= 1) equal chunks, cell_m being the grid step of the simulated
    field, whose multipath is uncorrelated from cell to cell and constant within one (5.3): the
    length over which the channel is constant, the definition of Delta l in 5.2.2. A sub-
    trajectory of zero length (the final stop, held at the first point of the final sub-route
    by the footnote of 5.1) is one chunk at that point. Returns (n_chunks, chunk midpoints)."""
    if not cell_m > 0:
        raise ValueError(f"cell_m: the chunk length must be > 0, got {cell_m!r}")
    n_chunks, pts = [], []
    for h in range(len(geo_m)):
        n = max(1, int(round(float(geo_m[h]) / cell_m))) if geo_m[h] > 0 else 1
        f = (np.arange(n) + 0.5) / n if geo_m[h] > 0 else np.zeros(1)
        pts.append(np.asarray(starts[h])[None, :] + f[:, None] * (np.asarray(ends[h]) - np.asarray(starts[h]))[None, :])
        n_chunks.append(n)
    return n_chunks, pts
