"""Compiled exponentials of the channel model, by numba: a vectorised exp (:func:`exp_neg`) and the
matrices built on it — R_beta of the fast fit from its pair distances (:func:`corr_upper_from_pairs`)
and the covariance Ψ of the Lemma 2 predictor between point sets (:func:`exp_cov`).  Re-exported by
:mod:`.kernels`; the tests compare them with numpy's exp and scipy's cdist.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["exp_neg", "corr_upper_from_pairs", "exp_cov"]

# --------------------------------------------------------------------------- vectorised exp
# numpy's float64 exp is scalar libm here (~5 ns per value, a third of a prediction's cost at m = 100,
# n = 2,000); this one compiles to AVX2/FMA: exp(x) = 2^k exp(r), k = round(x / ln 2),
# r = x - k ln 2 (Cody-Waite: ln 2 in two parts, |r| <= ln(2)/2), exp(r) by its Taylor polynomial
# of degree 13 (truncation < 4e-18 on |r| <= 0.347), 2^k from the exponent bits.  Within 2 ulp of
# libm's exp on [-708, 0] (tests/test_kernels.py); 0 below -708 (e^-708 = 3e-308: a covariance
# that small is 0 to every sum it enters).
#
# Two details keep every step in vector registers (AVX2 has no double -> int64 conversion, and a
# floor + int cast per value ran scalar, at ~2.9 ns per value; this runs at ~1.2 ns):
# * k by the shifter 1.5 * 2^52: t = x / ln 2 + shifter rounds x / ln 2 to the nearest integer in
#   the addition, k = t - shifter exactly, and the bits of t are those of the shifter plus k, so
#   2^k = ((bits(t) - bits(shifter) + 1023) << 52) takes integer adds and a shift only;
# * the polynomial by Estrin's scheme (a tree of depth 4 instead of Horner's chain of 13 FMAs).
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_EXP_LO = -708.0
_SHIFTER = 6755399441055744.0  # 1.5 * 2^52
_SHIFTER_BITS = int(np.array([_SHIFTER]).view(np.int64)[0])

# fastmath "contract" only: a * b + c may become one fused multiply-add (more accurate, and the
# same on every run of one machine); no reassociation, which would break the two-part reduction
# and the shifter's rounding
_jit_vec = numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})


@_jit_vec
def _exp_row(x, out, bits):
    """out[j] = exp(x[j]) for x[j] <= 0 (x[j] < -708: 0), vectorised; ``bits`` is int64 scratch."""
    m = x.shape[0]
    tf = bits.view(np.float64)
    for j in range(m):
        xj = x[j]
        xj = xj if xj > _EXP_LO else _EXP_LO
        t = xj * _LOG2E + _SHIFTER
        k = t - _SHIFTER
        r = (xj - k * _LN2_HI) - k * _LN2_LO
        r2 = r * r
        r4 = r2 * r2
        # sum_{i <= 13} r^i / i! = e0 + r^8 e1 (Estrin)
        d0 = (1.0 + r) + r2 * (0.5 + r * (1.0 / 6.0))
        d1 = (1.0 / 24.0 + r * (1.0 / 120.0)) + r2 * (1.0 / 720.0 + r * (1.0 / 5040.0))
        d2 = (1.0 / 40320.0 + r * (1.0 / 362880.0)) + r2 * (1.0 / 3628800.0 + r * (1.0 / 39916800.0))
        d3 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0)
        out[j] = (d0 + r4 * d1) + (r4 * r4) * (d2 + r4 * d3)
        tf[j] = t
    for j in range(m):
        bits[j] = (bits[j] - _SHIFTER_BITS + 1023) << 52
    scale = bits.view(np.float64)
    for j in range(m):
        out[j] = out[j] * scale[j] if x[j] >= _EXP_LO else 0.0


@_jit_vec
def exp_neg(x):
    """exp(x) of a 1-D array of x <= 0 by the vectorised exp (x < -708: 0)."""
    out = np.empty(x.shape[0])
    _exp_row(x, out, np.empty(x.shape[0], np.int64))
    return out


@_jit_vec
def corr_upper_from_pairs(d, m, beta):
    """R_beta = exp(-D / beta) (m, m) from the condensed pair distances ``d`` (pdist order), UPPER
    triangle and unit diagonal only (the strict lower triangle is 0), written row by row (each row's
    exponentials straight into R, with scratch of one row: no temporaries the size of ``d``).  Every
    consumer in fit_fast reads the upper triangle of this C-ordered matrix only: LAPACK on its
    Fortran view R.T with lower=1 (dsytrd, dpotrf), eigh with UPLO="U", sorted sub-blocks."""
    c = -1.0 / beta
    x = np.empty(m)
    bits = np.empty(m, np.int64)
    R = np.zeros((m, m))
    k = 0
    for i in range(m):
        R[i, i] = 1.0
        w = m - i - 1
        dd = d[k:k + w]
        for j in range(w):
            x[j] = dd[j] * c
        _exp_row(x[:w], R[i, i + 1:], bits[:w])
        k += w
    return R


@_jit_vec
def exp_cov(a, b, beta, xi2):
    """xi2 exp(-||a_i - b_j|| / beta) (len(a), len(b)), C order: the covariance of Lemma 2 between two
    point sets (``predict.exp_covariance``), distance, scaling and the vectorised exp fused row by row."""
    n, dim = a.shape
    m = b.shape[0]
    out = np.empty((n, m))
    x = np.empty(m)
    bits = np.empty(m, np.int64)
    c = -1.0 / beta
    bt = np.ascontiguousarray(b.T)
    for i in range(n):
        for j in range(m):
            x[j] = 0.0
        for k in range(dim):
            ak = a[i, k]
            for j in range(m):
                t = ak - bt[k, j]
                x[j] += t * t
        for j in range(m):
            x[j] = math.sqrt(x[j]) * c
        row = out[i]
        _exp_row(x, row, bits)
        for j in range(m):
            row[j] *= xi2
    return out
