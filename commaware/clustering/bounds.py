"""Closed-form bounds of 6.3.2: (6.6), (6.12), (6.13), N_c* (6.15), N* (6.16) and Theorem 8 (6.17)-(6.20)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .cost import ClusteringParams, c1_constant, no_clustering_cost_uniform_j
from .sfc import C_SF_SIERPINSKI

__all__ = [
    "kappa_m1",
    "kappa_m2",
    "comm_upper_j",
    "motion_upper_j",
    "total_upper_j",
    "n_c_star",
    "n_star_upper",
    "Theorem8",
    "theorem8",
]


def kappa_m1(motion) -> float:
    """kappa_M,1 = 2 sqrt(kappa1 kappa4) + kappa2 (6.12).

    Parameters
    ----------
    motion : MotionParams
        κ1 (W s²/m²), κ2 (W s/m), κ4 (W).

    Returns
    -------
    float
        κ_M,1, J/m.

    Raises
    ------
    ValueError
        κ1 κ4 negative (math domain error); AttributeError if ``motion`` lacks the fields.
    """
    return 2.0 * math.sqrt(motion.kappa1 * motion.kappa4) + motion.kappa2


def kappa_m2(motion) -> float:
    """kappa_M,2 = 2 kappa4 sqrt(kappa3/kappa1) (6.12).

    Parameters
    ----------
    motion : MotionParams
        κ1 (> 0), κ3, κ4.

    Returns
    -------
    float
        κ_M,2, J per stop.

    Raises
    ------
    ZeroDivisionError
        κ1 = 0.
    """
    return 2.0 * motion.kappa4 * math.sqrt(motion.kappa3 / motion.kappa1)


def _a(params: ClusteringParams, c_sf: float) -> float:
    """m alpha C_SF^n S^n (2^R - 1) rho T_tot / (K B R), J."""
    return params.m_sensors * params.comm_coeff_j * (c_sf * params.side_m) ** params.n_pl


def _b(params: ClusteringParams, c_sf: float) -> float:
    """varpi (kappa_M,1 C_SF S + kappa_M,2), J per stop."""
    return params.varpi * (kappa_m1(params.motion) * c_sf * params.side_m + kappa_m2(params.motion))


def comm_upper_j(params: ClusteringParams, n, c_sf: float = C_SF_SIERPINSKI):
    """Upper bound (6.6) of the communication cost with N equally spaced curve stops.

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    n : array_like
        Number of stops N.
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    numpy.ndarray or float
        Bound, J.

    Raises
    ------
    None
        (N = 0 gives inf.)
    """
    n = np.asarray(n, dtype=float)
    k = params.n_pl
    return _a(params, c_sf) / ((k / 2 + 1) * (2 * n) ** (k / 2))


def motion_upper_j(params: ClusteringParams, n, c_sf: float = C_SF_SIERPINSKI):
    """Upper bound (6.12) kappa_M,1 C_SF S sqrt(N) + kappa_M,2 N of the (unweighted) motion cost.

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    n : array_like
        Number of stops N.
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    numpy.ndarray or float
        Bound, J.

    Raises
    ------
    ZeroDivisionError
        κ1 = 0 (:func:`kappa_m2`).
    """
    n = np.asarray(n, dtype=float)
    return kappa_m1(params.motion) * c_sf * params.side_m * np.sqrt(n) + kappa_m2(params.motion) * n


def total_upper_j(params: ClusteringParams, n, c_sf: float = C_SF_SIERPINSKI):
    """E_tot,SF,unif,upper(N) of (6.13): (6.6) + ϖ (κ_M,1 C_SF S + κ_M,2) N.

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    n : array_like
        Number of stops N.
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    numpy.ndarray or float
        Bound, J.

    Raises
    ------
    ZeroDivisionError
        κ1 = 0 (:func:`kappa_m2`).
    """
    return comm_upper_j(params, n, c_sf) + _b(params, c_sf) * np.asarray(n, dtype=float)


def _x(params: ClusteringParams, c_sf: float) -> float:
    k = params.n_pl
    return (k * _a(params, c_sf) / ((k / 2 + 1) * _b(params, c_sf))) ** (2.0 / (k + 2))


def n_c_star(params: ClusteringParams, c_sf: float = C_SF_SIERPINSKI) -> float:
    """Continuous minimiser N_c* of (6.14), closed form (6.15) (2 when the closed form is below 2).

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    float
        N_c* (>= 2).

    Raises
    ------
    ZeroDivisionError
        κ1 = 0 (:func:`kappa_m2`).
    """
    x = _x(params, c_sf)
    return 0.5 * x if x >= 4.0 else 2.0


def n_star_upper(params: ClusteringParams, c_sf: float = C_SF_SIERPINSKI) -> int:
    """Integer minimiser N* of E_tot,SF,unif,upper over {floor(N_c*), ceil(N_c*)} (6.16).

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    int
        N* (>= 2).

    Raises
    ------
    ZeroDivisionError
        κ1 = 0 (:func:`kappa_m2`).
    """
    nc = n_c_star(params, c_sf)
    cands = sorted({max(2, math.floor(nc)), max(2, math.ceil(nc))})
    vals = [float(total_upper_j(params, c, c_sf)) for c in cands]
    return int(cands[int(np.argmin(vals))])


@dataclasses.dataclass(frozen=True)
class Theorem8:
    """Theorem 8 evaluated (built by :func:`theorem8`).

    Parameters
    ----------
    n_c_star : float
        N_c* (6.15).
    n_max : int
        ceil(N_c*).
    cond_617, cond_618 : bool
        Whether conditions (6.17) and (6.18) hold.
    bound_619_j : float
        The bound (6.19), J.
    no_clustering_j : float
        E_tot,noCl,unif (6.4), J.
    ratio_bound_620 : float
        The ratio bound (6.20).
    c1 : float
        C_1 of (6.4).

    Attributes
    ----------
    applies : bool
        Both conditions hold.

    Raises
    ------
    None
        No validation (a plain record).
    """

    n_c_star: float
    n_max: int
    cond_617: bool
    cond_618: bool
    bound_619_j: float
    no_clustering_j: float
    ratio_bound_620: float
    c1: float

    @property
    def applies(self) -> bool:
        return bool(self.cond_617 and self.cond_618)


def theorem8(params: ClusteringParams, c_sf: float = C_SF_SIERPINSKI) -> Theorem8:
    """Evaluate Theorem 8 for the uniform case: (6.17)-(6.20).

    Parameters
    ----------
    params : ClusteringParams
        The problem (uniform sensors on W).
    c_sf : float, default C_SF_SIERPINSKI = 2
        Locality constant C_SF of (6.1) (2 for the Sierpinski curve [104, 126]).

    Returns
    -------
    Theorem8
        N_c*, N_max, the conditions, the bound (J) and the ratio to no clustering.

    Raises
    ------
    ZeroDivisionError
        κ1 = 0 or κ4 = 0.
    """
    k = params.n_pl
    mo = params.motion
    nc = n_c_star(params, c_sf)
    n_max = int(math.ceil(nc))
    cond617 = _x(params, c_sf) >= 4.0  # (6.17) rearranged: N_c* >= 2
    need = math.sqrt(mo.kappa1 / mo.kappa4) * c_sf * params.side_m * math.sqrt(n_max) + 2 * math.sqrt(
        mo.kappa3 / mo.kappa1
    ) * n_max
    cond618 = params.motion_budget_s >= need
    a = _a(params, c_sf)
    b = _b(params, c_sf)
    bound = (k / (k / 2 + 1)) ** (2 / (k + 2)) * (1 / k + 0.75) * b ** (k / (k + 2)) * a ** (2 / (k + 2))
    e_nocl = no_clustering_cost_uniform_j(params)
    c1 = c1_constant(k)
    return Theorem8(nc, n_max, bool(cond617), bool(cond618), float(bound), e_nocl, float(bound / e_nocl), c1)
