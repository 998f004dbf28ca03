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


# ----------------------------------------------------------------------------- the paired stress comparison


@pytest.fixture(scope="module")
def corridor_rows():
    from commaware.channel.stress_quality import stress_comparison

    return stress_comparison("corridor", 1, k=3, scale=0.1, max_cv_points=40, max_link_points=50)


def test_stress_comparison_design(corridor_rows):
    from commaware.channel.comparison import paired_summary
    from commaware.channel.stress_quality import STRESS_METHODS
    from commaware.claims.ch2 import T_INTERVAL_METHOD

    df = corridor_rows
    assert {METHOD, T_INTERVAL_METHOD, "gstools/uk"} <= set(STRESS_METHODS) == set(df.method)
    assert set(df.scheme) == {"blocked_k3", "heldout"}
    assert set(df.dataset) == {"stress"} and set(df.campaign) == {"corridor"} and set(df.link) == {"corridor/seed1"}
    cv = df[(df.scheme == "blocked_k3") & (df.method == METHOD)]
    assert len(cv) == 3 and cv.n_link.max() == 40  # the CV subset cap
    assert (cv.n_train + cv.n_test == 40).all()  # every sample is tested exactly once over the folds
    ho = df[(df.scheme == "heldout") & (df.method == METHOD)]
    camp = stress_campaigns(seed=1, names=("corridor",), scale=0.1)["corridor"]
    assert len(ho) == 1 and int(ho.n_train.iloc[0]) == 50 and int(ho.n_test.iloc[0]) == camp.test_q.shape[0]
    # the block side comes from the TRUE beta (3 m): 3 betas, clipped by cv_block_size_m
    assert np.isfinite(cv.block_m).all()
    ps = paired_summary(df, METHOD)
    assert list(ps.n_paired) == [3, 1] and ps.n_failed_either.sum() == 0


def test_stress_comparison_is_deterministic_but_for_the_wall_times(corridor_rows):
    from commaware.channel.stress_quality import stress_comparison

    again = stress_comparison("corridor", 1, k=3, scale=0.1, max_cv_points=40, max_link_points=50)
    from commaware.report.present import is_timing_column

    cols = [c for c in again.columns if not is_timing_column(c)]
    pd_testing = pytest.importorskip("pandas.testing")
    pd_testing.assert_frame_equal(again[cols], corridor_rows[cols])


def test_stress_comparison_bad_arguments():
    from commaware.channel.stress_quality import stress_comparison

    with pytest.raises(ValueError, match="unknown stress campaign 'desert'"):
        stress_comparison("desert", 0)
    with pytest.raises(ValueError, match="k must be an integer >= 2"):
        stress_comparison("few", 0, k=1)
    with pytest.raises(ValueError, match="max_cv_points must be >= 10"):
        stress_comparison("few", 0, max_cv_points=5)


def test_concat_step_keeps_the_order_and_refuses_nothing(tmp_path):
    import pandas as pd

    from commaware.channel.quality_steps import concat_quality_step

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    pd.DataFrame({"link": ["b"], "x": [2]}).to_csv(a, index=False)
    pd.DataFrame({"link": ["a"], "x": [1]}).to_csv(b, index=False)
    concat_quality_step([str(a), str(b)], tmp_path / "out.csv")
    assert list(pd.read_csv(tmp_path / "out.csv").link) == ["b", "a"]
    with pytest.raises(ValueError, match="no per-fold row files"):
        concat_quality_step([], tmp_path / "none.csv")
    assert not (tmp_path / "none.csv").exists()


def test_stress_draws_pool_enough_heldout_values():
    """Issue 14: a campaign is drawn until each scheme pools min_heldout_values held-out values, a rule on
    the sample counts alone (blocked CV: the CV subset; heldout: the truth points)."""
    from commaware.channel.stress import N_TEST, STRESS_NAMES, stress_campaigns, stress_draws

    assert stress_draws("few", 3, min_heldout_values=1000) == 50  # 20 samples, 20 truth points per draw
    assert stress_draws("outdoor_sparse", 3, min_heldout_values=1000) == 7  # 150 per draw
    assert stress_draws("many", 3, max_cv_points=1000, min_heldout_values=1000) == 3  # 400 truth points: 3 x 400
    assert stress_draws("few", 3) == 3  # off: the configured draws
    for name in STRESS_NAMES:
        n = stress_draws(name, 1, scale=0.2, max_cv_points=300, min_heldout_values=500)
        camp = stress_campaigns(seed=0, names=(name,), scale=0.2)[name]
        per_draw = min(camp.samples.m, 300, camp.test_q.shape[0])
        assert camp.test_q.shape[0] == min(camp.samples.m, N_TEST)
        assert n * per_draw >= 500 > (n - 1) * per_draw or n == 1


@pytest.mark.parametrize("kw,msg", [({"seeds": 0}, "seeds"), ({"min_heldout_values": -1}, "min_heldout_values"),
                                    ({"scale": 0.0}, "scale")])
def test_stress_draws_refuses_bad_settings(kw, msg):
    from commaware.channel.stress import stress_draws

    args = dict(seeds=3, min_heldout_values=10) | kw
    seeds = args.pop("seeds")
    with pytest.raises(ValueError, match=msg):
        stress_draws("few", seeds, **args)
