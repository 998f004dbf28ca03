"""Evaluation of the real-data claims of ch. 2 on the one declared method (issue 12, points 1-3).

Input: the per-fold rows of `quality.run_real_comparison` for every real dataset. The method is
``commaware.claims.ch2.METHOD`` (declared in the registry before the comparison runs); every claim
below is evaluated on that same method, paired fold by fold with gstools universal kriging
(`comparison.paired_summary`):

* ``ch2.matches_gstools_on_real_data`` — max over dataset × scheme of the paired mean
  RMSE(method) − RMSE(gstools) ≤ 0 dB;
* ``ch2.real_data_coverage`` — the method's mean 95 % coverage in [0.92, 0.97] in every group;
* ``ch2.real_data_coverage_t`` — the same band for the original t interval
  (``claims.ch2.T_INTERVAL_METHOD``) it replaced;
* ``ch2.faster_than_gstools`` — min over groups of the median per-fold paired ratio
  time(gstools)/time(method) ≥ ``claims.ch2.MIN_PAIRED_SPEEDUP``; the 5 % quantile and the failed
  folds are reported beside it;
* issue 14, point 2 (new rules, kept beside the old ones): ``ch2.faster_than_gstools_margin`` —
  in every group median ≥ ``MARGIN_MEDIAN_SPEEDUP`` (20) AND 5 % quantile ≥ ``MARGIN_Q05_SPEEDUP``
  (10); ``ch2.matches_gstools_within_0p05`` — paired mean RMSE difference ≤ ``RMSE_TOLERANCE_DB``.

The same three rules (speed margin, accuracy within 0.05 dB, coverage band) on the stress set of
:mod:`.stress` (per campaign × scheme, folds pooled over seeds): :func:`stress_claims`.

Each claim counts the folds behind it (``n_solved``/``n_total``): a passing verdict that rests
on fewer than all folds becomes inconclusive. A claim that does not pass carries a ``why`` built
from these numbers.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import pandas as pd

from ..claims import evaluate, not_computed
from ..claims.ch2 import (ALL_FOLDS_SUFFIX, BASE_DRAWS_SUFFIX, COMPARATOR_CLAIM_IDS, DEFAULT_BUDGET_SUFFIX,
                          FIRST_RUNS_SUFFIX, LOADED_CLAIM_IDS, LOADED_SUFFIX, MARGIN_MEDIAN_SPEEDUP,
                          MARGIN_Q05_SPEEDUP, METHOD, MIN_PAIRED_SPEEDUP, REAL_CLAIM_IDS, RMSE_TOLERANCE_DB,
                          SCOPE_MIN_TRAIN, SPEED_CLAIM_IDS, STRESS_CLAIM_IDS, T_INTERVAL_METHOD, VARIOGRAM_METHOD,
                          VARIOGRAM_SUFFIX, VARIOGRAM_T_METHOD)
from .comparison import FOLD_KEYS, GSTOOLS_METHOD, paired_summary

__all__ = ["real_data_claims", "stress_claims", "training_scope", "base_draws_claims", "first_runs_claims",
           "default_budget_claims", "loaded_claims", "load_slowdown", "REAL_CLAIM_IDS", "STRESS_CLAIM_IDS", "COVERAGE_BAND",
           "VARIOGRAM_METHOD", "VARIOGRAM_T_METHOD", "VARIOGRAM_SUFFIX", "ALL_FOLDS_SUFFIX", "SCOPE_MIN_TRAIN",
           "BASE_DRAWS_SUFFIX", "FIRST_RUNS_SUFFIX", "SPEED_CLAIM_IDS"]

#: the band of both coverage claims (as in their registered rules)
COVERAGE_BAND = (0.92, 0.97)


def _group(row) -> str:
    return "/".join(str(row[c]) for c in ("dataset", "campaign", "scheme") if c in row.index)


def _fold_counts(df: pd.DataFrame, method: str) -> tuple[int, int]:
    from .comparison import _ok

    d = df[df["method"] == method]
    return int(_ok(d).sum()), int(len(d))


def _coverage_claim(claim_id: str, df: pd.DataFrame, method: str) -> dict[str, Any]:
    from .comparison import _ok
    from .quality import TAIL_NOMINAL

    keys = [c for c in ("dataset", "campaign", "scheme") if c in df.columns]
    d = df[(df["method"] == method)]
    if not len(d):
        return not_computed(claim_id, f"the comparison has no rows of method {method!r}")
    d = d[_ok(d)]
    per = {}
    for key, g in d.groupby(keys, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        per["/".join(map(str, key))] = (float(g["coverage95"].mean()),
                                        float(g["msse"].mean()) if "msse" in g else float("nan"),
                                        float(g["beyond_3p29"].mean()) if "beyond_3p29" in g else float("nan"),
                                        int(len(g)))
    n_ok, n_total = _fold_counts(df, method)
    cov = [v[0] for v in per.values()]
    lo, hi = COVERAGE_BAND
    outside = {k: v for k, v in per.items() if not lo <= v[0] <= hi}
    why = None
    if not per:
        why = f"{method} succeeded on none of the {n_total} folds, no coverage to measure."
    elif outside:
        why = "; ".join(
            f"{k}: coverage {c:.4f} {'below' if c < lo else 'above'} the band [{lo}, {hi}] over {n} folds "
            f"(mean squared standardised error {msse:.2f}, 1 if calibrated; {100 * tail:.2f} % of held-out values "
            f"beyond ±3.29σ, {100 * TAIL_NOMINAL:.1f} % for a Gaussian predictor)"
            for k, (c, msse, tail, n) in sorted(outside.items())) + "."
    return evaluate(claim_id, cov if per else None, spread={k: v[0] for k, v in per.items()},
                    n_draws=len(per), why=why, n_solved=n_ok, n_total=n_total,
                    details={"method": method, "folds_per_group": {k: v[3] for k, v in per.items()},
                             "msse": {k: v[1] for k, v in per.items()},
                             "beyond_3p29": {k: v[2] for k, v in per.items()},
                             "beyond_3p29_gaussian": TAIL_NOMINAL})


def _paired(df: pd.DataFrame, method: str):
    """The paired summary of ``method`` (with a ``group`` label), fold counts, failure counts and sentence."""
    ps = paired_summary(df, method)
    ps = ps.assign(group=[_group(r) for _, r in ps.iterrows()])
    n_paired, n_folds = int(ps["n_paired"].sum()), int(ps["n_folds"].sum())
    fail_counts = {g: {"method": int(a), "gstools": int(b), "either": int(c)}
                   for g, a, b, c in zip(ps.group, ps.n_failed_method, ps.n_failed_gstools, ps.n_failed_either)}
    failed = "; ".join(f"{g}: {method} failed on {a}, gstools on {b} of {n} folds"
                       for g, a, b, n in zip(ps.group, ps.n_failed_method, ps.n_failed_gstools, ps.n_folds) if a or b)
    failed = f"Folds where a method failed (counted, kept out of the paired statistic): {failed}." if failed else None
    return ps, n_paired, n_folds, fail_counts, failed


def _why(*parts):
    text = " ".join(p for p in parts if p)
    return text or None


def _accuracy_claim(claim_id: str, ps: pd.DataFrame, bar_db: float, n_paired: int, n_folds: int,
                    fail_counts, failed, method: str) -> dict[str, Any]:
    """Max over groups of the paired mean RMSE(method) − RMSE(gstools) against ``bar_db``."""
    diff = ps.set_index("group")["paired_mean_rmse_diff_db"]
    worst = diff.idxmax() if diff.notna().any() else None
    measured = float(diff.max()) if worst is not None else None
    why = None
    if worst is None:
        why = f"{method} and gstools both succeeded on none of the {n_folds} folds."
    elif measured > bar_db:
        r = ps.set_index("group").loc[worst]
        n_above = int((diff > bar_db).sum())
        why = (f"{worst}: {method}'s RMSE exceeds gstools' by {measured:+.4f} dB on average over {int(r.n_paired)} "
               f"paired folds (95 % bootstrap interval of the mean [{r.rmse_diff_ci_low:+.4f}, "
               f"{r.rmse_diff_ci_high:+.4f}] dB; mean RMSE {r.mean_rmse_method_db:.3f} vs {r.mean_rmse_gstools_db:.3f} "
               f"dB); {n_above} of {len(diff)} groups are above {bar_db:+g} dB.")
    return evaluate(
        claim_id, measured,
        spread={g: {"mean_diff_db": float(v), "ci95": [float(a), float(b)]}
                for g, v, a, b in zip(ps.group, ps.paired_mean_rmse_diff_db, ps.rmse_diff_ci_low, ps.rmse_diff_ci_high)},
        n_draws=n_paired, why=_why(why, failed), n_solved=n_paired, n_total=n_folds,
        details={"method": method, "bar_db": bar_db, "failed_folds": fail_counts})


def _speed_details(ps: pd.DataFrame, fail_counts, method: str) -> dict[str, Any]:
    return {"method": method, "statistic": "median over folds of time(gstools)/time(method), both successful",
            "q05_min_over_groups": float(ps["q05_speed_ratio"].min()) if ps["q05_speed_ratio"].notna().any()
            else None,
            "failed_folds": fail_counts,
            "median_time_s": {g: {"method": float(a), "gstools": float(b)} for g, a, b in
                              zip(ps.group, ps.median_time_method_s, ps.median_time_gstools_s)}}


def _speed_spread(ps: pd.DataFrame) -> dict[str, Any]:
    return {g: {"median": float(m), "q05": float(q), "min": float(mn), "n_paired": int(n)}
            for g, m, q, mn, n in zip(ps.group, ps.median_speed_ratio, ps.q05_speed_ratio, ps.min_speed_ratio,
                                      ps.n_paired)}


def _speed_margin_claim(claim_id: str, ps: pd.DataFrame, n_paired: int, n_folds: int, fail_counts,
                        failed, method: str) -> dict[str, Any]:
    """In every group: median ratio ≥ MARGIN_MEDIAN_SPEEDUP and 5 % quantile ≥ MARGIN_Q05_SPEEDUP (issue 14)."""
    g = ps.set_index("group")
    med, q05 = g["median_speed_ratio"], g["q05_speed_ratio"]
    measured = None
    why = None
    if not med.notna().any():
        why = f"{method} and gstools both succeeded on none of the {n_folds} folds, no paired time ratio."
    else:
        measured = {"min_median": float(med.min()), "min_q05": float(q05.min()),
                    "group_min_median": str(med.idxmin()), "group_min_q05": str(q05.idxmin())}
        bad = g[(med < MARGIN_MEDIAN_SPEEDUP) | (q05 < MARGIN_Q05_SPEEDUP) | med.isna()]
        if len(bad):
            why = (f"{len(bad)} of {len(g)} groups miss the margin (median ≥ {MARGIN_MEDIAN_SPEEDUP:g}×, 5 % quantile "
                   f"≥ {MARGIN_Q05_SPEEDUP:g}×): " + "; ".join(
                       f"{k}: median {r.median_speed_ratio:.2f}×, 5 % quantile {r.q05_speed_ratio:.2f}× over "
                       f"{int(r.n_paired)} paired folds (median time per fold {1e3 * r.median_time_gstools_s:.1f} ms "
                       f"gstools, {1e3 * r.median_time_method_s:.1f} ms {method})"
                       for k, r in bad.sort_values("median_speed_ratio").iterrows()) + ".")
    return evaluate(claim_id, measured, spread=_speed_spread(ps), n_draws=n_paired, why=_why(why, failed),
                    n_solved=n_paired, n_total=n_folds, details=_speed_details(ps, fail_counts, method))


def training_scope(df: pd.DataFrame, method: str, min_train: int = SCOPE_MIN_TRAIN) -> tuple[pd.DataFrame, dict[str, int], str | None]:
    """The folds of ``df`` in the scope of the real-data claims: training sets of at least ``min_train``
    samples (``claims.ch2.SCOPE_MIN_TRAIN``, what every compared method needs), a rule on the design
    (``n_train``) alone, every method's rows alike. Returns (the rows in scope, the number of ``method``'s
    folds out of scope per dataset/scheme group, the sentence naming them or None)."""
    if "n_train" not in df.columns:
        raise ValueError("the per-fold rows have no 'n_train' column (the training-set size of each fold, written "
                         "by quality.evaluate_methods): the training-size scope of the real-data claims needs it")
    small = df["n_train"] < min_train
    out = df[small & (df["method"] == method)]
    counts, sizes = {}, {}
    for key, g in out.groupby([c for c in ("dataset", "link", "scheme") if c in out.columns], sort=True):
        key = "/".join(map(str, key if isinstance(key, tuple) else (key,)))
        counts[key] = int(len(g))
        sizes[key] = sorted({int(n) for n in g["n_train"]})
    note = None
    if counts:
        note = (f"Out of the claim's scope by its design rule (fewer than {min_train} training samples, which no "
                "compared method fits), counted and not evaluated: " + "; ".join(
                    f"{k}: {n} fold{'s' if n > 1 else ''} of {', '.join(map(str, sizes[k]))} training samples"
                    for k, n in counts.items()) + ".")
    return df[~small], counts, note


def real_data_claims(df: pd.DataFrame | None, reason_absent: str = "", *, method: str = METHOD,
                     t_method: str = T_INTERVAL_METHOD, suffix: str = "", all_folds: bool = False,
                     only: Collection[str] | None = None) -> tuple[list[dict[str, Any]], pd.DataFrame | None]:
    """The real-data claims (``REAL_CLAIM_IDS``) from the per-fold rows ``df`` (None/empty: all ``not computed``).

    ``method``/``t_method``: the methods under test (default: the declared ones); ``suffix`` is appended
    to every claim id (``VARIOGRAM_SUFFIX``: the same claims on the estimator before the beta check;
    ``ALL_FOLDS_SUFFIX`` with ``all_folds=True``: the claims as before the training-size scope). Unless
    ``all_folds``, the claims rest on the folds of :func:`training_scope`, the others named in each claim.
    ``only``: the claims (ids of ``REAL_CLAIM_IDS``, without the suffix) to evaluate (None: all).
    Returns the claim results and the paired summary table of ``method`` (None when absent).
    """
    only = _only(REAL_CLAIM_IDS, only)
    ids = [cid + suffix for cid in REAL_CLAIM_IDS if cid in only]
    if df is None or not len(df):
        reason = reason_absent or "no real-data cross-validation ran, nothing to compare against gstools"
        return [not_computed(cid, reason) for cid in ids], None
    if method not in set(df["method"]):
        return [not_computed(cid, f"the comparison has no rows of method {method!r}") for cid in ids], None
    scope_counts, scope_note = {}, None
    if not all_folds:
        df, scope_counts, scope_note = training_scope(df, method)
        if not len(df):
            return [not_computed(cid, scope_note) for cid in ids], None
    claims, ps = _real_data_claims(df, method, t_method, suffix, only)
    for c in claims:
        c["why"] = _why(c.get("why"), scope_note)
        c["details"] = {**(c.get("details") or {}), "out_of_scope_folds": scope_counts,
                        "scope_min_train": None if all_folds else SCOPE_MIN_TRAIN}
    return claims, ps


def _only(ids, only) -> set[str]:
    """The claim ids of ``ids`` in ``only`` (None: all); an id outside ``ids`` is an error."""
    if only is None:
        return set(ids)
    unknown = set(only) - set(ids)
    if unknown:
        raise ValueError(f"only: unknown claim ids {sorted(unknown)}, expected some of {ids}")
    return set(only)


def _real_data_claims(df: pd.DataFrame, method: str, t_method: str, suffix: str, only: set[str]):
    ps, n_paired, n_folds, fail_counts, failed = _paired(df, method)
    claims = []
    if "ch2.matches_gstools_on_real_data" in only:
        claims.append(_accuracy_claim("ch2.matches_gstools_on_real_data" + suffix, ps, 0.0, n_paired, n_folds,
                                      fail_counts, failed, method))
    # ---- coverage of the declared method, and of the original t interval
    if "ch2.real_data_coverage" in only:
        claims.append(_coverage_claim("ch2.real_data_coverage" + suffix, df, method))
    if "ch2.real_data_coverage_t" in only:
        claims.append(_coverage_claim("ch2.real_data_coverage_t" + suffix, df, t_method))
    # ---- speed: median of the per-fold paired ratio, worst group
    med = ps.set_index("group")["median_speed_ratio"]
    slow = med.idxmin() if med.notna().any() else None
    measured = float(med.min()) if slow is not None else None
    why = None
    if slow is None:
        why = f"{method} and gstools both succeeded on none of the {n_folds} folds, no paired time ratio."
    elif measured < MIN_PAIRED_SPEEDUP:
        r = ps.set_index("group").loc[slow]
        n_below = int((med < MIN_PAIRED_SPEEDUP).sum())
        why = (f"{slow}: the median per-fold ratio time(gstools)/time({method}) is {measured:.2f}× < "
               f"{MIN_PAIRED_SPEEDUP:g} over {int(r.n_paired)} paired folds (5 % quantile {r.q05_speed_ratio:.2f}×; "
               f"median time per fold {1e3 * r.median_time_gstools_s:.2f} ms for gstools, "
               f"{1e3 * r.median_time_method_s:.2f} ms for {method}); {n_below} of {len(med)} groups below the bar.")
    if "ch2.faster_than_gstools" in only:
        claims.append(evaluate(
            "ch2.faster_than_gstools" + suffix, measured, spread=_speed_spread(ps),
            n_draws=n_paired, why=_why(why, failed), n_solved=n_paired, n_total=n_folds,
            details=_speed_details(ps, fail_counts, method)))
    # ---- issue 14, point 2: the margin rules
    if "ch2.faster_than_gstools_margin" in only:
        claims.append(_speed_margin_claim("ch2.faster_than_gstools_margin" + suffix, ps, n_paired, n_folds,
                                          fail_counts, failed, method))
    if "ch2.matches_gstools_within_0p05" in only:
        claims.append(_accuracy_claim("ch2.matches_gstools_within_0p05" + suffix, ps, RMSE_TOLERANCE_DB, n_paired,
                                      n_folds, fail_counts, failed, method))
    return claims, ps.drop(columns="group")


def stress_claims(df: pd.DataFrame | None, reason_absent: str = "", *, method: str = METHOD, suffix: str = "",
                  only: Collection[str] | None = None) -> tuple[list[dict[str, Any]], pd.DataFrame | None]:
    """The stress-set claims (``STRESS_CLAIM_IDS``) from the per-fold rows of the stress comparison.

    ``df``: rows of :func:`commaware.channel.stress_quality.stress_comparison` (dataset "stress",
    campaign, scheme, link = campaign/seed, fold). Groups are campaign × scheme, folds pooled over seeds.
    ``method``/``suffix``/``only`` as in :func:`real_data_claims`.
    Returns the claims and the paired summary of ``method`` (None when absent).
    """
    only = _only(STRESS_CLAIM_IDS, only)
    ids = [cid + suffix for cid in STRESS_CLAIM_IDS if cid in only]
    if df is None or not len(df):
        reason = reason_absent or "the stress comparison did not run (channel.stress.enabled is off)"
        return [not_computed(cid, reason) for cid in ids], None
    if method not in set(df["method"]):
        return [not_computed(cid, f"the comparison has no rows of method {method!r}") for cid in ids], None
    ps, n_paired, n_folds, fail_counts, failed = _paired(df, method)
    speed, accuracy, coverage = STRESS_CLAIM_IDS
    claims = []
    if speed in only:
        claims.append(_speed_margin_claim(speed + suffix, ps, n_paired, n_folds, fail_counts, failed, method))
    if accuracy in only:
        claims.append(_accuracy_claim(accuracy + suffix, ps, RMSE_TOLERANCE_DB, n_paired, n_folds, fail_counts, failed,
                                      method))
    if coverage in only:
        claims.append(_coverage_claim(coverage + suffix, df, method))
    return claims, ps.drop(columns="group")


def base_draws_claims(df: pd.DataFrame | None, base_draws: int | None, reason_absent: str = "") -> list[dict[str, Any]]:
    """The stress claims on the draws of the design before issue 14's extra draws (``*_base_draws``):
    the rows of draws (column ``seed``) 0..``base_draws``-1 (channel.stress.seeds; None: every draw)."""
    if df is not None and len(df) and base_draws is not None:
        df = df[df["seed"] < int(base_draws)]
    return stress_claims(df, reason_absent, suffix=BASE_DRAWS_SUFFIX)[0]


def first_runs_claims(real: pd.DataFrame | None, stress: pd.DataFrame | None, no_real: str = "",
                      no_stress: str = "") -> list[dict[str, Any]]:
    """The declared method's speed claims (``SPEED_CLAIM_IDS``) on ``total_first_s``, the minimum of the
    first runs of each part: the timing before issue 14's window (``*_first_runs``), on the real-data
    (training-size scope as the declared claims) and the stress rows."""
    missing = "the comparison rows carry no total_first_s (written before the timing window)"

    def first(df):
        return df.assign(total_s=df["total_first_s"]) if df is not None and "total_first_s" in df else None

    out = real_data_claims(first(real), no_real if real is None else missing, suffix=FIRST_RUNS_SUFFIX,
                           only=[c for c in SPEED_CLAIM_IDS if c in REAL_CLAIM_IDS])[0]
    return out + stress_claims(first(stress), no_stress if stress is None else missing, suffix=FIRST_RUNS_SUFFIX,
                               only=[c for c in SPEED_CLAIM_IDS if c in STRESS_CLAIM_IDS])[0]


def default_budget_claims(real: pd.DataFrame | None, stress: pd.DataFrame | None, no_real: str = "",
                          no_stress: str = "") -> list[dict[str, Any]]:
    """The declared method's claims that compare with gstools (``COMPARATOR_CLAIM_IDS``) on the comparator
    before issue 14's second variogram fit (``*_default_budget``): a gstools row whose fit needed more than
    gstools' default budget (``gstools_max_eval`` > 0) counts as a gstools failure."""
    missing = "the comparison rows carry no gstools_max_eval (written before the second gstools fit)"

    def old(df):
        if df is None or "gstools_max_eval" not in df:
            return None
        refit = (df["method"] == GSTOOLS_METHOD) & (df["gstools_max_eval"].fillna(0) > 0)
        df = df.copy()
        df.loc[refit, ["rmse_db", "coverage95", "total_s"]] = float("nan")
        df.loc[refit, "error"] = "VariogramBudgetError: stopped at gstools' default evaluation budget"
        return df

    out = real_data_claims(old(real), no_real if real is None else missing, suffix=DEFAULT_BUDGET_SUFFIX,
                           only=[c for c in COMPARATOR_CLAIM_IDS if c in REAL_CLAIM_IDS])[0]
    return out + stress_claims(old(stress), no_stress if stress is None else missing, suffix=DEFAULT_BUDGET_SUFFIX,
                               only=[c for c in COMPARATOR_CLAIM_IDS if c in STRESS_CLAIM_IDS])[0]


def loaded_claims(loaded: pd.DataFrame | None, reason_absent: str = "") -> list[dict[str, Any]]:
    """The declared real-data speed claims (``LOADED_CLAIM_IDS``) on the rows of the busy-machine rerun
    (``*_loaded``; rule ``channel_quality_loaded_link``), training-size scope as the declared claims."""
    reason = reason_absent or "the busy-machine rerun did not run (channel.load_check.enabled is off)"
    return real_data_claims(loaded, reason, suffix=LOADED_SUFFIX, only=LOADED_CLAIM_IDS)[0]


def load_slowdown(loaded: pd.DataFrame, quiet: pd.DataFrame, methods: Collection[str] = (METHOD, GSTOOLS_METHOD)
                  ) -> pd.DataFrame:
    """How much the busy machine slowed each method: per dataset x scheme and method, the folds paired
    by their keys (``comparison.FOLD_KEYS``) between the loaded and the quiet rows (both successful), and
    the median and maximum over them of time(loaded)/time(quiet) (``total_s``).  A loaded fold without
    its quiet twin is an error: the two runs must share their design."""
    key = [k for k in FOLD_KEYS if k in loaded.columns] + ["method"]
    missing = [k for k in key + ["total_s"] if k not in quiet.columns] + [
        k for k in ("dataset", "scheme", "total_s") if k not in loaded.columns]
    if missing:
        raise ValueError(f"load_slowdown: the loaded and quiet rows need the columns {key + ['total_s']}, "
                         f"missing {sorted(set(missing))}")
    pick = lambda df: df[df["method"].isin(list(methods))][key + ["total_s"]]  # noqa: E731
    both = pick(loaded).merge(pick(quiet), on=key, how="left", suffixes=("_loaded", "_quiet"),
                              validate="one_to_one", indicator=True)
    orphans = both[both["_merge"] != "both"]
    if len(orphans):
        r = orphans.iloc[0]
        raise ValueError(f"load_slowdown: {len(orphans)} loaded folds have no quiet twin, e.g. "
                         + ", ".join(f"{k} {r[k]}" for k in key))
    both = both[both["total_s_loaded"].notna() & both["total_s_quiet"].notna()]
    both = both.assign(ratio=both["total_s_loaded"] / both["total_s_quiet"])
    return (both.groupby(["dataset", "scheme", "method"], sort=True)["ratio"]
            .agg(n_paired="size", median_slowdown="median", max_slowdown="max").reset_index())
