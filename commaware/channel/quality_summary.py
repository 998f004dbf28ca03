"""Summaries of the per-fold rows of :func:`commaware.channel.quality.evaluate_methods`: per method
and group, accuracy, coverage, time and the speed against gstools (:func:`summarise`), and the quick
goal check of the foundation issue (:func:`goal_check`; the claims use the paired statistics of
:mod:`.comparison` instead, see :mod:`.real_claims`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .comparison import GSTOOLS_METHOD

__all__ = ["summarise", "goal_check"]


def summarise(df: pd.DataFrame, by: Sequence[str] | None = None) -> pd.DataFrame:
    """Per method (and per ``by`` group): accuracy, coverage, time, speed vs gstools.

    ``by`` defaults to whichever of ("dataset", "scheme") are columns of ``df``.
    Columns: n_folds, n_failed, median_rmse_db, mean_rmse_db, mean_coverage95, mean_msse,
    mean_beyond_3p29 (NaN when ``df`` lacks those columns),
    mean_fit_s, mean_predict_s, mean_total_s (per fold), speedup_vs_gstools (mean total
    time of gstools/uk in the same group / that of the method), and
    paired_rmse_minus_gstools_db (mean over the folds where both succeeded of the
    method's RMSE minus gstools' RMSE; <= 0 means at least as accurate). Failed folds
    are counted in n_failed and excluded from the means.
    """
    if by is None:
        by = [c for c in ("dataset", "scheme") if c in df.columns]
    by = list(by)
    fold_keys = [c for c in ("dataset", "scheme", "link", "fold") if c in df.columns]
    d = df.copy()
    d["ok"] = d["error"].fillna("").astype(str).eq("") & d["rmse_db"].notna()
    if "total_s" not in d.columns:  # per-fold rows written before the column existed
        d["total_s"] = d["fit_s"] + d["predict_s"]
    g = d[d["method"] == GSTOOLS_METHOD]
    out = []
    for key, grp in d.groupby(by + ["method"], sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        ok = grp[grp["ok"]]
        rec = dict(zip(by + ["method"], key))
        rec.update(
            n_folds=int(len(grp)),
            n_failed=int((~grp["ok"]).sum()),
            median_rmse_db=float(ok["rmse_db"].median()) if len(ok) else np.nan,
            mean_rmse_db=float(ok["rmse_db"].mean()) if len(ok) else np.nan,
            mean_coverage95=float(ok["coverage95"].mean()) if len(ok) else np.nan,
            mean_msse=float(ok["msse"].mean()) if len(ok) and "msse" in ok else np.nan,
            mean_beyond_3p29=float(ok["beyond_3p29"].mean()) if len(ok) and "beyond_3p29" in ok else np.nan,
            mean_fit_s=float(ok["fit_s"].mean()) if len(ok) else np.nan,
            mean_predict_s=float(ok["predict_s"].mean()) if len(ok) else np.nan,
            mean_total_s=float(ok["total_s"].mean()) if len(ok) else np.nan,
        )
        gg = g[g["ok"]]
        for col, val in zip(by, key[:-1]):
            gg = gg[gg[col] == val]
        if len(gg) and len(ok):
            rec["speedup_vs_gstools"] = float(gg["total_s"].mean() / ok["total_s"].mean())
            paired = ok.merge(gg[fold_keys + ["rmse_db"]], on=fold_keys, suffixes=("", "_gs"))
            rec["paired_rmse_minus_gstools_db"] = (
                float((paired["rmse_db"] - paired["rmse_db_gs"]).mean()) if len(paired) else np.nan
            )
        else:
            rec["speedup_vs_gstools"] = np.nan
            rec["paired_rmse_minus_gstools_db"] = np.nan
        out.append(rec)
    return pd.DataFrame(out)


def goal_check(
    summary: pd.DataFrame,
    method: str = "ml/prob_plsh",
    coverage_band: tuple[float, float] = (0.92, 0.97),
    min_speedup: float = 10.0,
) -> pd.DataFrame:
    """The issue's goal per summary group: RMSE <= gstools (paired), coverage in band, >= 10x faster.

    A quick look only: its speed test is the ratio of unpaired mean times (``speedup_vs_gstools``).
    The claims are decided on the declared method with the per-fold paired ratio and the paired RMSE
    difference of :func:`commaware.channel.comparison.paired_summary` (:mod:`.real_claims`).

    ``summary`` is the output of `summarise`; the gstools/uk figures of the same group are
    joined as ``gstools_*`` columns so that one row shows both methods side by side.
    """
    by = [c for c in ("dataset", "scheme") if c in summary.columns]
    s = summary[summary["method"] == method].copy()
    gs = summary[summary["method"] == GSTOOLS_METHOD][by + ["mean_rmse_db", "mean_coverage95", "mean_total_s", "n_failed"]]
    gs = gs.rename(columns={c: f"gstools_{c}" for c in gs.columns if c not in by})
    if by:
        s = s.merge(gs, on=by, how="left")
    s["rmse_ok"] = s["paired_rmse_minus_gstools_db"] <= 0.0
    s["coverage_ok"] = s["mean_coverage95"].between(*coverage_band)
    s["speed_ok"] = s["speedup_vs_gstools"] >= min_speedup
    s["goal_met"] = s["rmse_ok"] & s["coverage_ok"] & s["speed_ok"]
    return s.reset_index(drop=True)
