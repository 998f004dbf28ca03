"""Time against the number of training samples m, declared method vs gstools.

Design: on one link (the largest real link of a dataset, or a simulated campaign when the real data
are absent) a seeded permutation fixes a test set of ``n_test`` held-out samples and, from the other
samples, NESTED training sets: the first m of the permutation for every m of a log grid from
``m_min`` (50) to all remaining samples (:func:`m_grid`). For each m, the declared method
(``commaware.claims.ch2.METHOD``: fit + Lemma 2 prediction at the test points through
`quality.evaluate_methods`) and gstools universal kriging (up to ``gstools_max_m`` training samples,
its O(m³) system being the cost) are timed together at each m by `quality.evaluate_methods`, with the
one rule of every speed comparison (:mod:`.timing`): every part of both methods run ``timing_runs``
times, interleaved, the minimum kept, in the same process with one BLAS thread (the workflow sets it).
Accuracy (RMSE, 95 % coverage on the fixed test set) is that of the first run: deterministic, written
apart from the wall times.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..claims.ch2 import METHOD
from .comparison import GSTOOLS_METHOD
from .timing import TIMING_RUNS, check_timing_runs
from .types import LinkSamples

__all__ = ["m_grid", "scaling_study", "ACCURACY_COLUMNS", "TIME_COLUMNS"]

ACCURACY_COLUMNS = ["source", "link", "m", "method", "n_test", "rmse_db", "coverage95", "error"]
TIME_COLUMNS = ["source", "link", "m", "method", "n_test", "fit_s", "predict_s", "total_s", "total_first_s",
                "timing_runs"]


def m_grid(m_max: int, m_min: int = 50, per_decade: int = 4) -> list[int]:
    """Integers on a log grid from ``m_min`` to ``m_max`` (both included), ``per_decade`` per decade."""
    if not (isinstance(m_min, (int, np.integer)) and m_min >= 10):
        raise ValueError(f"m_min must be an integer >= 10, got {m_min!r}")
    if not (isinstance(m_max, (int, np.integer)) and m_max >= m_min):
        raise ValueError(f"m_max must be an integer >= m_min = {m_min}, got {m_max!r}")
    if not (isinstance(per_decade, (int, np.integer)) and per_decade >= 1):
        raise ValueError(f"per_decade must be a positive integer, got {per_decade!r}")
    n = max(2, int(np.ceil(np.log10(m_max / m_min) * per_decade)) + 1)
    grid = np.unique(np.round(np.geomspace(m_min, m_max, n)).astype(int))
    return [int(v) for v in grid]


def scaling_study(
    samples: LinkSamples,
    source: str,
    *,
    n_test: int = 200,
    m_min: int = 50,
    per_decade: int = 4,
    gstools_max_m: int | None = 2000,
    timing_runs: int = TIMING_RUNS,
    seed=0,
    methods: tuple[str, ...] = (METHOD, GSTOOLS_METHOD),
    progress=None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Accuracy and minimum wall time per m of ``methods`` on nested subsets of ``samples`` (see the module).

    Returns ``(accuracy, times)`` with the columns ``ACCURACY_COLUMNS`` and ``TIME_COLUMNS``; gstools
    rows exist only for m ≤ ``gstools_max_m`` (None: every m); a method that failed at an m has an
    accuracy row with its error and no time row.  ``timing_runs``: see `quality.evaluate_methods`.
    ``progress``: optional callable receiving one line per m.
    """
    from .quality import evaluate_methods

    if not (isinstance(n_test, (int, np.integer)) and n_test >= 10):
        raise ValueError(f"n_test must be an integer >= 10, got {n_test!r}")
    if samples.m < 30:
        raise ValueError(f"{samples.name or 'link'}: {samples.m} samples, need at least 30")
    # a small link keeps 4/5 of its samples for training: at most a fifth is the test set, and the grid
    # then starts at min(m_min, what is left)
    n_test = int(min(n_test, max(10, samples.m // 5)))
    m_min = int(min(m_min, samples.m - n_test))
    timing_runs = check_timing_runs(timing_runs)
    if gstools_max_m is not None and gstools_max_m < 10:
        raise ValueError(f"gstools_max_m must be >= 10 or None, got {gstools_max_m!r}")
    perm = np.random.default_rng(seed).permutation(samples.m)
    test_idx = np.sort(perm[:n_test])
    pool = perm[n_test:]
    acc, times = [], []
    grid = set(m_grid(int(pool.size), m_min, per_decade))
    if gstools_max_m is not None and m_min < gstools_max_m < pool.size:
        grid.add(int(gstools_max_m))  # gstools' last point is measured exactly at its cap
    for m in sorted(grid):
        train_idx = np.sort(pool[:m])
        at_m = [meth for meth in methods
                if not (meth == GSTOOLS_METHOD and gstools_max_m is not None and m > gstools_max_m)]
        rows = evaluate_methods(samples, [(train_idx, test_idx)], at_m, timing_runs=timing_runs)
        for row in rows.itertuples(index=False):
            err = row.error if isinstance(row.error, str) else ""
            acc.append({"source": source, "link": samples.name, "m": m, "method": row.method, "n_test": int(n_test),
                        "rmse_db": float(row.rmse_db), "coverage95": float(row.coverage95), "error": err})
            if not err:
                times.append({"source": source, "link": samples.name, "m": m, "method": row.method,
                              "n_test": int(n_test), "fit_s": float(row.fit_s), "predict_s": float(row.predict_s),
                              "total_s": float(row.total_s), "total_first_s": float(row.total_first_s),
                              "timing_runs": int(row.timing_runs)})
        if progress is not None:
            last = {t["method"]: t["total_s"] for t in times if t["m"] == m}
            progress(f"{source}: m = {m}: " + ", ".join(f"{k} {v:.3f} s" for k, v in sorted(last.items())))
    return pd.DataFrame(acc, columns=ACCURACY_COLUMNS), pd.DataFrame(times, columns=TIME_COLUMNS)
