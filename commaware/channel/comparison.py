"""Paired per-fold comparison of one declared method against gstools universal kriging.

The real-data claims of ch. 2 are decided on ONE method declared before
the comparison runs (``commaware.claims.ch2.METHOD``), paired fold by fold with gstools on the
same training and test samples:

* accuracy: per fold, RMSE(method) − RMSE(gstools); its mean over the folds where both
  succeeded, with a seeded 95 % bootstrap interval of that mean (`commaware.claims.stats`);
* coverage: the mean over the method's successful folds of the fraction of held-out
  measurements inside its 95 % interval (`quality.interval_metrics`);
* speed: per fold, the ratio time(gstools) / time(method) of the ``total_s`` column (wall time
  of fit + prediction at the test points, both taken by `quality.evaluate_methods` with the same
  clock in the same process); its median and 5 % quantile over the folds where both succeeded.

Folds where either method failed are counted (``n_failed_method``, ``n_failed_gstools``,
``n_failed_either``), never silently dropped.

Scope: a fold is out of the scope of a comparison only when EVERY compared method
refused it as one it cannot fit (:func:`is_refusal`: too few training samples), decided fold by fold
from the methods' own refusals (column ``refused`` of `quality.evaluate_methods`); a fold refused by
the method under test alone stays in, as a failure of that method (:func:`comparator_scope`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np
import pandas as pd

__all__ = ["paired_folds", "paired_summary", "comparator_scope", "is_refusal", "refusals", "GSTOOLS_METHOD",
           "FOLD_KEYS", "REFUSAL_PATTERNS", "ok_rows"]

GSTOOLS_METHOD = "gstools/uk"
#: the columns that identify one fold (whichever of them the per-fold rows have)
FOLD_KEYS = ("dataset", "campaign", "scheme", "link", "fold")


#: how a compared method refuses a fold as one it cannot fit, in the ``error`` column of
#: `quality.evaluate_methods`: commaware's fitters below ``fit_base.MIN_SAMPLES`` samples
#: ("<link>: the fast fit needs at least 5 samples, got 3", ``fit_base.check_count``) and gstools
#: universal kriging below 4 ("train: <link> has 3 samples, universal kriging needs >= 4",
#: ``kriging_baseline.gstools_universal_kriging``). Any other error is a failure, not a refusal.
REFUSAL_PATTERNS = (
    re.compile(r"needs at least \d+ samples, got \d+"),
    re.compile(r"has \d+ samples, universal kriging needs >= \d+"),
)


def is_refusal(error) -> bool:
    """Whether the ``error`` text of a fold's row is the method refusing too few training samples."""
    return isinstance(error, str) and any(p.search(error) for p in REFUSAL_PATTERNS)


def refusals(df: pd.DataFrame) -> pd.Series:
    """Per row of ``df``: the method refused the fold (column ``refused``, else :func:`is_refusal` of ``error``)."""
    if "refused" in df.columns:
        r = df["refused"]
        if r.dtype == object:  # read back from a CSV with missing values, or "True"/"False" text
            r = r.map(lambda v: v is True or (isinstance(v, str) and v.strip().lower() == "true"))
        return r.fillna(False).astype(bool)
    return df["error"].map(is_refusal).astype(bool)


def comparator_scope(rows: pd.DataFrame, method: str, comparator: str = GSTOOLS_METHOD
                     ) -> tuple[pd.DataFrame, dict[str, int], str | None]:
    """The folds of ``rows`` in the scope of the comparison of ``method`` with ``comparator``.

    A fold (``FOLD_KEYS``) is out of scope only when both ``method`` and ``comparator`` refused it
    (:func:`refusals`: too few training samples for either); a fold refused by one of them only stays in
    scope (a failure of that method), and so does a fold on which a method has no row.
    Returns (every method's rows of the folds in scope; the number of folds out of scope per
    dataset/link/scheme group, keys joined by "/"; one sentence naming them, or None when none is).
    """
    keys = [c for c in FOLD_KEYS if c in rows.columns]
    if not keys:
        raise ValueError(f"rows: none of the fold key columns {FOLD_KEYS} present")
    if "error" not in rows.columns and "refused" not in rows.columns:
        raise ValueError("rows: no 'refused' or 'error' column: the methods' refusals cannot be read")
    for name in (method, comparator):
        if not (rows["method"] == name).any():
            raise ValueError(f"rows: no rows of method {name!r}")
    refused = refusals(rows)
    fold_id = rows[keys].astype(str).agg("\x1f".join, axis=1)  # one text key per fold (NaN-safe)
    per = [set(fold_id[(rows["method"] == name) & refused]) for name in (method, comparator)]
    out = fold_id.isin(per[0] & per[1])
    if not out.any():
        return rows, {}, None
    group = [c for c in ("dataset", "link", "scheme") if c in keys]
    counts: dict[str, int] = {}
    sizes: dict[str, set] = {}
    sel = rows[out & (rows["method"] == method)]
    for key, g in (sel.groupby(group, sort=True) if group else [("all", sel)]):
        key = "/".join(map(str, key if isinstance(key, tuple) else (key,)))
        counts[key] = int(len(g))
        sizes[key] = {int(n) for n in g["n_train"]} if "n_train" in g else set()
    parts = []
    for k, n in counts.items():
        of = f" of {', '.join(map(str, sorted(sizes[k])))} training samples" if sizes[k] else ""
        parts.append(f"{k}: {n} fold{'s' if n > 1 else ''}{of}")
    note = (f"Out of scope, counted and not evaluated: folds that every compared method ({method} and "
            f"{comparator}) refused as too small to fit — " + "; ".join(parts) + ".")
    return rows[~out], counts, note


def ok_rows(d: pd.DataFrame) -> pd.Series:
    e = d["error"]
    return (e.isna() | e.astype(str).eq("")) & d["rmse_db"].notna()


def _total_s(d: pd.DataFrame) -> pd.Series:
    if "total_s" in d.columns:
        return d["total_s"].astype(float)
    return d["fit_s"].astype(float) + d["predict_s"].astype(float)


def paired_folds(df: pd.DataFrame, method: str, baseline: str = GSTOOLS_METHOD) -> pd.DataFrame:
    """One row per fold: the declared ``method`` and the ``baseline`` side by side.

    ``df``: per-fold rows of `quality.evaluate_methods` / `quality.run_real_comparison`.
    Columns: the fold keys, ``ok_method``, ``ok_baseline``, ``rmse_method_db``,
    ``rmse_baseline_db``, ``coverage_method``, ``coverage_baseline``, ``time_method_s``,
    ``time_baseline_s``, ``rmse_diff_db`` (method − baseline) and ``speed_ratio``
    (time_baseline_s / time_method_s); the last two are NaN unless both succeeded.
    A fold missing for either method counts as failed for it.
    """
    keys = [c for c in FOLD_KEYS if c in df.columns]
    if not keys:
        raise ValueError(f"df: none of the fold key columns {FOLD_KEYS} present")
    missing = [c for c in ("method", "rmse_db", "coverage95", "error") if c not in df.columns]
    if missing:
        raise ValueError(f"df: missing columns {missing}")
    for name in (method, baseline):
        if not (df["method"] == name).any():
            raise ValueError(f"df: no rows of method {name!r}")
    d = df.assign(_ok=ok_rows(df), _t=_total_s(df))
    cols = keys + ["_ok", "rmse_db", "coverage95", "_t"]
    a = d.loc[d["method"] == method, cols]
    b = d.loc[d["method"] == baseline, cols]
    if a.duplicated(keys).any() or b.duplicated(keys).any():
        raise ValueError(f"df: several rows per fold for {method!r} or {baseline!r} (fold keys {keys})")
    p = a.merge(b, on=keys, how="outer", suffixes=("_m", "_b"), sort=True)
    out = p[keys].copy()
    out["ok_method"] = p["_ok_m"].fillna(False).astype(bool)
    out["ok_baseline"] = p["_ok_b"].fillna(False).astype(bool)
    out["rmse_method_db"] = p["rmse_db_m"].astype(float)
    out["rmse_baseline_db"] = p["rmse_db_b"].astype(float)
    out["coverage_method"] = p["coverage95_m"].astype(float)
    out["coverage_baseline"] = p["coverage95_b"].astype(float)
    out["time_method_s"] = p["_t_m"].astype(float)
    out["time_baseline_s"] = p["_t_b"].astype(float)
    both = out["ok_method"] & out["ok_baseline"]
    out["rmse_diff_db"] = np.where(both, out["rmse_method_db"] - out["rmse_baseline_db"], np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = out["time_baseline_s"] / out["time_method_s"]
    out["speed_ratio"] = np.where(both & (out["time_method_s"] > 0), ratio, np.nan)
    return out.reset_index(drop=True)


def paired_summary(
    df: pd.DataFrame,
    method: str,
    by: Sequence[str] | None = None,
    baseline: str = GSTOOLS_METHOD,
    seed: int = 0,
    n_boot: int = 2000,
) -> pd.DataFrame:
    """Per group (default: whichever of dataset/campaign/scheme exist): the paired figures of the claims.

    Columns: n_folds, n_paired (both succeeded), n_failed_method, n_failed_gstools,
    n_failed_either, paired_mean_rmse_diff_db and its seeded bootstrap interval
    (rmse_diff_ci_low/high), mean_rmse_method_db / mean_rmse_gstools_db (over the paired
    folds), coverage_method / coverage_gstools (mean over each one's successful folds),
    median_speed_ratio, q05_speed_ratio (5 % quantile), min_speed_ratio,
    median_time_method_s, median_time_gstools_s (over the paired folds).
    """
    from ..claims.stats import paired_bootstrap

    folds = paired_folds(df, method, baseline)
    if by is None:
        by = [c for c in ("dataset", "campaign", "scheme") if c in folds.columns]
    by = list(by)
    rows = []
    groups = folds.groupby(by, sort=True, dropna=False) if by else [((), folds)]
    for i, (key, g) in enumerate(groups):
        key = key if isinstance(key, tuple) else (key,)
        both = g["ok_method"] & g["ok_baseline"]
        pg = g[both]
        rec = dict(zip(by, key))
        rec.update(
            n_folds=int(len(g)),
            n_paired=int(both.sum()),
            n_failed_method=int((~g["ok_method"]).sum()),
            n_failed_gstools=int((~g["ok_baseline"]).sum()),
            n_failed_either=int((~both).sum()),
        )
        if len(pg):
            cmp = paired_bootstrap(pg["rmse_diff_db"].to_numpy(), statistic="mean", seed=seed + i,
                                   n_boot=n_boot)
            r = pg["speed_ratio"].to_numpy(dtype=float)
            rec.update(
                paired_mean_rmse_diff_db=float(pg["rmse_diff_db"].mean()),
                rmse_diff_ci_low=cmp.ci_low,
                rmse_diff_ci_high=cmp.ci_high,
                mean_rmse_method_db=float(pg["rmse_method_db"].mean()),
                mean_rmse_gstools_db=float(pg["rmse_baseline_db"].mean()),
                median_speed_ratio=float(np.median(r)),
                q05_speed_ratio=float(np.quantile(r, 0.05)),
                min_speed_ratio=float(np.min(r)),
                median_time_method_s=float(pg["time_method_s"].median()),
                median_time_gstools_s=float(pg["time_baseline_s"].median()),
            )
        else:
            rec.update(dict.fromkeys(
                ("paired_mean_rmse_diff_db", "rmse_diff_ci_low", "rmse_diff_ci_high", "mean_rmse_method_db",
                 "mean_rmse_gstools_db", "median_speed_ratio", "q05_speed_ratio", "min_speed_ratio",
                 "median_time_method_s", "median_time_gstools_s"), np.nan))
        okm, okb = g[g["ok_method"]], g[g["ok_baseline"]]
        rec["coverage_method"] = float(okm["coverage_method"].mean()) if len(okm) else np.nan
        rec["coverage_gstools"] = float(okb["coverage_baseline"].mean()) if len(okb) else np.nan
        rows.append(rec)
    return pd.DataFrame(rows)
