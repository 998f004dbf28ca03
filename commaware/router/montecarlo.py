"""One Monte Carlo draw of the single-router window-search experiments (Figs 3.5–3.7, 3.16).

A draw: simulate the CNR maps from the TX and from the RX (2.1) on the workspace grid with
the simulator of :mod:`commaware.channel.simulate`, take a random ``fraction`` of a priori
samples of each, estimate the channel parameters with Lemma 1, predict both links at every
cell with each predictor of 3.1 (Lemma 2), and run the localized window search of 3.3.3 from
``n_starts`` random start cells with each strategy. Performance: the true end-to-end BER
(3.10)–(3.11) of the cell reached, from the simulated (true) CNR including multipath.

Jitter (3.1): after the search converges the robot measures both links at every cell of the
jitter square and moves to the best *measured* cell. A reading is what a robot would get: the
persistent path loss + shadowing of the cell plus a fresh multipath draw, independent of the
multipath of the map the final cell is scored on (so jitter cannot win by selecting on the very
values it is scored on).
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from .window import (
    jitter_reading_db,
    localization_perturb,
    objective_map,
    true_ber_map,
    window_cells,
    window_search,
)

__all__ = ["Strategy", "WindowExperiment", "run_window_draw"]


@dataclasses.dataclass(frozen=True)
class Strategy:
    """A window-search strategy of 3.3.3 (Figs 3.5–3.7).

    Parameters
    ----------
    name : str
        Its name (unique in an experiment).
    predictor : {"det_pl", "prob_pl", "det_plsh", "prob_plsh"}
        The predictor of 3.1.
    window_m : float
        Window side, m (> 0).
    jitter_m : float, optional
        Side of the jitter square applied after convergence, m (> 0).
    law : {"gamma", "lognormal"}, default "gamma"
        Fading law of the objective: (3.37), the dissertation's, or the exact (3.31).

    Raises
    ------
    ValueError
        ``predictor`` unknown; ``window_m`` <= 0; ``law`` unknown; ``jitter_m`` given and <= 0.
    """

    name: str
    predictor: str
    window_m: float
    jitter_m: float | None = None
    law: str = "gamma"

    def __post_init__(self) -> None:
        if self.predictor not in ("det_pl", "prob_pl", "det_plsh", "prob_plsh"):
            raise ValueError(f"strategy {self.name}: unknown predictor {self.predictor!r}")
        if not self.window_m > 0:
            raise ValueError(f"strategy {self.name}: window_m must be > 0, got {self.window_m}")
        if self.law not in ("gamma", "lognormal"):
            raise ValueError(f"strategy {self.name}: law must be 'gamma' or 'lognormal', got {self.law!r}")
        if self.jitter_m is not None and not self.jitter_m > 0:
            raise ValueError(f"strategy {self.name}: jitter_m must be > 0, got {self.jitter_m}")


@dataclasses.dataclass(frozen=True)
class WindowExperiment:
    """Channel and workspace of one experiment (one figure).

    Parameters
    ----------
    alpha_snr_db : float
        α_SNR,PL, dB (the CNR intercept with the transmit power included, so the simulated
        total is the SNR).
    n_pl : float
        Path-loss exponent.
    xi2_db : float
        Shadowing variance, dB².
    beta_m : float
        Shadowing decorrelation distance, m.
    k_ric : float
        Rician factor of the multipath (>= 0).
    extent_m : tuple
        (x_min, x_max, y_min, y_max), m.
    step_m : float
        Grid step, m.
    tx_m, rx_m : tuple
        End positions, m.
    fraction : float
        A priori sampling fraction, in (0, 1].
    M : int
        Constellation size.
    strategies : tuple of Strategy
        Non-empty, distinct names.
    n_starts : int
        Random starts (>= 1).
    max_steps : int
        Step limit of each search (>= 1).
    localization_m : tuple, default ()
        Standard deviations of the localization error, m (Fig. 3.16; empty = none).
    localization_strategy : str, optional
        The strategy scored under localization error (required with ``localization_m``).

    Raises
    ------
    ValueError
        ``n_starts`` or ``max_steps`` < 1; ``fraction`` outside (0, 1]; ``k_ric`` < 0;
        strategies empty or with repeated names; ``localization_strategy`` not a strategy name
        when ``localization_m`` is given.
    """

    alpha_snr_db: float
    n_pl: float
    xi2_db: float
    beta_m: float
    k_ric: float
    extent_m: tuple
    step_m: float
    tx_m: tuple
    rx_m: tuple
    fraction: float
    M: int
    strategies: tuple
    n_starts: int
    max_steps: int
    localization_m: tuple = ()
    localization_strategy: str | None = None

    def __post_init__(self) -> None:
        if self.n_starts < 1:
            raise ValueError(f"n_starts must be >= 1, got {self.n_starts}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")
        if not 0 < self.fraction <= 1:
            raise ValueError(f"fraction must be in (0, 1], got {self.fraction}")
        if self.k_ric < 0:
            raise ValueError(f"k_ric must be >= 0, got {self.k_ric}")
        names = [s.name for s in self.strategies]
        if len(set(names)) != len(names) or not names:
            raise ValueError(f"strategies must have distinct names, got {names}")
        if self.localization_m and self.localization_strategy not in names:
            raise ValueError(f"localization_strategy must be one of {names}, got {self.localization_strategy!r}")


def _predict_maps(samples, fit_params, points, predictors: Sequence[str]):
    from ..channel.predict import ChannelPredictor

    pred = ChannelPredictor.from_samples(samples, fit_params)
    out = {}
    for name in predictors:
        p = pred.predict(points, name)
        out[name] = (np.asarray(p.mean_db, dtype=float), np.asarray(p.var_db, dtype=float))
    return out


def run_window_draw(exp: WindowExperiment, rng: np.random.Generator) -> dict:
    """Run every strategy of ``exp`` on one channel draw; returns plain arrays and scalars.

    The jitter readings come from a child stream of ``rng`` (``rng.spawn``), so adding or
    removing a jitter strategy does not change the other strategies' draws.

    Parameters
    ----------
    exp : WindowExperiment
        The experiment.
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    dict
        ``ber_path[name]`` (n_starts, max_steps+1) true BER along the search (the final value
        repeated after the stop), ``ber_final[name]`` (n_starts,), ``steps[name]``,
        ``ber_localization`` (len(localization_m), n_starts), ``fit_tx``/``fit_rx`` (estimated
        parameters), ``fit_fallbacks`` (links where Lemma 1 failed and the REML fit of
        :func:`commaware.channel.fit.fit_ml` was used instead), ``ber_best`` (the best cell of
        the map, a bound no strategy beats), ``converged[name]`` (n_starts,), and
        ``jitter_moved[name]`` (jitter strategies only).

    Raises
    ------
    ValueError, ChannelError
        From the channel simulator and fits (e.g. a bad grid, both fits failing), and from
        :func:`window_search` (a start outside the map).
    """
    from ..channel.fit import fit_lemma1, fit_ml
    from ..channel.types import ChannelError
    from ..channel.simulate import make_grid, rician_db_moments, sample_field, simulate_channel
    from ..channel.types import ChannelParams
    from .objectives import c_of_m

    _, rho2 = rician_db_moments(exp.k_ric)
    params = ChannelParams(alpha_db=exp.alpha_snr_db, n_pl=exp.n_pl, xi2_db=exp.xi2_db,
                           beta_m=exp.beta_m, rho2_db=float(rho2))
    grid = make_grid(*exp.extent_m, exp.step_m)
    shape = grid.shape
    fields = [simulate_channel(params, grid, q, rng, multipath="rician", k_ric=exp.k_ric) for q in (exp.tx_m, exp.rx_m)]
    c = c_of_m(exp.M)
    needed = sorted({s.predictor for s in exp.strategies})
    maps, fits, notes = [], [], []
    for f, nm in zip(fields, ("tx", "rx")):
        samples, _ = sample_field(f, exp.fraction, rng, name=f"router_{nm}")
        try:
            fit = fit_lemma1(samples)
        except ChannelError as err:  # recorded, and counted by the aggregation: never silent
            fit = fit_ml(samples)
            notes.append(f"{nm}: Lemma 1 failed ({err}); REML fit used")
        fits.append(fit.params.as_dict())
        maps.append(_predict_maps(samples, fit.params, grid.points, needed))
    objs = {}
    for key in sorted({(s.predictor, s.law) for s in exp.strategies}):
        (m1, v1), (m2, v2) = maps[0][key[0]], maps[1][key[0]]
        objs[key] = objective_map(m1.reshape(shape), v1.reshape(shape), m2.reshape(shape), v2.reshape(shape), c, law=key[1])
    true_ber = true_ber_map(fields[0].total_db, fields[1].total_db, c)
    persistent = [f.path_loss_db + f.shadowing_db for f in fields]  # what a fresh reading shares with the map
    jitter_rng = rng.spawn(1)[0]
    starts = np.column_stack([rng.integers(0, shape[0], exp.n_starts), rng.integers(0, shape[1], exp.n_starts)])
    out = {"ber_path": {}, "ber_final": {}, "steps": {}, "final_cells": {}, "converged": {}}
    for s in exp.strategies:
        half = window_cells(s.window_m, exp.step_m)
        paths = np.empty((exp.n_starts, exp.max_steps + 1))
        finals = np.empty(exp.n_starts)
        nsteps = np.empty(exp.n_starts, dtype=int)
        cells = np.empty((exp.n_starts, 2), dtype=int)
        conv = np.empty(exp.n_starts, dtype=bool)
        moved = np.zeros(exp.n_starts, dtype=bool)
        for k, st in enumerate(starts):
            wp = window_search(objs[(s.predictor, s.law)], st, half, exp.max_steps)
            b = true_ber[wp.cells[:, 0], wp.cells[:, 1]]
            end = wp.final
            conv[k] = wp.converged
            if s.jitter_m is not None:
                h = max(0, int(round(0.5 * s.jitter_m / exp.step_m)))
                (r0, c0), m_tx = jitter_reading_db(persistent[0], end, h, exp.k_ric, jitter_rng)
                _, m_rx = jitter_reading_db(persistent[1], end, h, exp.k_ric, jitter_rng)
                j = int(np.argmax(np.log1p(-true_ber_map(m_tx, m_rx, c))))
                moved[k] = (r0 + j // m_tx.shape[1], c0 + j % m_tx.shape[1]) != end
                end = (r0 + j // m_tx.shape[1], c0 + j % m_tx.shape[1])
                b = np.append(b, true_ber[end])
            paths[k, : b.size] = b[: exp.max_steps + 1]
            paths[k, b.size:] = b[-1]
            finals[k] = true_ber[end]
            nsteps[k] = wp.cells.shape[0] - 1
            cells[k] = end
        out["ber_path"][s.name] = paths
        out["ber_final"][s.name] = finals
        out["steps"][s.name] = nsteps
        out["final_cells"][s.name] = cells
        out["converged"][s.name] = conv
        if s.jitter_m is not None:
            out.setdefault("jitter_moved", {})[s.name] = moved
    if exp.localization_m:
        base = out["final_cells"][exp.localization_strategy]
        loc = np.empty((len(exp.localization_m), exp.n_starts))
        for i, sig in enumerate(exp.localization_m):
            for k in range(exp.n_starts):
                loc[i, k] = true_ber[localization_perturb(base[k], float(sig), exp.step_m, shape, rng)]
        out["ber_localization"] = loc
    out["fit_tx"], out["fit_rx"] = fits
    out["fit_fallbacks"] = notes
    out["ber_best"] = float(true_ber.min())
    out["rho2_true_db"] = float(rho2)
    return out
