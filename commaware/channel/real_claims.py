"""The ch. 2 comparisons with gstools, decided as registered and as amended (:func:`commaware.claims.decide`).

Input: the per-fold rows of the real-data comparison (`quality.run_real_comparison`), of the stress set
(`stress_quality.stress_comparison`) and of the busy-machine rerun. Each claim of
``commaware.claims.ch2`` (``REAL_CLAIM_IDS``, ``STRESS_CLAIM_IDS``, ``LOADED_CLAIM_IDS``) is ONE claim with
its registered analysis (``Claim.design``) and its amendments; :func:`analyse` is the analysis as a
function of the choices, so :func:`decide` evaluates it as registered (``analysis(0)``) and after each
amendment. The choices it reads (values are the constants of ``claims.ch2``):

* ``draws`` (stress): ``BASE_DRAWS`` keeps the draws ``seed < channel.stress.seeds``; ``HELDOUT_DRAWS`` every draw;
* ``comparator_budget``: ``DEFAULT_BUDGET`` counts a gstools fold refitted beyond gstools' default budget
  (``gstools_max_eval`` > 0) as a gstools failure; ``REFIT_10X`` keeps it;
* ``timing`` (speed): ``FIRST_RUNS`` reads ``total_first_s``, ``INTERLEAVED_RUNS`` ``total_s``;
  ``WINDOW_TIMING`` is not recorded in the rows (its amendment is not replayable);
* ``scope``: ``EVERY_FOLD`` (a refused fold is that method's failure), ``TRAIN_SIZE_SCOPE`` (n_train ≥ 5),
  ``COMPARATOR_REFUSALS`` (`comparison.comparator_scope`: out only the folds every compared method refused);
* ``method``: a method of the rows, or ``BEST_OF_METHODS`` (chosen per group by the paired mean difference);
* ``statistic``: ``PAIRED_MEAN_DIFF`` / ``PAIRED_MEDIAN_RATIO`` / ``UNPAIRED_MEAN_RATIO`` (comparisons, decided
  per group by the seeded 95 % bootstrap interval against ``bar`` with :func:`commaware.claims.evaluate_bar`;
  with ``q05_bar`` also the 5 % quantile of the per-fold paired ratio, a point condition) or
  ``MEAN_COVERAGE`` (the band rule of the claim on the mean coverage per group);
* ``job_schedule``: recorded only (how the rows were produced; never replayable from them).

Each result counts the folds behind it (``n_solved``/``n_total``): a passing verdict that rests on fewer
than all folds in scope becomes inconclusive. ``details["scale"]`` says at which scale it was decided.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import Any

import numpy as np
import pandas as pd

from ..claims import decide, evaluate, evaluate_bar, not_computed
from ..claims import ch2 as c2
from ..claims.ch2 import LOADED_CLAIM_IDS, METHOD, REAL_CLAIM_IDS, STRESS_CLAIM_IDS
from .comparison import FOLD_KEYS, GSTOOLS_METHOD, ok_rows, paired_folds, paired_summary

__all__ = ["analyse", "real_data_claims", "stress_claims", "loaded_claims", "load_slowdown", "REAL_CLAIM_IDS",
           "STRESS_CLAIM_IDS", "LOADED_CLAIM_IDS", "COVERAGE_BAND", "N_BOOT"]

#: the band of the coverage claims (as in their registered rules)
COVERAGE_BAND = c2.COVERAGE_BAND
#: bootstrap resamples of every interval (as `comparison.paired_summary`'s interval of the RMSE difference)
N_BOOT = 2000

_SPEED_STATS = (c2.PAIRED_MEDIAN_RATIO, c2.UNPAIRED_MEAN_RATIO)


class _NotComputed(Exception):
    """The analysis cannot be computed from these rows (the reason is the message)."""


def _group(row) -> str:
    return "/".join(str(row[c]) for c in ("dataset", "campaign", "scheme") if c in row.index)


def _group_keys(df: pd.DataFrame) -> list[str]:
    return [c for c in ("dataset", "campaign", "scheme") if c in df.columns]


def _why(*parts) -> str | None:
    text = " ".join(p for p in parts if p)
    return text or None


def _bar_why(*parts) -> str | None:
    """``why`` for :func:`evaluate_bar`, which appends it to its own reasons and ends them with a period."""
    text = _why(*parts)
    return text.rstrip(".") if text else None


# ----------------------------------------------------------------------------- the choices applied to the rows


def _apply_draws(df: pd.DataFrame, draws: str | None, base_draws: int | None, notes: list[str]) -> pd.DataFrame:
    if draws is None or draws == c2.HELDOUT_DRAWS:
        return df
    if draws != c2.BASE_DRAWS:
        raise ValueError(f"unknown draws choice {draws!r}")
    if base_draws is None:
        return df
    if "seed" not in df.columns:
        raise _NotComputed("the stress rows carry no 'seed' column, so the registered draws (the first "
                           "channel.stress.seeds draws) cannot be selected")
    kept = df[df["seed"] < int(base_draws)]
    if len(kept) < len(df):
        notes.append(f"Draws 0..{int(base_draws) - 1} of every campaign only ({kept['link'].nunique()} of "
                     f"{df['link'].nunique()} drawn campaigns).")
    return kept


def _apply_budget(df: pd.DataFrame, budget: str | None, notes: list[str]) -> pd.DataFrame:
    if budget is None or budget == c2.REFIT_10X:
        return df
    if budget != c2.DEFAULT_BUDGET:
        raise ValueError(f"unknown comparator_budget choice {budget!r}")
    if "gstools_max_eval" not in df.columns:
        raise _NotComputed("the rows carry no gstools_max_eval (written before the second gstools fit), so the "
                           "folds beyond gstools' default budget cannot be told apart")
    refit = (df["method"] == GSTOOLS_METHOD) & (pd.to_numeric(df["gstools_max_eval"], errors="coerce").fillna(0) > 0)
    if refit.any():
        df = df.copy()
        df.loc[refit, ["rmse_db", "coverage95", "total_s"]] = float("nan")
        if "total_first_s" in df.columns:
            df.loc[refit, "total_first_s"] = float("nan")
        df.loc[refit, "error"] = "VariogramBudgetError: beyond gstools' default evaluation budget"
        notes.append(f"{int(refit.sum())} gstools folds needed more than gstools' default variogram budget: "
                     "counted as gstools failures.")
    return df


def _apply_timing(df: pd.DataFrame, timing: str | None) -> pd.DataFrame:
    if timing is None or timing == c2.INTERLEAVED_RUNS:
        return df
    if timing == c2.FIRST_RUNS:
        if "total_first_s" not in df.columns:
            raise _NotComputed("the rows carry no total_first_s, so the registered timing (each part the minimum "
                               "of its first 3 runs) cannot be read")
        return df.assign(total_s=df["total_first_s"])
    if timing == c2.WINDOW_TIMING:
        raise _NotComputed("the 0.03 s timing window is not recorded in these rows")
    raise ValueError(f"unknown timing choice {timing!r}")


def _apply_scope(df: pd.DataFrame, scope: str | None, method: str, notes: list[str]) -> tuple[pd.DataFrame, dict]:
    if scope is None or scope == c2.EVERY_FOLD:
        return df, {}
    if scope == c2.TRAIN_SIZE_SCOPE:
        if "n_train" not in df.columns:
            raise _NotComputed("the rows carry no n_train, so the training-size scope cannot be applied")
        small = df["n_train"] < c2.TRAIN_SIZE_SCOPE_MIN
        out = df[small & (df["method"] == method)]
        counts = {"/".join(map(str, k if isinstance(k, tuple) else (k,))): int(len(g))
                  for k, g in out.groupby([c for c in ("dataset", "link", "scheme") if c in out.columns], sort=True)}
        if counts:
            notes.append(f"Out of scope (fewer than {c2.TRAIN_SIZE_SCOPE_MIN} training samples), counted and not "
                         "evaluated: " + "; ".join(f"{k}: {n} folds" for k, n in counts.items()) + ".")
        return df[~small], counts
    if scope == c2.COMPARATOR_REFUSALS:
        if method == c2.BEST_OF_METHODS:
            raise ValueError("the scope by the comparator's refusals needs one declared method")
        from .comparison import comparator_scope

        kept, counts, note = comparator_scope(df, method, GSTOOLS_METHOD)
        if note:
            notes.append(note)
        return kept, counts
    raise ValueError(f"unknown scope choice {scope!r}")


def _prepare(rows: pd.DataFrame, choices: Mapping[str, Any], base_draws: int | None):
    """The rows of the analysis ``choices`` and the sentences saying what the choices did."""
    notes: list[str] = []
    method = choices["method"]
    if method != c2.BEST_OF_METHODS and method not in set(rows["method"]):
        raise _NotComputed(f"the comparison has no rows of method {method!r}")
    df = _apply_draws(rows, choices.get("draws"), base_draws, notes)
    df = _apply_budget(df, choices.get("comparator_budget"), notes)
    df = _apply_timing(df, choices.get("timing"))
    df, out_of_scope = _apply_scope(df, choices.get("scope"), method, notes)
    if not len(df) or (method != c2.BEST_OF_METHODS and not (df["method"] == method).any()):
        raise _NotComputed(_why("no fold is left in the claim's scope.", *notes))
    return df, notes, out_of_scope


# ----------------------------------------------------------------------------- the statistics


def _fail_sentence(ps: pd.DataFrame, method: str) -> tuple[dict, str | None]:
    counts = {g: {"method": int(a), "gstools": int(b), "either": int(c)}
              for g, a, b, c in zip(ps.group, ps.n_failed_method, ps.n_failed_gstools, ps.n_failed_either)}
    failed = "; ".join(f"{g}: {method} failed on {a}, gstools on {b} of {n} folds"
                       for g, a, b, n in zip(ps.group, ps.n_failed_method, ps.n_failed_gstools, ps.n_folds) if a or b)
    return counts, (f"Folds where a method failed (counted, kept out of the paired statistic): {failed}."
                    if failed else None)


def _summary(df: pd.DataFrame, method: str) -> pd.DataFrame:
    ps = paired_summary(df, method, n_boot=N_BOOT)
    return ps.assign(group=[_group(r) for _, r in ps.iterrows()])


def _best_per_group(df: pd.DataFrame) -> tuple[pd.DataFrame, dict[str, str]]:
    """BEST_OF_METHODS: per group, the commaware method with the lowest paired mean RMSE difference among those
    failing on no more folds than gstools; its row of the paired summary."""
    candidates = sorted(set(df["method"]) - {GSTOOLS_METHOD})
    tables = {m: _summary(df, m).set_index("group") for m in candidates}
    rows, best = [], {}
    groups = sorted(set().union(*(t.index for t in tables.values()))) if tables else []
    for g in groups:
        ok = [(t.loc[g, "paired_mean_rmse_diff_db"], m) for m, t in tables.items() if g in t.index
              and t.loc[g, "n_failed_method"] <= t.loc[g, "n_failed_gstools"]
              and np.isfinite(t.loc[g, "paired_mean_rmse_diff_db"])]
        m = min(ok)[1] if ok else candidates[0]
        best[g] = m
        rows.append(tables[m].loc[[g]].reset_index())
    return (pd.concat(rows, ignore_index=True) if rows else _summary(df, candidates[0])), best


def _accuracy(cid: str, df: pd.DataFrame, choices, notes, details) -> dict[str, Any]:
    method = choices["method"]
    if method == c2.BEST_OF_METHODS:
        ps, best = _best_per_group(df)
        details["best_method"] = best
        label = "the best method"
    else:
        ps, label = _summary(df, method), method
    fail_counts, failed = _fail_sentence(ps, label)
    details["failed_folds"] = fail_counts
    groups = {g: {"estimate": d, "ci_low": lo, "ci_high": hi, "n": n} for g, d, lo, hi, n in
              zip(ps.group, ps.paired_mean_rmse_diff_db, ps.rmse_diff_ci_low, ps.rmse_diff_ci_high, ps.n_paired)}
    details["mean_rmse_db"] = {g: {"method": float(a), "gstools": float(b)} for g, a, b in
                               zip(ps.group, ps.mean_rmse_method_db, ps.mean_rmse_gstools_db)}
    return evaluate_bar(cid, groups, float(choices["bar"]), what="mean paired RMSE difference (dB)",
                        details=details, why=_bar_why(failed, *notes), n_solved=int(ps.n_paired.sum()),
                        n_total=int(ps.n_folds.sum()))


def _unpaired_ratio(tg: np.ndarray, tm: np.ndarray, seed: int) -> tuple[float, float, float]:
    """mean(tg)/mean(tm), each over its own folds, and its seeded bootstrap interval (each side resampled)."""
    if not (len(tg) and len(tm)):
        return (float("nan"),) * 3
    rng = np.random.default_rng(seed)
    bg = tg[rng.integers(0, len(tg), size=(N_BOOT, len(tg)))].mean(axis=1)
    bm = tm[rng.integers(0, len(tm), size=(N_BOOT, len(tm)))].mean(axis=1)
    lo, hi = np.quantile(bg / bm, [0.025, 0.975])
    return float(tg.mean() / tm.mean()), float(lo), float(hi)


def _speed(cid: str, df: pd.DataFrame, choices, notes, details, speed_curve) -> dict[str, Any]:
    from ..claims.stats import paired_bootstrap

    method = choices["method"]
    folds = paired_folds(df, method)
    keys = _group_keys(folds)
    ps = _summary(df, method)
    fail_counts, failed = _fail_sentence(ps, method)
    groups, q05, times = {}, {}, {}
    for i, (key, g) in enumerate(folds.groupby(keys, sort=True)):
        label = "/".join(map(str, key if isinstance(key, tuple) else (key,)))
        both = g[g["ok_method"] & g["ok_baseline"]]
        r = both["speed_ratio"].to_numpy(dtype=float)
        if choices["statistic"] == c2.PAIRED_MEDIAN_RATIO:
            cmp = paired_bootstrap(r, statistic="median", seed=i, n_boot=N_BOOT)
            est, lo, hi = cmp.estimate, cmp.ci_low, cmp.ci_high
        else:
            tg = g.loc[g["ok_baseline"], "time_baseline_s"].to_numpy(dtype=float)
            tm = g.loc[g["ok_method"], "time_method_s"].to_numpy(dtype=float)
            est, lo, hi = _unpaired_ratio(tg, tm, seed=i)
        groups[label] = {"estimate": est, "ci_low": lo, "ci_high": hi, "n": int(len(both))}
        q05[label] = float(np.quantile(r, 0.05)) if len(r) else float("nan")
        times[label] = {"method": float(both["time_method_s"].median()) if len(both) else None,
                        "gstools": float(both["time_baseline_s"].median()) if len(both) else None}
    details.update(statistic=choices["statistic"], q05_paired_ratio=q05, median_time_s=times,
                   failed_folds=fail_counts, speed_by_size=_speed_curve(df, method, speed_curve))
    what = ("median paired speed ratio" if choices["statistic"] == c2.PAIRED_MEDIAN_RATIO
            else "ratio of mean times")
    out = evaluate_bar(cid, groups, float(choices["bar"]), what=what, details=details, why=_bar_why(failed, *notes),
                       n_solved=int(ps.n_paired.sum()), n_total=int(ps.n_folds.sum()))
    if choices.get("q05_bar") is not None:
        out = _tail_condition(out, q05, float(choices["q05_bar"]))
    return out


def _tail_condition(out: dict[str, Any], q05: Mapping[str, float], bar: float) -> dict[str, Any]:
    """The margin rules' second condition: in every group the 5 % quantile of the per-fold paired ratio (its
    point value) is ≥ ``bar``; a group below it fails the claim."""
    out = dict(out)
    low = {g: v for g, v in q05.items() if np.isfinite(v) and v < bar}
    for g, v in q05.items():
        if g in (out.get("spread") or {}):
            out["spread"][g] = {**out["spread"][g], "q05": v, "q05_ok": bool(np.isfinite(v) and v >= bar)}
    out["details"] = {**out["details"], "q05_bar": bar}
    if low:
        out["status"] = "fails"
        tails = "; ".join(f"{g}: {v:.2f}×" for g, v in sorted(low.items()))
        out["why"] = _why(f"{len(low)} of {len(q05)} groups have a 5 % quantile of the per-fold paired ratio below "
                          f"{bar:g}× (the tail condition): {tails}.", out.get("why"))
    return out


def _speed_curve(df: pd.DataFrame, method: str, cfg: Mapping[str, Any] | None) -> dict[str, Any]:
    """The paired ratio time(gstools)/time(method) read off the time-against-size curve
    (`speed_curve.speed_by_size`, every group pooled, bins of channel.speed_curve.size_edges) at the
    training sizes fixed in the registry (``ch2.SPEED_SIZES_M``); a size no bin of this run holds says so."""
    from .speed_curve import N_BOOT as CURVE_BOOT, SIZE_EDGES, ratio_at, speed_by_size

    cfg = dict(cfg or {})
    edges = [float(e) for e in cfg.get("size_edges") or SIZE_EDGES]
    try:
        table = speed_by_size(df, method, GSTOOLS_METHOD, edges, int(cfg.get("seed", 0)),
                              n_boot=int(cfg.get("n_boot", CURVE_BOOT)))
    except ValueError as exc:  # e.g. no fold left once the folds both methods refused are out
        return {"sizes_m": list(c2.SPEED_SIZES_M), "size_edges": edges, "note": f"no curve from these rows: {exc}"}
    at = {}
    for m in c2.SPEED_SIZES_M:
        r = ratio_at(table, m)
        if r["size_low"] is None:
            r["note"] = f"no fold of this run has a training size in the bin of {m} samples"
        elif r["n"] == 0:
            r["note"] = f"the bin of {m} samples holds folds but no pair where both methods succeeded"
        at[str(m)] = r
    return {"sizes_m": list(c2.SPEED_SIZES_M), "size_edges": edges, "at": at}


def _coverage(cid: str, df: pd.DataFrame, choices, notes, details) -> dict[str, Any]:
    from .quality import TAIL_NOMINAL

    method = choices["method"]
    keys = _group_keys(df)
    d = df[df["method"] == method]
    n_ok, n_total = int(ok_rows(d).sum()), int(len(d))
    per = {}
    for key, g in d[ok_rows(d)].groupby(keys, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        per["/".join(map(str, key))] = (float(g["coverage95"].mean()),
                                        float(g["msse"].mean()) if "msse" in g else float("nan"),
                                        float(g["beyond_3p29"].mean()) if "beyond_3p29" in g else float("nan"),
                                        int(len(g)))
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
    details.update(folds_per_group={k: v[3] for k, v in per.items()}, msse={k: v[1] for k, v in per.items()},
                   beyond_3p29={k: v[2] for k, v in per.items()}, beyond_3p29_gaussian=TAIL_NOMINAL)
    return evaluate(cid, [v[0] for v in per.values()] if per else None, spread={k: v[0] for k, v in per.items()},
                    n_draws=len(per), why=_why(why, *notes), n_solved=n_ok, n_total=n_total, details=details,
                    rule=choices["rule"])


# ----------------------------------------------------------------------------- one analysis, and the claims


def _scale(df: pd.DataFrame, scale: Mapping[str, Any] | None) -> dict[str, Any]:
    """At which scale the rows were produced: the configured sizes (``scale``) and what the rows show."""
    out = dict(scale or {})
    if "dataset" in df.columns and "link" in df.columns and "campaign" not in df.columns:
        out["links"] = {str(k): int(v) for k, v in df.groupby("dataset")["link"].nunique().items()}
    if "campaign" in df.columns and "seed" in df.columns:
        out["draws"] = {str(k): int(v) for k, v in df.groupby("campaign")["seed"].nunique().items()}
    if "n_train" in df.columns and len(df):
        out["n_train_range"] = [int(df["n_train"].min()), int(df["n_train"].max())]
    if "timing_runs" in df.columns:
        out["timing_runs_observed"] = sorted({str(v) for v in df["timing_runs"].dropna()})
    return out


def analyse(claim_id: str, rows: pd.DataFrame | None, choices: Mapping[str, Any], *, reason_absent: str = "",
            base_draws: int | None = None, scale: Mapping[str, Any] | None = None,
            speed_curve: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The result of ``claim_id`` on the per-fold ``rows`` under the analysis ``choices``
    (``REGISTRY[claim_id].analysis(k)``); ``not computed`` with the reason when the rows are absent
    (``reason_absent``) or lack what the choices need. ``base_draws``: channel.stress.seeds (the registered
    stress draws); ``scale``: the configured sizes of the run, shown in ``details["scale"]``; ``speed_curve``:
    channel.speed_curve (``size_edges``, ``seed``, ``n_boot``) of the time-against-size curve the speed claims
    read at ``ch2.SPEED_SIZES_M``."""
    if rows is None or not len(rows):
        return not_computed(claim_id, reason_absent or "the comparison rows are absent")
    try:
        df, notes, out_of_scope = _prepare(rows, choices, base_draws)
    except _NotComputed as exc:
        return not_computed(claim_id, str(exc), details={"scale": _scale(rows, scale)})
    details = {"method": choices["method"], "out_of_scope_folds": out_of_scope, "scale": _scale(df, scale)}
    stat = choices["statistic"]
    if stat == c2.MEAN_COVERAGE:
        return _coverage(claim_id, df, choices, notes, details)
    if stat == c2.PAIRED_MEAN_DIFF:
        return _accuracy(claim_id, df, choices, notes, details)
    if stat in _SPEED_STATS:
        return _speed(claim_id, df, choices, notes, details, speed_curve)
    raise ValueError(f"claim {claim_id}: unknown statistic {stat!r}")


def _decide_all(ids: Collection[str], rows, reason_absent: str, **kw) -> list[dict[str, Any]]:
    return [decide(cid, lambda ch, cid=cid: analyse(cid, rows, ch, reason_absent=reason_absent, **kw)) for cid in ids]


def _table(rows: pd.DataFrame | None) -> pd.DataFrame | None:
    """The paired summary of the declared method on every row (the report's table; failures counted)."""
    if rows is None or not len(rows) or METHOD not in set(rows["method"]) or GSTOOLS_METHOD not in set(rows["method"]):
        return None
    return paired_summary(rows, METHOD)


def real_data_claims(df: pd.DataFrame | None, reason_absent: str = "", *, scale: Mapping[str, Any] | None = None,
                     speed_curve: Mapping[str, Any] | None = None) -> tuple[list[dict[str, Any]], pd.DataFrame | None]:
    """The real-data claims (``REAL_CLAIM_IDS``), each decided as registered and as amended, and the paired
    summary of the declared method on every fold (None when absent)."""
    reason = reason_absent or "no real-data cross-validation ran, nothing to compare against gstools"
    return _decide_all(REAL_CLAIM_IDS, df, reason, scale=scale, speed_curve=speed_curve), _table(df)


def stress_claims(df: pd.DataFrame | None, reason_absent: str = "", *, base_draws: int | None = None,
                  scale: Mapping[str, Any] | None = None, speed_curve: Mapping[str, Any] | None = None
                  ) -> tuple[list[dict[str, Any]], pd.DataFrame | None]:
    """The stress-set claims (``STRESS_CLAIM_IDS``) from the rows of `stress_quality.stress_comparison`
    (groups campaign × scheme, folds pooled over the draws); ``base_draws``: channel.stress.seeds, the draws
    of the registered design (None: every draw)."""
    reason = reason_absent or "the stress comparison did not run (channel.stress.enabled is off)"
    return (_decide_all(STRESS_CLAIM_IDS, df, reason, base_draws=base_draws, scale=scale, speed_curve=speed_curve),
            _table(df))


def loaded_claims(loaded: pd.DataFrame | None, reason_absent: str = "", *, scale: Mapping[str, Any] | None = None,
                  speed_curve: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """The busy-machine claims (``LOADED_CLAIM_IDS``) on the rows of the loaded rerun (rule
    ``channel_quality_loaded_link``); not computed with the reason when it did not run."""
    reason = reason_absent or "the busy-machine rerun did not run (channel.load_check.enabled is off)"
    return _decide_all(LOADED_CLAIM_IDS, loaded, reason, scale=scale, speed_curve=speed_curve)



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
