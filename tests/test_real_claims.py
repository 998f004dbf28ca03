"""The real-data claims of ch. 2 on crafted per-fold rows whose verdict is known (issue 12, points 1-3)."""

import numpy as np
import pandas as pd
import pytest

from commaware.channel.comparison import paired_folds, paired_summary
from commaware.channel.quality import REFINED_METHOD
from commaware.channel.real_claims import REAL_CLAIM_IDS, real_data_claims, training_scope
from commaware.claims import REGISTRY
from commaware.claims.ch2 import ALL_FOLDS_SUFFIX, METHOD, SCOPE_MIN_TRAIN, T_INTERVAL_METHOD

GS = "gstools/uk"


def _rows(n_folds=10, rmse_m=3.0, rmse_g=3.1, t_m=0.01, t_g=0.5, cov_m=0.95, cov_t=0.94, fail_m=(), fail_g=(),
          schemes=("blocked_k5", "random_5pct")):
    rows = []
    for sch in schemes:
        for f in range(n_folds):
            jitter = 0.001 * f
            for method, rmse, t, cov, fails in ((METHOD, rmse_m, t_m, cov_m, fail_m),
                                                (T_INTERVAL_METHOD, rmse_m, t_m, cov_t, fail_m),
                                                (GS, rmse_g, t_g, 0.95, fail_g)):
                bad = f in fails
                rows.append({"dataset": "d", "scheme": sch, "link": "l", "fold": f, "method": method,
                             "rmse_db": np.nan if bad else rmse + jitter, "coverage95": np.nan if bad else cov,
                             "msse": 1.0, "beyond_3p29": 0.001, "fit_s": t * 0.8, "predict_s": t * 0.2,
                             "total_s": np.nan if bad else t * (1 + jitter), "error": "ChannelError: x" if bad else "",
                             "n_train": 50, "n_test": 200})
    return pd.DataFrame(rows)


def _by_id(claims):
    return {c["id"]: c for c in claims}


def test_one_declared_method_everywhere():
    assert REFINED_METHOD == METHOD
    for cid in ("ch2.matches_gstools_on_real_data", "ch2.real_data_coverage", "ch2.faster_than_gstools"):
        assert METHOD in REGISTRY[cid].statement
    assert T_INTERVAL_METHOD in REGISTRY["ch2.real_data_coverage"].statement
    assert "AFTER" in REGISTRY["ch2.real_data_coverage"].statement
    assert REGISTRY["ch2.real_data_coverage_t"].rule == REGISTRY["ch2.real_data_coverage"].rule
    assert "paired" in REGISTRY["ch2.faster_than_gstools"].statement


def test_all_hold_on_a_clean_comparison():
    claims, ps = real_data_claims(_rows())
    c = _by_id(claims)
    assert set(c) == set(REAL_CLAIM_IDS)
    assert all(r["status"] == "holds" for r in claims), [(r["id"], r["status"], r["why"]) for r in claims]
    assert c["ch2.faster_than_gstools"]["measured"] == pytest.approx(50.0, rel=0.01)
    assert c["ch2.matches_gstools_on_real_data"]["measured"] == pytest.approx(-0.1)
    assert c["ch2.faster_than_gstools"]["solves"] == {"solved": 20, "total": 20}
    assert list(ps.n_paired) == [10, 10]


def test_speed_is_the_paired_median_not_a_ratio_of_means():
    df = _rows(n_folds=9)
    # one very slow gstools fold inflates the mean ratio, not the median
    gs = (df.method == GS) & (df.fold == 0)
    df.loc[gs, "total_s"] = 100.0
    df.loc[df.method == GS, "total_s"] = df.loc[df.method == GS, "total_s"].where(gs, 0.05)
    c = _by_id(real_data_claims(df)[0])["ch2.faster_than_gstools"]
    assert c["measured"] == pytest.approx(5.0, rel=0.02)  # median 0.05 / 0.01, although the mean ratio is > 100
    assert c["status"] == "fails"
    assert "4.98× < 10" in c["why"]
    assert c["spread"]["d/blocked_k5"]["q05"] <= c["spread"]["d/blocked_k5"]["median"]


def test_accuracy_fails_when_worse_than_gstools_with_a_computed_why():
    c = _by_id(real_data_claims(_rows(rmse_m=3.2))[0])["ch2.matches_gstools_on_real_data"]
    assert c["status"] == "fails"
    assert c["measured"] == pytest.approx(0.1)
    assert "+0.1000 dB" in c["why"]


def test_coverage_and_t_interval_are_separate_claims():
    c = _by_id(real_data_claims(_rows(cov_m=0.95, cov_t=0.90))[0])
    assert c["ch2.real_data_coverage"]["status"] == "holds"
    t = c["ch2.real_data_coverage_t"]
    assert t["status"] == "fails" and "0.9000 below the band" in t["why"]
    assert c["ch2.real_data_coverage"]["details"]["method"] == METHOD


def test_failed_folds_make_a_pass_inconclusive_and_are_counted():
    claims, ps = real_data_claims(_rows(fail_g=(3,)))
    c = _by_id(claims)
    for cid in ("ch2.matches_gstools_on_real_data", "ch2.faster_than_gstools"):
        assert c[cid]["status"] == "inconclusive"
        assert c[cid]["solves"] == {"solved": 18, "total": 20}
        assert "only 18 of 20" in c[cid]["why"]
        assert "d/blocked_k5: fast/prob_plsh_cq failed on 0, gstools on 1 of 10 folds" in c[cid]["why"]
    assert c["ch2.real_data_coverage"]["status"] == "holds"  # the method itself solved every fold
    assert c["ch2.faster_than_gstools"]["details"]["failed_folds"]["d/blocked_k5"] == {
        "method": 0, "gstools": 1, "either": 1}


def test_not_computed_without_data():
    claims, ps = real_data_claims(None, "real data absent")
    assert ps is None
    assert [r["status"] for r in claims] == ["not computed"] * len(REAL_CLAIM_IDS)
    assert all(r["why"] == "real data absent" for r in claims)


def test_paired_folds_refuses_missing_method():
    df = _rows()
    with pytest.raises(ValueError, match="no rows of method 'ml/prob_plsh'"):
        paired_folds(df, "ml/prob_plsh")
    with pytest.raises(ValueError, match="missing columns"):
        paired_folds(df.drop(columns="coverage95"), METHOD)


def test_paired_summary_counts_a_missing_fold_as_failed():
    df = _rows(n_folds=4)
    df = df[~((df.method == GS) & (df.fold == 2) & (df.scheme == "random_5pct"))]
    ps = paired_summary(df, METHOD).set_index("scheme")
    assert ps.loc["random_5pct", "n_failed_gstools"] == 1 and ps.loc["random_5pct", "n_paired"] == 3
    assert ps.loc["blocked_k5", "n_failed_either"] == 0


# ----------------------------------------------------------------------------- issue 14, point 2: the margin rules


def test_margin_rules_are_new_claims_beside_the_old_ones():
    from commaware.claims.ch2 import MARGIN_MEDIAN_SPEEDUP, MARGIN_Q05_SPEEDUP, RMSE_TOLERANCE_DB

    assert (MARGIN_MEDIAN_SPEEDUP, MARGIN_Q05_SPEEDUP, RMSE_TOLERANCE_DB) == (20.0, 10.0, 0.05)
    assert REGISTRY["ch2.faster_than_gstools"].rule == "measured >= 10"
    assert REGISTRY["ch2.matches_gstools_on_real_data"].rule == "measured <= 0"
    for cid in ("ch2.faster_than_gstools_margin", "ch2.matches_gstools_within_0p05", "ch2.stress_speed_margin",
                "ch2.stress_accuracy", "ch2.stress_coverage"):
        assert "issue 14" in REGISTRY[cid].statement and METHOD in REGISTRY[cid].statement
    for cid in ("ch2.stress_speed_margin", "ch2.stress_accuracy", "ch2.stress_coverage"):
        assert "heldout" in REGISTRY[cid].statement and "seeds" in REGISTRY[cid].statement


def _ratio_rows(ratios, rmse_diff=-0.01, schemes=("blocked_k5",)):
    """Crafted per-fold rows whose paired speed ratio of fold f is ratios[f] (gstools 1 s per fold)."""
    rows = []
    for sch in schemes:
        for f, r in enumerate(ratios):
            for method, rmse, t in ((METHOD, 3.0 + rmse_diff, 1.0 / r), (T_INTERVAL_METHOD, 3.0 + rmse_diff, 1.0 / r),
                                    (GS, 3.0, 1.0)):
                rows.append({"dataset": "d", "scheme": sch, "link": "l", "fold": f, "method": method, "rmse_db": rmse,
                             "coverage95": 0.95, "msse": 1.0, "beyond_3p29": 0.001, "fit_s": t, "predict_s": 0.0,
                             "total_s": t, "error": "", "n_train": 50, "n_test": 200})
    return pd.DataFrame(rows)


def test_speed_margin_holds_with_median_and_q05_above_the_bars():
    c = _by_id(real_data_claims(_ratio_rows([25.0] * 20))[0])
    m = c["ch2.faster_than_gstools_margin"]
    assert m["status"] == "holds", m["why"]
    assert m["measured"]["min_median"] == pytest.approx(25.0) and m["measured"]["min_q05"] == pytest.approx(25.0)
    assert m["spread"]["d/blocked_k5"]["n_paired"] == 20
    assert c["ch2.matches_gstools_within_0p05"]["status"] == "holds"


def test_speed_margin_fails_on_a_slow_tail_although_the_median_passes():
    # median 30x, but 3 of 20 folds at 5x: the 5 % quantile is 5x < 10x
    ratios = [30.0] * 17 + [5.0] * 3
    c = _by_id(real_data_claims(_ratio_rows(ratios))[0])
    m = c["ch2.faster_than_gstools_margin"]
    assert m["status"] == "fails"
    assert m["measured"]["min_median"] == pytest.approx(30.0)
    assert m["measured"]["min_q05"] == pytest.approx(5.0)
    assert "5 % quantile 5.00×" in m["why"] and "1 of 1 groups miss the margin" in m["why"]
    assert c["ch2.faster_than_gstools"]["status"] == "holds"  # the old 10x median rule is unaffected


def test_speed_margin_fails_on_the_median_between_10_and_20():
    m = _by_id(real_data_claims(_ratio_rows([15.0] * 20))[0])["ch2.faster_than_gstools_margin"]
    assert m["status"] == "fails" and "median 15.00×" in m["why"]


def test_accuracy_within_0p05_holds_above_0_and_fails_above_0p05():
    c = _by_id(real_data_claims(_ratio_rows([30.0] * 10, rmse_diff=0.03))[0])
    assert c["ch2.matches_gstools_on_real_data"]["status"] == "fails"  # the old <= 0 rule
    assert c["ch2.matches_gstools_within_0p05"]["status"] == "holds"
    c = _by_id(real_data_claims(_ratio_rows([30.0] * 10, rmse_diff=0.08))[0])["ch2.matches_gstools_within_0p05"]
    assert c["status"] == "fails" and "+0.0800 dB" in c["why"] and "above +0.05 dB" in c["why"]


def test_margin_pass_on_fewer_than_all_folds_is_inconclusive():
    df = _ratio_rows([30.0] * 10)
    bad = (df.method == GS) & (df.fold == 4)
    df.loc[bad, "rmse_db"] = np.nan
    df.loc[bad, "error"] = "LinAlgError: singular"
    m = _by_id(real_data_claims(df)[0])["ch2.faster_than_gstools_margin"]
    assert m["status"] == "inconclusive" and m["solves"] == {"solved": 9, "total": 10}
    assert "gstools on 1 of 10 folds" in m["why"]


def _stress_rows(cov=0.95, ratio=40.0, rmse_diff=0.0):
    rows = []
    for camp in ("few", "many"):
        for sch in ("blocked_k5", "heldout"):
            for seed in range(3):
                for f in range(5 if sch == "blocked_k5" else 1):
                    for method, rmse, t, c in ((METHOD, 2.0 + rmse_diff, 1.0 / ratio, cov),
                                               (T_INTERVAL_METHOD, 2.0 + rmse_diff, 1.0 / ratio, cov),
                                               (GS, 2.0, 1.0, 0.95)):
                        rows.append({"dataset": "stress", "campaign": camp, "scheme": sch, "link": f"{camp}/seed{seed}",
                                     "fold": f, "method": method, "rmse_db": rmse, "coverage95": c, "msse": 1.0,
                                     "beyond_3p29": 0.001, "fit_s": t, "predict_s": 0.0, "total_s": t, "error": "",
                                     "n_train": 50, "n_test": 20})
    return pd.DataFrame(rows)


def test_stress_claims_hold_group_per_campaign_and_scheme_pooling_seeds():
    from commaware.channel.real_claims import STRESS_CLAIM_IDS, stress_claims

    claims, ps = stress_claims(_stress_rows())
    c = _by_id(claims)
    assert set(c) == set(STRESS_CLAIM_IDS)
    assert all(r["status"] == "holds" for r in claims), [(r["id"], r["why"]) for r in claims]
    assert sorted(c["ch2.stress_speed_margin"]["spread"]) == ["stress/few/blocked_k5", "stress/few/heldout",
                                                              "stress/many/blocked_k5", "stress/many/heldout"]
    assert c["ch2.stress_speed_margin"]["spread"]["stress/few/blocked_k5"]["n_paired"] == 15  # 5 folds x 3 seeds
    assert c["ch2.stress_speed_margin"]["spread"]["stress/few/heldout"]["n_paired"] == 3
    assert len(ps) == 4


def test_stress_claims_fail_with_a_computed_why():
    from commaware.channel.real_claims import stress_claims

    c = _by_id(stress_claims(_stress_rows(cov=0.85, ratio=8.0, rmse_diff=0.2))[0])
    assert c["ch2.stress_coverage"]["status"] == "fails" and "0.8500 below the band" in c["ch2.stress_coverage"]["why"]
    assert c["ch2.stress_speed_margin"]["status"] == "fails" and "4 of 4 groups" in c["ch2.stress_speed_margin"]["why"]
    assert c["ch2.stress_accuracy"]["status"] == "fails" and "+0.2000 dB" in c["ch2.stress_accuracy"]["why"]


def test_stress_claims_not_computed_without_rows():
    from commaware.channel.real_claims import STRESS_CLAIM_IDS, stress_claims

    claims, ps = stress_claims(None, "stress set off")
    assert ps is None and [r["status"] for r in claims] == ["not computed"] * len(STRESS_CLAIM_IDS)
    assert all(r["why"] == "stress set off" for r in claims)


def _tiny_folds(df, scheme="random_5pct", folds=(0, 1), n_train=3):
    """The rows of ``folds`` of ``scheme`` as folds of ``n_train`` training samples that every method refused."""
    df = df.copy()
    sel = (df.scheme == scheme) & df.fold.isin(folds)
    df.loc[sel, "n_train"] = n_train
    df.loc[sel, ["rmse_db", "coverage95", "total_s"]] = np.nan
    df.loc[sel, "error"] = "ChannelError: needs at least 5 samples"
    return df


def test_training_scope_is_a_rule_on_n_train_for_every_method_alike():
    df = _tiny_folds(_rows())
    kept, counts, note = training_scope(df, METHOD)
    assert (kept.n_train >= SCOPE_MIN_TRAIN).all() and len(kept) == len(df) - 2 * 3  # 2 folds x 3 methods
    assert counts == {"d/l/random_5pct": 2}
    assert "d/l/random_5pct: 2 folds of 3 training samples" in note
    # a fold at the bar is in scope, whatever its outcome: the rule never looks at the result
    at_bar = _tiny_folds(_rows(), n_train=SCOPE_MIN_TRAIN)
    assert len(training_scope(at_bar, METHOD)[0]) == len(at_bar)
    assert training_scope(_rows(), METHOD)[1:] == ({}, None)


def test_folds_no_method_can_fit_are_out_of_scope_named_and_kept_in_the_all_folds_twins():
    df = _tiny_folds(_rows())
    c = _by_id(real_data_claims(df)[0])
    for cid in REAL_CLAIM_IDS:
        assert c[cid]["status"] == "holds", (cid, c[cid]["why"])
        assert "Out of the claim's scope" in c[cid]["why"] and "2 folds of 3 training samples" in c[cid]["why"]
        assert c[cid]["details"]["out_of_scope_folds"] == {"d/l/random_5pct": 2}
    assert c["ch2.faster_than_gstools"]["solves"] == {"solved": 18, "total": 18}
    old = _by_id(real_data_claims(df, suffix=ALL_FOLDS_SUFFIX, all_folds=True)[0])
    assert set(old) == {cid + ALL_FOLDS_SUFFIX for cid in REAL_CLAIM_IDS}
    for cid in ("ch2.matches_gstools_on_real_data", "ch2.faster_than_gstools", "ch2.real_data_coverage"):
        r = old[cid + ALL_FOLDS_SUFFIX]
        assert r["status"] == "inconclusive" and "Out of the claim's scope" not in (r["why"] or "")
    # the twins are registered, on the statement they had before the scope, and the scoped claims disclose it
    for cid in REAL_CLAIM_IDS:
        assert cid + ALL_FOLDS_SUFFIX in REGISTRY
        assert "AFTER a default run" in REGISTRY[cid].statement and cid + ALL_FOLDS_SUFFIX in REGISTRY[cid].statement
        assert "Kept from before" in REGISTRY[cid + ALL_FOLDS_SUFFIX].statement
        assert REGISTRY[cid + ALL_FOLDS_SUFFIX].rule == REGISTRY[cid].rule


def test_scope_still_counts_a_method_failure_on_an_in_scope_fold():
    df = _tiny_folds(_rows(fail_g=(3,)))
    c = _by_id(real_data_claims(df)[0])["ch2.faster_than_gstools"]
    assert c["status"] == "inconclusive" and "gstools on 1 of" in c["why"]


def test_scope_leaving_nothing_is_not_computed():
    df = _rows()
    df["n_train"] = 3
    claims = real_data_claims(df)[0]
    assert all(r["status"] == "not computed" for r in claims) and "Out of the claim's scope" in claims[0]["why"]


def test_scope_needs_the_training_size_column():
    with pytest.raises(ValueError, match="n_train"):
        training_scope(_rows().drop(columns="n_train"), METHOD)


def test_first_runs_twins_time_on_the_first_runs_only():
    """Issue 14's timing window: the *_first_runs twins are the declared speed claims on total_first_s."""
    from commaware.channel.real_claims import SPEED_CLAIM_IDS, first_runs_claims
    from commaware.claims.ch2 import FIRST_RUNS_SUFFIX

    real = _rows()
    real["total_first_s"] = real["total_s"] * np.where(real["method"] == GS, 1.0, 4.0)  # method 4x slower at first
    stress = _stress_rows(ratio=40.0)
    stress["total_first_s"] = stress["total_s"] * np.where(stress["method"] == GS, 1.0, 4.0)
    c = _by_id(first_runs_claims(real, stress))
    assert set(c) == {cid + FIRST_RUNS_SUFFIX for cid in SPEED_CLAIM_IDS}
    assert c["ch2.faster_than_gstools_first_runs"]["measured"] == pytest.approx(50.0 / 4, rel=0.01)
    assert c["ch2.faster_than_gstools_margin_first_runs"]["status"] == "fails"  # 12.5x < 20
    assert c["ch2.stress_speed_margin_first_runs"]["measured"]["min_median"] == pytest.approx(10.0)
    # rows from before the window: not computed, named
    c = _by_id(first_runs_claims(_rows(), None, no_stress="off"))
    assert c["ch2.faster_than_gstools_first_runs"]["status"] == "not computed"
    assert "total_first_s" in c["ch2.faster_than_gstools_first_runs"]["why"]
    assert c["ch2.stress_speed_margin_first_runs"]["why"] == "off"


def test_base_draws_twins_use_the_first_draws_only():
    """Issue 14's extra stress draws: the *_base_draws twins read draws 0..seeds-1 only."""
    from commaware.channel.real_claims import base_draws_claims

    df = _stress_rows()
    df["seed"] = df["link"].str.extract(r"seed(\d+)$")[0].astype(int)
    bad = df["seed"] >= 2  # the extra draws cover badly
    df.loc[bad & (df["method"] == METHOD), "coverage95"] = 0.5
    c = _by_id(base_draws_claims(df, 2))
    assert c["ch2.stress_coverage_base_draws"]["status"] == "holds"
    assert c["ch2.stress_speed_margin_base_draws"]["spread"]["stress/few/blocked_k5"]["n_paired"] == 10  # 5 x 2
    assert _by_id(base_draws_claims(df, None))["ch2.stress_coverage_base_draws"]["status"] == "fails"


def test_scope_is_what_the_fast_fit_needs():
    """The scope's bar restates the fast fit's minimum (fit_base.MIN_SAMPLES): the two cannot drift apart."""
    from commaware.channel.fit_base import MIN_SAMPLES

    assert SCOPE_MIN_TRAIN == MIN_SAMPLES


def test_default_budget_twins_count_second_fits_as_gstools_failures():
    """Issue 14's second gstools fit: the *_default_budget twins count its folds as gstools failures."""
    from commaware.channel.real_claims import default_budget_claims
    from commaware.claims.ch2 import COMPARATOR_CLAIM_IDS, DEFAULT_BUDGET_SUFFIX

    real = _rows()
    real["gstools_max_eval"] = np.where(real["method"] == GS, 0.0, np.nan)
    real.loc[(real["method"] == GS) & (real["fold"] == 3), "gstools_max_eval"] = 3000.0
    stress = _stress_rows()
    stress["gstools_max_eval"] = np.where(stress["method"] == GS, 0.0, np.nan)
    c = _by_id(default_budget_claims(real, stress))
    assert set(c) == {cid + DEFAULT_BUDGET_SUFFIX for cid in COMPARATOR_CLAIM_IDS}
    assert c["ch2.faster_than_gstools_default_budget"]["status"] == "inconclusive"  # 2 of 20 folds lost
    assert c["ch2.faster_than_gstools_default_budget"]["solves"] == {"solved": 18, "total": 20}
    assert c["ch2.stress_speed_margin_default_budget"]["status"] == "holds"  # no second fit there
    # the declared claims keep those folds
    assert _by_id(real_data_claims(real)[0])["ch2.faster_than_gstools"]["status"] == "holds"
    assert _by_id(default_budget_claims(_rows(), None))["ch2.faster_than_gstools_default_budget"]["status"] == "not computed"


def test_loaded_twins_are_the_declared_speed_claims_on_the_loaded_rows():
    """Issue 14's busy machine: *_loaded are the real-data speed claims on the rows of the loaded rerun."""
    from commaware.channel.real_claims import loaded_claims
    from commaware.claims.ch2 import LOADED_CLAIM_IDS, LOADED_SUFFIX

    c = _by_id(loaded_claims(_ratio_rows([25.0] * 20)))
    assert set(c) == {cid + LOADED_SUFFIX for cid in LOADED_CLAIM_IDS}
    assert c["ch2.faster_than_gstools_loaded"]["status"] == "holds"
    assert c["ch2.faster_than_gstools_margin_loaded"]["status"] == "holds"
    # a busy machine that takes the margin away: the median drops to 15x
    c = _by_id(loaded_claims(_ratio_rows([15.0] * 20)))
    assert c["ch2.faster_than_gstools_loaded"]["status"] == "holds"
    assert c["ch2.faster_than_gstools_margin_loaded"]["status"] == "fails"
    # not run: not computed, with the reason given, or the default one naming the switch
    c = _by_id(loaded_claims(None, "no real data"))
    assert {v["status"] for v in c.values()} == {"not computed"}
    assert c["ch2.faster_than_gstools_loaded"]["why"] == "no real data"
    assert "channel.load_check.enabled" in loaded_claims(None)[0]["why"]


def test_loaded_claims_are_registered_with_the_declared_rules_and_the_design():
    from commaware.claims.ch2 import LOADED_CLAIM_IDS, LOADED_DESIGN, LOADED_SUFFIX

    for cid in LOADED_CLAIM_IDS:
        declared, loaded = REGISTRY[cid], REGISTRY[cid + LOADED_SUFFIX]
        assert loaded.rule == declared.rule and loaded.unit == declared.unit
        assert loaded.statement.startswith(LOADED_DESIGN) and declared.statement in loaded.statement


def test_load_slowdown_pairs_folds_with_the_quiet_rows():
    from commaware.channel.real_claims import load_slowdown

    quiet = _ratio_rows([25.0] * 10)
    loaded = quiet.copy()
    loaded["total_s"] = loaded["total_s"] * np.where(loaded["method"] == GS, 1.5, np.linspace(1.0, 3.0, len(loaded)))
    s = load_slowdown(loaded, quiet).set_index("method")
    assert list(s.index) == sorted([METHOD, GS])  # T_INTERVAL_METHOD is not asked for
    assert s.loc[GS, "median_slowdown"] == pytest.approx(1.5) and s.loc[GS, "n_paired"] == 10
    m = loaded[loaded.method == METHOD]["total_s"].to_numpy() / quiet[quiet.method == METHOD]["total_s"].to_numpy()
    assert s.loc[METHOD, "median_slowdown"] == pytest.approx(np.median(m))
    assert s.loc[METHOD, "max_slowdown"] == pytest.approx(m.max())
    # a failed fold (NaN time) on either side leaves the pairing
    loaded.loc[(loaded.method == GS) & (loaded.fold == 0), "total_s"] = np.nan
    assert load_slowdown(loaded, quiet).set_index("method").loc[GS, "n_paired"] == 9
    # a loaded fold the quiet run does not have: the designs differ, an error naming the fold
    extra = loaded[loaded.fold == 9].assign(fold=99)
    with pytest.raises(ValueError, match="no quiet twin.*fold 99"):
        load_slowdown(pd.concat([loaded, extra]), quiet)
    with pytest.raises(ValueError, match="missing.*total_s"):
        load_slowdown(loaded, quiet.drop(columns="total_s"))


def test_loaded_table_shows_the_loaded_ratio_and_both_slowdowns():
    from commaware.channel.summary import _loaded_table

    quiet = _ratio_rows([25.0] * 10)
    loaded = quiet.copy()
    loaded["total_s"] = loaded["total_s"] * np.where(loaded["method"] == GS, 3.0, 2.0)  # gstools hit harder
    t = _loaded_table(loaded, quiet, {"processes": 2})
    assert t["kind"] == "benchmark" and "ch2.faster_than_gstools_loaded" in t["claims"]
    assert "2 background load processes" in t["caption"] and "d: 1" in t["caption"]
    (row,) = t["rows"]
    cols = dict(zip(t["columns"], row))
    assert cols["median ratio (loaded)"] == pytest.approx(25.0 * 1.5)
    assert cols["method slowdown, median"] == pytest.approx(2.0)
    assert cols["gstools slowdown, max"] == pytest.approx(3.0)
