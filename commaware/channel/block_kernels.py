"""Compiled steps of the block-composite REML of the fast fit (:class:`spectral_reml.BlockReml`), by
numba: the spatial blocks (:func:`spatial_blocks`), each block's Householder tridiagonalisation with
Q^T [y, H] (:func:`tridiagonalize`), and a block's correlation matrix for the other paths (the
eigendecomposition of small blocks, the LAPACK reference: :func:`gather_upper`).  Re-exported by
:mod:`.kernels`; the tests compare them with the numpy bisection and LAPACK dsytrd / dormqr.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["spatial_blocks", "gather_upper", "tridiagonalize", "tridiagonalize_blocks"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
#: with sums that may be reassociated (summed in vector lanes, several times faster than one serial
#: chain per sum): the same result on every run of one machine, equal to the serial sums to round-off
_jit_sum = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "reassoc"})


@_jit
def spatial_blocks(xy, max_block):
    """``spectral_reml.spatial_block_indices`` compiled: recursive median bisection of the points ``xy``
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
def _tridiagonalize_into(Ru, idx, Y, yrows, d, e, Z):
    """The Householder tridiagonalisation of :func:`tridiagonalize` written into d, e (n,) and Z
    (n, 3) (views of the caller's stacked arrays); the block's [y, H] is Y[yrows] (n, 3)."""
    n = idx.shape[0]
    A = np.empty((n, n))
    for a in range(n):
        row = Ru[idx[a]]
        for b in range(a, n):
            A[b, a] = row[idx[b]]
    W = np.empty((3, n))  # Y^T: the columns of the block's [y, H] contiguous
    for a in range(n):
        for cc in range(3):
            W[cc, a] = Y[yrows[a], cc]
    v = np.empty(n)
    w = np.empty(n)
    p = np.empty(n)
    for k in range(n - 2):
        s = n - k - 1
        o = k + 1
        d[k] = A[k, k]
        e[k] = 0.0
        # the reflector of column k below the diagonal, x = A[k+1:, k]
        alpha = A[o, k]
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
            v[j] = A[o + j, k] * scal
        e[k] = beta
        # p = S v, S = A[k+1:, k+1:] from its lower triangle, two rows (i, i+1) at a time so that they
        # share the loads and stores of p[:i] and the loads of v[:i]: row r adds S[r, :r] v_r to
        # p[:r] and S[r, :r] . v[:r] + S_rr v_r to p_r
        for i in range(s):
            p[i] = 0.0
        i = 0
        while i + 1 < s:
            r0 = A[o + i, o:o + i]
            r1 = A[o + i + 1, o:o + i + 1]
            v0 = v[i]
            v1 = v[i + 1]
            acc0 = 0.0
            acc1 = 0.0
            for j in range(i):
                a0 = r0[j]
                a1 = r1[j]
                p[j] += a0 * v0 + a1 * v1
                vj = v[j]
                acc0 += a0 * vj
                acc1 += a1 * vj
            c10 = r1[i]  # S[i+1, i]
            p[i] += acc0 + A[o + i, o + i] * v0 + c10 * v1
            p[i + 1] += acc1 + c10 * v0 + A[o + i + 1, o + i + 1] * v1
            i += 2
        if i < s:
            r0 = A[o + i, o:o + i]
            v0 = v[i]
            acc0 = 0.0
            for j in range(i):
                a0 = r0[j]
                p[j] += a0 * v0
                acc0 += a0 * v[j]
            p[i] += acc0 + A[o + i, o + i] * v0
        pv = 0.0
        for j in range(s):
            p[j] *= tau
            pv += p[j] * v[j]
        c = 0.5 * tau * pv
        for j in range(s):
            w[j] = p[j] - c * v[j]
        # S -= v w^T + w v^T on the lower triangle (diagonal included), two rows at a time
        i = 0
        while i + 1 < s:
            r0 = A[o + i, o:o + i + 1]
            r1 = A[o + i + 1, o:o + i + 2]
            v0 = v[i]
            w0 = w[i]
            v1 = v[i + 1]
            w1 = w[i + 1]
            for j in range(i + 1):
                wj = w[j]
                vj = v[j]
                r0[j] -= v0 * wj + w0 * vj
                r1[j] -= v1 * wj + w1 * vj
            r1[i + 1] -= v1 * w[i + 1] + w1 * v[i + 1]
            i += 2
        if i < s:
            r0 = A[o + i, o:o + i + 1]
            v0 = v[i]
            w0 = w[i]
            for j in range(i + 1):
                r0[j] -= v0 * w[j] + w0 * v[j]
        # Q^T Y: H_k on rows k+1.. of the three columns
        for cc in range(3):
            z = W[cc, o:]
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
    e[n - 1] = 0.0
    for a in range(n):
        for cc in range(3):
            Z[a, cc] = W[cc, a]


@_jit
def tridiagonalize(Ru, idx, Y):
    """Householder tridiagonalisation Q^T S Q = T of the symmetric block S = R[idx][:, idx] (for
    sorted ``idx``, read from the upper triangle of the C-ordered ``Ru``), with Q^T Y applied on the
    way (Y = [y, H] of the block, (n, 3)): what LAPACK dsytrd
    (lower) + dormtr compute, by the same reflectors (dlarfg's convention: H_k = I - tau_k v v^T,
    v = [1, x[1:] / (alpha - beta)], beta = -sign(alpha) ||x||), unblocked on S's lower triangle in C
    order (row i of S: its elements j <= i, contiguous).  Each step: p = tau S v (one pass over the
    triangle: a dot product and an axpy per row), w = p - (tau p^T v / 2) v, S -= v w^T + w v^T (a
    second pass); both passes take two rows at a time (shared loads of p, v, w).  At the REML block
    sizes (n = 40-128, one thread) 35-45 % faster than dsytrd + dormqr through scipy, with no gather
    copy; the same T to round-off (tests/test_kernels.py).  Sums are reassociated (vector lanes).
    Returns (d (n,), e (n,) with e[n-1] = 0, Z = Q^T Y (n, 3) C-ordered)."""
    n = idx.shape[0]
    d = np.empty(n)
    e = np.empty(n)
    Z = np.empty((n, 3))
    _tridiagonalize_into(Ru, idx, Y, np.arange(n), d, e, Z)
    return d, e, Z


@_jit
def tridiagonalize_blocks(Ru, perm, offsets, Y):
    """:func:`tridiagonalize` of every block b = perm[offsets[b]:offsets[b + 1]] (sorted, as from
    :func:`spatial_blocks`), stacked in one call, with Y = [y, H] of all the samples (m, 3) (block b
    gets its rows perm[offsets[b]:offsets[b + 1]]): (D, E, Z) with block b in rows
    offsets[b]:offsets[b + 1] and E = 0 at the end of each block (no coupling), what
    :func:`kernels.tau_search` reads."""
    m = offsets[-1]
    D = np.empty(m)
    E = np.empty(m)
    Z = np.empty((m, 3))
    for b in range(offsets.shape[0] - 1):
        a0 = offsets[b]
        a1 = offsets[b + 1]
        idx = perm[a0:a1]
        _tridiagonalize_into(Ru, idx, Y, idx, D[a0:a1], E[a0:a1], Z[a0:a1])
    return D, E, Z
