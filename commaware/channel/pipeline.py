"""Workflow edge of the channel stage: one function per workflow step.

Each function reads its inputs from files, calls the channel library, and
writes its outputs atomically with :mod:`commaware.io`. The Snakemake scripts
in ``workflow/scripts/channel_*.py`` call exactly one of these.

Artifacts (per campaign ``<c>``):

- ``results/channel/campaigns/<c>.csv`` + ``.yaml`` — canonical RSSI table and metadata;
- ``results/channel/truth/<c>.npz`` — the true simulated field (simulated campaigns);
- ``results/channel/fit/<c>.json`` — Lemma 1 and likelihood fits per link, with diagnostics;
- ``results/channel/predict/<c>.npz`` — predicted mean/variance maps per predictor;
- figures under ``results/channel/figures/``.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import io
from ..claims import evaluate, not_computed, write_stage
from ..report import assumption, figure, table, write_section
from .quality import REFINED_METHOD
from .types import ChannelParams, LinkSamples

log = logging.getLogger(__name__)

__all__ = [
    "simulate_campaign",
    "ingest_table",
    "ingest_real",
    "fit_campaign",
    "fit_campaigns",
    "predict_campaign",
    "predict_campaigns",
    "simulated_quality_step",
    "real_quality_step",
    "table_quality_step",
    "recovery_study",
    "decomposition_figure",
    "summarise_stage",
]


def _params(spec: Mapping[str, Any]) -> ChannelParams:
    return ChannelParams(**{k: float(v) for k, v in spec["params"].items()})


def _simulated_field(spec: Mapping[str, Any]):
    from .simulate import make_grid, simulate_channel

    x0, x1, y0, y1 = (float(v) for v in spec["extent_m"])
    grid = make_grid(x0, x1, y0, y1, float(spec["step_m"]))
    rng = np.random.default_rng([int(spec["seed"]), 0])
    field = simulate_channel(
        _params(spec),
        grid,
        np.asarray(spec["q_b"], dtype=float),
        rng,
        multipath=spec.get("multipath", "lognormal"),
        k_ric=spec.get("k_ric"),
    )
    return field, rng


def simulate_campaign(out_csv, out_meta, out_truth, name: str, spec: Mapping[str, Any]) -> None:
    """Simulate a campaign (2.1 model) and write its samples as a canonical table.

    The true field goes to ``out_truth``; the samples (``spec["fraction"]`` of the
    grid points, as the dissertation's 5 %/10 % a priori samples) go to the
    canonical table, with rssi_dbm = CNR_dB + tx_power_dbm + noise_dbm.
    """
    from .simulate import sample_field
    from .table import CampaignMeta, validate_frame, write_campaign

    field, rng = _simulated_field(spec)
    samples, idx = sample_field(field, float(spec["fraction"]), rng)
    tx_power = float(spec.get("tx_power_dbm", 30.0))
    noise = float(spec.get("noise_dbm", -104.0))
    frame = pd.DataFrame(
        {
            "x_m": samples.q[:, 0],
            "y_m": samples.q[:, 1],
            "rssi_dbm": samples.y_db + tx_power + noise,
            "tx_id": "tx",
        }
    )
    meta = CampaignMeta(
        name=name,
        tx={"tx": tuple(float(v) for v in spec["q_b"])},
        tx_power_dbm=tx_power,
        noise_dbm=noise,
        description=spec.get("description", "simulated campaign"),
        citation="simulated by commaware (model of 2.1)",
        license="CC0-1.0",
    )
    campaign = validate_frame(frame, meta, source=f"simulated campaign {name}")
    write_campaign(campaign, out_csv, out_meta)
    g = field.grid
    io.write_npz(
        out_truth,
        x_m=g.x_m,
        y_m=g.y_m,
        q_b=field.q_b,
        path_loss_db=field.path_loss_db,
        shadowing_db=field.shadowing_db,
        multipath_db=field.multipath_db,
        total_db=field.total_db,
        sample_idx=np.asarray(idx),
    )
    log.info("simulated %s: grid %s, %d samples", name, g.shape, samples.m)


def ingest_table(csv_path, meta_path, out_csv, out_meta) -> None:
    """Validate a user campaign (canonical RSSI table + metadata) and write it normalised."""
    from .table import read_campaign, write_campaign

    campaign = read_campaign(csv_path, meta_path)
    log.info("ingested %s: %s", csv_path, campaign.report)
    write_campaign(campaign, out_csv, out_meta)


def ingest_real(dataset: str, dataset_dir, outputs: Mapping[str, tuple[str, str]], min_samples: int = 30) -> None:
    """Convert one real dataset into one canonical campaign per link.

    ``outputs`` maps each link id (as listed by the adapter at DAG-build time)
    to its ``(csv, yaml)`` output pair.
    """
    from . import adapters
    from .table import write_campaign

    if dataset == "danis_ble_tetam":
        campaigns = adapters.load_danis(Path(dataset_dir))
    elif dataset == "powder_frs_outdoor":
        campaigns = adapters.load_powder(Path(dataset_dir), min_samples=int(min_samples))
    else:
        raise ValueError(f"unknown real dataset {dataset!r} (known: danis_ble_tetam, powder_frs_outdoor)")
    missing = sorted(set(outputs) - set(campaigns))
    for link_id in missing:
        log.warning("%s: link %s has no usable samples", dataset, link_id)
    for link_id, (csv_path, meta_path) in sorted(outputs.items()):
        if link_id not in campaigns:
            raise ValueError(f"{dataset}: the adapter produced no campaign for link {link_id!r}")
        write_campaign(campaigns[link_id], csv_path, meta_path)


def _load_links(csv_path, meta_path) -> dict[str, LinkSamples]:
    from .table import read_campaign

    return read_campaign(csv_path, meta_path).links()


def fit_campaign(csv_path, meta_path, out_json, out_fig, campaign: str) -> None:
    """Fit every link of a campaign with Lemma 1 and the likelihood estimator; plot diagnostics.

    ``out_fig`` may be None (no diagnostics figure).
    """
    from .fit import empirical_correlation, fit_fast, fit_lemma1, fit_ml, fit_path_loss

    links = _load_links(csv_path, meta_path)
    result: dict[str, Any] = {"campaign": campaign, "links": {}}
    diag_plots = []
    for link_id, samples in sorted(links.items()):
        entry: dict[str, Any] = {"n_samples": samples.m}
        for method, fitter in (("lemma1", fit_lemma1), ("ml", fit_ml), ("fast", fit_fast)):
            t0 = time.perf_counter()
            try:
                fit = fitter(samples)
            except ValueError as exc:  # ChannelError: too few / degenerate samples
                log.warning("%s/%s: %s fit failed: %s", campaign, link_id, method, exc)
                entry[method] = {"ok": False, "error": str(exc)}
                continue
            entry[method] = {
                "ok": True,
                "params": fit.params.as_dict(),
                "diagnostics": fit.diagnostics,
                "fit_s": time.perf_counter() - t0,
            }
        result["links"][link_id] = entry
        if entry.get("lemma1", {}).get("ok"):
            alpha, n_pl, resid = fit_path_loss(samples)
            lags, r_hat, counts = empirical_correlation(samples.q, resid)
            diag_plots.append((link_id, samples, alpha, n_pl, lags, r_hat, entry))
    io.write_json(out_json, result)
    if out_fig is not None:
        _plot_fit(out_fig, campaign, diag_plots)


def fit_campaigns(csv_paths, meta_paths, fit_paths, campaigns: Sequence[str],
                  figures: Mapping[str, str] | None = None) -> None:
    """:func:`fit_campaign` for several campaigns in one process (the links of a real dataset).

    ``figures`` maps the campaigns that get a diagnostics figure to its path.
    """
    figures = dict(figures or {})
    for csv_path, meta_path, fit_path, name in zip(csv_paths, meta_paths, fit_paths, campaigns, strict=True):
        log.info("fitting %s", name)
        fit_campaign(csv_path, meta_path, fit_path, figures.get(name), name)


def _plot_fit(path, campaign, diag_plots) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(diag_plots))
    fig, axes = plt.subplots(n, 2, figsize=(10, 3.6 * n), squeeze=False)
    for row, (link_id, samples, alpha, n_pl, lags, r_hat, entry) in enumerate(diag_plots):
        ax = axes[row, 0]
        dlog = 10 * np.log10(samples.distances_m)
        ax.scatter(dlog, samples.y_db, s=6, alpha=0.5, label="samples")
        xs = np.linspace(dlog.min(), dlog.max(), 50)
        ax.plot(xs, alpha - n_pl * xs, "r-", label=f"LS fit: α={alpha:.1f} dB, n={n_pl:.2f}")
        ax.set_xlabel("10 log10(distance / 1 m)")
        ax.set_ylabel("CNR (dB)")
        ax.set_title(f"{campaign} / {link_id}: path loss (Lemma 1)")
        ax.legend(fontsize=8)
        ax = axes[row, 1]
        ok = r_hat > 0
        ax.semilogy(lags[ok], r_hat[ok], "o", ms=4, label="empirical r̂(l)")
        ls = np.linspace(0, lags.max() if lags.size else 1.0, 100)
        for method, style in (("lemma1", "r-"), ("ml", "g--")):
            p = entry.get(method, {})
            if p.get("ok"):
                xi2, beta = p["params"]["xi2_db"], p["params"]["beta_m"]
                ax.semilogy(ls, xi2 * np.exp(-ls / max(beta, 1e-9)), style,
                            label=f"{method}: ξ²={xi2:.2f} dB², β={beta:.2f} m")
        ax.set_xlabel("lag l (m)")
        ax.set_ylabel("correlation (dB²)")
        ax.set_title("shadowing correlation")
        ax.legend(fontsize=8)
    if not diag_plots:
        axes[0, 0].text(0.5, 0.5, "no link could be fitted", ha="center")
    fig.tight_layout()
    io.save_figure(fig, path)


def _prediction_grid(samples: LinkSamples, spec: Mapping[str, Any] | None, cells: int):
    from .simulate import make_grid

    if spec is not None:
        x0, x1, y0, y1 = (float(v) for v in spec["extent_m"])
        return make_grid(x0, x1, y0, y1, float(spec["step_m"]))
    lo = samples.q[:, :2].min(axis=0)
    hi = samples.q[:, :2].max(axis=0)
    step = float(max(hi - lo) / cells)
    return make_grid(lo[0], hi[0], lo[1], hi[1], step)


def predict_campaign(
    csv_path, meta_path, fit_json, out_npz, out_fig, campaign: str,
    predictors: Sequence[str], sim_spec: Mapping[str, Any] | None, real_grid_cells: int,
    max_samples: int | None = None,
) -> None:
    """Predict every link's CNR map with each predictor of 3.1 (Lemma 2), from the likelihood fit.

    Links with more than ``max_samples`` samples are conditioned on a seeded random subset of
    that size (Lemma 2 costs O(m³) once and O(m) per point; the shadowing correlation of a dense
    link is captured long before m reaches thousands). The number used is logged.
    """
    from .predict import ChannelPredictor
    from .quality import subsample_link

    links = _load_links(csv_path, meta_path)
    fits = io.read_json(fit_json)["links"]
    arrays: dict[str, np.ndarray] = {}
    plots = []
    for link_id, samples in sorted(links.items()):
        entry = fits.get(link_id, {})
        method = "ml" if entry.get("ml", {}).get("ok") else "lemma1"
        if not entry.get(method, {}).get("ok"):
            log.warning("%s/%s: no fit, no prediction", campaign, link_id)
            continue
        params = ChannelParams(**entry[method]["params"])
        grid = _prediction_grid(samples, sim_spec, real_grid_cells)
        points = grid.points
        z = None
        if samples.q.shape[1] == 3:
            z = float(np.mean(samples.q[:, 2]))
        t0 = time.perf_counter()
        if max_samples is not None and samples.m > max_samples:
            log.info("%s/%s: conditioning on %d of %d samples", campaign, link_id, max_samples, samples.m)
            samples = subsample_link(samples, max_samples, np.random.default_rng([len(link_id), samples.m]))
        predictor = ChannelPredictor.from_samples(samples, params)
        arrays[f"{link_id}__x_m"] = grid.x_m
        arrays[f"{link_id}__y_m"] = grid.y_m
        for name in predictors:
            pred = predictor.predict(points, name, **({"z_m": z} if z is not None else {}))
            arrays[f"{link_id}__{name}__mean_db"] = pred.mean_db.reshape(grid.shape)
            arrays[f"{link_id}__{name}__var_db"] = pred.var_db.reshape(grid.shape)
        log.info("%s/%s: %d points x %d predictors in %.3f s", campaign, link_id, len(points),
                 len(predictors), time.perf_counter() - t0)
        plots.append((link_id, samples, grid, arrays, method))
    io.write_npz(out_npz, **arrays)
    if out_fig is not None:
        _plot_maps(out_fig, campaign, plots)


def predict_campaigns(csv_paths, meta_paths, fit_paths, npz_paths, campaigns: Sequence[str],
                      predictors: Sequence[str], real_grid_cells: int, max_samples: int | None = None,
                      figures: Mapping[str, str] | None = None) -> None:
    """:func:`predict_campaign` for several measured campaigns in one process.

    ``figures`` maps the campaigns that get a map figure to its path.
    """
    figures = dict(figures or {})
    for csv_path, meta_path, fit_path, npz, name in zip(csv_paths, meta_paths, fit_paths, npz_paths, campaigns,
                                                        strict=True):
        log.info("predicting %s", name)
        predict_campaign(csv_path, meta_path, fit_path, npz, figures.get(name), name, predictors, None,
                         real_grid_cells, max_samples)


def _plot_maps(path, campaign, plots) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(plots))
    fig, axes = plt.subplots(n, 2, figsize=(11, 4.4 * n), squeeze=False)
    for row, (link_id, samples, grid, arrays, method) in enumerate(plots):
        ext = [grid.x_m[0], grid.x_m[-1], grid.y_m[0], grid.y_m[-1]]
        for col, (key, label, cmap) in enumerate(
            (("mean_db", "predicted mean CNR (dB), (2.2)", "viridis"),
             ("var_db", "prediction std (dB), (2.3)", "magma"))
        ):
            ax = axes[row, col]
            data = arrays[f"{link_id}__prob_plsh__{key}"]
            if key == "var_db":
                data = np.sqrt(data)
            im = ax.imshow(data, origin="lower", extent=ext, cmap=cmap, aspect="equal")
            fig.colorbar(im, ax=ax, shrink=0.85)
            ax.scatter(samples.q[:, 0], samples.q[:, 1], s=4, c="w", edgecolors="k", linewidths=0.3)
            ax.plot(*samples.q_b[:2], "r*", ms=12)
            ax.set_title(f"{campaign}/{link_id}: {label}\n(Prob PL/SH, {method} fit)", fontsize=9)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
    if not plots:
        axes[0, 0].text(0.5, 0.5, "no link could be predicted", ha="center")
    fig.tight_layout()
    io.save_figure(fig, path)


def simulated_quality_step(truth_npz, csv_path, meta_path, fit_json, out_csv) -> None:
    """RMSE and 95 % coverage of each fit × predictor against the true simulated field."""
    from .quality import simulated_quality
    from .simulate import Grid, SimulatedField
    from .fit import ChannelFit

    truth = io.read_npz(truth_npz)
    (link_id, samples), = _load_links(csv_path, meta_path).items()
    fits_json = io.read_json(fit_json)["links"][link_id]
    fits = {
        m: ChannelFit(ChannelParams(**fits_json[m]["params"]), m, fits_json[m]["diagnostics"])
        for m in ("lemma1", "ml", "fast") if fits_json.get(m, {}).get("ok")
    }
    grid = Grid(truth["x_m"], truth["y_m"])
    field = SimulatedField(
        grid=grid, q_b=truth["q_b"], params=next(iter(fits.values())).params, multipath="",
        k_ric=None, path_loss_db=truth["path_loss_db"], shadowing_db=truth["shadowing_db"],
        multipath_db=truth["multipath_db"], total_db=truth["total_db"],
    )
    df = simulated_quality(field, samples, truth["sample_idx"], fits)
    io.write_csv(out_csv, df)


def real_quality_step(link_files: Mapping[str, tuple[str, str]], out_csv, dataset: str,
                      quality: Mapping[str, Any]) -> None:
    """Blocked k-fold CV and random hold-outs of every method on every link of a real dataset.

    Every method (Lemma 1, likelihood fit, gstools universal kriging) sees the same samples and
    folds; see :func:`commaware.channel.quality.run_link_comparison`.
    """
    links = {}
    for link_id, (csv_path, meta_path) in sorted(link_files.items()):
        (tx, samples), = _load_links(csv_path, meta_path).items()
        links[link_id] = samples
    io.write_csv(out_csv, _comparison(links, dataset, quality))


def _comparison(links: Mapping[str, LinkSamples], name: str, quality: Mapping[str, Any]) -> pd.DataFrame:
    from .quality import run_real_comparison

    return run_real_comparison(
        links, name, seed=int(quality["seed"]), progress=log.info,
        k=int(quality["kfold"]), block_factor=float(quality["block_betas"]),
        min_block_m=float(quality["min_block_m"]),
        train_fractions=tuple(float(f) for f in quality["holdout_fractions"]),
        n_repeats=int(quality["holdout_repeats"]),
        max_cv_points=quality.get("max_cv_points"), max_link_points=quality.get("max_link_points"),
    )


def table_quality_step(csv_path, meta_path, out_csv, campaign: str, quality: Mapping[str, Any]) -> None:
    """The real datasets' quality check on a user campaign (``channel.tables``): blocked k-fold CV and
    random hold-outs of every method, gstools on the same samples and folds, on every link (transmitter)
    of the campaign; the rows carry ``dataset`` = the campaign name and ``link`` = the transmitter id."""
    links = _load_links(csv_path, meta_path)
    if not links:
        raise ValueError(f"{csv_path}: campaign {campaign!r} has no link to validate")
    io.write_csv(out_csv, _comparison(links, campaign, quality))


def recovery_study(out_csv, designs: Sequence[Mapping[str, Any]], seeds: int) -> None:
    """Lemma 1 and likelihood fits on ``seeds`` simulated campaigns per sampling design.

    ``designs``: a list of {name, n_samples, spec[, description]}; the first one is the design the
    ch. 2 recovery claims are evaluated on (column ``claim``), the others are shown beside it.
    Each row also carries ``se_n_pl``, the exact standard error of Lemma 1's n̂_PL for that seed's
    sample positions (:func:`fit.path_loss_fit_covariance`), so the measured errors can be read
    against what the design can resolve.
    """
    from .fit import fit_lemma1, fit_ml, path_loss_fit_covariance
    from .simulate import sample_field

    if not designs:
        raise ValueError("designs: at least one recovery design is needed")
    names = [str(d["name"]) for d in designs]
    if len(set(names)) != len(names):
        raise ValueError(f"designs: names must be unique, got {names}")
    rows = []
    for k, design in enumerate(designs):
        spec, n_samples = design["spec"], int(design["n_samples"])
        true = _params(spec)
        for seed in range(int(seeds)):
            sub = dict(spec, seed=int(spec["seed"]) * 1000 + seed)
            field, rng = _simulated_field(sub)
            frac = min(1.0, n_samples / field.total_db.size)
            samples, _ = sample_field(field, frac, rng)
            se = math.sqrt(path_loss_fit_covariance(samples.q, samples.q_b, true,
                                                    lattice_step_m=float(spec["step_m"]))[1, 1])
            log.info("recovery: design %s, seed %d/%d: %d samples, SE(n_PL) %.3f", names[k], seed + 1, seeds,
                     samples.m, se)
            for method, fitter in (("lemma1", fit_lemma1), ("ml", fit_ml)):
                t0 = time.perf_counter()
                est = fitter(samples).params
                rows.append({"design": names[k], "claim": k == 0, "seed": seed, "method": method,
                             "n_samples": samples.m, "se_n_pl": se,
                             "fit_s": time.perf_counter() - t0,
                             **{f"true_{key}": v for key, v in true.as_dict().items()},
                             **{f"est_{key}": v for key, v in est.as_dict().items()}})
    io.write_csv(out_csv, pd.DataFrame(rows))


def decomposition_figure(out_fig, spec: Mapping[str, Any], length_m: float = 14.0, step_m: float = 0.02) -> None:
    """Fig. 1.1-style plot: a simulated CNR along a straight path and its three components (2.1)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .simulate import simulate_at_points

    s = np.arange(1.0, 1.0 + length_m, step_m)
    qb = np.asarray(spec["q_b"], dtype=float)
    points = np.column_stack([qb[0] + s, np.full_like(s, qb[1])])
    rng = np.random.default_rng([int(spec["seed"]), 11])
    comp = simulate_at_points(_params(spec), points, qb, rng, multipath=spec.get("multipath", "lognormal"),
                              k_ric=spec.get("k_ric"))
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(s, comp["total_db"], color="tab:blue", lw=0.8, label="received CNR")
    ax.plot(s, comp["path_loss_db"] + comp["shadowing_db"], color="tab:orange", lw=1.5, label="path loss + shadowing")
    ax.plot(s, comp["path_loss_db"], color="k", lw=2, label="path loss")
    ax.set_xlabel("distance to the transmitter (m)")
    ax.set_ylabel("CNR (dB)")
    ax.set_title("Multi-scale channel (2.1): path loss, shadowing and multipath along a path")
    ax.legend()
    fig.tight_layout()
    io.save_figure(fig, out_fig)


# --------------------------------------------------------------------------------------
# claims and report section


def _lemma3_convexity_check() -> dict[str, Any]:
    from ..motion import MotionParams, energy_accel

    ok = True
    worst = np.inf
    t = np.logspace(-2, 3, 400)
    for kappa in ((4.39, 24.67, 5.47, 14.77), (0.77, 10.1, 5.47, 4.24), (7.4, 0.29, 1.0, 0.5)):
        p = MotionParams(kappa1=kappa[0], kappa2=kappa[1], kappa3=kappa[2], kappa4=kappa[3])
        for d in (0.5, 10.0, 240.0):
            e = energy_accel(d, t, p)
            # second differences on a log grid -> convexity in t needs the non-uniform formula
            h1, h2 = np.diff(t)[:-1], np.diff(t)[1:]
            second = 2 * (h1 * e[2:] - (h1 + h2) * e[1:-1] + h2 * e[:-2]) / (h1 * h2 * (h1 + h2))
            scale = np.abs(e[1:-1]) / t[1:-1] ** 2
            rel = second / scale
            worst = min(worst, float(rel.min()))
            ok &= bool(np.all(rel > -1e-9))
    return {"convex": ok, "min_scaled_second_difference": worst}


def _plot_real_quality(path, summary: pd.DataFrame | None, refined: str) -> None:
    """RMSE and per-fold time of each method, per dataset and validation scheme (real campaigns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    if summary is None or not len(summary):
        for ax in axes:
            ax.text(0.5, 0.5, "no real campaigns (dataset folder absent)", ha="center", va="center")
            ax.set_axis_off()
        io.save_figure(fig, path)
        return
    methods = ["lemma1/prob_plsh", "ml/prob_plsh", refined, "gstools/uk"]
    groups = sorted({(d, s) for d, s in zip(summary.dataset, summary.scheme)})
    width = 0.8 / len(methods)
    x = np.arange(len(groups))
    for k, method in enumerate(methods):
        sub = summary[summary.method == method].set_index(["dataset", "scheme"])
        rmse = [float(sub.mean_rmse_db.get(g, np.nan)) for g in groups]
        t = [float(sub.mean_total_s.get(g, np.nan)) * 1e3 for g in groups]
        axes[0].bar(x + (k - 1.5) * width, rmse, width, label=method)
        axes[1].bar(x + (k - 1.5) * width, t, width, label=method)
    labels = [f"{d.split('_')[0]}\n{s}" for d, s in groups]
    for ax, ylabel in zip(axes, ("mean RMSE on held-out samples (dB)", "fit + predict time per fold (ms)")):
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_ylabel(ylabel)
    axes[0].set_ylim(bottom=max(0.0, float(np.nanmin(summary.mean_rmse_db)) - 1.0))
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=8)
    axes[0].set_title("accuracy: commaware vs gstools universal kriging")
    axes[1].set_title("speed (same samples and folds)")
    fig.tight_layout()
    io.save_figure(fig, path)


def _user_campaign_quality(table_quality: Mapping[str, str], campaigns: Sequence[str]):
    """The quality check of every user campaign (issue 14, point 5): the report table (declared method and
    gstools per campaign and scheme) and one measured sentence per campaign for the section's intro."""
    from .comparison import paired_summary

    frames = [pd.read_csv(p) for _, p in sorted(table_quality.items())]
    frames = [f for f in frames if len(f)]
    unchecked = sorted(set(campaigns) - set(table_quality))
    note = ""
    if unchecked:
        note += (f" User campaigns without a quality check (channel.quality.tables is off): {', '.join(unchecked)}.")
    if not frames:
        return None, note
    paired = paired_summary(pd.concat(frames, ignore_index=True), REFINED_METHOD)
    for name, g in paired.groupby("dataset", sort=True):
        parts = [f"{s}: RMSE {r.mean_rmse_method_db:.2f} dB (gstools {r.mean_rmse_gstools_db:.2f} dB), 95 % coverage "
                 f"{r.coverage_method:.3f} (gstools {r.coverage_gstools:.3f}) over {int(r.n_paired)} of "
                 f"{int(r.n_folds)} folds" for s, r in zip(g.scheme, g.itertuples())]
        note += f" User campaign {name}, how far to trust its map ({REFINED_METHOD}): " + "; ".join(parts) + "."
    tab = _paired_table(paired.rename(columns={"dataset": "campaign"}),
                        "User campaigns (channel.tables), quality check before planning on their maps: the "
                        f"declared method {REFINED_METHOD} and gstools on the same blocked-CV and random hold-out "
                        "folds as the real datasets")
    return tab, note


def _paired_table(paired: pd.DataFrame, title: str):
    """Report table of `comparison.paired_summary`: per group, RMSE, coverage and paired speed of both."""
    keys = [c for c in ("dataset", "campaign", "scheme") if c in paired.columns]
    cols = keys + ["n_folds", "n_paired", "n_failed_method", "n_failed_gstools", "mean_rmse_method_db",
                   "mean_rmse_gstools_db", "paired_mean_rmse_diff_db", "rmse_diff_ci_low", "rmse_diff_ci_high",
                   "coverage_method", "coverage_gstools", "median_speed_ratio", "q05_speed_ratio",
                   "median_time_method_s", "median_time_gstools_s"]
    return table(
        f"{title}: folds (paired = both succeeded; failures counted per method), mean RMSE of each over the "
        "paired folds (dB), mean paired RMSE difference (method − gstools, dB) with its seeded 95 % bootstrap "
        "interval, mean 95 % coverage of each over its own successful folds, and the per-fold paired speed ratio "
        "time(gstools)/time(method) (median and 5 % quantile) with the median time per fold of each (s)",
        cols, paired[cols].round(4).values.tolist())


def _calibration_note(summary: pd.DataFrame | None, method: str) -> str:
    """Measured sentences on the real-data calibration of ``method`` (and of the t interval
    fast/prob_plsh_ukt it replaced): coverage range, mean squared standardised error, tails."""
    if summary is None or not len(summary):
        return ""
    from .quality import TAIL_NOMINAL

    parts = []
    for name in dict.fromkeys([method, "fast/prob_plsh_ukt"]):
        sub = summary[summary.method == name].dropna(subset=["mean_coverage95"])
        if not len(sub):
            continue
        worst = sub.loc[sub.mean_coverage95.idxmin()]
        tails = float(sub.mean_beyond_3p29.median())
        verdict = ("heavier tails than the Gaussian model (2.1) assumes" if tails > 2 * TAIL_NOMINAL
                   else "tails consistent with a Gaussian predictor")
        parts.append(
            f" {name} on the real hold-outs: 95 % coverage {sub.mean_coverage95.min():.4f}–"
            f"{sub.mean_coverage95.max():.4f} (lowest: {worst.dataset}/{worst.scheme}); mean squared "
            f"standardised error {sub.mean_msse.min():.2f}–{sub.mean_msse.max():.2f} (1 if calibrated); "
            f"{100 * sub.mean_beyond_3p29.min():.2f}–{100 * sub.mean_beyond_3p29.max():.2f} % of held-out values "
            f"beyond ±3.29σ (a calibrated Gaussian predictor: {100 * TAIL_NOMINAL:.1f} %), i.e. {verdict}.")
    return "".join(parts)


def _recovery_errors(rec: pd.DataFrame) -> tuple[pd.Series, pd.Series, pd.Series]:
    """|n̂_PL − n_PL|, |ξ̂²/ξ² − 1| and |β̂/β − 1| per row of the recovery table."""
    return ((rec.est_n_pl - rec.true_n_pl).abs(),
            (rec.est_xi2_db - rec.true_xi2_db).abs() / rec.true_xi2_db,
            (rec.est_beta_m - rec.true_beta_m).abs() / rec.true_beta_m)


def _recovery_table(rec: pd.DataFrame):
    """Per design and fitter: samples, the exact SE of n̂_PL, and the measured errors over seeds."""
    rows = []
    for (design, method), g in rec.groupby(["design", "method"], sort=False):
        n_err, xi_rel, beta_rel = _recovery_errors(g)
        rows.append([design, "yes" if bool(g.claim.iloc[0]) else "no", method, len(g), int(g.n_samples.median()),
                     round(float(g.se_n_pl.mean()), 4), round(float(n_err.max()), 4), round(float(n_err.mean()), 4),
                     round(float(xi_rel.mean()), 4), round(float(beta_rel.mean()), 4)])
    return table(
        "Parameter recovery over seeds (simulated, Fig. 3.8 parameters). SE(n̂_PL) is the exact standard "
        "error of Lemma 1's least-squares n̂_PL for the design, (H^T H)^-1 H^T Σ H (H^T H)^-1: inside a fixed "
        "workspace it does not shrink with more samples, because the shadowing is averaged over only "
        "(workspace area)/(2π β²) independent patches. The claims are evaluated on the design marked "
        "'claim'; the full per-seed rows are in results/channel/recovery.csv.",
        ["design", "claim", "fitter", "seeds", "samples", "SE(n̂_PL)", "max |n̂−n|", "mean |n̂−n|",
         "mean |ξ̂²/ξ²−1|", "mean |β̂/β−1|"], rows)


def summarise_stage(
    out_claims, out_section, fits: Mapping[str, str], sim_quality: Mapping[str, str],
    real_quality: Mapping[str, str], recovery_csv, figures: Sequence[Mapping[str, str]],
    sim_specs: Mapping[str, Any], real_root: str, real_present: bool, out_quality_fig=None,
    table_quality: Mapping[str, str] | None = None, user_campaigns: Sequence[str] = (),
) -> None:
    """Evaluate the ch. 2 claims and write the channel section of the report.

    ``table_quality``: user campaign -> its hold-out comparison rows (`table_quality_step`), shown per
    campaign (declared method and gstools: RMSE and coverage); ``user_campaigns``: every user campaign of the
    run (those without a comparison are listed as not checked)."""
    user_campaigns = list(user_campaigns)
    claims = []
    # --- recovery of the parameters (Lemma 1) over seeds
    rec = pd.read_csv(recovery_csv)
    lem = rec[(rec.method == "lemma1") & rec.claim.astype(bool)]
    n_err, xi_rel, beta_rel = _recovery_errors(lem)
    claims.append(evaluate("ch2.fit_recovers_n_pl", float(n_err.max()),
                           spread={"mean": float(n_err.mean()), "se_n_pl": float(lem.se_n_pl.mean())},
                           n_draws=len(lem),
                           details={"n_samples": int(lem.n_samples.iloc[0]), "design": str(lem.design.iloc[0])}))
    claims.append(evaluate("ch2.fit_recovers_shadowing",
                           float(max(xi_rel.mean(), beta_rel.mean())),
                           spread={"xi2_mean_rel_err": float(xi_rel.mean()),
                                   "beta_mean_rel_err": float(beta_rel.mean())},
                           n_draws=len(lem), details={"design": str(lem.design.iloc[0])}))
    # --- predictor quality on the simulated campaigns
    qrows = []
    for name, path in sorted(sim_quality.items()):
        df = pd.read_csv(path)
        df.insert(0, "campaign", name)
        qrows.append(df)
    simq = pd.concat(qrows, ignore_index=True) if qrows else pd.DataFrame()
    cov, gain = [], []
    for name, df in simq.groupby("campaign") if len(simq) else []:
        ml = df[df.fitter == "ml"]
        get = lambda pred, col: float(ml.loc[ml.predictor == pred, col].iloc[0])  # noqa: E731
        cov.append(get("prob_plsh", "coverage95"))
        spec = sim_specs[name]
        if spec["params"]["xi2_db"] > 0 and spec["params"]["beta_m"] > 0:
            gain.append(get("prob_pl", "rmse_db") - get("prob_plsh", "rmse_db"))
    claims.append(evaluate("ch2.prob_predictor_calibrated", cov, n_draws=len(cov),
                           details={"campaigns": sorted(sim_quality)}))
    claims.append(evaluate("ch2.shadowing_predictor_beats_path_loss", gain, n_draws=len(gain)))
    convexity = _lemma3_convexity_check()
    claims.append(evaluate("ch2.lemma3_convex", convexity["convex"], details=convexity, n_draws=0))
    # --- real data vs gstools: one declared method (claims.ch2.METHOD), paired fold by fold
    from .quality import summarise
    from .real_claims import real_data_claims

    frames = [pd.read_csv(p) for _, p in sorted(real_quality.items())]
    frames = [f for f in frames if len(f)]
    real_table = paired_table = None
    summary = None
    folds = pd.concat(frames, ignore_index=True) if frames else None
    real_claims, paired = real_data_claims(
        folds, "no real-data cross-validation ran: the real datasets are absent or disabled "
               "(channel.real.enabled), so there is nothing to compare against gstools")
    claims += real_claims
    if folds is not None:
        summary = summarise(folds)
        cols = ["dataset", "scheme", "method", "n_folds", "n_failed", "mean_rmse_db", "paired_rmse_minus_gstools_db",
                "mean_coverage95", "mean_msse", "mean_beyond_3p29", "mean_total_s", "speedup_vs_gstools"]
        real_table = table(
            "Real campaigns, every method against gstools universal kriging on the same samples and folds "
            "(comparison table; only the declared method " f"{REFINED_METHOD} enters a claim): mean "
            "RMSE (dB), paired RMSE difference to gstools (dB, ≤ 0: at least as accurate), 95 % coverage, mean "
            "squared standardised error (1 if calibrated), fraction of held-out values beyond ±3.29σ (0.001 "
            "for a Gaussian predictor: far above it means heavier tails than model (2.1)), mean "
            "fit+predict time per fold (s) and the ratio of unpaired mean times to gstools'",
            cols, summary[cols].round(4).values.tolist())
        paired_table = _paired_table(paired, f"Real campaigns, the declared method {REFINED_METHOD} paired fold by "
                                     "fold with gstools")
    write_stage(out_claims, claims)
    figures = list(figures)
    if out_quality_fig is not None:
        _plot_real_quality(out_quality_fig, summary, REFINED_METHOD)
        n_folds = int(summary[summary.method == REFINED_METHOD].n_folds.sum()) if summary is not None else 0
        figures.append({"path": str(out_quality_fig), "n_draws": n_folds,
                        "caption": "Real campaigns: mean RMSE and fit+predict time per fold of Lemma 1, the "
                                   f"likelihood fit and the refined estimator ({REFINED_METHOD}) against gstools "
                                   "universal kriging, per dataset and validation scheme (draws = validation "
                                   "folds over all links)."})

    # --- report section
    fit_rows = []
    for campaign, path in sorted(fits.items()):
        res = io.read_json(path)
        for link_id, entry in sorted(res["links"].items()):
            for method in ("lemma1", "ml", "fast"):
                e = entry.get(method, {})
                if e.get("ok"):
                    p = e["params"]
                    fit_rows.append([campaign, link_id, method, entry["n_samples"],
                                     round(p["alpha_db"], 2), round(p["n_pl"], 3), round(p["xi2_db"], 2),
                                     round(p["beta_m"], 2), round(p["rho2_db"], 2)])
                else:
                    fit_rows.append([campaign, link_id, method, entry["n_samples"], "failed: " + e.get("error", ""),
                                     "", "", "", ""])
    tables = [table("Fitted channel parameters per campaign and link: Lemma 1, the likelihood (REML) fit and "
                    "the fast refined fit",
                    ["campaign", "link", "method", "m", "α (dB)", "n_PL", "ξ² (dB²)", "β (m)", "ρ² (dB²)"],
                    fit_rows)]
    if len(simq):
        tables.append(table("Simulated campaigns: prediction quality against the true field "
                            "(all unsampled grid points)", ["campaign", *[c for c in simq.columns if c != "campaign"]],
                            simq.round(4).values.tolist()))
    if paired_table is not None:
        tables.append(paired_table)
    user_table, user_note = _user_campaign_quality(table_quality or {}, user_campaigns)
    if user_table is not None:
        tables.append(user_table)
    if real_table is not None:
        tables.append(real_table)
    tables.append(_recovery_table(rec))
    assumptions = [
        assumption("α_PL,dB of the Fig. 3.8 campaign", sim_specs.get("sim_fig38", {}).get("params", {}).get("alpha_db"),
                   "10 log10(α̂_SNR,PL = 3320) of 3.3.3: the SNR intercept used as CNR intercept (1 W)."),
        assumption("α_PL,dB of the downtown campaign", sim_specs.get("sim_downtown", {}).get("params", {}).get("alpha_db"),
                   "Not in the text; chosen so that CNR stays in 0–60 dB over the workspace with noise −104 dBm."),
        assumption("Rician multipath in dB", "10 log10|h|², E|h|² = 1",
                   "Multipath of Figs 3.5–3.7 and 5.3 is uncorrelated Rician with factor K_ric."),
        assumption("Correlation bins of Lemma 1", "see commaware.channel.fit.fit_lemma1 defaults",
                   "Distances are continuous, so A(l) is taken over distance bins."),
    ]
    assumptions.append(assumption(
        "Declared method of the real-data claims (commaware.claims.ch2.METHOD)", REFINED_METHOD,
        "Lemma 2's mean with the universal-kriging interval widened to the conformal quantile of the samples' "
        "own leave-one-out residuals (commaware.channel.predict). Accuracy, coverage and speed are all "
        "evaluated on this one method. It replaced the t interval fast/prob_plsh_ukt AFTER that one's "
        "real-data coverage had been seen (just below 0.92 in one group, with heavy-tailed errors); it was "
        "checked on simulated Gaussian and heavy-tailed channels before the real data were run again. The t "
        "interval stays in the table and is reported as the claim ch2.real_data_coverage_t."))
    if not real_present:
        assumptions.append(assumption("real datasets", f"absent ({real_root})",
                                      "The real-data claims were not evaluated: the folder is not present."))
    write_section(
        out_section, stage="channel", order=2,
        title="Chapter 2 — probabilistic channel prediction",
        intro=("Channel parameters are fitted with Lemma 1 (least squares) and with a likelihood estimator, "
               "and the CNR is predicted at unvisited points with Lemma 2, for each predictor of 3.1. "
               "Quality is measured against the true field on simulated campaigns and by blocked "
               "cross-validation and random 5 %/10 % hold-outs on real campaigns, side by side with gstools "
               "universal kriging." + _calibration_note(summary, REFINED_METHOD) + user_note),
        figures=[figure(f["path"], f["caption"], f.get("n_draws")) for f in figures],
        tables=tables,
        assumptions=assumptions,
    )
