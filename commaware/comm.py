"""Communication models of the dissertation (ch. 2.2 and 3.3.1).

All functions are numpy-vectorised (inputs broadcast against each other) and
return ``float`` arrays (0-d arrays are returned as numpy scalars via
``ndarray[()]``).

Units and conventions
---------------------
- ``snr``: received SNR, linear (not dB), dimensionless.
- ``cnr``: channel-to-noise ratio Υ (or γ), linear, in 1/W: received SNR = CNR × transmit
  power in W (2.1 / 2.6).  Any consistent power unit works; the returned power is in the
  reciprocal of the CNR's unit.
- ``*_db``: decibels; ``var_db`` is a variance in dB², ``sigma_db`` a standard deviation in dB.
- ``R``: spectral efficiency log2(M), bits/s/Hz.
- ``p_b_th``: target bit error rate, 0 < p_b_th < 0.2 (the range where K of (2.7) is positive).
- ``t_tr_s`` / ``times_s``: transmission times in s; energies are in J when powers are in W.
- ``a = ln(10)/10`` converts dB to nepers-of-power: Υ = exp(a Υ_dB).

Bad input (NaN, negative where not allowed, wrong range) raises ``ValueError`` naming
the parameter.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "A_DB",
    "db_to_lin",
    "lin_to_db",
    "dbm_to_w",
    "w_to_dbm",
    "ber_mqam",
    "c_coefficient",
    "k_coefficient",
    "required_power",
    "comm_energy",
    "expected_inverse_cnr",
    "average_comm_power",
    "adaptive_rate_energy",
    "lognormal_moments",
    "gamma_match",
    "expected_link_success",
    "end_to_end_success",
    "log_end_to_end_success",
    "log_link_success_grad_db",
]

#: a = ln(10)/10, so that 10**(x_db/10) = exp(a x_db) (used in 2.13 and 3.32–3.36).
A_DB = np.log(10.0) / 10.0


# ----------------------------------------------------------------------------- validation
def _arr(x, name: str, *, nonneg: bool = False, positive: bool = False, allow_inf: bool = True):
    """Float array of ``x``; refuse NaN (and negatives / non-positives / inf when asked)."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {x!r}") from exc
    if np.any(np.isnan(a)):
        raise ValueError(f"{name} contains NaN")
    if not allow_inf and np.any(np.isinf(a)):
        raise ValueError(f"{name} must be finite")
    if positive and np.any(a <= 0):
        raise ValueError(f"{name} must be > 0 (min given: {np.min(a)!r})")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} must be >= 0 (min given: {np.min(a)!r})")
    return a


def _out(a):
    a = np.asarray(a, dtype=float)
    return a[()] if a.ndim == 0 else a


# ----------------------------------------------------------------------------- unit helpers
def db_to_lin(x_db):
    """10^(x_dB/10): dB -> linear power ratio (±inf allowed: -inf dB -> 0).

    Parameters
    ----------
    x_db : array_like
        Level, dB (±inf allowed).

    Returns
    -------
    float or numpy.ndarray
        Linear power ratio, same shape as ``x_db``.

    Raises
    ------
    ValueError
        ``x_db`` not numeric or containing NaN.
    """
    x = _arr(x_db, "x_db")
    return _out(np.power(10.0, x / 10.0))


def lin_to_db(x):
    """10 log10(x): linear power ratio (>= 0) -> dB (0 -> -inf dB).

    Parameters
    ----------
    x : array_like
        Linear power ratio, >= 0.

    Returns
    -------
    float or numpy.ndarray
        Level, dB, same shape as ``x``.

    Raises
    ------
    ValueError
        ``x`` not numeric, containing NaN, or negative.
    """
    a = _arr(x, "x", nonneg=True)
    with np.errstate(divide="ignore"):
        return _out(10.0 * np.log10(a))


def dbm_to_w(p_dbm):
    """Power in dBm -> W: 10^((p_dBm - 30)/10).

    Parameters
    ----------
    p_dbm : array_like
        Power, dBm (±inf allowed).

    Returns
    -------
    float or numpy.ndarray
        Power, W.

    Raises
    ------
    ValueError
        ``p_dbm`` not numeric or containing NaN.
    """
    p = _arr(p_dbm, "p_dbm")
    return _out(np.power(10.0, (p - 30.0) / 10.0))


def w_to_dbm(p_w):
    """Power in W (>= 0) -> dBm: 10 log10(p_W) + 30 (0 W -> -inf dBm).

    Parameters
    ----------
    p_w : array_like
        Power, W, >= 0.

    Returns
    -------
    float or numpy.ndarray
        Power, dBm.

    Raises
    ------
    ValueError
        ``p_w`` not numeric, containing NaN, or negative.
    """
    p = _arr(p_w, "p_w", nonneg=True)
    with np.errstate(divide="ignore"):
        return _out(10.0 * np.log10(p) + 30.0)


# ----------------------------------------------------------------------------- (2.6)–(2.12)
def _check_m(M):
    m = _arr(M, "M", allow_inf=False)
    if np.any(m <= 1):
        raise ValueError(f"M (constellation size) must be > 1 (min given: {np.min(m)!r})")
    return m


def ber_mqam(snr, M):
    """M-QAM bit error rate approximation (2.6): p_b ≈ 0.2 exp(-1.5/(M-1) · snr).

    Tight within 1 dB for M >= 4 and 0 dB < SNR_dB < 30 dB (text below (2.6)).

    Parameters
    ----------
    snr : array_like
        Received SNR, linear (not dB), >= 0.
    M : array_like
        Constellation size, finite, > 1.

    Returns
    -------
    float or numpy.ndarray
        Bit error rate p_b (broadcast shape).

    Raises
    ------
    ValueError
        ``snr`` not numeric, NaN or negative; ``M`` not numeric, NaN, infinite or <= 1; shapes
        that do not broadcast.
    """
    s = _arr(snr, "snr", nonneg=True)
    m = _check_m(M)
    return _out(0.2 * np.exp(-1.5 / (m - 1.0) * s))


def c_coefficient(M):
    """c = 1.5/(M-1) of (3.11): p_b = 0.2 exp(-c · SNR).

    Parameters
    ----------
    M : array_like
        Constellation size, finite, > 1.

    Returns
    -------
    float or numpy.ndarray
        c, dimensionless.

    Raises
    ------
    ValueError
        ``M`` not numeric, NaN, infinite or <= 1.
    """
    m = _check_m(M)
    return _out(1.5 / (m - 1.0))


def k_coefficient(p_b_th):
    """K = -1.5/ln(5 p_b,th) of (2.7); requires 0 < p_b_th < 0.2 (so that K > 0).

    Parameters
    ----------
    p_b_th : array_like
        Target bit error rate, 0 < p_b_th < 0.2.

    Returns
    -------
    float or numpy.ndarray
        K, dimensionless, > 0.

    Raises
    ------
    ValueError
        ``p_b_th`` not numeric, NaN, or outside (0, 0.2).
    """
    p = _arr(p_b_th, "p_b_th")
    if np.any((p <= 0) | (p >= 0.2)):
        raise ValueError(f"p_b_th must satisfy 0 < p_b_th < 0.2 (given: {p!r})")
    return _out(-1.5 / np.log(5.0 * p))


def _two_pow_minus_one(R):
    """2^R - 1, accurate for small R."""
    return np.expm1(R * np.log(2.0))


def required_power(cnr, R, p_b_th):
    """Minimum transmit power for target BER p_b_th (2.7): (2^R - 1)/(K γ).

    Exactly inverts (2.6): ber_mqam(required_power(γ, R, p) · γ, 2^R) = p.

    Parameters
    ----------
    cnr : array_like
        CNR γ, linear, 1/W (> 0; any power unit, the result is in its reciprocal).
    R : array_like
        Spectral efficiency, bits/s/Hz (finite, >= 0).
    p_b_th : array_like
        Target BER, 0 < p_b_th < 0.2.

    Returns
    -------
    float or numpy.ndarray
        Transmit power, W (the reciprocal unit of ``cnr``), broadcast shape.

    Raises
    ------
    ValueError
        ``cnr`` not numeric, NaN or <= 0; ``R`` not numeric, NaN, infinite or negative;
        ``p_b_th`` outside (0, 0.2) (:func:`k_coefficient`); shapes that do not broadcast.
    """
    g = _arr(cnr, "cnr", positive=True)
    r = _arr(R, "R", nonneg=True, allow_inf=False)
    k = k_coefficient(p_b_th)
    return _out(_two_pow_minus_one(r) / (k * g))


def comm_energy(cnr, R, t_tr_s, p_b_th):
    """Communication energy (2.8): (2^R - 1)/(K γ) · t_tr.

    Parameters
    ----------
    cnr : array_like
        CNR γ, linear, 1/W (> 0).
    R : array_like
        Spectral efficiency, bits/s/Hz (finite, >= 0).
    t_tr_s : array_like
        Transmission time, s (>= 0).
    p_b_th : array_like
        Target BER, 0 < p_b_th < 0.2.

    Returns
    -------
    float or numpy.ndarray
        Energy, J (W · s), broadcast shape.

    Raises
    ------
    ValueError
        ``t_tr_s`` not numeric, NaN or negative; the checks of :func:`required_power`; shapes
        that do not broadcast.
    """
    t = _arr(t_tr_s, "t_tr_s", nonneg=True)
    return _out(required_power(cnr, R, p_b_th) * t)


def expected_inverse_cnr(mean_db, var_db):
    """E{1/Υ} of a lognormal CNR (2.13): exp(a² σ²_dB / 2) / Ῡ, a = ln10/10.

    Computed as exp(a²σ²/2 - a Ῡ_dB) to avoid overflow.

    Parameters
    ----------
    mean_db : array_like
        Predicted mean Ῡ_dB, dB (re 1/W for a result in W), finite.
    var_db : array_like
        Prediction variance σ²_dB, dB² (finite, >= 0).

    Returns
    -------
    float or numpy.ndarray
        E{1/Υ} in the reciprocal unit of Υ (W when Υ is in 1/W).

    Raises
    ------
    ValueError
        ``mean_db`` not numeric, NaN or infinite; ``var_db`` not numeric, NaN, infinite or
        negative; shapes that do not broadcast.
    """
    m = _arr(mean_db, "mean_db", allow_inf=False)
    v = _arr(var_db, "var_db", nonneg=True, allow_inf=False)
    return _out(np.exp(0.5 * A_DB**2 * v - A_DB * m))


def average_comm_power(mean_db, var_db, R, p_b_th):
    """Average communication power (2.9): P_C = ((2^R - 1)/K) · E{1/Υ}.

    Parameters
    ----------
    mean_db : array_like
        Predicted mean CNR Ῡ_dB, dB re 1/W, finite.
    var_db : array_like
        Prediction variance σ²_dB, dB² (finite, >= 0).
    R : array_like
        Spectral efficiency, bits/s/Hz (finite, >= 0).
    p_b_th : array_like
        Target BER, 0 < p_b_th < 0.2.

    Returns
    -------
    float or numpy.ndarray
        Power, W (with Υ in 1/W).

    Raises
    ------
    ValueError
        ``R`` not numeric, NaN, infinite or negative; ``p_b_th`` outside (0, 0.2); the checks
        of :func:`expected_inverse_cnr`; shapes that do not broadcast.
    """
    r = _arr(R, "R", nonneg=True, allow_inf=False)
    k = k_coefficient(p_b_th)
    return _out(_two_pow_minus_one(r) / k * expected_inverse_cnr(mean_db, var_db))


def adaptive_rate_energy(einv, rates, times_s, p_b_th):
    """Average communication energy with adaptive rate (2.12).

    E_C = Σ_ℓ (2^{R^ℓ} - 1)/K · E{1/Υ} · t_tr,ℓ.

    Parameters
    ----------
    einv : array_like, shape S
        E{1/Υ}, W (>= 0), broadcastable.
    rates : array_like, shape (n,)
        The set R^ℓ, bits/s/Hz (finite, >= 0); the entry R^0 = 0 contributes 0 automatically.
    times_s : array_like, shape (..., n)
        Time spent at each rate, s (finite, >= 0), broadcastable against S + (n,).
    p_b_th : array_like
        Target BER, 0 < p_b_th < 0.2.

    Returns
    -------
    float or numpy.ndarray
        Energy, J, summed over the last axis of ``times_s``.

    Raises
    ------
    ValueError
        ``einv`` not numeric, NaN or negative; ``rates`` not numeric, NaN, infinite, negative
        or not 1-D; ``times_s`` not numeric, NaN, infinite, negative, 0-d, or with a last axis
        other than len(rates); ``p_b_th`` outside (0, 0.2); shapes that do not broadcast.
    """
    e = _arr(einv, "einv", nonneg=True)
    r = _arr(rates, "rates", nonneg=True, allow_inf=False)
    if r.ndim != 1:
        raise ValueError(f"rates must be 1-D (the set R^l), got shape {r.shape}")
    t = _arr(times_s, "times_s", nonneg=True, allow_inf=False)
    if t.ndim == 0 or t.shape[-1] != r.shape[0]:
        raise ValueError(
            f"times_s must have a last axis of length len(rates)={r.shape[0]}, got shape {t.shape}"
        )
    k = k_coefficient(p_b_th)
    weights = _two_pow_minus_one(r) / k  # (n,)
    return _out(e * np.sum(weights * t, axis=-1))


# ----------------------------------------------------------------------------- (3.33)–(3.37)
def lognormal_moments(mean_lin, sigma_db):
    """First and second moments of a lognormal SNR (3.33)–(3.34).

    Parameters
    ----------
    mean_lin : array_like
        Ῡ = 10^(Ῡ_dB/10), linear (>= 0).
    sigma_db : array_like
        σ_dB, dB (finite, >= 0).

    Returns
    -------
    first : float or numpy.ndarray
        E{Υ} = Ῡ exp(0.5 (aσ)²), unit of ``mean_lin``.
    second : float or numpy.ndarray
        E{Υ²} = Ῡ² exp(2 (aσ)²), square of that unit.

    Raises
    ------
    ValueError
        ``mean_lin`` not numeric, NaN or negative; ``sigma_db`` not numeric, NaN, infinite or
        negative; shapes that do not broadcast.
    """
    m = _arr(mean_lin, "mean_lin", nonneg=True)
    s = _arr(sigma_db, "sigma_db", nonneg=True, allow_inf=False)
    as2 = (A_DB * s) ** 2
    return _out(m * np.exp(0.5 * as2)), _out(m**2 * np.exp(2.0 * as2))


def gamma_match(sigma_db):
    """Shape φ and scale factor ϑ of the moment-matched gamma law (3.35).

    φ = 1/(exp((aσ)²) - 1), ϑ = exp(1.5(aσ)²) - exp(0.5(aσ)²), so that a gamma variable of
    shape φ and scale ϑ Ῡ has the lognormal's mean Ῡ exp(0.5(aσ)²) and second moment
    Ῡ² exp(2(aσ)²) (3.33–3.34).

    σ_dB = 0 (a deterministic channel): returns φ = +inf and ϑ = 0 (the gamma law
    degenerates to a point mass at Ῡ, φ ϑ -> 1). Callers should not form (1 + cϑῩ)^(-φ)
    from these values themselves; use :func:`expected_link_success`, which handles the
    limit exactly.

    Parameters
    ----------
    sigma_db : array_like
        σ_dB, dB (finite, >= 0).

    Returns
    -------
    phi : float or numpy.ndarray
        Shape φ, dimensionless (+inf at σ = 0).
    theta : float or numpy.ndarray
        Scale factor ϑ, dimensionless (the gamma scale is ϑ Ῡ).

    Raises
    ------
    ValueError
        ``sigma_db`` not numeric, NaN, infinite or negative.
    """
    s = _arr(sigma_db, "sigma_db", nonneg=True, allow_inf=False)
    as2 = (A_DB * s) ** 2
    em1 = np.expm1(as2)
    with np.errstate(divide="ignore"):
        phi = np.where(em1 > 0, 1.0 / np.where(em1 > 0, em1, 1.0), np.inf)
    theta = np.exp(0.5 * as2) * em1
    return _out(phi), _out(theta)


def _neg_log_mgf(mean_snr_db, sigma_db, c):
    """-ln E{exp(-c Υ)} under the gamma approximation: φ ln(1 + c ϑ Ῡ) (σ = 0: c Ῡ)."""
    m = _arr(mean_snr_db, "mean_snr_db", allow_inf=False)
    s = _arr(sigma_db, "sigma_db", nonneg=True, allow_inf=False)
    cc = _arr(c, "c", positive=True, allow_inf=False)
    m, s, cc = np.broadcast_arrays(m, s, cc)
    as2 = (A_DB * s) ** 2
    em1 = np.expm1(as2)
    cy = cc * np.exp(A_DB * m)  # c Ῡ
    safe = np.where(em1 > 0, em1, 1.0)
    val = np.log1p(cy * np.exp(0.5 * as2) * safe) / safe
    return np.where(em1 > 0, val, cy)


def expected_link_success(mean_snr_db, sigma_db, c):
    """Per-link factor of (3.36): E{1 - 0.2 exp(-c Υ)} ≈ 1 - 0.2 (1 + c ϑ Ῡ)^(-φ).

    Uses the gamma approximation (3.35) of the lognormal SNR, evaluated as
    1 - 0.2 exp(-φ log1p(cϑῩ)); σ = 0 gives exactly 1 - 0.2 exp(-c Ῡ).

    Accuracy against the exact lognormal expectation (Gauss–Hermite, c = 0.5, i.e. M = 4),
    success probability gamma vs lognormal: σ = 2 dB: within 1.4e-3 (0.9943 vs 0.9956 at
    10 dB); σ = 4 dB: within 2.0e-2 (0.967 vs 0.987 at 10 dB); σ = 8 dB: off by up to 0.14
    (0.841 vs 0.968 at 10 dB, 0.854 vs 0.996 at 20 dB). The gamma law is always the
    pessimistic side here (too much mass near Υ = 0); in BER terms 1 - success is over-
    estimated by ×1.3 (σ = 2, 10 dB) to ×40–180 (20 dB mean), so the approximation is
    faithful in the success probability only for small σ (text: "as σ decreases, this
    approximation becomes better").

    Parameters
    ----------
    mean_snr_db : array_like
        Ῡ_SNR,dB, the mean received SNR, dB (transmit power included), finite.
    sigma_db : array_like
        Its standard deviation σ_dB, dB (finite, >= 0).
    c : array_like
        c = 1.5/(M-1) of (3.11) (finite, > 0; :func:`c_coefficient`).

    Returns
    -------
    float or numpy.ndarray
        Expected success probability of the link, in (0.8, 1), broadcast shape.

    Raises
    ------
    ValueError
        ``mean_snr_db`` not numeric, NaN or infinite; ``sigma_db`` not numeric, NaN, infinite
        or negative; ``c`` not numeric, NaN, infinite or <= 0; shapes that do not broadcast.
    """
    return _out(1.0 - 0.2 * np.exp(-_neg_log_mgf(mean_snr_db, sigma_db, c)))


def _log_link_success(mean_snr_db, sigma_db, c):
    return np.log1p(-0.2 * np.exp(-_neg_log_mgf(mean_snr_db, sigma_db, c)))


def end_to_end_success(mean_snr_db, sigma_db, c, axis: int = -1):
    """E{p_c(RX)} of (3.36): product over the links (along ``axis``) of the per-link factor.

    Links are assumed statistically independent (text below (3.36)).

    Parameters
    ----------
    mean_snr_db : array_like
        Ῡ_SNR,dB, the mean received SNR, dB (transmit power included), finite.
    sigma_db : array_like
        Its standard deviation σ_dB, dB (finite, >= 0).
    c : array_like
        c = 1.5/(M-1) of (3.11) (finite, > 0; :func:`c_coefficient`).
    axis : int, default -1
        The axis along which the links run (after broadcasting).

    Returns
    -------
    float or numpy.ndarray
        End-to-end success probability, the broadcast shape without ``axis``.

    Raises
    ------
    ValueError
        ``mean_snr_db`` not numeric, NaN or infinite; ``sigma_db`` not numeric, NaN, infinite
        or negative; ``c`` not numeric, NaN, infinite or <= 0; shapes that do not broadcast.
    numpy.exceptions.AxisError
        (a ValueError and IndexError) ``axis`` out of range.
    """
    return _out(np.exp(np.sum(_log_link_success(mean_snr_db, sigma_db, c), axis=axis)))


def log_end_to_end_success(mean_snr_db, sigma_db, c, axis: int = -1):
    """Objective of (3.37): Σ_links ln(1 - 0.2 (1 + c ϑ Ῡ)^(-φ)) (computed with log1p).

    Parameters
    ----------
    mean_snr_db : array_like
        Ῡ_SNR,dB, the mean received SNR, dB (transmit power included), finite.
    sigma_db : array_like
        Its standard deviation σ_dB, dB (finite, >= 0).
    c : array_like
        c = 1.5/(M-1) of (3.11) (finite, > 0; :func:`c_coefficient`).
    axis : int, default -1
        The axis along which the links run (after broadcasting).

    Returns
    -------
    float or numpy.ndarray
        Log of the end-to-end success probability (<= 0), the broadcast shape without ``axis``.

    Raises
    ------
    ValueError
        ``mean_snr_db`` not numeric, NaN or infinite; ``sigma_db`` not numeric, NaN, infinite
        or negative; ``c`` not numeric, NaN, infinite or <= 0; shapes that do not broadcast.
    numpy.exceptions.AxisError
        (a ValueError and IndexError) ``axis`` out of range.
    """
    return _out(np.sum(_log_link_success(mean_snr_db, sigma_db, c), axis=axis))


def log_link_success_grad_db(mean_snr_db, sigma_db, c):
    """∂/∂Ῡ_SNR,dB of one summand of (3.37), ln(1 - 0.2 (1 + cϑῩ)^(-φ)).

    With L = φ ln(1 + cϑῩ) (L = cῩ at σ = 0): ∂L/∂Ῡ_dB = a φ c ϑ Ῡ/(1 + cϑῩ) and
    ∂ ln(1 - 0.2 e^{-L})/∂L = 0.2 e^{-L}/(1 - 0.2 e^{-L}). σ_dB is held fixed. The chain
    rule through Ῡ_dB(q) (path loss, shadowing prediction) is the caller's (ch. 3).

    Parameters
    ----------
    mean_snr_db : array_like
        Ῡ_SNR,dB, the mean received SNR, dB (transmit power included), finite.
    sigma_db : array_like
        Its standard deviation σ_dB, dB (finite, >= 0).
    c : array_like
        c = 1.5/(M-1) of (3.11) (finite, > 0; :func:`c_coefficient`).

    Returns
    -------
    float or numpy.ndarray
        The derivative, 1/dB (>= 0), broadcast shape.

    Raises
    ------
    ValueError
        ``mean_snr_db`` not numeric, NaN or infinite; ``sigma_db`` not numeric, NaN, infinite
        or negative; ``c`` not numeric, NaN, infinite or <= 0; shapes that do not broadcast.
    """
    m = _arr(mean_snr_db, "mean_snr_db", allow_inf=False)
    s = _arr(sigma_db, "sigma_db", nonneg=True, allow_inf=False)
    cc = _arr(c, "c", positive=True, allow_inf=False)
    m, s, cc = np.broadcast_arrays(m, s, cc)
    as2 = (A_DB * s) ** 2
    em1 = np.expm1(as2)
    cy = cc * np.exp(A_DB * m)
    safe = np.where(em1 > 0, em1, 1.0)
    x = cy * np.exp(0.5 * as2) * safe  # c ϑ Ῡ
    dl = np.where(em1 > 0, A_DB * (x / safe) / (1.0 + x), A_DB * cy)
    big_l = _neg_log_mgf(m, s, cc)
    f = 0.2 * np.exp(-big_l)
    return _out(f / (1.0 - f) * dl)
