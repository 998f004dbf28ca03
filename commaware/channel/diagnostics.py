"""Sanity checks of a fitted channel (2.1): whether a link's fit can be trusted, in words a user can act on.

A fit of (2.1) always returns numbers; this module says when they are not meaningful.
:func:`fit_diagnostics` compares the fitted :class:`ChannelParams` of one link with the physical
range of each parameter and with what the link's samples can resolve, and returns one
:class:`FitFlag` per problem (an empty list when there is none):

=====================  ==================  =========================================================
code                   parameter           flagged when
=====================  ==================  =========================================================
``n_pl_below_range``   ``n_pl``            n_PL < :data:`N_PL_MIN` (1)
``n_pl_above_range``   ``n_pl``            n_PL > :data:`N_PL_MAX` (6)
``n_pl_unidentified``  ``n_pl_se``         SE(n̂_PL) > :data:`N_PL_SE_MAX` (0.5): the log-distance
                                           spread of the samples is too small to identify n_PL
``beta_below_spacing`` ``beta_m``          beta < median nearest-neighbour spacing of the samples
``beta_above_extent``  ``beta_m``          beta > diameter of the samples (bounding-box diagonal)
``xi2_below_range``    ``xi2_db``          xi² < :data:`XI2_MIN_DB2` (0.01 dB²)
``xi2_above_range``    ``xi2_db``          xi² > :data:`XI2_MAX_DB2` (169 dB², a 13 dB std)
``rho2_below_range``   ``rho2_db``         rho² < :data:`RHO2_MIN_DB2` (0.01 dB²)
``rho2_above_range``   ``rho2_db``         rho² > :data:`RHO2_MAX_DB2` (93.1 dB², Nakagami m = 1/2)
=====================  ==================  =========================================================

Severity: ``"severe"`` — the path-loss part of the map (H_q theta_PL of (2.2)) is not meaningful
away from the samples (n_PL outside its physical range or not identified by the samples);
``"warning"`` — a covariance parameter is implausible, so the shadowing part of (2.2) or the
variance (2.3) is doubtful.

Standard error of n̂_PL.  Lemma 1's path loss is the least-squares line of Y on x = 10 log10 d
(d clipped at D_MIN_M = 1 m, as in H_Q).  With residuals of variance sigma² = xi² + rho²
treated as independent, the slope's standard error is

    SE(n̂_PL) = sigma / sqrt(sum_i (x_i - x̄)²) = sigma / (10 sd(log10 d) sqrt(m)),

sd the population standard deviation over the m samples.  It is a lower bound in practice:
correlated shadowing does not average out over samples closer than beta, so the exact standard
error (:func:`commaware.channel.fit.path_loss_fit_covariance`) is larger; a design flagged by this
bound is certainly unable to identify n_PL.  Samples on a ring 9.9-10.1 m from q_b have
sd(log10 d) ~ 0.0025, so with sigma = 5 dB and m = 200 the bound is ~14: any n_PL fits.

Everything here is deterministic (no wall times, no random numbers).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, Sequence

import numpy as np

from .fit_base import bbox_diameter, link_distances
from .types import ChannelParams, LinkSamples

__all__ = [
    "N_PL_MIN",
    "N_PL_MAX",
    "N_PL_SE_MAX",
    "XI2_MIN_DB2",
    "XI2_MAX_DB2",
    "RHO2_MIN_DB2",
    "RHO2_MAX_DB2",
    "BETA_MIN_SPACINGS",
    "BETA_MAX_DIAMETERS",
    "SEVERITIES",
    "FitFlag",
    "SamplingDesign",
    "fit_diagnostics",
    "flags_from_json",
    "flag_rows",
    "trust_label",
]

# ----------------------------------------------------------------------------- thresholds
#: Physical range of the path-loss exponent n_PL (dimensionless).  Upper end: the dissertation calls
#: n_PL in [2, 6] typical (ch. 6, below (6.21)); obstructed in-building links measure 4-6 (Rappaport,
#: Wireless Communications, 2nd ed. 2002, Table 4.2), the largest tabulated.  Lower end: 1 is
#: cylindrical spreading (the energy held in a plane); measured indoor line-of-sight corridors, where
#: waveguiding is strongest, give 1.6-1.8 (same table).  Below 1 the distance explains almost none of
#: the CNR: the regression fits noise, a wrong q_b, or a trend that is not distance.
N_PL_MIN = 1.0
N_PL_MAX = 6.0

#: Largest standard error of n̂_PL (dimensionless) at which the samples identify n_PL.  At 0.5 the
#: 95 % interval is about ±1: free space (2) and a cluttered indoor link (3) can no longer be told
#: apart, i.e. the samples do not identify the path loss the map extrapolates away from them.
N_PL_SE_MAX = 0.5

#: Plausible range of the shadowing variance xi²_dB, dB².  Upper end: measured log-normal shadowing
#: standard deviations are 4-13 dB (Goldsmith, Wireless Communications, 2005, sec. 2.7; Rappaport 2002,
#: sec. 4.9: 5-12 dB); the dissertation's are 2.6-10 dB (5.3; Figs 3.5-3.8), so 13² = 169 dB².
#: Lower end: 0.01 dB² (0.1 dB std) is far below the smallest measured shadowing (3 dB std, line of
#: sight, IEEE 802.11 TGn channel models, Erceg et al. 2004): the fit found no spatially correlated
#: component at all.
XI2_MIN_DB2 = 0.01
XI2_MAX_DB2 = 13.0**2

#: Plausible range of the multipath variance rho²_dB, dB².  Upper end: the variance of 10 log10 |h|²
#: under the most severe Nakagami fading, m = 1/2 (Nakagami 1960): (10/ln 10)² psi'(1/2) =
#: (10/ln 10)² pi²/2 = 93.1 dB², three times Rayleigh's 31.0 dB² (the dissertation's Fig. 3.8 fit:
#: 9.99 dB²).  Lower end: RSSI reported in 1 dB steps carries 1/12 = 0.083 dB² of white quantisation
#: noise alone (0.5 dB steps: 0.021 dB²), which lands in rho²; 0.01 dB² means the fit treats the
#: samples as noise-free.
RHO2_MIN_DB2 = 0.01
RHO2_MAX_DB2 = (10.0 / math.log(10.0)) ** 2 * math.pi**2 / 2.0

#: beta below this many median nearest-neighbour spacings of the samples is not resolved by them: most
#: samples have no neighbour within beta, so the empirical correlation (Lemma 1) and the likelihood
#: see the shadowing only as white noise.
BETA_MIN_SPACINGS = 1.0
#: beta above this many sample diameters (bounding-box diagonal) is not resolved either: the
#: shadowing never decorrelates inside the campaign and is confounded with the path-loss trend.
BETA_MAX_DIAMETERS = 1.0

#: severities of a flag, most serious first.
SEVERITIES = ("severe", "warning")


# ----------------------------------------------------------------------------- types
@dataclasses.dataclass(frozen=True)
class FitFlag:
    """One problem of one link's fit.

    Attributes
    ----------
    code: machine-readable kind (see the module's table), e.g. ``"n_pl_unidentified"``.
    parameter: the quantity checked: a :class:`ChannelParams` field (``"n_pl"``, ``"beta_m"``,
        ``"xi2_db"``, ``"rho2_db"``) or ``"n_pl_se"`` (standard error of n̂_PL).
    value: its value, in the parameter's unit (m for beta_m, dB² for xi2_db/rho2_db,
        dimensionless for n_pl and n_pl_se).
    lower, upper: the plausible range it falls outside of, same unit (None: unbounded on that side).
    meaning: one line for a user: what is wrong, what it does to the map, what to do.
    severity: ``"severe"`` (the map's path-loss part is not meaningful) or ``"warning"``.

    Raises
    ------
    ValueError
        ``severity`` not in ``SEVERITIES``.
    """

    code: str
    parameter: str
    value: float
    lower: float | None
    upper: float | None
    meaning: str
    severity: str

    def __post_init__(self) -> None:
        if self.severity not in SEVERITIES:
            raise ValueError(f"severity: expected one of {SEVERITIES}, got {self.severity!r}")

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the fields, by name)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "FitFlag":
        """The flag of :meth:`as_dict` (as read back from a fit JSON; a non-finite value was stored as null)."""
        value = d.get("value")
        return cls(code=str(d["code"]), parameter=str(d["parameter"]),
                   value=math.nan if value is None else float(value),
                   lower=None if d.get("lower") is None else float(d["lower"]),
                   upper=None if d.get("upper") is None else float(d["upper"]),
                   meaning=str(d["meaning"]), severity=str(d["severity"]))

    @property
    def range_text(self) -> str:
        """The plausible range as text, e.g. ``"[1, 6]"``, ``"<= 0.5"``."""
        lo, hi = self.lower, self.upper
        if lo is not None and hi is not None:
            return f"[{lo:.4g}, {hi:.4g}]"
        return f">= {lo:.4g}" if lo is not None else (f"<= {hi:.4g}" if hi is not None else "any")


@dataclasses.dataclass(frozen=True)
class SamplingDesign:
    """What a link's sample positions can resolve (no CNR values needed).

    Attributes
    ----------
    m: number of samples.
    sd_log10_d: population standard deviation of log10 d over the samples, d = ||q - q_b|| clipped
        at D_MIN_M = 1 m as in H_Q (dimensionless).
    d_min_m, d_max_m: smallest and largest (clipped) distance to q_b, m.
    median_spacing_m: median distance from each distinct sample position to its nearest distinct
        neighbour, m (repeated measurements at one position do not count as spacing; 0 with fewer
        than two distinct positions).
    diameter_m: diagonal of the samples' bounding box, m (the extent of Lemma 1's lags).

    Raises
    ------
    TypeError
        :meth:`from_samples` given something other than a LinkSamples (the bare constructor
        does not validate).
    """

    m: int
    sd_log10_d: float
    d_min_m: float
    d_max_m: float
    median_spacing_m: float
    diameter_m: float

    @classmethod
    def from_samples(cls, samples: LinkSamples) -> "SamplingDesign":
        """The design of ``samples`` (a :class:`LinkSamples`)."""
        if not isinstance(samples, LinkSamples):
            raise TypeError(f"samples: expected LinkSamples, got {type(samples).__name__}")
        d = link_distances(samples.q, samples.q_b)
        return cls(m=samples.m, sd_log10_d=float(np.std(np.log10(d))) if d.size else 0.0,
                   d_min_m=float(d.min()) if d.size else math.nan, d_max_m=float(d.max()) if d.size else math.nan,
                   median_spacing_m=_median_spacing(samples.q), diameter_m=bbox_diameter(samples.q) if d.size else 0.0)

    def n_pl_se(self, sigma_db: float) -> float:
        """Standard error of Lemma 1's n̂_PL for residuals of standard deviation ``sigma_db`` (dB), treated as
        independent: sigma / (10 sd(log10 d) sqrt(m)) (dimensionless; inf when every d is the same)."""
        s = float(sigma_db)
        if not (math.isfinite(s) and s >= 0):
            raise ValueError(f"sigma_db: must be a finite standard deviation >= 0 dB, got {sigma_db}")
        den = 10.0 * self.sd_log10_d * math.sqrt(self.m)
        return s / den if den > 0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the fields, by name)."""
        return dataclasses.asdict(self)


def _median_spacing(q: np.ndarray) -> float:
    """Median nearest-neighbour distance among the distinct rows of ``q`` (m); 0 if fewer than two."""
    from scipy.spatial import cKDTree

    u = np.unique(np.asarray(q, dtype=float), axis=0)
    if u.shape[0] < 2:
        return 0.0
    dnn, _ = cKDTree(u).query(u, k=2)
    return float(np.median(dnn[:, 1]))


# ----------------------------------------------------------------------------- the checks
def fit_diagnostics(samples: LinkSamples, params: ChannelParams,
                    design: SamplingDesign | None = None) -> list[FitFlag]:
    """The flags of one link's fit: every parameter outside its plausible range, and a path loss the
    samples do not identify (empty list: nothing found).

    Parameters
    ----------
    samples : LinkSamples
        The samples the fit was made on (positions in m, CNR in dB).
    params : ChannelParams
        The fitted parameters of (2.1) (n_pl dimensionless, beta_m in m, xi2_db and rho2_db in dB²).
    design : SamplingDesign, optional
        ``SamplingDesign.from_samples(samples)``, if the caller already has it (several fits of one link).

    Returns
    -------
    list of FitFlag
        In the order of the module's table (n_PL, its standard error, beta, xi², rho²).  The standard error
        uses sigma² = xi² + rho² (the fit's total fading variance chi²).

    Raises
    ------
    TypeError
        ``params`` not a ChannelParams, or (without ``design``) ``samples`` not a LinkSamples.
    """
    if not isinstance(params, ChannelParams):
        raise TypeError(f"params: expected ChannelParams, got {type(params).__name__}")
    if design is None:
        design = SamplingDesign.from_samples(samples)
    name = samples.name or "link"
    flags: list[FitFlag] = []
    n = float(params.n_pl)
    if n < N_PL_MIN:
        flags.append(FitFlag(
            "n_pl_below_range", "n_pl", n, N_PL_MIN, N_PL_MAX,
            f"{name}: n_PL = {n:.3g} decays slower than any measured link (physical range [{N_PL_MIN:g}, "
            f"{N_PL_MAX:g}], free space 2): the path-loss part of the map is not meaningful away from the samples; "
            "check the transmitter position q_b and the position units, or sample over a wider range of distances",
            "severe"))
    elif n > N_PL_MAX:
        flags.append(FitFlag(
            "n_pl_above_range", "n_pl", n, N_PL_MIN, N_PL_MAX,
            f"{name}: n_PL = {n:.3g} decays faster than any measured link (physical range [{N_PL_MIN:g}, "
            f"{N_PL_MAX:g}]): the path-loss part of the map is not meaningful away from the samples; check q_b and "
            "the position units, or sample over a wider range of distances", "severe"))
    sigma = math.sqrt(max(float(params.xi2_db) + float(params.rho2_db), 0.0))
    se = design.n_pl_se(sigma)
    if not se <= N_PL_SE_MAX:
        ratio = design.d_max_m / design.d_min_m if design.d_min_m > 0 else math.inf
        flags.append(FitFlag(
            "n_pl_unidentified", "n_pl_se", se, 0.0, N_PL_SE_MAX,
            f"{name}: the samples span too few distances to identify n_PL (sd(log10 d) = {design.sd_log10_d:.3g}, "
            f"d from {design.d_min_m:.3g} to {design.d_max_m:.3g} m, ratio {ratio:.3g}): its standard error is "
            f"at least {se:.3g} > {N_PL_SE_MAX:g}, so the map's path loss away from the samples is a guess; sample "
            "nearer to and farther from the transmitter", "severe"))
    beta = float(params.beta_m)
    lo_b = BETA_MIN_SPACINGS * design.median_spacing_m
    hi_b = BETA_MAX_DIAMETERS * design.diameter_m
    if beta < lo_b:
        flags.append(FitFlag(
            "beta_below_spacing", "beta_m", beta, lo_b, hi_b,
            f"{name}: beta = {beta:.3g} m is below the median spacing of the samples ({lo_b:.3g} m), so the fit "
            "cannot resolve it: the map's shadowing part only acts right at the samples and the map is the path "
            "loss elsewhere; sample more densely to measure the decorrelation", "warning"))
    elif beta > hi_b:
        flags.append(FitFlag(
            "beta_above_extent", "beta_m", beta, lo_b, hi_b,
            f"{name}: beta = {beta:.3g} m exceeds the samples' extent ({hi_b:.3g} m): the shadowing never "
            "decorrelates inside the campaign and is confounded with the path-loss trend (n_PL and xi² trade off); "
            "do not trust the map beyond the sampled area", "warning"))
    for par, value, lo, hi, what in (
        ("xi2_db", float(params.xi2_db), XI2_MIN_DB2, XI2_MAX_DB2, "xi²"),
        ("rho2_db", float(params.rho2_db), RHO2_MIN_DB2, RHO2_MAX_DB2, "rho²"),
    ):
        short = par.split("_")[0]
        if value < lo:
            meaning = (f"{name}: {what} = {value:.3g} dB² (< {lo:g}): the fit found no shadowing, so the map's "
                       "shadowing part is zero and the map is the path loss; check beta and the sampling density"
                       if par == "xi2_db" else
                       f"{name}: {what} = {value:.3g} dB² (< {lo:g}): the fit treats the samples as noise-free, so "
                       "the map interpolates them exactly and its variance (2.3) near them is overconfident")
            flags.append(FitFlag(f"{short}_below_range", par, value, lo, hi, meaning, "warning"))
        elif value > hi:
            meaning = (f"{name}: {what} = {value:.3g} dB² (std {math.sqrt(value):.3g} dB) exceeds measured shadowing "
                       f"(std <= {math.sqrt(hi):.3g} dB): usually a fit that ran to a large beta; the map's "
                       "shadowing part and variance are not reliable"
                       if par == "xi2_db" else
                       f"{name}: {what} = {value:.3g} dB² exceeds the most severe multipath fading ({hi:.3g} dB²): "
                       "the multipath term absorbs something else (unmodelled path loss, outliers, several "
                       "transmitters); the map's variance is not reliable")
            flags.append(FitFlag(f"{short}_above_range", par, value, lo, hi, meaning, "warning"))
    return flags


def flags_from_json(items: Sequence[Mapping[str, Any]] | None) -> tuple[FitFlag, ...] | None:
    """The flags stored in a fit JSON (``entry[method]["fit_flags"]``); None when the entry has none
    (an artifact written before the checks existed: not checked, which is not the same as no flags)."""
    if items is None:
        return None
    return tuple(FitFlag.from_dict(d) for d in items)


def flag_rows(items: Sequence[Mapping[str, Any]] | None) -> list[list[Any]]:
    """Report-table rows [severity, code, value, plausible range, meaning] of stored flags (as in a fit JSON):
    one per flag, or a single row saying "no flags" (empty list) or "not checked" (None)."""
    flags = flags_from_json(items)
    if not flags:
        return [["", "not checked" if flags is None else "no flags", "", "", ""]]
    return [[f.severity, f.code, round(f.value, 4), f.range_text, f.meaning] for f in flags]


def trust_label(flags: Sequence[FitFlag] | None) -> str:
    """One word on a map's fit for a plan: ``"ok"``, ``"flagged: <codes>"`` or ``"not checked"`` (None)."""
    if flags is None:
        return "not checked"
    codes = list(dict.fromkeys(f.code for f in flags))
    return f"flagged: {', '.join(codes)}" if codes else "ok"
