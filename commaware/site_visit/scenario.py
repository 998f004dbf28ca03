"""The simulated set-ups of 5.3: the 50 m x 50 m workspace (Figs. 5.2-5.3) and the 400 m
"to go or not to go" line (Fig. 5.4). Plain functions, no file I/O."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..channel.fit import fit_lemma1
from ..channel.predict import ChannelPredictor
from ..channel.simulate import make_grid, rician_db_moments, sample_field, simulate_at_points, simulate_channel
from ..channel.types import ChannelParams
from .go_or_not import CommSetup, FinalRouteProblem, LinearMotion, cost_stay, solve_final_route
from .ncomm import j_ncomm

__all__ = ["channel_params", "Workspace", "simulate_workspace", "einv_function", "best_point",
           "LineDraw", "simulate_line", "line_savings"]


def channel_params(alpha_db: float, n_pl: float, xi_db: float, beta_m: float, k_ric: float) -> ChannelParams:
    """ChannelParams of 5.3: shadowing variance xi^2 and the multipath variance of Rician K (in dB)."""
    _, var_mp = rician_db_moments(k_ric)
    return ChannelParams(alpha_db=alpha_db, n_pl=n_pl, xi2_db=xi_db ** 2, beta_m=beta_m, rho2_db=var_mp)


@dataclasses.dataclass(frozen=True)
class Workspace:
    """One channel draw over the workspace grid: the true CNR ``true_db`` (ny, nx), the a priori
    samples, the Lemma-1 fit and the Lemma-2 prediction (``mean_db``, ``var_db``, ``einv``)."""

    x_m: np.ndarray
    y_m: np.ndarray
    q_b: np.ndarray
    true_db: np.ndarray
    large_scale_db: np.ndarray  # path loss + shadowing of the draw (true_db without multipath)
    sample_xy: np.ndarray
    sample_db: np.ndarray
    fitted: ChannelParams
    mean_db: np.ndarray
    var_db: np.ndarray
    einv: np.ndarray


def simulate_workspace(params: ChannelParams, extent_m, step_m: float, q_b, fraction: float, k_ric: float,
                       rng: np.random.Generator, predictor: str = "prob_plsh") -> Workspace:
    """Simulate (2.1) on the grid, draw ``fraction`` of the cells as a priori samples, fit
    Lemma 1 and predict with Lemma 2 everywhere."""
    grid = make_grid(*extent_m, step_m)
    field = simulate_channel(params, grid, q_b, rng, multipath="rician", k_ric=k_ric)
    samples, _ = sample_field(field, fraction, rng, name="site_visit")
    fit = fit_lemma1(samples)
    pred = ChannelPredictor.from_samples(samples, fit.params)
    pr = pred.predict(grid.points, predictor)
    einv = np.exp(0.5 * (np.log(10) / 10) ** 2 * pr.var_db - np.log(10) / 10 * pr.mean_db)
    shape = grid.shape
    return Workspace(grid.x_m, grid.y_m, np.asarray(q_b, float), field.total_db,
                     field.path_loss_db + field.shadowing_db, samples.q, samples.y_db,
                     fit.params, pr.mean_db.reshape(shape), pr.var_db.reshape(shape), einv.reshape(shape))


def einv_function(ws: Workspace):
    """E{1/Upsilon} at arbitrary points from the predicted grid (nearest cell)."""
    x0, y0 = ws.x_m[0], ws.y_m[0]
    dx = ws.x_m[1] - ws.x_m[0]
    dy = ws.y_m[1] - ws.y_m[0]

    def f(points):
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        ix = np.clip(np.rint((pts[:, 0] - x0) / dx).astype(int), 0, ws.x_m.size - 1)
        iy = np.clip(np.rint((pts[:, 1] - y0) / dy).astype(int), 0, ws.y_m.size - 1)
        return ws.einv[iy, ix]

    return f


def true_db_at(ws: Workspace, points) -> np.ndarray:
    """The true (simulated) CNR at points (nearest cell), dB."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    dx = ws.x_m[1] - ws.x_m[0]
    dy = ws.y_m[1] - ws.y_m[0]
    ix = np.clip(np.rint((pts[:, 0] - ws.x_m[0]) / dx).astype(int), 0, ws.x_m.size - 1)
    iy = np.clip(np.rint((pts[:, 1] - ws.y_m[0]) / dy).astype(int), 0, ws.y_m.size - 1)
    return ws.true_db[iy, ix]


__all__.append("true_db_at")


def best_point(ws: Workspace, min_dist_m: float = 1.0) -> np.ndarray:
    """The grid point of best predicted channel (smallest E{1/Upsilon}) at least ``min_dist_m``
    from the station (S_i of 5.3)."""
    X, Y = np.meshgrid(ws.x_m, ws.y_m)
    d = np.hypot(X - ws.q_b[0], Y - ws.q_b[1])
    e = np.where(d >= min_dist_m, ws.einv, np.inf)
    iy, ix = np.unravel_index(int(np.argmin(e)), e.shape)
    return np.array([ws.x_m[ix], ws.y_m[iy]])


@dataclasses.dataclass(frozen=True)
class LineDraw:
    """One channel draw along the line route of Fig. 5.4: sub-route lengths and predicted
    E{1/Upsilon} (from the 5 % samples and Lemma 2 with the true parameters)."""

    d_m: np.ndarray
    einv: np.ndarray
    mid_m: np.ndarray


def simulate_line(params: ChannelParams, start_xy, q_b, sub_m: float, step_m: float, fraction: float,
                  k_ric: float, rng: np.random.Generator) -> LineDraw:
    """Simulate the CNR along the segment start -> q_b at ``step_m`` spacing, keep ``fraction``
    of the points as samples and predict E{1/Upsilon} at the sub-route midpoints (Lemma 2)."""
    start = np.asarray(start_xy, dtype=float)
    qb = np.asarray(q_b, dtype=float)
    length = float(np.linalg.norm(qb - start))
    n = int(round(length / sub_m))
    u = (qb - start) / length
    s = np.arange(0.0, length - 1.0 + 1e-9, step_m)  # stay >= 1 m from the station
    pts = start[None, :] + s[:, None] * u[None, :]
    sim = simulate_at_points(params, pts, qb, rng, multipath="rician", k_ric=k_ric)
    m = max(2, int(round(fraction * pts.shape[0])))
    idx = np.sort(rng.choice(pts.shape[0], size=m, replace=False))
    from ..channel.types import LinkSamples

    samples = LinkSamples(pts[idx], sim["total_db"][idx], qb, "fig5_4_line")
    pred = ChannelPredictor.from_samples(samples, params)
    d = np.full(n, length / n)
    mid = (np.arange(n) + 0.5) * length / n
    mid = np.minimum(mid, length - 1.0)
    pr = pred.predict(start[None, :] + mid[:, None] * u[None, :], "prob_plsh")
    einv = np.exp(0.5 * (np.log(10) / 10) ** 2 * pr.var_db - np.log(10) / 10 * pr.mean_db)
    return LineDraw(d, einv, mid)


def line_savings(line: LineDraw, q_norm: float, t_tot_s: float, comm: CommSetup, motion: LinearMotion) -> dict:
    """Optimal (5.1) on the line versus sending everything at the start: energies and saving."""
    p = FinalRouteProblem(line.d_m, line.einv, q_norm, t_tot_s, comm, motion)
    s = solve_final_route(p)
    stay = cost_stay(p)
    return {"q_norm": q_norm, "t_tot_s": t_tot_s, "energy_j": s.energy_j, "stay_j": stay,
            "saving": 1.0 - s.energy_j / stay if np.isfinite(stay) and stay > 0 else 0.0,
            "final_index": s.final_index, "moved_m": float(line.d_m[: s.final_index].sum()),
            "j_ncomm": float(j_ncomm(q_norm, t_tot_s, comm.rates))}


def rician_db(n: int, k_ric: float, rng: np.random.Generator) -> np.ndarray:
    """n independent Rician multipath gains (E|h|^2 = 1) in dB."""
    los = np.sqrt(k_ric / (k_ric + 1.0))
    sc = np.sqrt(1.0 / (2.0 * (k_ric + 1.0)))
    re = los + sc * rng.standard_normal(n)
    im = sc * rng.standard_normal(n)
    return 10.0 * np.log10(np.maximum(re * re + im * im, 1e-300))


__all__.append("rician_db")
