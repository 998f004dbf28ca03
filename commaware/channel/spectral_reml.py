"""The spectral / blocked REML of the fast estimator (step 2 of :func:`fast_fit.fit_fast`): the
restricted likelihood of tau = rho²/xi² at a fixed beta, obj(tau) = (m - 2) log S + log|V| +
log|H^T V^-1 H|, V = R_beta + tau I, with theta_PL and xi² profiled out (the model (2.1)).

* :class:`SpectralReml` — one spectral factorisation of R_beta (eigendecomposition, or the
  Householder tridiagonalisation R = Q T Q^T with the tridiagonal LDL^T of T + tau I) makes every
  tau O(m);
* :class:`BlockReml` — composite REML over spatial blocks (:func:`spatial_block_indices`, recursive
  median bisection): V approximated by its block diagonal, theta and xi² shared.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from . import kernels as _kernels
from .types import ChannelError
from .fit_base import exp_corr, pairwise_distances

__all__ = ['FAST_EIGH_MAX_M', "block_partition", "BlockReml", "SpectralReml", "spatial_block_indices", "spatial_block_indices_reference", "tridiagonal_grams"]


def _householder_apply_t(c: np.ndarray, tau: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Q^T X for the Q = H_0 ... H_{m-2} of LAPACK dsytrd(lower) (reflector i: v = e_{i+1} +
    c[i+2:, i], H_i = I - tau_i v v^T).  Q = diag(1, Q') where Q' is the Q of a QR
    factorisation with reflectors below the diagonal of c[1:, :m-1], so this is LAPACK dormqr on
    X[1:] — what dormtr does (not wrapped by scipy).  Returns a new array."""
    m = c.shape[0]
    out = np.array(X, dtype=float, order="F", copy=True)
    if m > 1:
        k = out.shape[1]
        cq, _, info = lapack.dormqr("L", "T", c[1:, : m - 1], tau, out[1:], max(1, 64 * k))
        if info != 0:  # pragma: no cover - LAPACK argument error
            raise ChannelError(f"dormqr failed (info = {info})")
        out[1:] = cq
    return out


class SpectralReml:
    """Exact REML profile over tau = rho²/xi² at fixed beta, O(m) per tau.

    R_beta = Q T Q^T with T tridiagonal (Householder tridiagonalisation, LAPACK dsytrd — about a
    third of the cost of a full eigendecomposition) or, for m <= FAST_EIGH_MAX_M, diagonal
    (eigendecomposition, cheaper than dsytrd + reflectors there).  Then V = R + tau I =
    Q (T + tau I) Q^T with the same Q for every tau: with Z = Q^T [y, H], log|V| and
    Z^T V^-1 Z come from the LDL^T of T + tau I (LAPACK dpttrf/dpttrs, O(m); closed form and
    vectorised over the tau grid when T is diagonal).  The GLS drift, S = e^T V^-1 e and
    log|H^T V^-1 H| follow from the 3 x 3 Gram G = Z^T (T + tau I)^-1 Z:
    A = G[1:, 1:], theta = A^-1 G[1:, 0], S = G[0, 0] - G[0, 1:] theta.
    A grid of taus (and, in :class:`BlockReml`, every block) is evaluated by one stacked
    dpttrf/dpttrs call (:func:`tridiagonal_grams`), identical to one factorisation per tau.
    """

    def __init__(self, R, y, H, eig: bool, overwrite: bool = False, idx=None, compiled: bool = True):
        """``R``: R_beta (only its upper triangle is read), or with ``idx`` (sorted) the matrix whose
        block R[idx][:, idx] is the one to factor (y, H are the block's); ``overwrite``: R is scratch
        the LAPACK path may overwrite; ``compiled``: the tridiagonalisation by
        :func:`kernels.tridiagonalize` (else LAPACK dsytrd + dormqr, its reference)."""
        self.m, self.p = H.shape
        Y = np.column_stack([y, H])
        if not eig and compiled and Y.shape[1] == 3:
            Ru = R if R.flags.c_contiguous else np.ascontiguousarray(R)
            rows = np.arange(self.m) if idx is None else np.ascontiguousarray(idx, dtype=np.int64)
            d, e, Z = _kernels.tridiagonalize(Ru, rows, Y)
            self.d, self.e, self.Z = d, e[:-1], Z
            return
        if idx is not None:
            R = _kernels.gather_upper(R if R.flags.c_contiguous else np.ascontiguousarray(R), np.ascontiguousarray(idx, dtype=np.int64))
            overwrite = True
        if eig:
            lam, U = np.linalg.eigh(R, UPLO="U")  # the upper triangle only (fit_fast may fill no more)
            self.d = np.maximum(lam, 0.0)  # R is PSD; clip round-off
            self.e = None
            self.Z = U.T @ Y
            self.ZZ = (self.Z[:, :, None] * self.Z[:, None, :]).reshape(self.m, 9)
        else:
            # only R's upper triangle is read (fit_fast may fill no more): the lower triangle of
            # the Fortran-ordered view R.T of a C-ordered R, handed to LAPACK without a transposing
            # copy; with overwrite (the caller's scratch block) no copy at all
            if not R.flags.c_contiguous:
                R = np.ascontiguousarray(R)
            Rf = R.T
            c, d, e, tq, info = lapack.dsytrd(Rf, lower=1, overwrite_a=int(bool(overwrite) and Rf.flags.f_contiguous))
            if info != 0:  # pragma: no cover - LAPACK argument error
                raise ChannelError(f"dsytrd failed (info = {info})")
            self.d, self.e = d, e
            self.Z = _householder_apply_t(c, tq, Y)

    @classmethod
    def _from_tridiagonal(cls, d, e, Z, p):
        """The profile of a block already tridiagonalised: T's diagonal d, off-diagonal e (n - 1,),
        Z = Q^T [y, H] (n, 3); p drift parameters."""
        self = cls.__new__(cls)
        self.m, self.p = d.shape[0], p
        self.d, self.e, self.Z = d, e, Z
        return self

    def stacked(self):
        """(D, E, Z) for :func:`kernels.tau_search`: the diagonal of T (the eigenvalues on the eigh
        path), its off-diagonal padded with a final 0 (all 0 on the eigh path) and Q^T [y, H]
        (C order)."""
        e = np.zeros(self.m) if self.e is None else np.append(self.e, 0.0)
        return self.d, e, np.ascontiguousarray(self.Z)

    def _finish(self, G, logdet):
        """objective, theta, s2 from Grams G (n, 3, 3) and log|T + tau I| (n,); inf where invalid."""
        A00, A01, A11 = G[:, 1, 1], G[:, 1, 2], G[:, 2, 2]
        b0, b1 = G[:, 1, 0], G[:, 2, 0]
        det_a = A00 * A11 - A01 * A01
        with np.errstate(divide="ignore", invalid="ignore"):
            th0 = (A11 * b0 - A01 * b1) / det_a
            th1 = (A00 * b1 - A01 * b0) / det_a
            S = G[:, 0, 0] - b0 * th0 - b1 * th1
            dof = self.m - self.p
            obj = dof * np.log(S) + logdet + np.log(det_a)
        obj = np.where((det_a > 0) & (S > 0) & np.isfinite(obj), obj, np.inf)
        return obj, np.column_stack([th0, th1]), S / dof

    def grid(self, log_taus: np.ndarray):
        """(objective, theta (n, 2), s2) at every log tau of the grid."""
        return self._finish(*self.gram(log_taus))

    def gram(self, log_taus: np.ndarray):
        """Z^T V^-1 Z (n, 3, 3) and log|V| (n,) at every log tau of the grid (NaN/inf if not PD)."""
        taus = np.exp(np.asarray(log_taus, dtype=float))
        if self.e is None:  # diagonal: vectorised over the grid
            DT = self.d[None, :] + taus[:, None]  # (n, m)
            G = ((1.0 / DT) @ self.ZZ).reshape(-1, 3, 3)
            return G, np.sum(np.log(DT), axis=1)
        return tridiagonal_grams([self], taus, self.__dict__.setdefault("_stack_cache", {}))[0]

    def _gram_loop(self, taus: np.ndarray):
        """One LDL^T (dpttrf/dpttrs) per tau; NaN/inf where T + tau I is not PD."""
        n = taus.size
        G = np.full((n, 3, 3), np.nan)
        logdet = np.full(n, np.inf)
        for k in range(n):
            dl, el, info = lapack.dpttrf(self.d + taus[k], self.e)
            if info != 0:
                continue
            X, info = lapack.dpttrs(dl, el, self.Z)
            G[k] = self.Z.T @ X
            logdet[k] = float(np.sum(np.log(dl)))
        return G, logdet


def tridiagonal_grams(parts, taus: np.ndarray, cache: dict | None = None):
    """(G (n, 3, 3), log|T + tau I| (n,)) of every tridiagonal part at every tau, in one LAPACK call.

    The n_parts x n tridiagonal systems T_p + tau_k I are stacked into one block-diagonal
    tridiagonal matrix (zero off-diagonal between consecutive systems) and factorised by a single
    dpttrf / solved by a single dpttrs: a zero coupling leaves the LDL^T recurrences of every
    system unchanged (e/d = 0 and d - 0·0 = d exactly), so this is the per-tau loop
    (:meth:`SpectralReml._gram_loop`) without its Python overhead.  If any system is not PD
    (dpttrf stops there) the per-tau loop is used instead, which marks the failing taus.
    ``cache`` (a dict owned by the caller) keeps the stacked off-diagonals and right-hand sides
    per grid size n (they do not depend on tau).
    """
    n = taus.size
    sizes = [pt.d.size for pt in parts]
    hit = cache.get(n) if cache is not None else None
    if hit is None:
        ee, zz = [], []
        for pt, mp in zip(parts, sizes):
            e2 = np.zeros((n, mp))
            e2[:, : mp - 1] = pt.e
            ee.append(e2.reshape(-1))
            zz.append(np.tile(pt.Z, (n, 1)))
        hit = (np.concatenate(ee)[:-1], np.asfortranarray(np.concatenate(zz)))
        if cache is not None:
            cache[n] = hit
    ee, zs = hit
    dd = np.concatenate([(pt.d[None, :] + taus[:, None]).reshape(-1) for pt in parts])
    dl, el, info = lapack.dpttrf(dd, ee)
    if info != 0:
        return [pt._gram_loop(taus) for pt in parts]
    X, info = lapack.dpttrs(dl, el, zs)
    if info != 0:  # pragma: no cover - LAPACK argument error
        return [pt._gram_loop(taus) for pt in parts]
    logd = np.log(dl)
    out, a = [], 0
    for pt, mp in zip(parts, sizes):
        b = a + n * mp
        Xp = X[a:b].reshape(n, mp, 3)
        G = np.matmul(pt.Z.T[None, :, :], Xp)
        out.append((G, np.sum(logd[a:b].reshape(n, mp), axis=1)))
        a = b
    return out


class BlockReml(SpectralReml):
    """Composite REML over spatial blocks (independent-block approximation of V).

    The samples are split into blocks of at most ``max_block`` samples by recursive median
    bisection along the longer horizontal side (:func:`spatial_block_indices`); each block gets its own
    eigendecomposition (O(m_b³), so the cost is linear in m), and V is approximated by its
    block diagonal: log|V| and Z^T V^-1 Z are sums over the blocks, with the drift theta and
    xi² shared (GLS / REML on the summed Gram).  Exact when there is a single block.
    """

    def __init__(self, q, y, H, beta, max_block, R_full=None, partition=None):
        self.m, self.p = H.shape
        # ``partition``: (perm, offsets) of block_partition(q, max_block), when the caller has them
        perm, off = partition if partition is not None else block_partition(q, max_block)
        self.blocks = [perm[off[b]:off[b + 1]] for b in range(off.size - 1)]
        self.parts = []
        self._stacked = None
        if R_full is not None and self.p == 2 and int(np.diff(off).min()) > FAST_EIGH_MAX_M:
            # every block tridiagonal, its block of R_full read in place: all of them in one compiled call,
            # already stacked for the tau search (the parts are views of the stacked arrays)
            Ru = R_full if R_full.flags.c_contiguous else np.ascontiguousarray(R_full)
            D, E, Z = _kernels.tridiagonalize_blocks(Ru, perm, off, np.column_stack([y, H]))
            self._stacked = (D, E, Z)
            self.parts = [SpectralReml._from_tridiagonal(D[a:b], E[a:b - 1], Z[a:b], self.p)
                          for a, b in zip(off[:-1].tolist(), off[1:].tolist())]
            return
        for idx in self.blocks:
            eig = idx.size <= FAST_EIGH_MAX_M
            if R_full is not None:
                # the block R_full[np.ix_(idx, idx)] of the full correlation matrix (computed once by
                # the caller), read from its upper triangle (idx is sorted; all that fit_fast fills)
                self.parts.append(SpectralReml(R_full, y[idx], H[idx], eig=eig, idx=idx))
            else:  # R is a scratch copy here: the spectral step may overwrite it
                R = exp_corr(pairwise_distances(q[idx]), beta)
                self.parts.append(SpectralReml(R, y[idx], H[idx], eig=eig, overwrite=True))

    def stacked(self):
        """(D, E, Z) of every block stacked (zero coupling between blocks): the block-composite
        objective is the sum over the blocks, which :func:`kernels.tau_search` evaluates in one pass."""
        if self._stacked is not None:
            return self._stacked
        st = [pt.stacked() for pt in self.parts]
        if len(st) == 1:
            return st[0]
        return tuple(np.concatenate([s[i] for s in st]) for i in range(3))

    def gram(self, log_taus):
        taus = np.exp(np.asarray(log_taus, dtype=float))
        tri = [pt for pt in self.parts if pt.e is not None]
        res = dict(zip(map(id, tri), tridiagonal_grams(tri, taus, self.__dict__.setdefault("_stack_cache", {})))) if tri else {}
        G = logdet = None
        for part in self.parts:
            g, l = res[id(part)] if part.e is not None else part.gram(log_taus)
            if G is None:
                G, logdet = g.copy(), l.copy()
            else:
                G += g
                logdet += l
        return G, logdet


def spatial_block_indices(q: np.ndarray, max_block: int) -> list[np.ndarray]:
    """Index blocks of at most max_block samples: recursive median bisection of the horizontal
    plane (split the block along its longer side at the median; deterministic), each block sorted.
    Compiled (:func:`kernels.spatial_blocks`); :func:`spatial_block_indices_reference` is the same in numpy."""
    perm, off = block_partition(q, max_block)
    return [perm[off[b]:off[b + 1]] for b in range(off.size - 1)]


def block_partition(q: np.ndarray, max_block: int) -> tuple[np.ndarray, np.ndarray]:
    """The blocks of :func:`spatial_block_indices` as (perm, offsets): block b is perm[offsets[b]:offsets[b + 1]]."""
    return _kernels.spatial_blocks(np.ascontiguousarray(q[:, : min(2, q.shape[1])], dtype=float), int(max_block))


def spatial_block_indices_reference(q: np.ndarray, max_block: int) -> list[np.ndarray]:
    """:func:`spatial_block_indices` in numpy (the reference the tests compare the kernel with)."""
    xy = q[:, : min(2, q.shape[1])]
    out, stack = [], [np.arange(q.shape[0])]
    while stack:
        idx = stack.pop()
        if idx.size <= max_block:
            out.append(np.sort(idx))
            continue
        pts = xy[idx]
        ax = int(np.argmax(np.ptp(pts, axis=0)))
        order = idx[np.argsort(pts[:, ax], kind="stable")]
        h = idx.size // 2
        stack.extend([order[h:], order[:h]])
    return out


#: fit_fast uses the eigendecomposition instead of the tridiagonalisation up to this many samples
#: (measured with the four tau grids of the search, one BLAS thread: eigh + closed form is cheaper
#: below ~30-40 samples, dsytrd + dpttrf above; 80 before issue 14).
FAST_EIGH_MAX_M = 32
