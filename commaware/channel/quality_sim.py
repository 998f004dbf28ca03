"""Prediction quality on simulated campaigns of the model (2.1): each fitted parameter set (Lemma 1,
the likelihood fit, the fast fit, or the true parameters) × each predictor of 3.1 against the true
simulated field at every unsampled grid point (truth ``total_db``, with multipath: the interval
(2.3) is for a new measurement).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from .types import ChannelParams, LinkSamples
from .comparison import GSTOOLS_METHOD
from .metrics import FIT_FAILURES, interval_metrics
from .splits import as_generator

__all__ = ['simulated_quality', 'simulated_campaign_quality', 'SIMULATED_CASES', 'run_simulated']


def simulated_quality(
    field,
    samples: LinkSamples,
    sample_idx,
    fits: Mapping,
    z: float = 1.96,
    gstools: bool = False,
) -> pd.DataFrame:
    """Each fitter × predictor against the true simulated field at all unsampled points.

    Parameters
    ----------
    field: a ``SimulatedField`` (``grid.points`` (n, 2) in the order of
        ``total_db.ravel()``).
    samples: the a priori samples drawn from ``field`` (``sample_field``).
    sample_idx: their flat grid indices (excluded from the evaluation).
    fits: name -> ``ChannelFit`` (or plain ``ChannelParams``, e.g. the true parameters
        as an oracle reference).
    gstools: also add a ``gstools/uk`` row (universal kriging on the same samples).

    Returns
    -------
    One row per (fit, predictor): fitter, predictor, method ("<fitter>/<predictor>"),
    rmse_db, mae_db, bias_db, coverage95, mean_sd_db, n, the parameters used, and the
    prediction wall time; the gstools row also the budget its variogram fit needed
    (``gstools_max_eval``, 0: gstools' default; :func:`.kriging_baseline.gstools_kriging_refit`).
    Truth is ``total_db`` (with multipath): the interval (2.3)
    is for a new measurement.
    """
    from .predict import ALL_PREDICTORS as PREDICTORS
    from .predict import ChannelPredictor

    if not fits:
        raise ValueError("fits: no fitted parameters given")
    points = np.asarray(field.grid.points, dtype=float)
    truth_all = np.asarray(field.total_db, dtype=float).reshape(-1)
    if points.shape[0] != truth_all.shape[0]:
        raise ValueError(f"field: {points.shape[0]} grid points but {truth_all.shape[0]} field values")
    sample_idx = np.asarray(sample_idx, dtype=np.int64).reshape(-1)
    if sample_idx.shape[0] != samples.m:
        raise ValueError(f"sample_idx has {sample_idx.shape[0]} entries but samples has {samples.m}")
    if sample_idx.size and (sample_idx.min() < 0 or sample_idx.max() >= truth_all.shape[0]):
        raise ValueError("sample_idx: index outside the grid")
    mask = np.ones(truth_all.shape[0], dtype=bool)
    mask[sample_idx] = False
    if not mask.any():
        raise ValueError("sample_idx: every grid point is sampled, nothing left to evaluate")
    pts, truth = points[mask], truth_all[mask]
    rows = []
    for name, fit in fits.items():
        params = fit if isinstance(fit, ChannelParams) else fit.params
        pred_obj = ChannelPredictor.from_samples(samples, params)
        for predictor in PREDICTORS:
            t0 = time.perf_counter()
            p = pred_obj.predict(pts, predictor)
            dt = time.perf_counter() - t0
            met = interval_metrics(p.mean_db, p.var_db, truth, z)
            rows.append(
                {
                    "fitter": name,
                    "predictor": predictor,
                    "method": f"{name}/{predictor}",
                    **met,
                    **params.as_dict(),
                    "predict_s": dt,
                }
            )
    if gstools:
        from .kriging_baseline import gstools_kriging_refit

        # the comparison's comparator: a variogram fit stopped at gstools' own budget is fitted again
        mean, var, fit_s, pred_s, max_eval = gstools_kriging_refit(samples, pts)
        rows.append(
            {
                "fitter": "gstools",
                "predictor": "uk",
                "method": GSTOOLS_METHOD,
                **interval_metrics(mean, var, truth, z),
                "fit_s": fit_s,
                "predict_s": pred_s,
                "gstools_max_eval": 0 if max_eval is None else max_eval,
            }
        )
    return pd.DataFrame(rows)


def simulated_campaign_quality(
    params: ChannelParams,
    grid,
    q_b,
    fraction: float,
    rng,
    multipath: str = "rician",
    k_ric: float | None = None,
    gstools: bool = True,
) -> pd.DataFrame:
    """Simulate one channel draw, sample a ``fraction`` of it, fit, score against the truth.

    Fitters: the true parameters ("true", an oracle), Lemma 1 ("lemma1", left out with
    its error in ``fit_errors`` if it fails), the likelihood fit ("ml") and ``fit_fast``
    ("fast"); then
    `simulated_quality` (with gstools if asked). Adds columns ``fit_s`` for the fitters
    and ``m`` (number of samples).
    """
    from . import fit as _fit
    from .simulate import sample_field, simulate_channel

    g = as_generator(rng)
    field = simulate_channel(params, grid, q_b, g, multipath=multipath, k_ric=k_ric)
    samples, idx = sample_field(field, fraction, g)
    fits: dict = {"true": params}
    fit_s: dict = {"true": 0.0}
    errors = []
    for name, fn in (("lemma1", _fit.fit_lemma1), ("ml", _fit.fit_ml), ("fast", _fit.fit_fast)):
        t0 = time.perf_counter()
        try:
            fits[name] = fn(samples)
            fit_s[name] = time.perf_counter() - t0
        except FIT_FAILURES as exc:
            errors.append(f"{name}: {type(exc).__name__}: {exc}")
    df = simulated_quality(field, samples, idx, fits, gstools=gstools)
    mask = df["fitter"].isin(list(fit_s))
    df.loc[mask, "fit_s"] = df.loc[mask, "fitter"].map(fit_s)
    df["m"] = samples.m
    df["fit_errors"] = "; ".join(errors)
    return df


#: simulated campaigns of the dissertation (Fig. 3.5: n_PL = 2, xi = 10 dB, beta = 10 m, K_ric = 5;
#: sec. 5.3: n_PL = 4.4, xi = 2.6 dB, beta = 22.6 m, K_ric = 3.9, 5 % a priori samples).
#: alpha_db only shifts the map and does not affect any error; 40 dB is arbitrary.
SIMULATED_CASES = {
    "fig3.5": dict(n_pl=2.0, xi_db=10.0, beta_m=10.0, k_ric=5.0),
    "sec5.3": dict(n_pl=4.4, xi_db=2.6, beta_m=22.6, k_ric=3.9),
}


def run_simulated(
    n_draws: int = 3,
    fractions: Sequence[float] = (0.05, 0.10),
    side_m: float = 50.0,
    step_m: float = 1.0,
    seed: int = 0,
) -> pd.DataFrame:
    """`simulated_campaign_quality` for SIMULATED_CASES × fractions × draws (seed [seed, case, f, draw]).

    Workspace: a side_m × side_m square grid of step_m, transmitter 5 m outside the middle
    of its left edge; multipath Rician with the case's K (rho² = its dB variance).
    """
    from .simulate import make_grid, rician_db_moments

    grid = make_grid(0.0, side_m, 0.0, side_m, step_m)
    q_b = np.array([-5.0, side_m / 2])
    frames = []
    for ci, (case, c) in enumerate(SIMULATED_CASES.items()):
        params = ChannelParams(40.0, c["n_pl"], c["xi_db"] ** 2, c["beta_m"], rician_db_moments(c["k_ric"])[1])
        for fi, f in enumerate(fractions):
            for draw in range(n_draws):
                df = simulated_campaign_quality(
                    params, grid, q_b, f, np.random.default_rng([seed, ci, fi, draw]), "rician", c["k_ric"]
                )
                df.insert(0, "draw", draw)
                df.insert(0, "fraction", f)
                df.insert(0, "case", case)
                frames.append(df)
    return pd.concat(frames, ignore_index=True)
