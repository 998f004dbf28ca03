"""The timing rule of the method comparison (:func:`.quality.evaluate_methods`; issue 14).

Every part of a method (the fit, the prediction at the test points) is run until its runs number at
least ``timing_repeats`` and together took at least ``timing_window_s`` of wall time, at most
``max_timing_runs`` runs, and only while its best run is below ``repeat_below_s`` (a long run is not
made noisier by a scheduler tick); its time is the minimum over the runs.  The window gives a short
part the protection against a disturbance of a few milliseconds that a long one has: three runs of a
3 ms fit all fall inside one such disturbance, three runs of a 60 ms fit do not.  The minimum over
the first ``timing_repeats`` runs alone (the rule before the window) is kept beside it.

The same rule for gstools, whose API runs both parts in one call (:meth:`RepeatRule.time_pair`):
there a part's runs take the calls' whole time.  Wall clock: ``time.perf_counter``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time
from collections.abc import Callable

__all__ = ["RepeatRule", "PartTime", "TIMING_REPEATS", "REPEAT_BELOW_S", "TIMING_WINDOW_S", "MAX_TIMING_RUNS"]

#: a part is run at least this many times (issue 14: the minimum of a few repeats) ...
TIMING_REPEATS = 3
#: ... but repeated only while a run takes less than this (s): long runs are not noisy ...
REPEAT_BELOW_S = 0.5
#: ... and, below that, until its runs together take at least this wall time (s): a fast part's minimum
#: is taken over as long a stretch of the machine's time as a slow part's three runs ...
TIMING_WINDOW_S = 0.03
#: ... with at most this many runs.
MAX_TIMING_RUNS = 100


@dataclasses.dataclass(frozen=True)
class PartTime:
    """The time of one part: ``best`` (s) over all ``runs``, ``first`` (s) over the first ``timing_repeats``."""

    best: float
    first: float
    runs: int


@dataclasses.dataclass(frozen=True)
class RepeatRule:
    """How often a part is run and which time is kept (see the module)."""

    timing_repeats: int = TIMING_REPEATS
    repeat_below_s: float = REPEAT_BELOW_S
    timing_window_s: float = TIMING_WINDOW_S
    max_timing_runs: int = MAX_TIMING_RUNS

    def __post_init__(self):
        r = self.timing_repeats
        if not (isinstance(r, numbers.Integral) and not isinstance(r, bool) and r >= 1):
            raise ValueError(f"timing_repeats: must be an integer >= 1, got {r!r}")
        for name in ("repeat_below_s", "timing_window_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")
        n = self.max_timing_runs
        if not (isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= r):
            raise ValueError(f"max_timing_runs: must be an integer >= timing_repeats ({r}), got {n!r}")

    def more(self, runs: int, best: float, spent: float) -> bool:
        """Whether a part measured ``runs`` times (best run ``best`` s, its runs taking ``spent`` s) runs again."""
        return (best < self.repeat_below_s and runs < self.max_timing_runs
                and (runs < self.timing_repeats or spent < self.timing_window_s))

    def time(self, first_s: float, run: Callable[[], object]) -> PartTime:
        """The part whose first run took ``first_s``: ``run()`` again while :meth:`more`."""
        best = first = spent = first_s
        n = 1
        while self.more(n, best, spent):
            t0 = time.perf_counter()
            run()
            t = time.perf_counter() - t0
            best, spent = min(best, t), spent + t
            if n < self.timing_repeats:
                first = min(first, t)
            n += 1
        return PartTime(best, first, n)

    def time_pair(self, first: tuple[float, float], call: Callable[[], tuple[float, float]]) -> tuple[PartTime, PartTime]:
        """Two parts measured by one call (``call()`` returns both times; the first call's are ``first``):
        the call runs again while either part needs a run, and each part counts only the calls it needed."""
        best, firsts, runs = list(first), list(first), [1, 1]
        spent = [first[0] + first[1]] * 2
        while True:
            need = [self.more(runs[i], best[i], spent[i]) for i in (0, 1)]
            if not any(need):
                break
            times = call()
            for i in (0, 1):
                if need[i]:
                    if runs[i] < self.timing_repeats:
                        firsts[i] = min(firsts[i], times[i])
                    best[i], runs[i], spent[i] = min(best[i], times[i]), runs[i] + 1, spent[i] + times[0] + times[1]
        return PartTime(best[0], firsts[0], runs[0]), PartTime(best[1], firsts[1], runs[1])
