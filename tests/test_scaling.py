"""Time against m (issue 14, point 3): the design of the study, not its times (no timing assertions beyond
the run counts of the one timing rule, commaware.channel.timing)."""

import numpy as np
import pytest

from commaware.channel.scaling import ACCURACY_COLUMNS, TIME_COLUMNS, m_grid, scaling_study
from commaware.channel.stress import stress_campaigns
from commaware.claims.ch2 import METHOD

GS = "gstools/uk"


def test_m_grid_is_a_log_grid_with_both_ends():
    g = m_grid(2000)
    assert g[0] == 50 and g[-1] == 2000 and g == sorted(set(g))
    ratios = np.diff(np.log10(g))
    assert np.allclose(ratios, ratios[0], atol=0.01)  # evenly spaced in log m (up to rounding)
    assert len(g) == int(np.ceil(np.log10(2000 / 50) * 4)) + 1
    assert m_grid(60) == [50, 60] and m_grid(50) == [50]
    with pytest.raises(ValueError, match="m_max must be an integer >= m_min = 50"):
        m_grid(40)
    with pytest.raises(ValueError, match="m_min must be an integer >= 10"):
        m_grid(100, m_min=5)


@pytest.fixture(scope="module")
def study():
    s = stress_campaigns(seed=0, names=("clustered",), scale=0.5)["clustered"].samples  # 200 samples
    return s, scaling_study(s, "sim", n_test=40, m_min=20, per_decade=2, gstools_max_m=60, timing_runs=4)


def test_gstools_only_up_to_its_cap_and_measured_at_it(study):
    s, (acc, times) = study
    assert list(acc.columns) == ACCURACY_COLUMNS and list(times.columns) == TIME_COLUMNS
    ms = sorted(set(acc.m))
    assert ms[0] == 20 and ms[-1] == s.m - 40 and 60 in ms
    assert sorted(acc[acc.method == GS].m) == [m for m in ms if m <= 60]
    assert sorted(acc[acc.method == METHOD].m) == ms
    assert (acc.error == "").all() and (acc.n_test == 40).all()
    assert (times.total_s > 0).all() and (times.total_first_s >= times.total_s).all()
    assert (times.timing_runs == 4).all()  # both methods at every m: the same count, the configured one
    assert set(zip(times.m, times.method)) == set(zip(acc.m, acc.method))


def test_accuracy_is_deterministic_and_scored_on_one_test_set(study):
    s, (acc, _) = study
    again, _ = scaling_study(s, "sim", n_test=40, m_min=20, per_decade=2, gstools_max_m=60, timing_runs=3)
    assert again.equals(acc)  # accuracy from the first run: the run count changes no number
    # the largest m trains on every sample but the test set: its RMSE is finite and its coverage a fraction
    last = acc[(acc.method == METHOD) & (acc.m == acc.m.max())].iloc[0]
    assert np.isfinite(last.rmse_db) and 0.0 <= last.coverage95 <= 1.0


def test_a_small_link_keeps_four_fifths_for_training():
    s = stress_campaigns(seed=0, names=("clustered",), scale=0.3)["clustered"].samples  # 120 samples
    acc, _ = scaling_study(s, "sim", n_test=200, m_min=50, per_decade=2, gstools_max_m=None, timing_runs=3)
    assert set(acc.n_test) == {24} and acc.m.max() == 96 and acc.m.min() == 50
    assert set(acc[acc.method == GS].m) == set(acc.m)  # no cap: gstools at every m


def test_bad_arguments():
    s = stress_campaigns(seed=0, names=("few",))["few"].samples  # 20 samples
    with pytest.raises(ValueError, match="stress/few: 20 samples, need at least 30"):
        scaling_study(s, "sim")
    big = stress_campaigns(seed=0, names=("clustered",), scale=0.5)["clustered"].samples
    with pytest.raises(ValueError, match="gstools_max_m must be >= 10"):
        scaling_study(big, "sim", n_test=20, gstools_max_m=5)
    with pytest.raises(ValueError, match="timing_runs: must be an integer >= 3"):
        scaling_study(big, "sim", n_test=20, timing_runs=2)
    with pytest.raises(ValueError, match="n_test must be an integer >= 10"):
        scaling_study(big, "sim", n_test=5)


def test_report_table_joins_accuracy_and_min_time(study, tmp_path):
    from commaware.channel.summary import scaling_table

    _, (acc, times) = study
    a, t = tmp_path / "sim.csv", tmp_path / "scaling_sim.csv"
    acc.to_csv(a, index=False)
    times.to_csv(t, index=False)
    tab = scaling_table([str(a)], [str(t)], 60)
    cols = tab["columns"]
    assert cols[:4] == ["source", "link", "m", "method"] and "total_s" in cols and "repeats" not in cols
    assert len(tab["rows"]) == len(acc) and "m ≤ 60" in tab["caption"]
    first = tab["rows"][0]
    row = times[(times.m == first[2]) & (times.method == first[3])].iloc[0]
    assert first[cols.index("total_s")] == pytest.approx(row.total_s, abs=1e-4)
