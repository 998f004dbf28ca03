"""The likelihood estimator of the channel parameters (:func:`fit_ml`): the same Gaussian model as
Lemma 1, Y = H theta + omega_SH + omega_MP, Cov = xi² exp(-D/beta) + rho² I (2.1), fitted by
restricted (or plain) maximum likelihood with the path-loss drift and xi² profiled out by
generalised least squares, started from Lemma 1.  The likelihood is exact up to EXACT_MAX_M
samples (:class:`ExactProfile`, one Cholesky per evaluation, analytic gradient) and a Vecchia
approximation above (:class:`VecchiaProfile`: each sample conditioned on its VECCHIA_NEIGHBORS
nearest predecessors in a maximin-like order).
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg
import scipy.optimize
from scipy.linalg import lapack

from .types import ChannelError, ChannelParams, LinkSamples
from .fit_base import ChannelFit, pairwise_distances, spatial_setup
from .lemma1 import fit_lemma1

__all__ = ['EXACT_MAX_M', 'VECCHIA_NEIGHBORS', 'SCAN_M', 'SCAN_EXACT_MAX_M', 'SCAN_BETAS', 'SCAN_TAUS', 'ML_FTOL', 'fit_ml', 'ExactProfile', 'VecchiaProfile']

#: above this many samples fit_ml uses the Vecchia likelihood (exact likelihood below).
EXACT_MAX_M = 800

#: default number of conditioning neighbours of the Vecchia likelihood.
VECCHIA_NEIGHBORS = 16

#: size of the deterministic subsample on which fit_ml scans for its start point.
SCAN_M = 600

#: the start scan uses the exact likelihood up to this many samples, Vecchia above.
SCAN_EXACT_MAX_M = 400

#: start-scan grid: number of beta values and the tau = rho²/xi² values.
SCAN_BETAS = 4

SCAN_TAUS = (0.15, 1.0)

#: fit_ml: L-BFGS-B relative objective tolerance (the objective is -2 log L, O(m); 1e-8 of it is
#: far below the 0.01-unit changes that move the estimates).
ML_FTOL = 1e-9


class ExactProfile:
    """Profiled (RE)ML objective of Y ~ N(H theta, s² (R_beta + tau I)), exact (one Cholesky).

    s² (= xi²) and theta are profiled out in closed form (GLS), so the objective is a function
    of (log beta, log tau) only, tau = rho²/xi²; its minimiser is that of the full likelihood
    over (log xi², log beta, log rho²).
    """

    def __init__(self, q, y, H, reml):
        self.D = pairwise_distances(q)
        self.y, self.H, self.reml = y, H, reml
        self.m, self.p = H.shape
        self.R = np.empty_like(self.D)
        self.buf = np.empty_like(self.D)
        self.rhs = np.asfortranarray(np.column_stack([y, H]))

    def solve(self, log_beta, log_tau):
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        R, V = self.R, self.buf
        np.multiply(self.D, -1.0 / beta, out=R)
        np.exp(R, out=R)
        np.copyto(V, R)
        V.flat[:: self.m + 1] += tau
        # V is symmetric: its transpose is the Fortran-ordered array LAPACK factorises in place
        L, info = lapack.dpotrf(V.T, lower=1, overwrite_a=1, clean=0)
        if info != 0:
            return None
        Z, info = lapack.dtrtrs(L, self.rhs, lower=1)
        logdet = 2.0 * float(np.sum(np.log(np.diag(L))))
        return Z, logdet, L

    def terms(self, log_beta, log_tau):
        out = self.solve(log_beta, log_tau)
        if out is None:
            return None
        Z, logdet, _ = out
        return _gls_terms(Z[:, 0], Z[:, 1:], logdet, self.m, self.p, self.reml)

    def value_and_grad(self, log_beta, log_tau):
        """Objective and its exact gradient w.r.t. (log beta, log tau), or None.

        d obj = tr(P dV) - dof/S * ẽ^T dV ẽ (envelope theorem for theta and s²), with
        P = V^-1 - G A^-1 G^T (REML) or V^-1 (ML), G = V^-1 H, A = H^T V^-1 H, ẽ = V^-1 e;
        dV/dlog beta = R o D / beta, dV/dlog tau = tau I.  One extra O(m³) step (V^-1 from the
        Cholesky factor) instead of two more objective evaluations for a finite difference.
        """
        out = self.solve(log_beta, log_tau)
        if out is None:
            return None
        Z, logdet, L = out
        terms = _gls_terms(Z[:, 0], Z[:, 1:], logdet, self.m, self.p, self.reml)
        if terms is None:
            return None
        obj, theta, s2 = terms
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        dof = self.m - self.p if self.reml else self.m
        e_w = Z[:, 0] - Z[:, 1:] @ theta
        S = float(e_w @ e_w)
        et, info = lapack.dtrtrs(L, e_w, lower=1, trans=1)  # ẽ = V^-1 e
        G, info = lapack.dtrtrs(L, np.asfortranarray(Z[:, 1:]), lower=1, trans=1)  # V^-1 H
        Vinv, info = lapack.dpotri(L, lower=1)  # V^-1 in the lower triangle
        if info != 0:
            return None
        K = self.R
        K *= self.D
        K *= 1.0 / beta  # dV/dlog beta, symmetric with zero diagonal (R is recomputed next call)
        # tr(V^-1 K) = 2 sum_{i > j} [V^-1]_ij K_ij  (K_ii = 0); np.tril zeroes the stale upper part
        g_beta = 2.0 * float(np.einsum("ij,ij->", np.tril(Vinv, -1), K)) - dof / S * float(et @ (K @ et))
        g_tau = tau * float(np.sum(np.diag(Vinv))) - dof / S * tau * float(et @ et)
        if self.reml:
            A = Z[:, 1:].T @ Z[:, 1:]
            Ainv = np.linalg.inv(A)
            g_beta -= float(np.sum(Ainv * (G.T @ (K @ G))))
            g_tau -= tau * float(np.sum(Ainv * (G.T @ G)))
        return obj, np.array([g_beta, g_tau])


def _gls_terms(z, Zh, logdet, m, p, reml):
    """GLS on whitened data: returns (objective, theta, s2).

    p = 2 (the path-loss design [1, -10 log10 d]): closed-form 2x2 normal equations
    A theta = Zh^T z, A = Zh^T Zh, log|A| = log(A00 A11 - A01²), S = ||z - Zh theta||²
    (residual formed explicitly, no cancellation); other p: QR.
    """
    if p == 2:
        A00 = float(Zh[:, 0] @ Zh[:, 0])
        A01 = float(Zh[:, 0] @ Zh[:, 1])
        A11 = float(Zh[:, 1] @ Zh[:, 1])
        b0 = float(Zh[:, 0] @ z)
        b1 = float(Zh[:, 1] @ z)
        det = A00 * A11 - A01 * A01
        if not det > 0:
            return None
        theta = np.array([(A11 * b0 - A01 * b1) / det, (A00 * b1 - A01 * b0) / det])
        e = z - Zh @ theta
        log_det_a = math.log(det)
    else:
        Qm, Rm = np.linalg.qr(Zh)
        theta = scipy.linalg.solve_triangular(Rm, Qm.T @ z)
        e = z - Zh @ theta
        log_det_a = 2.0 * float(np.sum(np.log(np.abs(np.diag(Rm)))))
    S = float(e @ e)
    if not S > 0:
        return None
    dof = m - p if reml else m
    obj = dof * math.log(S) + logdet
    if reml:
        obj += log_det_a
    return obj, theta, S / dof


def _batched_cholesky(P: np.ndarray, K: int, L: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factors of a batch of SPD K x K matrices, batch last.

    P holds the lower triangles packed column by column, shape (K(K+1)/2, m): column j
    (rows j..K-1) is P[s_j : s_j + K - j], s_j = j K - j(j-1)/2.  Cholesky-Banachiewicz,
    every step vectorised over the batch; the factor is written into L (K, K, m), whose strict
    upper triangle is never read.  Returns None if a matrix is not positive definite.
    """
    for j in range(K):
        sj = j * K - (j * (j - 1)) // 2
        col = P[sj : sj + K - j]
        if j:
            Lj = L[j, :j]
            s = col[0] - np.einsum("pm,pm->m", Lj, Lj)
        else:
            s = col[0]
        if not np.all(s > 0):
            return None
        dj = np.sqrt(s)
        L[j, j] = dj
        if j + 1 < K:
            if j:
                L[j + 1 :, j] = (col[1:] - np.einsum("ipm,pm->im", L[j + 1 :, :j], Lj)) / dj
            else:
                L[j + 1 :, j] = col[1:] / dj
    return L


def _batched_forward_last(L: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Last row of L^-1 rhs for a batch: L (K, K, m), rhs (K, c, m) -> (c, m)."""
    K = L.shape[0]
    w = np.empty_like(rhs)
    for j in range(K):
        if j:
            w[j] = (rhs[j] - np.einsum("pm,pcm->cm", L[j, :j], w[:j])) / L[j, j]
        else:
            w[j] = rhs[j] / L[j, j]
    return w[K - 1]


def _predecessor_neighbors(qo: np.ndarray, k: int) -> np.ndarray:
    """For each i, the indices of its k nearest points among qo[:i] (-1 padded), exactly.

    Doubling blocks: the points i in [2^j, 2^(j+1)) query a KD-tree of qo[:2^(j+1)] for
    their kq = 3k + 1 nearest points and keep the first k with index < i (exact whenever
    at least k of the kq are predecessors); the rare rows with too few are redone by brute
    force over their predecessors.
    """
    from scipy.spatial import cKDTree

    m = qo.shape[0]
    nbr = np.full((m, k), -1, dtype=np.int64)
    small = min(m, 2 * k + 2)
    for i in range(1, small):  # the first points: all predecessors (at most k)
        d = np.sum((qo[:i] - qo[i]) ** 2, axis=1)
        sel = np.argsort(d, kind="stable")[:k]
        nbr[i, : sel.size] = sel
    lo = small
    while lo < m:
        hi = min(m, 2 * lo)
        tree = cKDTree(qo[:hi])
        kq = min(hi, 3 * k + 1)
        _, idx = tree.query(qo[lo:hi], k=kq)
        idx = np.asarray(idx).reshape(hi - lo, kq)
        rows = np.arange(lo, hi)
        ok = idx < rows[:, None]
        rank = np.cumsum(ok, axis=1)
        take = ok & (rank <= k)
        full = rank[:, -1] >= k
        r_i, c_i = np.nonzero(take & full[:, None])
        nbr[lo + r_i, rank[r_i, c_i] - 1] = idx[r_i, c_i]
        for r in np.flatnonzero(~full):  # fallback: brute force over the predecessors
            i = lo + r
            d = np.sum((qo[:i] - qo[i]) ** 2, axis=1)
            nbr[i] = np.argsort(d, kind="stable")[:k]
        lo = hi
    return nbr


class VecchiaProfile:
    """Profiled (RE)ML objective with the Vecchia approximation of the likelihood.

    The samples are put in a fixed pseudo-random order (seed 0, deterministic) and each
    sample is conditioned on its k nearest predecessors: p(y) ~ prod_i p(y_i | y_N(i))
    (Vecchia 1988; random orderings are much better than coordinate orderings, Guinness 2018).
    For sample i the (k+1) x (k+1) correlation matrix of [y_N(i), y_i] (plus tau I) is
    factorised, L_i; the last row of L_i^-1 [y_N(i), y_i] is (y_i - b_i^T y_N(i)) / sqrt(d_i),
    i.e. the i-th entry of U y for the sparse inverse Cholesky factor U (U^T U ~ V^-1), and
    [L_i]_{kk}² = d_i is the conditional variance, so log|V| ~ sum log d_i.  The drift and the
    scale are profiled exactly as in the exact case, with H whitened by the same U.  Cost per
    evaluation O(m k³) vectorised over the samples (no m x m matrix); the approximation is exact
    for k >= m - 1.  Padded slots (the first samples have fewer than k predecessors) are
    independent dummies with value 0 and do not change the result.
    """

    def __init__(self, q, y, H, reml, k):
        m = q.shape[0]
        order = np.random.default_rng(0).permutation(m)
        qo = q[order]
        k = int(max(1, min(k, m - 1)))
        nbr = _predecessor_neighbors(qo, k)
        mask = np.concatenate([nbr >= 0, np.ones((m, 1), dtype=bool)], axis=1)  # (m, K), self last
        full = np.concatenate([np.where(nbr >= 0, nbr, 0), np.arange(m)[:, None]], axis=1)
        qn = qo[full]  # (m, K, d)
        K = k + 1
        ii, jj = [], []
        for j in range(K):  # packed lower triangle, column by column
            ii.extend(range(j, K))
            jj.extend([j] * (K - j))
        ii, jj = np.array(ii), np.array(jj)
        D = np.linalg.norm(qn[:, ii, :] - qn[:, jj, :], axis=-1)  # (m, n_tri)
        D = np.where(mask[:, ii] & mask[:, jj], D, np.inf)  # padded slots uncoupled
        D[:, ii == jj] = 0.0
        self.D = np.ascontiguousarray(D.T)  # (n_tri, m)
        self.diag_rows = np.flatnonzero(ii == jj)
        self.K = K
        self.L = np.zeros((K, K, m))
        yo, Ho = y[order], H[order]
        rhs = np.concatenate([yo[:, None], Ho], axis=1)[full]  # (m, K, 1 + p)
        rhs = np.where(mask[:, :, None], rhs, 0.0)
        self.rhs = np.ascontiguousarray(rhs.transpose(1, 2, 0))  # (K, 1 + p, m)
        self.m, self.p = H.shape
        self.k = k
        self.reml = reml

    def terms(self, log_beta, log_tau):
        beta, tau = math.exp(log_beta), math.exp(log_tau)
        C = np.exp(self.D * (-1.0 / beta))
        C[self.diag_rows] += tau
        L = _batched_cholesky(C, self.K, self.L)
        if L is None:
            return None
        w = _batched_forward_last(L, self.rhs)
        dsd = L[-1, -1]
        logdet = 2.0 * float(np.sum(np.log(dsd)))
        return _gls_terms(w[0], w[1:].T, logdet, self.m, self.p, self.reml)


def _make_profile(q, y, H, reml, exact_max_m, k):
    if q.shape[0] > exact_max_m:
        return VecchiaProfile(q, y, H, reml, k), True
    return ExactProfile(q, y, H, reml), False


def fit_ml(
    samples: LinkSamples,
    method: str = "reml",
    init: ChannelParams | None = None,
    exact_max_m: int = EXACT_MAX_M,
    vecchia_neighbors: int = VECCHIA_NEIGHBORS,
    maxiter: int = 200,
) -> ChannelFit:
    """Refined estimator: (restricted) maximum likelihood of the Gaussian model of 2.1.

    Model: Y_Q = H_Q theta_PL + omega_SH + omega_MP ~ N(H_Q theta_PL, xi² R_beta + rho² I),
    [R_beta]_ij = exp(-||q_i - q_j||/beta) — exactly the model under which Lemma 2 predicts.

    * theta_PL is profiled out by GLS, theta(beta, tau) = (H^T V^-1 H)^-1 H^T V^-1 Y
      (the LS path loss of Lemma 1 ignores the correlation of the residuals);
    * the scale xi² is profiled out in closed form, xi² = S / (m - 2) (REML) or S / m (ML) with
      S = e^T V^-1 e, V = R_beta + tau I, tau = rho²/xi²; so the search is over
      (log beta, log tau) — the concentrated likelihood, whose optimum is the optimum over
      (log xi², log beta, log rho²);
    * method "reml" (default) adds log|H^T V^-1 H| (restricted likelihood: removes the
      downward bias of xi² caused by estimating the drift); "ml" is the plain likelihood;
    * start: the likelihood can have a spurious local optimum (short beta, no nugget), so
      the start is the best, on a deterministic subsample of at most SCAN_M samples, of the
      Lemma 1 estimate of that subsample, ``init`` (if given) and a SCAN_BETAS x SCAN_TAUS grid
      (beta log-spaced from half the median nearest-neighbour spacing to half the diameter,
      tau in SCAN_TAUS); recorded in diagnostics["start"];
    * optimiser: scipy L-BFGS-B on (log beta, log tau), bounds beta in [1e-3, 10] x sample
      diameter, tau in [1e-6, 1e3]; for m <= exact_max_m the exact likelihood, one Cholesky per
      evaluation, with its analytic gradient (``ExactProfile.value_and_grad``: V^-1 from the
      same factor; typically ~10 evaluations);
    * for m > exact_max_m the Vecchia approximation (``VecchiaProfile``: each sample
      conditioned on its ``vecchia_neighbors`` nearest predecessors in a fixed random order)
      replaces the exact likelihood (finite-difference gradient): O(m k³) per evaluation, so a
      3,000-sample link fits in well under a second.  ``method`` is then reported as
      "reml-vecchia" / "ml-vecchia".

    Speed note: the exact path is dense LAPACK; on a shared machine run with
    OPENBLAS_NUM_THREADS=1 (multi-threaded OpenBLAS is 10-100x slower there).

    Diagnostics: start point, optimiser status/iterations/evaluations, objective (-2 log
    profile likelihood up to a constant), whether a bound is active (tau at 1e-6 means
    rho² ~ 0), n samples, time.

    Parameters
    ----------
    samples : LinkSamples
        m >= MIN_SAMPLES (5) measurements of one link (positions m, CNR Y dB), not all at one
        distance from q_b nor at one position.
    method : {"reml", "ml"}, default "reml"
        Restricted (default, ours) or plain maximum likelihood.
    init : ChannelParams, optional
        An extra start candidate (its β, m, and ρ²/ξ²).
    exact_max_m : int, default EXACT_MAX_M = 800
        Largest m fitted by the exact likelihood; above, the Vecchia approximation (ours).
    vecchia_neighbors : int, default VECCHIA_NEIGHBORS = 16
        Conditioning neighbours k of the Vecchia likelihood (>= 1; ours).
    maxiter : int, default 200
        Iteration limit of L-BFGS-B.

    Returns
    -------
    ChannelFit
        ``params`` (α_PL,dB dB, n_PL, ξ² dB², β m, ρ² dB²; in the unit of the samples),
        ``method`` ("reml", "ml", "reml-vecchia" or "ml-vecchia") and ``diagnostics`` (above).

    Raises
    ------
    ValueError
        ``method`` not "reml"/"ml"; ``exact_max_m`` not an integer >= 0; ``vecchia_neighbors``
        not an integer >= 1.
    TypeError
        ``init`` not a ChannelParams or None; ``samples`` not a LinkSamples.
    ChannelError
        (a ValueError) naming the link: fewer than MIN_SAMPLES samples, all at one distance from
        q_b or all at one position; the likelihood not finite at any start point; the covariance
        not positive definite at the optimum.
    """
    if method not in ("reml", "ml"):
        raise ValueError(f"method: expected 'reml' or 'ml', got {method!r}")
    if not (isinstance(exact_max_m, (int, np.integer)) and exact_max_m >= 0):
        raise ValueError(f"exact_max_m: must be an integer >= 0, got {exact_max_m!r}")
    if not (isinstance(vecchia_neighbors, (int, np.integer)) and vecchia_neighbors >= 1):
        raise ValueError(f"vecchia_neighbors: must be an integer >= 1, got {vecchia_neighbors!r}")
    if init is not None and not isinstance(init, ChannelParams):
        raise TypeError(f"init: expected ChannelParams or None, got {type(init).__name__}")
    t0 = time.perf_counter()
    H, y, name, m, q, diam = spatial_setup(samples, "the likelihood fit")
    reml = method == "reml"
    lb_beta, ub_beta = math.log(1e-3 * diam), math.log(10.0 * diam)
    lb_tau, ub_tau = math.log(1e-6), math.log(1e3)

    def clip(x):
        return np.array([min(max(x[0], lb_beta), ub_beta), min(max(x[1], lb_tau), ub_tau)])

    # ---- start point: scan on a deterministic subsample
    if m > SCAN_M:
        sub = np.sort(np.random.default_rng(0).permutation(m)[:SCAN_M])
    else:
        sub = np.arange(m)
    sub_samples = samples.subset(sub)
    sprof, _ = _make_profile(q[sub], y[sub], H[sub], reml, SCAN_EXACT_MAX_M, vecchia_neighbors)
    from scipy.spatial import cKDTree

    dnn, _ = cKDTree(q[sub]).query(q[sub], k=2)
    h = float(np.median(dnn[:, 1]))
    h = h if h > 0 else 1e-3 * diam
    cands: list[tuple[str, np.ndarray]] = []
    if init is not None:
        tau_i = init.rho2_db / init.xi2_db if init.xi2_db > 0 else 1.0
        cands.append(("init", clip([math.log(max(init.beta_m, 1e-300)), math.log(max(tau_i, 1e-6))])))
    try:
        lem = fit_lemma1(sub_samples).params
        tau_l = lem.rho2_db / lem.xi2_db
        cands.append(("lemma1", clip([math.log(lem.beta_m), math.log(max(tau_l, 0.02))])))
    except ChannelError as exc:
        lem = None
        lem_error = str(exc)
    for b in np.geomspace(0.5 * h, 0.5 * diam, SCAN_BETAS):
        for t in SCAN_TAUS:
            cands.append(("scan", clip([math.log(b), math.log(t)])))
    best, best_f = None, math.inf
    for label, x in cands:
        out = sprof.terms(float(x[0]), float(x[1]))
        if out is not None and out[0] < best_f:
            best, best_f = (label, x), out[0]
    if best is None:
        raise ChannelError(f"{name}: likelihood not finite at any start point")
    x0 = best[1]
    start_info = {
        "start": best[0],
        "start_beta_m": math.exp(x0[0]),
        "start_tau": math.exp(x0[1]),
        "scan_subsample": int(sub.size),
        "lemma1_start": None if lem is None else lem.as_dict(),
    }
    if lem is None:
        start_info["lemma1_error"] = lem_error

    # ---- full optimisation
    prof, use_vecchia = _make_profile(q, y, H, reml, exact_max_m, vecchia_neighbors)
    n_eval = [0]

    def f(x):
        n_eval[0] += 1
        out = prof.terms(float(x[0]), float(x[1]))
        if out is None:
            return 1e300
        return out[0]

    def fg(x):
        n_eval[0] += 1
        out = prof.value_and_grad(float(x[0]), float(x[1]))
        if out is None:
            return 1e300, np.zeros(2)
        return out

    x0 = clip([min(max(x0[0], lb_beta + 1e-6), ub_beta - 1e-6), min(max(x0[1], lb_tau + 1e-6), ub_tau - 1e-6)])
    res = scipy.optimize.minimize(
        f if use_vecchia else fg,
        x0,
        jac=not use_vecchia,
        method="L-BFGS-B",
        bounds=[(lb_beta, ub_beta), (lb_tau, ub_tau)],
        options={"maxiter": maxiter, "ftol": ML_FTOL, "gtol": 1e-2, "eps": 1e-6},
    )
    out = prof.terms(float(res.x[0]), float(res.x[1]))
    if out is None:
        raise ChannelError(f"{name}: likelihood fit failed (covariance not positive definite at the optimum)")
    obj, theta, s2 = out
    beta = math.exp(res.x[0])
    tau = math.exp(res.x[1])
    params = ChannelParams(
        alpha_db=float(theta[0]), n_pl=float(theta[1]), xi2_db=float(s2), beta_m=beta, rho2_db=float(s2 * tau)
    )
    tol = 1e-4
    diag = {
        "n_samples": m,
        "likelihood": "vecchia" if use_vecchia else "exact",
        "vecchia_neighbors": int(prof.k) if use_vecchia else None,
        **start_info,
        "objective": float(obj),
        "converged": bool(res.success),
        "optimizer_message": str(res.message),
        "n_iterations": int(res.nit),
        "n_evaluations": int(n_eval[0]),
        "beta_at_bound": bool(res.x[0] - lb_beta < tol or ub_beta - res.x[0] < tol),
        "tau_at_lower_bound": bool(res.x[1] - lb_tau < tol),
        "tau_at_upper_bound": bool(ub_tau - res.x[1] < tol),
        "tau": tau,
        "time_s": time.perf_counter() - t0,
    }
    label = method + ("-vecchia" if use_vecchia else "")
    return ChannelFit(params=params, method=label, diagnostics=diag)
