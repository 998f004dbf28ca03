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

The claims and the report section (``summarise_stage``) live in :mod:`.summary`; the quality checks at
real size, the user campaigns' among them (``table_quality_step``), in :mod:`.quality_steps`.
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
from .quality_steps import table_quality_step  # noqa: F401 - re-exported: the user-campaign check is a quality step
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
    "load_links",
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


def load_links(csv_path, meta_path) -> dict[str, LinkSamples]:
    from .table import read_campaign

    return read_campaign(csv_path, meta_path).links()


def fit_campaign(csv_path, meta_path, out_json, out_fig, campaign: str) -> None:
    """Fit every link of a campaign with Lemma 1 and the likelihood estimator; plot diagnostics.

    Each link's entry carries ``sampling`` (:class:`.diagnostics.SamplingDesign`: log-distance spread,
    median spacing, diameter) and each successful fit its sanity checks (:func:`.diagnostics.fit_diagnostics`):
    ``fit_flags``, a list of flag dicts (empty when none), and ``n_pl_se``, the standard error of n̂_PL for
    these samples at the fit's chi².  ``out_fig`` may be None (no diagnostics figure).
    """
    from .diagnostics import SamplingDesign, fit_diagnostics
    from .fit import empirical_correlation, fit_fast, fit_lemma1, fit_ml, fit_path_loss

    links = load_links(csv_path, meta_path)
    result: dict[str, Any] = {"campaign": campaign, "links": {}}
    diag_plots = []
    for link_id, samples in sorted(links.items()):
        design = SamplingDesign.from_samples(samples)
        entry: dict[str, Any] = {"n_samples": samples.m, "sampling": design.as_dict()}
        for method, fitter in (("lemma1", fit_lemma1), ("ml", fit_ml), ("fast", fit_fast)):
            t0 = time.perf_counter()
            try:
                fit = fitter(samples)
            except ValueError as exc:  # ChannelError: too few / degenerate samples
                log.warning("%s/%s: %s fit failed: %s", campaign, link_id, method, exc)
                entry[method] = {"ok": False, "error": str(exc)}
                continue
            # wall times go to the log and the rule's benchmark, not into the artifact (determinism)
            log.info("%s/%s: %s fit in %.3f s", campaign, link_id, method, time.perf_counter() - t0)
            entry[method] = {
                "ok": True,
                "params": fit.params.as_dict(),
                "diagnostics": {k: v for k, v in fit.diagnostics.items() if k != "time_s"},
                "n_pl_se": design.n_pl_se(math.sqrt(max(fit.params.chi2_db, 0.0))),
                "fit_flags": [f.as_dict() for f in fit_diagnostics(samples, fit.params, design)],
            }
            for flag in entry[method]["fit_flags"]:
                log.warning("%s/%s: %s fit flagged %s (%s): %s", campaign, link_id, method, flag["code"],
                            flag["severity"], flag["meaning"])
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

    Links with more than ``max_samples`` samples (default
    :data:`commaware.channel.local_predict.EXACT_MAX_M`) are mapped by local kriging
    (:class:`commaware.channel.local_predict.LocalPredictor`: Lemma 2 on the LOCAL_K samples
    nearest to each tile of the grid, at the same fitted parameters) instead of the exact Lemma 2
    (O(m³) once and O(m²) per point for (2.3)); which one was used is logged.
    """
    from .local_predict import EXACT_MAX_M, LOCAL_K, make_predictor

    links = load_links(csv_path, meta_path)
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
        predictor, kind = make_predictor(samples, params, EXACT_MAX_M if max_samples is None else int(max_samples))
        if kind == "local":
            log.info("%s/%s: %d samples > %d: local kriging, each grid tile conditioned on its %d nearest samples",
                     campaign, link_id, samples.m, EXACT_MAX_M if max_samples is None else max_samples, LOCAL_K)
        else:
            log.info("%s/%s: exact Lemma 2 on all %d samples", campaign, link_id, samples.m)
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
    (link_id, samples), = load_links(csv_path, meta_path).items()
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
        (tx, samples), = load_links(csv_path, meta_path).items()
        links[link_id] = samples
    io.write_csv(out_csv, _comparison(links, dataset, quality))


def _comparison(links: Mapping[str, LinkSamples], name: str, quality: Mapping[str, Any]) -> pd.DataFrame:
    from .quality import run_real_comparison
    from .quality_steps import link_kwargs

    return run_real_comparison(links, name, seed=int(quality["seed"]), progress=log.info, **link_kwargs(quality))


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
                est = fitter(samples).params
                rows.append({"design": names[k], "claim": k == 0, "seed": seed, "method": method,
                             "n_samples": samples.m, "se_n_pl": se,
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


from .summary import summarise_stage  # noqa: E402,F401 - the workflow step of the report section
