"""Compiled steps of the block-composite REML of the fast fit (:class:`spectral_reml._BlockReml`), by
numba: the spatial blocks (:func:`spatial_blocks`), each block's Householder tridiagonalisation with
Q^T [y, H] (:func:`tridiagonalize`), and a block's correlation matrix for the other paths (the
eigendecomposition of small blocks, the LAPACK reference: :func:`gather_upper`).  Re-exported by
:mod:`.kernels`; the tests compare them with the numpy bisection and LAPACK dsytrd / dormqr.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["spatial_blocks", "gather_upper", "tridiagonalize"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
#: with sums that may be reassociated (summed in vector lanes, several times faster than one serial
#: chain per sum): the same result on every run of one machine, equal to the serial sums to round-off
_jit_sum = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "reassoc"})


@_jit
def spatial_blocks(xy, max_block):
    """``spectral_reml._spatial_blocks`` compiled: recursive median bisection of the points ``xy``
    (m, d) into blocks of at most ``max_block``, splitting a block along its longer side (the first
    axis on a tie) at the median of a stable sort; the blocks in the same order (depth first, lower
    half first), each sorted.  Returns (perm, offsets): block b is perm[offsets[b]:offsets[b + 1]]."""
    m, dim = xy.shape
    perm = np.arange(m)
    offsets = np.empty(m + 1, np.int64)
    out = np.empty(m, np.int64)
    stack_lo = np.empty(m + 1, np.int64)
    stack_hi = np.empty(m + 1, np.int64)
    stack_lo[0] = 0
    stack_hi[0] = m
    top = 1
    nb = 0
    pos = 0
    offsets[0] = 0
    key = np.empty(m)
    while top > 0:
        top -= 1
        lo = stack_lo[top]
        hi = stack_hi[top]
        size = hi - lo
        if size <= max_block:
            blk = np.sort(perm[lo:hi])
            out[pos:pos + size] = blk
            pos += size
            nb += 1
            offsets[nb] = pos
            continue
        ax = 0
        best = -1.0
        for c in range(dim):
            mn = xy[perm[lo], c]
            mx = mn
            for i in range(lo + 1, hi):
                v = xy[perm[i], c]
                if v < mn:
                    mn = v
                if v > mx:
                    mx = v
            if mx - mn > best:
                best = mx - mn
                ax = c
        for i in range(size):
            key[i] = xy[perm[lo + i], ax]
        order = np.argsort(key[:size], kind="mergesort")
        sub = perm[lo:hi].copy()
        for i in range(size):
            perm[lo + i] = sub[order[i]]
        h = size // 2
        stack_lo[top] = lo + h
        stack_hi[top] = hi
        stack_lo[top + 1] = lo
        stack_hi[top + 1] = lo + h
        top += 2
    return out, offsets[: nb + 1].copy()


@_jit
def gather_upper(R, idx):
    """The sub-matrix R[idx][:, idx] (C order) of the upper-triangle matrix R from
    :func:`corr_upper_from_pairs`, for sorted ``idx``: its upper triangle and diagonal (the strict
    lower triangle is 0), which is all that LAPACK reads of its Fortran view with lower=1."""
    n = idx.shape[0]
    out = np.zeros((n, n))
    for a in range(n):
        row = R[idx[a]]
        o = out[a]
        for b in range(a, n):
            o[b] = row[idx[b]]
    return out


@_jit_sum
def tridiagonalize(Ru, idx, Y):
    """Householder tridiagonalisation Q^T S Q = T of the symmetric block S = R[idx][:, idx] (for
    sorted ``idx``, read from the upper triangle of the C-ordered ``Ru``), with Q^T Y applied on the
    way (Y = [y, H], (n, 3)): what LAPACK dsytrd (lower) + dormtr compute, by the same reflectors
    (dlarfg's convention: H_k = I - tau_k v v^T, v = [1, x[1:] / (alpha - beta)], beta =
    -sign(alpha) ||x||), unblocked on S's lower triangle in C order (row i of S: its elements
    j <= i, contiguous).  Each step: p = tau S v (one pass over the triangle: a dot product and an
    axpy per row), w = p - (tau p^T v / 2) v, S -= v w^T + w v^T (a second pass).  At the REML block
    sizes (n = 40-128, one thread) 10-35 % faster than dsytrd + dormqr through scipy, with no
    gather copy; the same T to round-off (tests/test_kernels.py).  Sums are reassociated (vector
    lanes).  Returns (d (n,), e (n,) with e[n-1] = 0, Z = Q^T Y (n, 3) C-ordered)."""
    n = idx.shape[0]
    A = np.empty((n, n))
    for a in range(n):
        row = Ru[idx[a]]
        for b in range(a, n):
            A[b, a] = row[idx[b]]
    W = np.ascontiguousarray(Y.T).copy()  # (3, n): the columns of Y contiguous
    d = np.empty(n)
    e = np.zeros(n)
    v = np.empty(n)
    w = np.empty(n)
    p = np.empty(n)
    for k in range(n - 2):
        s = n - k - 1
        d[k] = A[k, k]
        # the reflector of column k below the diagonal, x = A[k+1:, k]
        alpha = A[k + 1, k]
        xn2 = 0.0
        for j in range(k + 2, n):
            xn2 += A[j, k] * A[j, k]
        if xn2 == 0.0:  # already reduced: H_k = I
            e[k] = alpha
            continue
        beta = -math.copysign(math.sqrt(alpha * alpha + xn2), alpha)
        tau = (beta - alpha) / beta
        scal = 1.0 / (alpha - beta)
        v[0] = 1.0
        for j in range(1, s):
            v[j] = A[k + 1 + j, k] * scal
        e[k] = beta
        # p = S v, S = A[k+1:, k+1:] from its lower triangle: row i adds S[i, :i] v_i to p[:i] and
        # S[i, :i] . v[:i] + S_ii v_i to p_i
        for i in range(s):
            p[i] = 0.0
        for i in range(s):
            row = A[k + 1 + i, k + 1:k + 1 + i]
            vi = v[i]
            pp = p[:i]
            vv = v[:i]
            acc = 0.0
            for j in range(i):
                rj = row[j]
                pp[j] += rj * vi
                acc += rj * vv[j]
            p[i] += acc + A[k + 1 + i, k + 1 + i] * vi
        pv = 0.0
        for j in range(s):
            p[j] *= tau
            pv += p[j] * v[j]
        c = 0.5 * tau * pv
        for j in range(s):
            w[j] = p[j] - c * v[j]
        # S -= v w^T + w v^T on the lower triangle (diagonal included)
        for i in range(s):
            row = A[k + 1 + i, k + 1:k + 2 + i]
            vi = v[i]
            wi = w[i]
            ww = w[:i + 1]
            vv = v[:i + 1]
            for j in range(i + 1):
                row[j] -= vi * ww[j] + wi * vv[j]
        # Q^T Y: H_k on rows k+1.. of the three columns
        for cc in range(3):
            z = W[cc, k + 1:]
            t = 0.0
            for j in range(s):
                t += v[j] * z[j]
            t *= tau
            for j in range(s):
                z[j] -= t * v[j]
    if n >= 2:
        d[n - 2] = A[n - 2, n - 2]
        e[n - 2] = A[n - 1, n - 2]
    d[n - 1] = A[n - 1, n - 1]
    return d, e, np.ascontiguousarray(W.T)
