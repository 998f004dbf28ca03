"""Compiled linear algebra of the Lemma 2 predictor (:mod:`.predict`), by numba.

* :func:`tri_inverse` — L^-1 of a lower-triangular factor, in place in one buffer: recursive 2 x 2
  blocks, L^-1 = [[A^-1, 0], [-C^-1 B A^-1, C^-1]] for L = [[A, 0], [B, C]], the leaves by LAPACK
  dtrtri and the off-diagonal blocks by two BLAS dtrmm, called from compiled code on sub-blocks of
  the buffer (leading dimension m).  The same recursion through scipy's f2py wrappers copied every
  sub-block and paid ~5 µs per call: this is 25-30 % faster than that at m = 240-640, and 1.3-2.2x
  faster than OpenBLAS' dtrtri on the whole matrix there (one BLAS thread; the same from m ~ 1,000);
* :func:`lower_solve` — L^-1 B, B with a few columns (forward substitution, column-oriented);
* :func:`uk_variance` — the refined predictors' variance from ||L^-1 Ψ_j||² and (L^-1 H)^T (L^-1 Ψ), in
  one pass over L^-1 Ψ;
* :func:`loo_scores` — the leave-one-out scores of "prob_plsh_cq" from diag Φ^-1 and Φ^-1 H, in one
  pass over the nonzero half of L^-1.

BLAS / LAPACK are scipy's (``scipy.linalg.cython_blas`` / ``cython_lapack``, the library numpy and
scipy already use): their addresses are looked up in Python on each run and passed to the compiled
code as integers (:func:`_call_ptrs` emits the indirect call), so the compiled code holds no
process-specific pointer and is cached like the other kernels.
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import get_cython_function_address, intrinsic

__all__ = ["tri_inverse", "lower_solve", "uk_variance", "loo_scores", "warm_up", "TRI_INV_LEAF", "tri_inverse_inplace"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")
#: reductions that may be reassociated (summed in vector lanes, several times faster than one serial
#: chain per sum); the same result on every run of one machine, equal to the serial sum to round-off
_jit_sum = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "reassoc"})

#: leaves of :func:`tri_inverse` up to this size go to dtrtri (32 measured fastest of 16-128 at
#: m = 50-640, one BLAS thread)
TRI_INV_LEAF = 32


@intrinsic
def _call_ptrs(typingctx, addr, args):
    """Call the C function at address ``addr`` (an integer) with ``args``, a tuple of integers that
    are addresses (every argument of a Fortran-style BLAS / LAPACK routine is a pointer); no result."""
    if not isinstance(addr, types.Integer) or not isinstance(args, types.BaseTuple):
        return None
    n = len(args)
    sig = types.void(addr, args)

    def codegen(context, builder, signature, llargs):
        ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [ptr] * n)
        fn = builder.inttoptr(llargs[0], fnty.as_pointer())
        vals = [builder.inttoptr(builder.extract_value(llargs[1], i), ptr) for i in range(n)]
        builder.call(fn, vals)
        return context.get_dummy_value()

    return sig, codegen


@functools.lru_cache(maxsize=None)
def _address(module: str, name: str) -> int:
    return int(get_cython_function_address(f"scipy.linalg.{module}", name))


@_jit
def tri_inverse_inplace(Xt, leaf, p_dtrtri, p_dtrmm):
    """L^-1 in place in Xt = L^T (C order, i.e. L in Fortran order, leading dimension m); returns
    info as dtrtri (0, or i + 1 when L[i, i] = 0).  Nodes of the bisection tree in reverse pre-order
    (both children before their parent)."""
    m = Xt.shape[0]
    # the bisection tree: (offset, size) in pre-order
    node_off = np.empty(2 * m + 1, np.int64)
    node_n = np.empty(2 * m + 1, np.int64)
    stack_off = np.empty(2 * m + 1, np.int64)
    stack_n = np.empty(2 * m + 1, np.int64)
    stack_off[0] = 0
    stack_n[0] = m
    top = 1
    nn = 0
    while top > 0:
        top -= 1
        off, n = stack_off[top], stack_n[top]
        node_off[nn] = off
        node_n[nn] = n
        nn += 1
        if n > leaf:
            h = n // 2
            stack_off[top], stack_n[top] = off + h, n - h
            stack_off[top + 1], stack_n[top + 1] = off, h
            top += 2
    ch = np.array([ord("L"), ord("R"), ord("N")], dtype=np.uint8)
    iv = np.zeros(4, np.int32)
    dv = np.zeros(1)
    base = Xt.ctypes.data
    c_l, c_r, c_n = ch.ctypes.data, ch.ctypes.data + 1, ch.ctypes.data + 2
    p_n0, p_n1, p_m, p_info = iv.ctypes.data, iv.ctypes.data + 4, iv.ctypes.data + 8, iv.ctypes.data + 12
    p_alpha = dv.ctypes.data
    iv[2] = m
    for t in range(nn - 1, -1, -1):
        off, n = node_off[t], node_n[t]
        if n <= leaf:
            iv[0] = n
            # dtrtri(uplo, diag, n, a, lda, info) on the leaf at (off, off)
            _call_ptrs(p_dtrtri, (c_l, c_n, p_n0, base + 8 * (off * m + off), p_m, p_info))
            if iv[3] != 0:
                return off + iv[3]
            continue
        h = n // 2
        a_ptr = base + 8 * (off * m + off)  # A^-1 (h x h) at (off, off)
        b_ptr = base + 8 * (off * m + off + h)  # B (n - h x h) at (off + h, off)
        c_ptr = base + 8 * ((off + h) * m + off + h)  # C^-1 at (off + h, off + h)
        iv[0] = n - h
        iv[1] = h
        dv[0] = 1.0
        # B <- B A^-1: dtrmm(side R, lower, no transpose, non-unit, rows n - h, cols h)
        _call_ptrs(p_dtrmm, (c_r, c_l, c_n, c_n, p_n0, p_n1, p_alpha, a_ptr, p_m, b_ptr, p_m))
        dv[0] = -1.0
        # B <- -C^-1 B: dtrmm(side L, ...)
        _call_ptrs(p_dtrmm, (c_l, c_l, c_n, c_n, p_n0, p_n1, p_alpha, c_ptr, p_m, b_ptr, p_m))
    return 0


def tri_inverse(L: np.ndarray, leaf: int = TRI_INV_LEAF) -> tuple[np.ndarray, int]:
    """(L^-1, info) for a lower-triangular L whose strict upper triangle is 0 (dpotrf's clean
    factor): Fortran-ordered, strict upper triangle 0; info as LAPACK dtrtri (> 0: L[info-1, info-1]
    is 0 and the result is not the inverse).  L is not modified."""
    L = np.asarray(L, dtype=float)
    if L.ndim != 2 or L.shape[0] != L.shape[1]:
        raise ValueError(f"L: expected a square matrix, got shape {L.shape}")
    Xt = np.array(L.T, order="C", copy=True)  # the memory of a Fortran-ordered copy of L
    if Xt.shape[0] == 0:
        return Xt.T, 0
    info = tri_inverse_inplace(Xt, int(leaf), _address("cython_lapack", "dtrtri"), _address("cython_blas", "dtrmm"))
    return Xt.T, int(info)


@_jit
def lower_solve(L, B):
    """X = L^-1 B (forward substitution) for lower-triangular L, Fortran-ordered (as dpotrf returns
    it: its columns are contiguous) and B (m, k), k small: column-oriented, every right-hand side in
    the same pass over L.  Returns X (m, k) C-ordered; no check of L's diagonal (the caller's factor
    is positive definite)."""
    m, k = B.shape
    Xt = np.ascontiguousarray(B.T).copy()  # (k, m)
    Lt = L.T  # C-ordered view: row j of Lt = column j of L
    for j in range(m):
        col = Lt[j, j + 1:]
        inv = 1.0 / Lt[j, j]
        for c in range(k):
            x = Xt[c]
            xj = x[j] * inv
            x[j] = xj
            xs = x[j + 1:]
            for i in range(col.shape[0]):
                xs[i] -= xj * col[i]
    return np.ascontiguousarray(Xt.T)


@_jit_sum
def uk_variance(Vt, hw, hq, Ainv, chi2, scale):
    """The variance of the refined predictors at c points, in one pass over V = L^-1 Ψ^T (m, c), given
    as Vt (c, m) C-ordered (V Fortran-ordered, as dtrmm leaves it): for point j,
    scale * (max(chi2 - ||V_j||², 0) + r_j^T Ainv r_j), r_j = hq_j - hw^T V_j, with hw = L^-1 H (m, 2),
    hq (c, 2) the points' H_q rows and Ainv = (H^T Φ^-1 H)^-1: (2.3) clipped at 0 against round-off,
    plus the universal-kriging drift term, times the interval scaling (1, the t factor or the
    conformal one)."""
    c, m = Vt.shape
    out = np.empty(c)
    h0 = np.ascontiguousarray(hw[:, 0])
    h1 = np.ascontiguousarray(hw[:, 1])
    for j in range(c):
        v = Vt[j]
        s = 0.0
        a = 0.0
        b = 0.0
        for i in range(m):
            vi = v[i]
            s += vi * vi
            a += h0[i] * vi
            b += h1[i] * vi
        r0 = hq[j, 0] - a
        r1 = hq[j, 1] - b
        out[j] = scale * (max(chi2 - s, 0.0) + r0 * (Ainv[0, 0] * r0 + Ainv[0, 1] * r1) + r1 * (Ainv[1, 0] * r0 + Ainv[1, 1] * r1))
    return out


@_jit_sum
def loo_scores(LinvT, hw, w, H, Ainv):
    """The normalised universal-kriging leave-one-out residuals s_i = |[P Y]_i| / sqrt(P_ii) of
    ``ChannelPredictor.loo_scores`` in one pass over L^-1, from LinvT = (L^-1)^T C-ordered (row j:
    column j of L^-1, zero above j), hw = L^-1 H (m, 2), w = Φ^-1 (Y - H theta), H (m, 2) and
    Ainv = (H^T Φ^-1 H)^-1 (2, 2): with F = Φ^-1 H (row j: column j of L^-1 against hw) and
    u = Ainv H^T w, [P Y]_j = w_j - F_j u and P_jj = [Φ^-1]_jj - F_j Ainv F_j^T.
    Returns (s (m,), min_j P_jj); s is meaningless where P_jj <= 0 (the caller refuses)."""
    m = LinvT.shape[0]
    g0 = 0.0
    g1 = 0.0
    for i in range(m):
        g0 += H[i, 0] * w[i]
        g1 += H[i, 1] * w[i]
    u0 = Ainv[0, 0] * g0 + Ainv[0, 1] * g1
    u1 = Ainv[1, 0] * g0 + Ainv[1, 1] * g1
    h0 = np.ascontiguousarray(hw[:, 0])
    h1 = np.ascontiguousarray(hw[:, 1])
    out = np.empty(m)
    pmin = np.inf
    for j in range(m):
        # the nonzero part of column j of L^-1, rows j.. (slices: the loop then vectorises, an offset
        # start index does not)
        v = LinvT[j, j:]
        g0 = h0[j:]
        g1 = h1[j:]
        s = 0.0
        a = 0.0
        b = 0.0
        for i in range(v.shape[0]):
            vi = v[i]
            s += vi * vi
            a += g0[i] * vi
            b += g1[i] * vi
        py = w[j] - (a * u0 + b * u1)
        pjj = s - (a * (Ainv[0, 0] * a + Ainv[0, 1] * b) + b * (Ainv[1, 0] * a + Ainv[1, 1] * b))
        if pjj < pmin:
            pmin = pjj
        out[j] = abs(py) / math.sqrt(pjj) if pjj > 0 else np.nan
    return out, pmin


def warm_up() -> None:
    """Compile (or load from the cache) every kernel here with the argument types the predictor
    passes, on tiny inputs (see :func:`kernels.warm_up`); read-only arrays where the predictor's are
    (its fields are frozen), which numba compiles separately."""
    rng = np.random.default_rng(0)
    X = rng.standard_normal((8, 8))
    L = np.asfortranarray(np.linalg.cholesky(X @ X.T + 8.0 * np.eye(8)))
    Linv, _ = tri_inverse(L, 2)
    B = np.ascontiguousarray(rng.standard_normal((8, 3)))
    lower_solve(L, B)
    hw = np.ascontiguousarray(B[:, :2])
    w = B[:, 0].copy()
    H = np.ascontiguousarray(B[:, 1:])
    for a in (Linv, hw, w, H):
        a.setflags(write=False)
    V = np.asfortranarray(Linv @ rng.standard_normal((8, 4)))
    Ainv = np.eye(2)
    Ainv.setflags(write=False)
    uk_variance(V.T, hw, np.ascontiguousarray(B[:4, :2]), Ainv, 1.0, 1.0)
    loo_scores(np.ascontiguousarray(Linv.T), hw, w, H, Ainv)
