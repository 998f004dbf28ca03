"""Workflow edge of the channel stage's quality checks at real size.

* :func:`real_link_quality_step` — one real link per job (`quality.run_link_comparison` with the
  seed ``[channel.quality.seed, i]`` that `quality.run_real_comparison` gives the i-th link of the
  sorted dataset, so the rows are those of the per-dataset run), written to
  ``results/channel/quality/real/<dataset>/<link>.csv``;
* :func:`table_quality_step` — every link of a user campaign (``channel.tables``), with the seeds of
  `quality.run_real_comparison`, each link bounded by ``channel.quality.table_max_points``
  (:func:`table_link_kwargs`), one progress line per link and per scheme (fold group);
* :func:`concat_quality_step` — the per-link (or per stress campaign × seed) rows concatenated in
  the given order into one CSV (``results/channel/quality/real_<dataset>.csv``, ``stress.csv``);
* :func:`stress_quality_step` — one stress campaign × seed (`stress_quality.stress_comparison`);
* :func:`scaling_step` / :func:`scaling_figure_step` — time against m of the declared method and
  gstools (`scaling.scaling_study`): accuracy per m to ``results/channel/scaling/<source>.csv``,
  wall times to ``benchmarks/channel/scaling_<source>.csv``, the log-log figure.

Each writes atomically (:mod:`commaware.io`) and logs one progress line.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from .. import io
from .types import LinkSamples

log = logging.getLogger(__name__)

__all__ = ["real_link_quality_step", "table_quality_step", "concat_quality_step", "stress_quality_step", "link_kwargs",
           "table_link_kwargs", "TABLE_MAX_POINTS", "scaling_step", "scaling_figure_step", "scaling_kwargs"]

#: default of ``channel.quality.table_max_points``: a user campaign's link is checked on at most this many
#: samples, for the random hold-outs and for the blocked CV (so every fold trains on fewer)
TABLE_MAX_POINTS = 1000


def _progress(msg: str, stream=None) -> None:
    """One progress line: to the step's log and to ``stream`` (default stdout, shown by Snakemake as the job ends)."""
    log.info(msg)
    print(msg, file=sys.stdout if stream is None else stream, flush=True)


def link_kwargs(quality: Mapping[str, Any]) -> dict[str, Any]:
    """The keyword arguments of `quality.run_link_comparison` from the ``channel.quality`` config."""
    return dict(k=int(quality["kfold"]), block_factor=float(quality["block_betas"]),
                min_block_m=float(quality["min_block_m"]),
                train_fractions=tuple(float(f) for f in quality["holdout_fractions"]),
                n_repeats=int(quality["holdout_repeats"]),
                max_cv_points=quality.get("max_cv_points"), max_link_points=quality.get("max_link_points"),
                timing_runs=_timing_runs(quality))


def table_link_kwargs(quality: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`link_kwargs` for a user campaign: ``max_link_points`` and ``max_cv_points`` each bounded by
    ``channel.quality.table_max_points``.

    Parameters
    ----------
    quality : mapping
        The ``channel.quality`` config; ``table_max_points`` (samples, an integer >= 50, or None: no bound
        beyond the real datasets' caps) defaults to :data:`TABLE_MAX_POINTS`.

    Returns
    -------
    dict
        The keyword arguments of `quality.run_link_comparison`.
    """
    kw = link_kwargs(quality)
    bound = quality.get("table_max_points", TABLE_MAX_POINTS)
    if bound is None:
        return kw
    if isinstance(bound, bool) or not isinstance(bound, int) or bound < 50:
        raise ValueError(f"channel.quality.table_max_points must be an integer >= 50 (samples) or null, got {bound!r}")
    for key in ("max_link_points", "max_cv_points"):
        kw[key] = bound if kw[key] is None else min(int(kw[key]), bound)
    return kw


def _timing_runs(settings: Mapping[str, Any]):
    """``channel.quality.timing_runs`` (the runs of every part of every method; :mod:`.timing`), default TIMING_RUNS."""
    from .timing import TIMING_RUNS

    return settings.get("timing_runs", TIMING_RUNS)


def real_link_quality_step(csv_path, meta_path, out_csv, dataset: str, link: str, index: int,
                           quality: Mapping[str, Any], load_processes: int = 0) -> None:
    """Blocked k-fold CV and random hold-outs of every method on one link of a real dataset.

    ``index``: the link's position in the dataset's sorted link list (its seed is ``[seed, index]``).
    ``load_processes``: run the comparison beside that many background load processes
    (:class:`.background_load.BackgroundLoad`; 0: none).  The load changes the timing columns only.
    """
    from .background_load import BackgroundLoad
    from .pipeline import load_links
    from .quality import run_link_comparison

    links = load_links(csv_path, meta_path)
    if len(links) != 1:
        raise ValueError(f"{csv_path}: a real link's table must hold exactly one transmitter, found {len(links)}")
    (samples,) = links.values()
    t0 = time.perf_counter()
    with BackgroundLoad(int(load_processes)):
        df = run_link_comparison(samples, seed=[int(quality["seed"]), int(index)], **link_kwargs(quality))
    df.insert(0, "link", link)
    df.insert(0, "dataset", dataset)
    io.write_csv(out_csv, df)
    loaded = f", beside {int(load_processes)} load processes" if load_processes else ""
    _progress(f"{dataset}/{link}: m = {samples.m}, {len(df)} fold rows, {time.perf_counter() - t0:.1f} s{loaded}")


def _scheme_line(where: str, scheme: str, n_link: int, splits, elapsed_s: float) -> str:
    """The progress line of one fold group: folds, the samples they drew from, training / test sizes, time (s)."""
    n_tr = [len(a) for a, _ in splits]
    n_te = [len(b) for _, b in splits]
    span = lambda v: f"{min(v)}" if min(v) == max(v) else f"{min(v)}-{max(v)}"  # noqa: E731
    folds = f"{len(splits)} fold{'s' if len(splits) != 1 else ''}"
    return (f"{where} {scheme}: {folds} on {n_link} samples, {span(n_tr)} training and {span(n_te)} test samples "
            f"per fold, {elapsed_s:.1f} s")


def table_quality_step(csv_path, meta_path, out_csv, campaign: str, quality: Mapping[str, Any]) -> None:
    """The real datasets' quality check on a user campaign (``channel.tables``), at a bounded size.

    Blocked k-fold CV and random hold-outs of every method, gstools on the same samples and folds, on every
    link (transmitter) of the campaign, link i of the sorted links with the seed ``[channel.quality.seed, i]``
    of `quality.run_real_comparison`; each link reduced to at most :func:`table_link_kwargs`' sizes. One
    progress line per link and per scheme goes to the log and to stderr.

    Parameters
    ----------
    csv_path, meta_path : path
        The campaign's canonical table and metadata.
    out_csv : path
        The per-fold rows (written atomically): ``dataset`` = the campaign name, ``link`` = the transmitter id,
        the columns of `quality.run_link_comparison`, ``n_samples_link`` (the link's samples before the
        reduction), ``table_max_points`` (the declared bound, samples; empty when none) and ``max_link_points``
        / ``max_cv_points`` (the sizes in force for the hold-outs and the blocked CV, samples; empty: all).
    campaign : str
        The campaign's name (``channel.tables`` key).
    quality : mapping
        The ``channel.quality`` config.
    """
    from .pipeline import load_links
    from .quality import run_link_comparison

    links = load_links(csv_path, meta_path)
    if not links:
        raise ValueError(f"{csv_path}: campaign {campaign!r} has no link to validate")
    kw = table_link_kwargs(quality)
    bound = quality.get("table_max_points", TABLE_MAX_POINTS)
    frames = []
    for i, (name, samples) in enumerate(sorted(links.items())):
        where, t0 = f"{campaign}/{name}", time.perf_counter()
        cap = {k: "all" if kw[k] is None else kw[k] for k in ("max_link_points", "max_cv_points")}
        _progress(f"{where}: link {i + 1} of {len(links)}, {samples.m} samples, checked on at most "
                  f"{cap['max_link_points']} (hold-outs) and {cap['max_cv_points']} (blocked CV) of them "
                  f"(channel.quality.table_max_points = {'null' if bound is None else bound})", sys.stderr)
        df = run_link_comparison(samples, seed=[int(quality["seed"]), i], **kw, on_scheme=lambda *a, w=where: (
            _progress(_scheme_line(w, *a), sys.stderr)))
        df.insert(0, "link", name)
        df.insert(0, "dataset", campaign)
        df["n_samples_link"] = samples.m
        df["table_max_points"] = bound
        df["max_link_points"] = kw["max_link_points"]
        df["max_cv_points"] = kw["max_cv_points"]
        frames.append(df)
        _progress(f"{where}: {len(df)} fold rows, {time.perf_counter() - t0:.1f} s", sys.stderr)
    io.write_csv(out_csv, pd.concat(frames, ignore_index=True))


def concat_quality_step(inputs: Sequence[str], out_csv) -> None:
    """Concatenate per-fold row files in the given order (an empty input set is an error)."""
    if not inputs:
        raise ValueError(f"{out_csv}: no per-fold row files to concatenate")
    frames = [pd.read_csv(p, keep_default_na=True) for p in inputs]
    io.write_csv(out_csv, pd.concat(frames, ignore_index=True))
    log.info("%s: %d files, %d rows", out_csv, len(frames), sum(len(f) for f in frames))


def stress_quality_step(out_csv, name: str, seed: int, stress: Mapping[str, Any],
                        quality: Mapping[str, Any]) -> None:
    """The paired comparison on stress campaign ``name`` drawn with ``seed`` (`stress_quality`)."""
    from .stress_quality import stress_comparison

    t0 = time.perf_counter()
    df = stress_comparison(name, int(seed), k=int(quality["kfold"]), block_factor=float(quality["block_betas"]),
                           min_block_m=float(quality["min_block_m"]), scale=float(stress["scale"]),
                           max_cv_points=stress.get("max_cv_points"), max_link_points=stress.get("max_link_points"),
                           timing_runs=_timing_runs(quality))
    io.write_csv(out_csv, df)
    _progress(f"stress/{name} seed {int(seed)}: m = {int(df['n_link'].max())}, {len(df)} fold rows, "
              f"{time.perf_counter() - t0:.1f} s")


def scaling_kwargs(scaling: Mapping[str, Any]) -> dict[str, Any]:
    """``channel.scaling`` with ``timing_runs`` (the rule workflow/rules/channel.smk adds from channel.quality)."""
    return dict(n_test=int(scaling["n_test"]), m_min=int(scaling["m_min"]), per_decade=int(scaling["per_decade"]),
                gstools_max_m=scaling.get("gstools_max_m"), timing_runs=_timing_runs(scaling),
                seed=int(scaling["seed"]))


def scaling_step(link_files: Mapping[str, tuple[str, str]] | None, out_accuracy, out_times, source: str,
                 scaling: Mapping[str, Any]) -> None:
    """Time against m (`scaling.scaling_study`) on the largest link of ``link_files`` (link -> csv, meta;
    ties: the first name), or, when ``link_files`` is None, on the stress campaign "many" (seed
    ``scaling.seed``) resized to ``scaling.sim_samples`` samples; ``scaling["timing_runs"]``: the runs of the
    timing rule (:mod:`.timing`; the workflow passes ``channel.quality.timing_runs``). Accuracy goes to ``out_accuracy`` (deterministic), wall times to ``out_times``."""
    from .pipeline import load_links
    from .scaling import scaling_study

    if link_files is None:
        from .stress import STRESS_SIZES, stress_campaigns

        n = int(scaling.get("sim_samples", 3000))
        samples = stress_campaigns(seed=int(scaling["seed"]), names=("many",), scale=n / STRESS_SIZES["many"])["many"].samples
    else:
        if not link_files:
            raise ValueError(f"{source}: no links to time")
        links = {}
        for link, (csv_path, meta_path) in sorted(link_files.items()):
            (s,) = load_links(csv_path, meta_path).values()
            links[link] = s
        name = max(sorted(links), key=lambda k: links[k].m)
        samples = links[name]
        samples = LinkSamples(samples.q, samples.y_db, samples.q_b, name=name)
    log.info("%s: timing on %s (m = %d)", source, samples.name, samples.m)
    acc, times = scaling_study(samples, source, progress=log.info, **scaling_kwargs(scaling))
    io.write_csv(out_accuracy, acc)
    io.write_csv(out_times, times)


def scaling_figure_step(accuracy_csvs: Sequence[str], time_csvs: Sequence[str], out_png,
                        gstools_max_m: int | None) -> None:
    """The log-log figure of fit + prediction time against m, both methods, one panel per source."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = pd.concat([pd.read_csv(p) for p in time_csvs], ignore_index=True) if time_csvs else pd.DataFrame()
    sources = sorted(times["source"].unique()) if len(times) else []
    fig, axes = plt.subplots(1, max(1, len(sources)), figsize=(5.2 * max(1, len(sources)), 4.2), squeeze=False)
    for ax, src in zip(axes[0], sources):
        d = times[times.source == src]
        for method, g in d.groupby("method", sort=True):
            g = g.sort_values("m")
            ax.loglog(g["m"], g["total_s"], "o-", label=method)
        ax.set_title(f"{src}: {d['link'].iloc[0]} ({int(d['n_test'].iloc[0])} test points)", fontsize=9)
        ax.set_xlabel("training samples m")
        ax.set_ylabel("fit + prediction wall time (s), min of repeats")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    if not sources:
        axes[0][0].text(0.5, 0.5, "no timing ran", ha="center", va="center")
        axes[0][0].set_axis_off()
    cap = "every m" if gstools_max_m is None else f"m ≤ {int(gstools_max_m)}"
    fig.suptitle(f"Time against m, one BLAS thread, same process (gstools timed for {cap} only)", fontsize=10)
    fig.tight_layout()
    io.save_figure(fig, out_png)
