"""The one timing rule of every speed comparison (commaware.channel.timing; issue 25, point 2): every part
of every compared method is run exactly ``timing_runs`` times, interleaved across the methods, its time
the minimum; the same count for commaware and gstools on every fold."""

import numpy as np
import pytest

from commaware.channel.timing import FIRST_RUNS, TIMING_RUNS, InterleavedRuns, PartTime, check_timing_runs
from commaware.claims.ch2 import METHOD

GS = "gstools/uk"


def test_the_rule_defaults_to_five_runs_and_keeps_the_first_three():
    assert TIMING_RUNS == 5 and FIRST_RUNS == 3
    t = PartTime.of([0.010, 0.009, 0.008, 0.002, 0.005])
    assert (t.best, t.first, t.runs) == (0.002, 0.008, 5)


def test_every_task_runs_the_same_number_of_times_interleaved():
    calls = []
    runs = InterleavedRuns(4)
    a = runs.add((0.3,), lambda: calls.append("A") or (0.1,))  # a slow part ...
    b = runs.add((0.001, 0.0002), lambda: calls.append("B") or (0.002, 0.0001))  # ... and a fast two-part call
    c = runs.add((1e-5,), lambda: calls.append("C") or (2e-5,))
    times = runs.run()
    assert calls == ["A", "B", "C"] * 3  # runs 2, 3, 4 of every task, round by round: no window, no cap, no cut
    (ta,), (tb_fit, tb_pred), (tc,) = times[a], times[b], times[c]
    assert ta.runs == tb_fit.runs == tb_pred.runs == tc.runs == 4
    assert (ta.best, ta.first) == (0.1, 0.1)
    assert (tb_fit.best, tb_fit.first) == (0.001, 0.001) and tb_pred.best == 0.0001
    assert (tc.best, tc.first) == (1e-5, 1e-5)


def test_first_runs_minimum_is_never_below_the_minimum_of_all_runs():
    seq = iter([(0.004,), (0.006,), (0.001,), (0.003,)])
    runs = InterleavedRuns(5)
    runs.add((0.005,), lambda: next(seq))
    ((t,),) = runs.run()
    assert t.first == 0.004 and t.best == 0.001 and t.runs == 5 and t.first >= t.best


def test_a_task_must_keep_its_number_of_parts():
    runs = InterleavedRuns(3)
    runs.add((0.1, 0.2), lambda: (0.1,))
    with pytest.raises(ValueError, match="returned 1 part times, its first run 2"):
        runs.run()


@pytest.mark.parametrize("bad", [0, 2, 2.5, True, False, -5, "5", None])
def test_bad_timing_runs_is_a_value_error_naming_it(bad):
    with pytest.raises(ValueError, match=r"timing_runs: must be an integer >= 3"):
        check_timing_runs(bad)
    with pytest.raises(ValueError, match="timing_runs"):
        InterleavedRuns(bad)


def test_numpy_integers_are_accepted():
    assert check_timing_runs(np.int64(7)) == 7 and isinstance(check_timing_runs(np.int64(7)), int)


@pytest.fixture(scope="module")
def stress_rows():
    from commaware.channel.stress_quality import stress_comparison

    return stress_comparison("corridor", 1, k=3, scale=0.1, max_cv_points=40, max_link_points=50,
                             methods=(METHOD, "fast/prob_plsh", GS), timing_runs=4)


def test_both_methods_get_the_configured_runs_on_every_fold(stress_rows):
    """A comparison on a small simulated campaign: commaware's and gstools' timing_runs are equal on every
    fold and equal the configured number; total_first_s (first 3 runs) is never below total_s."""
    df = stress_rows
    assert set(df["method"]) == {METHOD, "fast/prob_plsh", GS}
    assert df["timing_runs"].dtype.kind == "i"
    for _, fold in df.groupby(["scheme", "fold"]):
        assert fold["timing_runs"].nunique() == 1 and int(fold["timing_runs"].iloc[0]) == 4
        assert set(fold["method"]) >= {METHOD, GS}
    ok = df["error"] == ""
    assert ok.all()
    assert (df["total_first_s"] >= df["total_s"]).all() and (df["total_s"] > 0).all()
    np.testing.assert_allclose(df["total_s"], df["fit_s"] + df["predict_s"])


def test_the_runs_are_interleaved_across_methods(monkeypatch):
    """Run 1 of every part (fit, prediction, gstools call) in the order of the methods, then run 2 of every
    part, ...: the calls recorded through a wrapped fitter, predictor and gstools."""
    from commaware.channel import kriging_baseline
    from commaware.channel.fit import fit_fast
    from commaware.channel.predict import ChannelPredictor
    from commaware.channel.quality import evaluate_methods

    calls = []
    gs_call = kriging_baseline.gstools_universal_kriging
    predict = ChannelPredictor.predict

    def recorded_gstools(*a, **kw):
        calls.append("gstools")
        return gs_call(*a, **kw)

    def recorded_predict(self, *a, **kw):
        calls.append("predict")
        return predict(self, *a, **kw)

    monkeypatch.setattr(kriging_baseline, "gstools_universal_kriging", recorded_gstools)
    monkeypatch.setattr(ChannelPredictor, "predict", recorded_predict)
    fitters = {"rec": lambda s: calls.append("fit") or fit_fast(s)}
    rng = np.random.default_rng(2)
    q = rng.uniform(0, 20, size=(40, 2))
    y = -40 - 20 * np.log10(np.maximum(np.linalg.norm(q - 10, axis=1), 1)) + rng.normal(0, 2, 40)
    from commaware.channel.types import LinkSamples

    samples = LinkSamples(q=q, y_db=y, q_b=np.array([10.0, 10.0]), name="t")
    df = evaluate_methods(samples, [(np.arange(25), np.arange(25, 40))], ["rec/prob_plsh", GS], fitters=fitters,
                          timing_runs=5)
    assert (df["error"] == "").all() and list(df["timing_runs"]) == [5, 5]
    assert calls == ["fit", "predict", "gstools"] * 5


def test_the_workflow_passes_the_configured_runs_to_every_comparison():
    """The real-link comparison and its loaded rerun (link_kwargs), the stress set and the scaling study read
    channel.quality.timing_runs (the scaling rule adds it to channel.scaling's mapping)."""
    from commaware.channel.quality_steps import link_kwargs, scaling_kwargs

    quality = dict(kfold=3, block_betas=3.0, min_block_m=2.0, holdout_fractions=[0.1], holdout_repeats=1,
                   timing_runs=7)
    assert link_kwargs(quality)["timing_runs"] == 7
    assert link_kwargs({k: v for k, v in quality.items() if k != "timing_runs"})["timing_runs"] == TIMING_RUNS
    scaling = dict(n_test=100, m_min=50, per_decade=2, gstools_max_m=300, seed=3, timing_runs=7)
    assert scaling_kwargs(scaling)["timing_runs"] == 7
