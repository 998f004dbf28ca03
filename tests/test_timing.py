"""The timing rule of the method comparison (commaware.channel.timing; issue 14): counts and minima,
checked on call times given by the test (no clock is read for the pairs)."""

import itertools

import pytest

from commaware.channel.timing import RepeatRule


def test_a_fast_part_runs_until_its_window_is_filled():
    rule = RepeatRule(timing_repeats=3, repeat_below_s=0.5, timing_window_s=0.05, max_timing_runs=100)
    fit, pred = rule.time_pair((0.010, 0.001), lambda: (0.010, 0.001))
    # each call takes 0.011 s: 5 calls fill the 0.05 s window (3 would be the minimum)
    assert (fit.runs, pred.runs) == (5, 5)


def test_a_slow_part_keeps_its_three_runs_and_a_long_one_one():
    rule = RepeatRule(timing_repeats=3, repeat_below_s=0.5, timing_window_s=0.05)
    fit, pred = rule.time_pair((0.2, 0.01), lambda: (0.2, 0.01))
    assert (fit.runs, pred.runs) == (3, 3)  # the window is filled by the first call already
    fit, pred = rule.time_pair((0.6, 0.01), lambda: (0.6, 0.01))
    assert fit.runs == 1 and pred.runs == 3  # a fit above repeat_below_s is not repeated; its prediction is


def test_first_runs_and_all_runs_minima():
    times = iter([(0.009, 0.0009), (0.008, 0.0008), (0.002, 0.0002)] + [(0.005, 0.0005)] * 100)
    rule = RepeatRule(timing_repeats=3, timing_window_s=0.05, max_timing_runs=6)
    fit, pred = rule.time_pair((0.010, 0.001), lambda: next(times))
    assert fit.runs == pred.runs == 6  # the cap
    assert fit.first == pytest.approx(0.008)  # the first 3 runs: 0.010, 0.009, 0.008
    assert fit.best == pytest.approx(0.002)  # all 6 runs
    assert pred.first == pytest.approx(0.0008) and pred.best == pytest.approx(0.0002)


def test_time_counts_the_runs_of_a_callable():
    calls = itertools.count()
    t = RepeatRule(timing_repeats=2, timing_window_s=1e6, max_timing_runs=7).time(1e-9, lambda: next(calls))
    assert t.runs == 7 and next(calls) == 6  # 6 reruns after the first run
    assert t.best <= t.first <= 1e-9
    t = RepeatRule(timing_repeats=2, timing_window_s=0.0).time(1e-9, lambda: None)
    assert t.runs == 2


@pytest.mark.parametrize("kw,msg", [({"timing_repeats": 0}, "timing_repeats"), ({"timing_repeats": 2.0}, "timing_repeats"),
                                    ({"repeat_below_s": float("nan")}, "repeat_below_s"),
                                    ({"timing_window_s": -1.0}, "timing_window_s"),
                                    ({"max_timing_runs": 2}, "max_timing_runs")])
def test_bad_rules_are_refused(kw, msg):
    with pytest.raises(ValueError, match=msg):
        RepeatRule(**kw)
