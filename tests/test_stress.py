"""The stress set of simulated campaigns (issue 14, point 1): every input character the estimators must
handle, scored against the model's truth. No timing here (tests/bench_stress.py times the same set)."""

import numpy as np
import pytest

from commaware.channel.metrics import interval_metrics
from commaware.channel.predict import fit_predict_fast
from commaware.channel.stress import STRESS_NAMES, stress_campaigns
from commaware.claims.ch2 import METHOD

PREDICTOR = METHOD.split("/")[1]


@pytest.fixture(scope="module")
def stress():
    return stress_campaigns(seed=0, scale=0.25)


def test_the_set_has_the_characters_it_promises(stress):
    assert tuple(stress) == STRESS_NAMES
    robot = stress["robot_log"].samples.q
    assert np.unique(robot, axis=0).shape[0] < robot.shape[0]  # exactly repeated positions
    corridor = stress["corridor"].samples.q
    assert np.ptp(corridor[:, 0]) > 20 * np.ptp(corridor[:, 1])
    assert np.ptp(stress["outdoor_sparse"].samples.q) > 1000.0
    assert stress["few"].samples.m == 10 and stress["many"].samples.m == 750
    assert stress["strong_shadowing"].params.xi2_db == 400 * stress["weak_shadowing"].params.xi2_db
    again = stress_campaigns(seed=0, scale=0.25, names=("clustered",))["clustered"]
    assert np.array_equal(again.samples.y_db, stress["clustered"].samples.y_db)  # seeded


@pytest.mark.parametrize("name", STRESS_NAMES)
def test_declared_method_on_every_stress_campaign(stress, name):
    c = stress[name]
    fit, pred = fit_predict_fast(c.samples)
    d = fit.diagnostics
    assert d["converged"] is (d["tau_search"] in ("parabolic", "bound")), d["tau_search"]
    if c.samples.m >= 50:
        assert d["converged"], d["tau_search"]
    # (with 10 samples the decorrelation distance hits its lower bound and the REML profile of tau
    # is flat: the search stops on the grid and the fit says converged=False rather than pretending)
    p = pred.predict(c.test_q, PREDICTOR)
    assert np.all(np.isfinite(p.mean_db)) and np.all(p.var_db > 0)
    met = interval_metrics(p.mean_db, p.var_db, c.test_y_db)
    pl = pred.predict(c.test_q, "prob_pl")
    base = interval_metrics(pl.mean_db, pl.var_db, c.test_y_db)
    # conditioning on the samples (Lemma 2) is never much worse than the path loss alone ...
    assert met["rmse_db"] <= base["rmse_db"] + 0.1, (met["rmse_db"], base["rmse_db"])
    # ... and clearly better where the shadowing is strong and sampled densely enough
    if name in ("clustered", "strong_shadowing"):
        assert met["rmse_db"] < 0.8 * base["rmse_db"], (met["rmse_db"], base["rmse_db"])
    if name == "corridor":  # samples ~1.2 m apart for beta = 3 m: a smaller, still clear gain
        assert met["rmse_db"] < 0.9 * base["rmse_db"], (met["rmse_db"], base["rmse_db"])
    if met["n"] >= 100:  # a coverage estimate worth checking (±0.04 at 1 sigma below 100 points)
        assert 0.85 <= met["coverage95"] <= 0.995, met["coverage95"]


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown stress campaign 'desert'"):
        stress_campaigns(names=("desert",))
    with pytest.raises(ValueError, match="scale must be positive"):
        stress_campaigns(scale=0.0)
