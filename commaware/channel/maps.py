"""The one channel-map type the planners read: a predicted CNR map of one link, in 1/W.

A map is the output of the prediction framework of 2.1 (Lemma 2) on a regular grid: the
predicted mean CNR Ῡ_dB(q) and its variance σ²_dB(q) at every cell, the fitted parameters of
the link (Lemma 1 / likelihood), and the transmitter position q_b. The planners of chapters
3–6 all take E{1/Υ} (2.13) in W, i.e. a CNR Υ in 1/W (channel gain over noise power in W).

Units trap: a campaign's CNR is ``rssi_dbm − tx_power_dbm − noise_dbm`` (section 2.2 of
data/README.md), a gain over a noise power in **mW**, i.e. a CNR in 1/mW. In 1/W it is
30 dB larger (Υ_W = 1000 Υ_mW, so E{1/Υ} in W is 1/1000 of the per-mW value). A
:class:`ChannelMap` is built with the unit of its input (``unit="1/mW"`` or ``"1/W"``) and
converts **once**, at construction; afterwards ``mean_db`` and ``params.alpha_db`` are always
in dB re 1/W (``unit`` is always ``"1/W"``; ``source_unit`` records what came in).

Loaders: :func:`load_map` reads the channel stage's artifacts
(``results/channel/fit/<c>.json``, ``results/channel/predict/<c>.npz`` and the campaign
metadata ``results/channel/campaigns/<c>.yaml``); :func:`predict_map` builds a map from
samples and fitted parameters in a notebook.  Either way the map carries the sanity checks of
its fit (``fit_flags``, :mod:`.diagnostics`), which every plan on it copies.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np

from .diagnostics import FitFlag, fit_diagnostics, flags_from_json, trust_label
from .types import ChannelError, ChannelParams, LinkSamples

__all__ = ["ChannelMap", "MW_TO_W_DB", "UNITS", "load_map", "predict_map", "cnr_offset_db"]

#: dB to add to a CNR in 1/mW to get it in 1/W (Υ_W = 1000 Υ_mW).
MW_TO_W_DB = 30.0
#: The accepted CNR units and their offset to 1/W, dB.
UNITS = {"1/W": 0.0, "1/mW": MW_TO_W_DB}

_A = math.log(10.0) / 10.0


def cnr_offset_db(unit: str) -> float:
    """dB to add to a CNR given in ``unit`` ("1/mW" or "1/W") to express it in 1/W.

    Parameters
    ----------
    unit : str
        "1/mW" or "1/W" (the keys of ``UNITS``).

    Returns
    -------
    float
        The offset, dB: ``MW_TO_W_DB`` = 30 dB for "1/mW" (Υ_W = 1000 Υ_mW), 0 for "1/W".

    Raises
    ------
    ChannelError
        (a ValueError) ``unit`` not a key of ``UNITS``.
    """
    if unit not in UNITS:
        raise ChannelError(f"unit: the CNR unit must be one of {sorted(UNITS)}, got {unit!r}")
    return UNITS[unit]


@dataclasses.dataclass(frozen=True)
class ChannelMap:
    """Predicted CNR of one link on a regular grid, in dB re 1/W (Lemma 2, (2.2)–(2.3)).

    Attributes
    ----------
    x_m: (nx,) and y_m: (ny,) grid axes, m (regular, increasing).
    mean_db: (ny, nx) predicted mean CNR Ῡ_dB, dB re 1/W.
    var_db: (ny, nx) prediction variance σ²_dB, dB² (>= 0).
    tx_m: (2,) transmitter (remote station) position q_b, m.
    params: fitted channel parameters, ``alpha_db`` in dB re 1/W.
    campaign, tx_id, predictor: where the map comes from (used in messages).
    source_unit: the unit the input CNR was given in ("1/mW" or "1/W").
    tx_power_dbm: transmit power of the measured transmitter (metadata), dBm; None if unknown.
    fit_flags: the sanity checks of the fit ``params`` come from (:func:`.diagnostics.fit_diagnostics`),
        a tuple of :class:`FitFlag` (empty: none found); None: not checked (a map built from bare arrays,
        or a fit artifact written before the checks existed).
    fit_method: the estimator ``params`` come from ("lemma1", "ml", "fast"; "" if unknown).

    Raises
    ------
    ChannelError
        (a ValueError) at construction, naming the map: an axis with fewer than 2 finite, strictly
        increasing coordinates; ``mean_db``/``var_db`` not both (ny, nx); non-finite values; a
        variance below -1e-9 dB² (smaller negatives are clipped to 0); ``tx_m`` not a finite 2-D
        position; ``source_unit`` not in ``UNITS``; ``fit_flags`` holding a non-FitFlag.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    mean_db: np.ndarray
    var_db: np.ndarray
    tx_m: np.ndarray
    params: ChannelParams
    campaign: str = ""
    tx_id: str = ""
    predictor: str = "prob_plsh"
    source_unit: str = "1/W"
    tx_power_dbm: float | None = None
    fit_flags: tuple[FitFlag, ...] | None = None
    fit_method: str = ""

    unit = "1/W"

    def __post_init__(self) -> None:
        x = np.array(self.x_m, dtype=float).reshape(-1)  # copies: the map freezes its own arrays
        y = np.array(self.y_m, dtype=float).reshape(-1)
        for nm, a in (("x_m", x), ("y_m", y)):
            if a.size < 2 or not np.all(np.isfinite(a)) or not np.all(np.diff(a) > 0):
                raise ChannelError(f"{self.label}: {nm} must be >= 2 finite, strictly increasing coordinates")
        mean = np.array(self.mean_db, dtype=float)
        var = np.array(self.var_db, dtype=float)
        if mean.shape != (y.size, x.size) or var.shape != mean.shape:
            raise ChannelError(f"{self.label}: mean_db {mean.shape} and var_db {var.shape} must both be "
                               f"(ny, nx) = {(y.size, x.size)}")
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var))):
            raise ChannelError(f"{self.label}: the map has non-finite mean or variance values")
        if var.min() < -1e-9:
            raise ChannelError(f"{self.label}: prediction variances must be >= 0, min {var.min():g}")
        tx = np.array(self.tx_m, dtype=float).reshape(-1)[:2]
        if tx.size != 2 or not np.all(np.isfinite(tx)):
            raise ChannelError(f"{self.label}: tx_m must be a finite 2-D position")
        cnr_offset_db(self.source_unit)
        if self.fit_flags is not None:
            flags = tuple(self.fit_flags)
            bad = [type(f).__name__ for f in flags if not isinstance(f, FitFlag)]
            if bad:
                raise ChannelError(f"{self.label}: fit_flags must be FitFlag objects, got {', '.join(bad)}")
            object.__setattr__(self, "fit_flags", flags)
        for nm, v in (("x_m", x), ("y_m", y), ("mean_db", mean), ("var_db", np.clip(var, 0.0, None)), ("tx_m", tx)):
            v.setflags(write=False)
            object.__setattr__(self, nm, v)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_db(cls, x_m, y_m, mean_db, var_db, tx_m, params: ChannelParams, *, unit: str,
                **meta: Any) -> "ChannelMap":
        """A map from a CNR mean (dB) in ``unit`` and its variance, converted to 1/W here, once.

        Parameters
        ----------
        x_m, y_m : array_like, shapes (nx,), (ny,)
            Grid axes, m (>= 2 finite, strictly increasing coordinates each).
        mean_db : array_like, shape (ny, nx)
            Predicted mean CNR Ῡ_dB (Lemma 2, (2.2)), dB re ``unit``.
        var_db : array_like, shape (ny, nx)
            Prediction variance σ²_dB ((2.3)), dB² (>= 0).
        tx_m : array_like, shape (2,) or (3,)
            Transmitter position q_b, m (the first two coordinates are kept).
        params : ChannelParams
            Fitted parameters of the link, ``alpha_db`` in dB re ``unit``.
        unit : {"1/mW", "1/W"}
            Unit of ``mean_db`` and ``params.alpha_db`` ("1/mW": a campaign's
            rssi − tx_power − noise); "1/mW" adds ``MW_TO_W_DB`` = 30 dB.
        **meta
            Other :class:`ChannelMap` fields (campaign, tx_id, predictor, tx_power_dbm,
            fit_flags, fit_method).

        Returns
        -------
        ChannelMap
            The map in dB re 1/W, ``source_unit`` = ``unit``.

        Raises
        ------
        ChannelError
            (a ValueError) ``unit`` not in ``UNITS``, or any check of :class:`ChannelMap`.
        """
        off = cnr_offset_db(unit)
        p = dataclasses.replace(params, alpha_db=float(params.alpha_db) + off)
        return cls(x_m, y_m, np.asarray(mean_db, dtype=float) + off, var_db, tx_m, p, source_unit=unit, **meta)

    def shifted(self, offset_db: float, note: str = "") -> "ChannelMap":
        """The same map with every CNR raised by ``offset_db`` (e.g. a corrected noise floor).

        Parameters
        ----------
        offset_db : float
            Added to ``mean_db`` and ``params.alpha_db``, dB.
        note : str, optional
            Unused (kept for callers that describe the shift).

        Returns
        -------
        ChannelMap
            A new map; the variance, grid and metadata are unchanged.

        Raises
        ------
        ChannelError
            (a ValueError) the shifted mean is not finite (the :class:`ChannelMap` checks).
        TypeError, ValueError
            ``offset_db`` not convertible to float.
        """
        p = dataclasses.replace(self.params, alpha_db=self.params.alpha_db + float(offset_db))
        return dataclasses.replace(self, mean_db=self.mean_db + float(offset_db), params=p)

    # ------------------------------------------------------------------ geometry
    @property
    def label(self) -> str:
        return f"map {self.campaign or '?'}/{self.tx_id or '?'}"

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx)."""
        return self.mean_db.shape

    @property
    def step_m(self) -> float:
        """Grid step (the larger of dx, dy), m."""
        return float(max(self.x_m[1] - self.x_m[0], self.y_m[1] - self.y_m[0]))

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max), m."""
        return (float(self.x_m[0]), float(self.x_m[-1]), float(self.y_m[0]), float(self.y_m[-1]))

    @property
    def points(self) -> np.ndarray:
        """(ny*nx, 2) cell positions in C order of the (ny, nx) arrays."""
        X, Y = np.meshgrid(self.x_m, self.y_m)
        return np.column_stack([X.ravel(), Y.ravel()])

    def contains(self, points, tol_m: float = 1e-9) -> np.ndarray:
        """Whether each point lies inside the map's extent.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
            Positions (x, y), m.
        tol_m : float, default 1e-9
            Tolerance on the extent's edges, m.

        Returns
        -------
        numpy.ndarray of bool, shape (n,)
            True where x_min - tol <= x <= x_max + tol and likewise for y (NaN: False).

        Raises
        ------
        ValueError
            ``points`` not convertible to a float array; IndexError if it has fewer than two columns.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        x0, x1, y0, y1 = self.extent_m
        return ((p[:, 0] >= x0 - tol_m) & (p[:, 0] <= x1 + tol_m) & (p[:, 1] >= y0 - tol_m)
                & (p[:, 1] <= y1 + tol_m))

    def check_inside(self, points, what: str = "point") -> np.ndarray:
        """``points`` as an (n, 2) array, checked to lie inside the map's extent.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
            Positions (x, y), m.
        what : str, default "point"
            Name used in error messages.

        Returns
        -------
        numpy.ndarray, shape (n, 2)
            The points as floats, m.

        Raises
        ------
        ChannelError
            (a ValueError) naming ``what``: not finite (x, y) positions, or the first point
            outside the extent (tolerance 1e-9 m), with the extent in the message.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
            raise ChannelError(f"{what}: expected finite (x, y) positions in m, got {np.asarray(points).tolist()}")
        bad = np.flatnonzero(~self.contains(p))
        if bad.size:
            x0, x1, y0, y1 = self.extent_m
            raise ChannelError(f"{what} {int(bad[0])} at {p[bad[0]].tolist()} m is outside the extent of "
                               f"{self.label}: x in [{x0:g}, {x1:g}], y in [{y0:g}, {y1:g}] m")
        return p

    # ------------------------------------------------------------------ values
    def _bilinear(self, arr: np.ndarray, p: np.ndarray) -> np.ndarray:
        x, y = self.x_m, self.y_m
        ix = np.clip(np.searchsorted(x, p[:, 0], side="right") - 1, 0, x.size - 2)
        iy = np.clip(np.searchsorted(y, p[:, 1], side="right") - 1, 0, y.size - 2)
        tx = np.clip((p[:, 0] - x[ix]) / (x[ix + 1] - x[ix]), 0.0, 1.0)
        ty = np.clip((p[:, 1] - y[iy]) / (y[iy + 1] - y[iy]), 0.0, 1.0)
        return ((1 - tx) * (1 - ty) * arr[iy, ix] + tx * (1 - ty) * arr[iy, ix + 1]
                + (1 - tx) * ty * arr[iy + 1, ix] + tx * ty * arr[iy + 1, ix + 1])

    def sample(self, points, what: str = "point") -> tuple[np.ndarray, np.ndarray]:
        """Predicted mean and variance at ``points``, bilinear in the grid cells.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
            Positions (x, y), m, inside the extent.
        what : str, default "point"
            Name used in error messages.

        Returns
        -------
        mean_db : numpy.ndarray, shape (n,)
            Ῡ_dB (2.2), dB re 1/W.
        var_db : numpy.ndarray, shape (n,)
            σ²_dB (2.3), dB².

        Raises
        ------
        ChannelError
            (a ValueError) as :meth:`check_inside`: non-finite positions or a point outside the extent.
        """
        p = self.check_inside(points, what)
        return self._bilinear(self.mean_db, p), self._bilinear(self.var_db, p)

    def einv_w(self, points, what: str = "point") -> np.ndarray:
        """E{1/Υ} (2.13) at ``points``: exp(a²σ²_dB/2 − a Ῡ_dB), a = ln10/10, Υ in 1/W.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
            Positions (x, y), m, inside the extent.
        what : str, default "point"
            Name used in error messages.

        Returns
        -------
        numpy.ndarray, shape (n,)
            Expected inverse CNR, W (from the bilinear :meth:`sample`).

        Raises
        ------
        ChannelError
            (a ValueError) as :meth:`check_inside`: non-finite positions or a point outside the extent.
        """
        mean, var = self.sample(points, what)
        return np.exp(0.5 * _A**2 * var - _A * mean)

    @property
    def einv_grid_w(self) -> np.ndarray:
        """E{1/Υ} (2.13) at every cell (ny, nx), W."""
        return np.exp(0.5 * _A**2 * self.var_db - _A * self.mean_db)

    def pathloss_db(self, points) -> np.ndarray:
        """Path-loss-only CNR α_dB − 10 n_PL log10‖q − q_b‖ (2.1) at ``points``.

        Parameters
        ----------
        points : array_like, shape (n, 2) or (2,)
            Positions (x, y), m (not checked against the extent); distances below 1 mm are
            taken as 1 mm.

        Returns
        -------
        numpy.ndarray, shape (n,)
            CNR, dB re 1/W.

        Raises
        ------
        ValueError
            ``points`` not convertible to a float array of (x, y) rows (numpy's broadcasting error).
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        d = np.maximum(np.linalg.norm(p - self.tx_m, axis=1), 1e-3)
        return self.params.alpha_db - 10.0 * self.params.n_pl * np.log10(d)

    @property
    def trust(self) -> str:
        """``"ok"``, ``"flagged: <codes>"`` or ``"not checked"``: whether the fit behind the map passed its checks."""
        return trust_label(self.fit_flags)

    def fit_checks(self) -> dict[str, Any]:
        """A JSON-ready account of the map's fit checks.

        Returns
        -------
        dict
            ``campaign``, ``tx_id``, ``fit_method``, ``trust`` (:attr:`trust`) and ``fit_flags``
            (a list of :meth:`FitFlag.as_dict`, or None if not checked).

        Raises
        ------
        None
            Reads fields validated at construction.
        """
        return {"campaign": self.campaign, "tx_id": self.tx_id, "fit_method": self.fit_method, "trust": self.trust,
                "fit_flags": None if self.fit_flags is None else [f.as_dict() for f in self.fit_flags]}

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary of the map.

        Returns
        -------
        dict
            ``campaign``, ``tx_id``, ``predictor``, ``unit`` ("1/W"), ``source_unit``,
            ``extent_m`` (m), ``shape`` (ny, nx), ``step_m`` (m), ``tx_m`` (m), ``params_per_w``
            (:meth:`ChannelParams.as_dict`, α in dB re 1/W), ``tx_power_dbm`` (dBm or None),
            ``fit_method``.

        Raises
        ------
        None
            Reads fields validated at construction.
        """
        return {"campaign": self.campaign, "tx_id": self.tx_id, "predictor": self.predictor,
                "unit": self.unit, "source_unit": self.source_unit, "extent_m": list(self.extent_m),
                "shape": list(self.shape), "step_m": self.step_m, "tx_m": self.tx_m.tolist(),
                "params_per_w": self.params.as_dict(), "tx_power_dbm": self.tx_power_dbm,
                "fit_method": self.fit_method}


# ---------------------------------------------------------------------------- loaders
def _fit_params(fit: Mapping[str, Any], tx_id: str, source: str,
                method: str = "auto") -> tuple[ChannelParams, str, tuple[FitFlag, ...] | None]:
    """(params, the method they come from, its fit flags or None) of link ``tx_id`` of a fit JSON."""
    if method not in ("auto", "ml", "lemma1"):
        raise ChannelError(f"{source}: fit method must be 'auto', 'ml' or 'lemma1', got {method!r}")
    links = fit.get("links", {})
    if tx_id not in links:
        raise ChannelError(f"{source}: tx_id {tx_id!r} is not a link of the campaign (known: {', '.join(sorted(links))})")
    entry = links[tx_id]
    if method == "auto":
        method = "ml" if entry.get("ml", {}).get("ok") else "lemma1"
    if not entry.get(method, {}).get("ok"):
        raise ChannelError(f"{source}: link {tx_id!r} has no successful {method} fit")
    return ChannelParams(**entry[method]["params"]), method, flags_from_json(entry[method].get("fit_flags"))


def load_map(fit_json, predict_npz, meta_yaml, tx_id: str, predictor: str = "prob_plsh", *,
             tx_power_dbm: float | None = None, noise_dbm: float | None = None,
             fit_method: str = "auto") -> ChannelMap:
    """The map of link ``tx_id`` from the channel stage's artifacts, in 1/W.

    Parameters
    ----------
    fit_json : path-like
        ``results/channel/fit/<c>.json`` (the likelihood fit, Lemma 1 if it failed).
    predict_npz : path-like
        ``results/channel/predict/<c>.npz`` (keys ``<tx>__x_m``, ``<tx>__y_m``,
        ``<tx>__<predictor>__mean_db``/``__var_db``, CNR in dB re 1/mW).
    meta_yaml : path-like
        The campaign metadata (transmitter position m, tx power dBm, noise dBm).
    tx_id : str
        The link (transmitter id of the metadata).
    predictor : str, default "prob_plsh"
        Which predicted map of the npz to read (Lemma 2, (3.7)-(3.8), by default).
    tx_power_dbm, noise_dbm : float, optional
        Replace the metadata's transmit power / noise floor, dBm, when the campaign's were
        unknown; the CNR moves by the differences (metadata − given), dB.
    fit_method : {"auto", "ml", "lemma1"}, default "auto"
        Which fit gives ``params``: "auto" the likelihood fit if it succeeded, else Lemma 1.
        The map carries that fit's ``fit_flags`` (None if the artifact has none: not checked).

    Returns
    -------
    ChannelMap
        In dB re 1/W (``source_unit`` "1/mW"), ``tx_power_dbm`` from the metadata unless given.

    Raises
    ------
    ChannelError
        (a ValueError) naming the campaign: ``tx_id`` not in the metadata or not a link of the
        fit; ``fit_method`` unknown; no successful fit of that method; no ``predictor`` map of
        ``tx_id`` in the npz (the message lists those present); the :class:`ChannelMap` checks.
    CampaignError
        (a ChannelError) the metadata YAML missing, unreadable or invalid (:func:`read_meta`).
    OSError, json.JSONDecodeError
        ``fit_json`` or ``predict_npz`` missing or unreadable (not wrapped).
    """
    from .. import io
    from .table import read_meta

    meta = read_meta(meta_yaml)
    name = meta.name
    if tx_id not in meta.tx:
        raise ChannelError(f"campaign {name}: tx_id {tx_id!r} is not in its metadata (known: {', '.join(sorted(meta.tx))})")
    params, method, flags = _fit_params(io.read_json(fit_json), tx_id, f"campaign {name}", fit_method)
    with np.load(predict_npz) as z:
        key = f"{tx_id}__{predictor}__mean_db"
        if key not in z.files:
            have = sorted({k.split("__")[1] for k in z.files if k.count("__") == 2})
            raise ChannelError(f"campaign {name}: no {predictor!r} map of {tx_id!r} in {predict_npz} "
                               f"(predictors there: {', '.join(have) or 'none'})")
        x, y = z[f"{tx_id}__x_m"], z[f"{tx_id}__y_m"]
        mean, var = z[key], z[f"{tx_id}__{predictor}__var_db"]
    shift = 0.0
    if tx_power_dbm is not None:
        shift += float(meta.tx_power_dbm) - float(tx_power_dbm)
    if noise_dbm is not None:
        shift += float(meta.noise_dbm) - float(noise_dbm)
    m = ChannelMap.from_db(x, y, mean, var, meta.tx[tx_id][:2], params, unit="1/mW", campaign=name,
                           tx_id=tx_id, predictor=predictor,
                           tx_power_dbm=float(meta.tx_power_dbm if tx_power_dbm is None else tx_power_dbm),
                           fit_flags=flags, fit_method=method)
    return m.shifted(shift) if shift else m


def predict_map(samples: LinkSamples, params: ChannelParams, extent_m, step_m: float, *, unit: str = "1/mW",
                predictor: str = "prob_plsh", campaign: str = "", tx_id: str = "",
                tx_power_dbm: float | None = None) -> ChannelMap:
    """Predict a link's map with Lemma 2 (:class:`ChannelPredictor`, (2.2)-(2.3)) on a regular grid.

    Parameters
    ----------
    samples : LinkSamples
        The link's measurements (positions m, CNR dB re ``unit``), m >= 1.
    params : ChannelParams
        Fitted channel parameters of (2.1) in ``unit`` (e.g. from :func:`fit_ml`).
    extent_m : sequence of 4 floats
        (x_min, x_max, y_min, y_max) of the grid, m.
    step_m : float
        Grid step, m (> 0); see :func:`make_grid`.
    unit : {"1/mW", "1/W"}, default "1/mW"
        Unit of ``samples`` and ``params`` (a campaign's CNR is in 1/mW); converted to 1/W.
    predictor : str, default "prob_plsh"
        One of ``ALL_PREDICTORS`` (:meth:`ChannelPredictor.predict`).
    campaign, tx_id : str, optional
        Labels of the map (``tx_id`` defaults to ``samples.name``).
    tx_power_dbm : float, optional
        Transmit power of the measured transmitter, dBm (None: unknown).

    Returns
    -------
    ChannelMap
        In dB re 1/W; ``fit_flags`` are :func:`.diagnostics.fit_diagnostics` of ``samples``
        and ``params``.

    Raises
    ------
    ValueError
        ``step_m`` not positive or an extent with max < min (:func:`make_grid`); ``predictor``
        unknown; ``extent_m`` without 4 numbers (unpacking).
    TypeError
        ``samples`` not a LinkSamples or ``params`` not a ChannelParams.
    ChannelError
        (a ValueError) invalid ``params``, Φ not positive definite, ``unit`` unknown, or a
        :class:`ChannelMap` check (e.g. a one-cell axis: the grid needs >= 2 points per axis).
    """
    from .predict import ChannelPredictor
    from .simulate import make_grid

    x0, x1, y0, y1 = (float(v) for v in extent_m)
    grid = make_grid(x0, x1, y0, y1, float(step_m))
    pred = ChannelPredictor.from_samples(samples, params).predict(grid.points, predictor)
    return ChannelMap.from_db(grid.x_m, grid.y_m, pred.mean_db.reshape(grid.shape), pred.var_db.reshape(grid.shape),
                              samples.q_b[:2], params, unit=unit, campaign=campaign, tx_id=tx_id or samples.name,
                              predictor=predictor, tx_power_dbm=tx_power_dbm,
                              fit_flags=tuple(fit_diagnostics(samples, params)))
