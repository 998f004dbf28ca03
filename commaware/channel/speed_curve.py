"""Time against training size: the speed evidence of the comparison with gstools.

From the per-fold rows of the comparisons (`quality.run_link_comparison` on the real links,
`stress_quality.stress_comparison` on the stress set; both timed by the one rule of :mod:`.timing`),
for the declared method (``commaware.claims.ch2.METHOD``) and gstools universal kriging:

* the folds in scope (:func:`.comparison.comparator_scope`: a fold is out only when both refused it);
* per fold where both succeeded (paired on the same training and test samples), each method's time
  (column ``total_s``: fit + prediction at the test points) against the fold's training size
  ``n_train``, and the paired ratio time(comparator) / time(method);
* that ratio binned by training size (:data:`SIZE_EDGES`, log-spaced; a bin holds
  ``size_low <= n_train < size_high``; bins without a fold in scope are omitted, folds outside the
  edges fall in no bin): per bin the folds, the pairs, each method's failures, the median ratio, its
  5 % and 95 % quantiles (the band of the figure) and a seeded 95 % percentile bootstrap interval of
  the median (`commaware.claims.stats.paired_bootstrap`, seed ``seed + bin index``) —
  :func:`speed_by_size`;
* the claims read off it at named sizes: :func:`ratio_at` (the bin holding a size).

:func:`speed_curve_step` is the workflow's edge (rule ``channel_speed_curve``): the figure (one panel
per dataset, log-log times of both methods over the folds; below it the binned ratio with its band
and interval) and the binned table.  The table holds wall times: it is a timing artifact, written
under ``benchmarks/`` (never a byte-reproducible result file).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from ..claims.ch2 import METHOD
from .comparison import FOLD_KEYS, GSTOOLS_METHOD, comparator_scope, paired_folds

log = logging.getLogger(__name__)

__all__ = ["SIZE_EDGES", "N_BOOT", "LEVEL", "TABLE_COLUMNS", "paired_times", "speed_by_size", "ratio_at",
           "speed_curve_figure", "speed_curve_step"]

#: edges of the training-size bins (samples): [5, 20), [20, 50), ..., [2000, 5000)
SIZE_EDGES = (5, 20, 50, 100, 200, 500, 1000, 2000, 5000)
#: bootstrap resamples of each bin's median ratio, and the interval's level
N_BOOT = 2000
LEVEL = 0.95
#: the columns of :func:`speed_by_size` after its ``by`` columns
TABLE_COLUMNS = ["method", "comparator", "size_low", "size_high", "n_folds", "n_pairs", "n_failed_method",
                 "n_failed_comparator", "median_n_train", "speed_ratio_median", "speed_ratio_q05", "speed_ratio_q95",
                 "speed_ratio_ci_low", "speed_ratio_ci_high", "median_time_method_s", "median_time_comparator_s"]


def _check_edges(edges: Sequence[float]) -> np.ndarray:
    e = np.asarray(edges, dtype=float)
    if e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) or e[0] <= 0 or np.any(np.diff(e) <= 0):
        raise ValueError(f"edges: need at least 2 positive, finite, increasing training sizes, got {list(edges)!r}")
    return e


def paired_times(rows: pd.DataFrame, method: str = METHOD, comparator: str = GSTOOLS_METHOD, *,
                 time_col: str = "total_s") -> pd.DataFrame:
    """Per fold in scope (:func:`.comparison.comparator_scope`): the fold keys, ``n_train``, ``ok_method``,
    ``ok_comparator``, ``time_method_s``, ``time_comparator_s`` (column ``time_col`` of each) and
    ``speed_ratio`` = time_comparator_s / time_method_s (NaN unless both succeeded)."""
    for col in ("method", "n_train", time_col):
        if col not in rows.columns:
            raise ValueError(f"rows: no {col!r} column (per-fold rows of quality.evaluate_methods needed)")
    scoped, _, _ = comparator_scope(rows, method, comparator)
    keys = [c for c in FOLD_KEYS if c in scoped.columns]
    p = paired_folds(scoped.assign(total_s=scoped[time_col].astype(float)), method, comparator)
    n_train = (scoped[scoped["method"].isin([method, comparator])]
               .groupby(keys, sort=False, dropna=False)["n_train"].first().reset_index())
    p = p.merge(n_train, on=keys, how="left")
    out = p[keys + ["n_train"]].copy()
    out["ok_method"] = p["ok_method"]
    out["ok_comparator"] = p["ok_baseline"]
    out["time_method_s"] = p["time_method_s"]
    out["time_comparator_s"] = p["time_baseline_s"]
    out["speed_ratio"] = p["speed_ratio"]
    return out


def speed_by_size(rows: pd.DataFrame, method: str = METHOD, comparator: str = GSTOOLS_METHOD,
                  edges: Sequence[float] = SIZE_EDGES, seed: int = 0, *, by: Sequence[str] = (),
                  time_col: str = "total_s", n_boot: int = N_BOOT, level: float = LEVEL) -> pd.DataFrame:
    """The paired speed ratio time(comparator) / time(method) per training-size bin (see the module).

    ``rows``: per-fold rows of `quality.evaluate_methods` (real links or stress set); ``by``: columns
    of ``rows`` to bin separately (e.g. ``("dataset",)``; default: all rows pooled); ``time_col``:
    the time compared (``total_s``; ``total_first_s`` for the minimum of the first 3 runs).
    Returns one row per group and non-empty bin: the ``by`` columns, then ``TABLE_COLUMNS``.
    """
    from ..claims.stats import paired_bootstrap

    e = _check_edges(edges)
    by = list(by)
    missing = [c for c in by if c not in rows.columns]
    if missing:
        raise ValueError(f"by: columns {missing} not in the rows")
    folds = paired_times(rows, method, comparator, time_col=time_col)
    if by:
        extra = [c for c in by if c not in folds.columns]
        if extra:
            raise ValueError(f"by: {extra} are not fold keys {FOLD_KEYS}")
    bins = np.searchsorted(e, folds["n_train"].to_numpy(dtype=float), side="right") - 1
    folds = folds.assign(_bin=np.where((bins >= 0) & (bins < e.size - 1), bins, -1))
    recs = []
    groups = folds.groupby(by, sort=True, dropna=False) if by else [((), folds)]
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        for i, b in g[g["_bin"] >= 0].groupby("_bin", sort=True):
            both = b["ok_method"] & b["ok_comparator"]
            pb = b[both]
            r = pb["speed_ratio"].to_numpy(dtype=float)
            rec: dict[str, Any] = dict(zip(by, key))
            rec.update(method=method, comparator=comparator, size_low=float(e[i]), size_high=float(e[i + 1]),
                       n_folds=int(len(b)), n_pairs=int(both.sum()), n_failed_method=int((~b["ok_method"]).sum()),
                       n_failed_comparator=int((~b["ok_comparator"]).sum()),
                       median_n_train=float(b["n_train"].median()))
            if r.size:
                ci = paired_bootstrap(r, statistic="median", level=level, n_boot=n_boot, seed=int(seed) + int(i))
                rec.update(speed_ratio_median=float(np.median(r)), speed_ratio_q05=float(np.quantile(r, 0.05)),
                           speed_ratio_q95=float(np.quantile(r, 0.95)), speed_ratio_ci_low=float(ci.ci_low),
                           speed_ratio_ci_high=float(ci.ci_high),
                           median_time_method_s=float(pb["time_method_s"].median()),
                           median_time_comparator_s=float(pb["time_comparator_s"].median()))
            else:
                rec.update(dict.fromkeys(TABLE_COLUMNS[9:], np.nan))
            recs.append(rec)
    return pd.DataFrame(recs, columns=by + TABLE_COLUMNS)


def ratio_at(rows_or_table: pd.DataFrame, size_m: float, **kwargs) -> dict[str, Any]:
    """The bin of training size ``size_m`` (``size_low <= size_m < size_high``) of a :func:`speed_by_size`
    table, or of the per-fold rows given (binned first, pooled, with ``kwargs`` of :func:`speed_by_size`).

    Returns ``size_m``, ``size_low``/``size_high`` (None when no bin holds it), ``n`` (pairs),
    ``n_folds``, ``n_failed_method``, ``n_failed_comparator``, ``median``, ``ci`` (low, high),
    ``q05``, ``q95`` (NaN without pairs).  A table of several groups (``by``) must be filtered to one
    first: a size held by more than one row is a ValueError.
    """
    size = float(size_m)
    if not (np.isfinite(size) and size > 0):
        raise ValueError(f"size_m: must be a positive training size, got {size_m!r}")
    tab = rows_or_table if "speed_ratio_median" in rows_or_table.columns else speed_by_size(rows_or_table, **kwargs)
    hit = tab[(tab["size_low"] <= size) & (size < tab["size_high"])]
    nan = float("nan")
    if not len(hit):
        return dict(size_m=size, size_low=None, size_high=None, n=0, n_folds=0, n_failed_method=0,
                    n_failed_comparator=0, median=nan, ci=(nan, nan), q05=nan, q95=nan)
    if len(hit) > 1:
        groups = [c for c in tab.columns if c not in TABLE_COLUMNS]
        raise ValueError(f"size_m = {size:g} is in {len(hit)} rows of the table (groups {groups}): "
                         "filter it to one group first")
    r = hit.iloc[0]
    return dict(size_m=size, size_low=float(r["size_low"]), size_high=float(r["size_high"]), n=int(r["n_pairs"]),
                n_folds=int(r["n_folds"]), n_failed_method=int(r["n_failed_method"]),
                n_failed_comparator=int(r["n_failed_comparator"]), median=float(r["speed_ratio_median"]),
                ci=(float(r["speed_ratio_ci_low"]), float(r["speed_ratio_ci_high"])),
                q05=float(r["speed_ratio_q05"]), q95=float(r["speed_ratio_q95"]))


def _runs_text(rows: pd.DataFrame) -> str:
    if "timing_runs" not in rows.columns or not len(rows):
        return "runs not recorded"
    runs = sorted({int(v) for v in pd.to_numeric(rows["timing_runs"], errors="coerce").dropna()})
    return "min of " + "/".join(map(str, runs)) + " interleaved runs per part" if runs else "runs not recorded"


def speed_curve_figure(panels: dict[str, pd.DataFrame], out_png, method: str = METHOD,
                       comparator: str = GSTOOLS_METHOD, edges: Sequence[float] = SIZE_EDGES, seed: int = 0,
                       n_boot: int = N_BOOT) -> None:
    """One column per panel (title -> per-fold rows): above, each method's time against ``n_train`` over
    the paired folds (log-log); below, the per-fold ratio, and per bin its median, 5-95 % band and the
    bootstrap interval of the median."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import io

    n = max(1, len(panels))
    fig, axes = plt.subplots(2, n, figsize=(4.6 * n, 7.6), squeeze=False, sharex=True)
    for j, (title, rows) in enumerate(panels.items()):
        top, bot = axes[0][j], axes[1][j]
        folds = paired_times(rows, method, comparator)
        pb = folds[folds["ok_method"] & folds["ok_comparator"]]
        top.loglog(pb["n_train"], pb["time_comparator_s"], "s", ms=3, alpha=0.45, color="tab:red", label=comparator)
        top.loglog(pb["n_train"], pb["time_method_s"], "o", ms=3, alpha=0.45, color="tab:blue", label=method)
        top.set_title(f"{title}: {len(pb)} paired folds ({_runs_text(rows)})", fontsize=9)
        top.set_ylabel("fit + prediction wall time (s)")
        top.grid(True, which="major", alpha=0.3)
        top.legend(fontsize=7, loc="upper left")
        tab = speed_by_size(rows, method, comparator, edges, seed, n_boot=n_boot)
        bot.loglog(pb["n_train"], pb["speed_ratio"], ".", ms=3, alpha=0.35, color="0.4", label="fold")
        t = tab[tab["n_pairs"] > 0]
        for k, (_, r) in enumerate(t.iterrows()):
            lo, hi = r["size_low"], r["size_high"]
            x = float(np.sqrt(lo * hi))
            bot.fill_between([lo, hi], r["speed_ratio_q05"], r["speed_ratio_q95"], color="tab:green", alpha=0.18,
                             lw=0, label="5-95 % of the bin's folds" if k == 0 else None)
            bot.plot([lo, hi], [r["speed_ratio_median"]] * 2, color="tab:green", lw=1.5)
            bot.errorbar([x], [r["speed_ratio_median"]], yerr=[[r["speed_ratio_median"] - r["speed_ratio_ci_low"]],
                                                              [r["speed_ratio_ci_high"] - r["speed_ratio_median"]]],
                         fmt="o", color="tab:green", ms=4, capsize=3,
                         label="median, 95 % bootstrap CI" if k == 0 else None)
            bot.annotate(f"n={int(r['n_pairs'])}", (x, r["speed_ratio_median"]), textcoords="offset points",
                         xytext=(0, 7), ha="center", fontsize=6)
        bot.axhline(1.0, color="k", lw=0.8, ls="--")
        for edge in edges:
            bot.axvline(edge, color="0.85", lw=0.5)
        bot.set_xlim(0.8 * edges[0], 1.25 * edges[-1])
        bot.set_xlabel("training samples of the fold (n_train)")
        bot.set_ylabel(f"time({comparator}) / time({method})")
        bot.grid(True, which="major", axis="y", alpha=0.3)
        bot.legend(fontsize=7, loc="best")
    if not panels:
        for ax in axes[:, 0]:
            ax.text(0.5, 0.5, "no comparison ran", ha="center", va="center")
            ax.set_axis_off()
    fig.suptitle("Time against training size, per fold, paired on the same samples (one BLAS thread, same process);"
                 " below: the paired ratio per training-size bin", fontsize=10)
    fig.tight_layout()
    io.save_figure(fig, out_png)


def _read_rows(path) -> pd.DataFrame:
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def speed_curve_step(real_csvs: Sequence[str], stress_csv: str | None, out_png, out_csv, *,
                     size_edges: Sequence[float] = SIZE_EDGES, seed: int = 0, n_boot: int = N_BOOT,
                     method: str = METHOD, comparator: str = GSTOOLS_METHOD) -> None:
    """The figure and the binned table from the real datasets' per-fold rows (``real_csvs``, one file per
    dataset) and the stress set's (``stress_csv``, or None).

    Table rows (``source`` "real", ``dataset`` each real dataset, then "all" pooled over them; ``source``
    "stress", ``dataset`` "stress"): the columns of :func:`speed_by_size`.
    """
    from .. import io

    _check_edges(size_edges)
    panels: dict[str, pd.DataFrame] = {}
    tables = []
    real = [_read_rows(p) for p in real_csvs]
    real = [d for d in real if len(d)]
    if real:
        rows = pd.concat(real, ignore_index=True)
        for ds, d in rows.groupby("dataset", sort=True):
            panels[str(ds)] = d
        tab = speed_by_size(rows, method, comparator, size_edges, seed, by=("dataset",), n_boot=n_boot)
        pooled = speed_by_size(rows, method, comparator, size_edges, seed, n_boot=n_boot).assign(dataset="all")
        tables.append(pd.concat([tab, pooled], ignore_index=True).assign(source="real"))
        _log_scope("real", rows, method, comparator, size_edges)
    if stress_csv:
        rows = _read_rows(stress_csv)
        if len(rows):
            panels["stress set"] = rows
            tables.append(speed_by_size(rows, method, comparator, size_edges, seed, n_boot=n_boot)
                          .assign(dataset="stress", source="stress"))
            _log_scope("stress", rows, method, comparator, size_edges)
    cols = ["source", "dataset"] + TABLE_COLUMNS
    table = pd.concat(tables, ignore_index=True)[cols] if tables else pd.DataFrame(columns=cols)
    speed_curve_figure(panels, out_png, method, comparator, size_edges, seed, n_boot)
    io.write_csv(out_csv, table)
    log.info("%s: %d bins; %s", out_csv, len(table), out_png)


def _log_scope(source: str, rows: pd.DataFrame, method: str, comparator: str, edges: Sequence[float]) -> None:
    _, counts, note = comparator_scope(rows, method, comparator)
    folds = paired_times(rows, method, comparator)
    outside = int(((folds["n_train"] < edges[0]) | (folds["n_train"] >= edges[-1])).sum())
    log.info("%s: %d folds in scope, %d out of scope (%s), %d outside the size edges %s", source, len(folds),
             sum(counts.values()), note or "none", outside, list(edges))
