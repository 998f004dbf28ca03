"""fit_fast's check of the variogram's beta (issue 14): beta_rule="select" against the variogram alone."""

import math

import numpy as np
import pytest

from commaware.channel.fast_fit import FAST_BETA_RULES, FAST_MAX_LAG_FRACTION, FAST_SILL_BETAS, fit_fast
from commaware.channel.fit_base import bbox_diameter
from commaware.channel.predict import fit_predict_fast
from commaware.channel.stress import stress_campaigns
from commaware.channel.stress_quality import stress_folds
from commaware.channel.types import ChannelError


def _blocked_folds(name, seed, k=5):
    """The blocked training sets of the stress comparison of (name, seed) (its own folds, every sample)."""
    f = stress_folds(name, seed, k=k)
    return f.campaign, [f.cv.subset(np.asarray(tr)) for tr, _ in f.blocked]


@pytest.fixture(scope="module")
def strong_seed1():
    return _blocked_folds("strong_shadowing", 1)


def test_bad_beta_rule_is_refused():
    camp = stress_campaigns(seed=0, names=("few",), scale=1.0)["few"]
    with pytest.raises(ValueError, match="beta_rule"):
        fit_fast(camp.samples, beta_rule="reml")
    assert FAST_BETA_RULES == ("variogram", "select")


def test_variogram_rule_is_the_variogram_beta(strong_seed1):
    _, folds = strong_seed1
    for tr in folds:
        f = fit_fast(tr, beta_rule="variogram")
        d = f.diagnostics
        assert f.params.beta_m == d["beta_variogram_m"] and not d["beta_checked"] and d["n_beta_evaluations"] == 1
        assert math.isnan(d["beta_third_m"])


def test_select_takes_the_better_reml_objective_and_only_when_triggered(strong_seed1):
    _, folds = strong_seed1
    n_checked = 0
    for tr in folds:
        v, s = fit_fast(tr, beta_rule="variogram"), fit_fast(tr, beta_rule="select")
        dv, ds = v.diagnostics, s.diagnostics
        assert ds["beta_variogram_m"] == dv["beta_variogram_m"]
        half = FAST_MAX_LAG_FRACTION * bbox_diameter(tr.q)
        triggered = FAST_SILL_BETAS * dv["beta_variogram_m"] > half
        assert math.isnan(ds["beta_third_m"]) is (not triggered)
        if not ds["beta_checked"]:  # nothing compared: the same estimate, bit for bit
            assert s.params == v.params and ds["n_beta_evaluations"] == 1
            continue
        n_checked += 1
        assert ds["n_beta_evaluations"] == 2
        assert s.params.beta_m in (ds["beta_variogram_m"], ds["beta_third_m"])
        # the REML objective at the chosen beta is never above the one at the variogram's beta
        assert ds["objective"] <= dv["objective"] + 1e-9
    assert n_checked >= 1  # the design case: the failure the check was added for


def test_select_moves_the_runaway_beta_towards_the_truth(strong_seed1):
    camp, folds = strong_seed1
    true_log = math.log(camp.params.beta_m)
    moved = 0
    for tr in folds:
        v, s = fit_fast(tr, beta_rule="variogram"), fit_fast(tr, beta_rule="select")
        if s.params.beta_m != v.params.beta_m:
            moved += 1
            assert abs(math.log(s.params.beta_m) - true_log) < abs(math.log(v.params.beta_m) - true_log)
    assert moved >= 1


def test_select_is_deterministic_and_feeds_the_predictor(strong_seed1):
    _, folds = strong_seed1
    tr = folds[0]
    a, pa = fit_predict_fast(tr)
    b, pb = fit_predict_fast(tr)
    assert a.params == b.params
    pts = tr.q[:5] + 0.5
    assert np.array_equal(pa.predict(pts, "prob_plsh_cq").mean_db, pb.predict(pts, "prob_plsh_cq").mean_db)
    # the predictor is built at the selected beta
    v, pv = fit_predict_fast(tr, beta_rule="variogram")
    if v.params.beta_m != a.params.beta_m:
        assert not np.array_equal(pv.predict(pts, "prob_plsh_cq").mean_db, pa.predict(pts, "prob_plsh_cq").mean_db)


def test_few_samples_still_fit_or_refuse_clearly():
    camp = stress_campaigns(seed=2, names=("few",))["few"]
    for m in (camp.samples.m, 5):
        sub = camp.samples.subset(np.arange(m))
        try:
            f = fit_fast(sub)
        except ChannelError as exc:
            assert sub.name in str(exc) or "samples" in str(exc)
        else:
            assert f.params.beta_m > 0 and np.isfinite(f.diagnostics["objective"])
