"""The ch. 2 comparisons with gstools on crafted per-fold rows whose verdicts are known: one claim each,
decided as registered and as amended, comparisons by their intervals, scope by the comparator's refusals."""

import re

import numpy as np
import pandas as pd
import pytest

from commaware.channel.comparison import paired_folds, paired_summary
from commaware.channel.quality import REFINED_METHOD
from commaware.channel.real_claims import (LOADED_CLAIM_IDS, REAL_CLAIM_IDS, STRESS_CLAIM_IDS, analyse, loaded_claims,
                                           real_data_claims, stress_claims)
from commaware.claims import REGISTRY, write_stage
from commaware.claims import ch2
from commaware.claims.ch2 import METHOD, T_INTERVAL_METHOD, VARIOGRAM_METHOD, VARIOGRAM_T_METHOD

GS = "gstools/uk"
COMMAWARE = (METHOD, T_INTERVAL_METHOD, VARIOGRAM_METHOD, VARIOGRAM_T_METHOD)
TWIN_SUFFIXES = ("_all_folds", "_default_budget", "_first_runs", "_base_draws", "_variogram_beta", "_t")
REFUSAL = "ChannelError: l: the fast fit needs at least 5 samples, got 3"
GS_REFUSAL = "ValueError: train: l has 3 samples, universal kriging needs >= 4"


def _rows(n_folds=20, diff=-0.1, ratio=50.0, cov=0.95, cov_t=0.94, schemes=("blocked_k5", "random_5pct"),
          methods=COMMAWARE, diffs=None, ratios=None, first_slowdown=1.0):
    """Per-fold rows: each commaware method's RMSE is gstools' + ``diff`` (or ``diffs[f]``), its time gstools'
    (0.5 s) / ``ratio`` (or ``ratios[f]``); ``total_first_s`` is ``first_slowdown`` × the method's ``total_s``."""
    rows = []
    for sch in schemes:
        for f in range(n_folds):
            jitter = 0.001 * f
            d = diffs[f] if diffs is not None else diff + jitter
            r = ratios[f] if ratios is not None else ratio * (1 + jitter)
            for method in (*methods, GS):
                gs = method == GS
                t = 0.5 if gs else 0.5 / r
                c = 0.95 if gs else cov_t if method.endswith("_ukt") else cov
                rows.append({"dataset": "d", "scheme": sch, "link": "l", "fold": f, "method": method,
                             "rmse_db": 3.0 if gs else 3.0 + d, "coverage95": c, "msse": 1.0, "beyond_3p29": 0.001,
                             "fit_s": 0.8 * t, "predict_s": 0.2 * t, "total_s": t,
                             "total_first_s": t if gs else t * first_slowdown, "timing_runs": 5, "refused": False,
                             "error": "", "gstools_max_eval": 0 if gs else np.nan, "n_train": 50, "n_test": 200})
    return pd.DataFrame(rows)


def _fail(df, sel, error="LinAlgError: singular", refused=False):
    df = df.copy()
    df.loc[sel, ["rmse_db", "coverage95", "total_s", "total_first_s"]] = np.nan
    df.loc[sel, "error"] = error
    df.loc[sel, "refused"] = refused
    return df


def _by_id(claims):
    return {c["id"]: c for c in claims}


def _real(df, **kw):
    return _by_id(real_data_claims(df, **kw)[0])


# ----------------------------------------------------------------------------- the registry


def test_one_claim_per_registered_rule_no_twins():
    ch2_ids = sorted(c for c in REGISTRY if c.startswith("ch2."))
    assert not any(cid.endswith(sfx) for cid in ch2_ids for sfx in TWIN_SUFFIXES), ch2_ids
    assert ch2_ids == sorted(["ch2.fit_recovers_n_pl", "ch2.fit_recovers_shadowing", "ch2.prob_predictor_calibrated",
                              "ch2.shadowing_predictor_beats_path_loss", "ch2.lemma3_convex", *REAL_CLAIM_IDS,
                              *STRESS_CLAIM_IDS, *LOADED_CLAIM_IDS])
    assert len(set(REAL_CLAIM_IDS + STRESS_CLAIM_IDS + LOADED_CLAIM_IDS)) == 10


def test_statements_are_short_and_about_the_dissertation():
    for cid, c in REGISTRY.items():
        if not cid.startswith("ch2."):
            continue
        assert len(c.statement) <= 300, (cid, len(c.statement))
        for text in (c.statement, c.source):
            assert not re.search(r"\bissue\b|\bsession\b|\bstop|foundation", text, re.I), (cid, text)
        assert re.match(r"(\d|Lemma \d)", c.source) and "(" not in c.source.replace("(2.", "").replace("(3.", ""), \
            (cid, c.source)  # a section, lemma or equation of the dissertation only


def test_every_amendment_has_what_why_and_a_commit_of_this_repository():
    import subprocess

    for cid in REAL_CLAIM_IDS + STRESS_CLAIM_IDS + LOADED_CLAIM_IDS:
        c = REGISTRY[cid]
        assert c.amendments, cid
        for a in c.amendments:
            assert a.what.strip() and a.why.strip() and not re.search(r"\bissue\b", a.what + a.why, re.I)
            assert re.fullmatch(r"[0-9a-f]{7,40}", a.commit), (cid, a.commit)
            ok = subprocess.run(["git", "cat-file", "-e", f"{a.commit}^{{commit}}"], capture_output=True)
            assert ok.returncode == 0, f"{cid}: amendment commit {a.commit} is not in this repository"
            assert set(a.change) <= set(c.design)


def test_comparisons_are_comparison_claims_and_coverage_a_band():
    for cid in ("ch2.matches_gstools_on_real_data", "ch2.matches_gstools_within_0p05", "ch2.stress_accuracy"):
        assert REGISTRY[cid].kind == "comparison" and REGISTRY[cid].direction == "<"
    for cid in ("ch2.faster_than_gstools", "ch2.faster_than_gstools_margin", "ch2.stress_speed_margin",
                *LOADED_CLAIM_IDS):
        assert REGISTRY[cid].kind == "comparison" and REGISTRY[cid].direction == ">"
    for cid in ("ch2.faster_than_gstools_margin", "ch2.stress_speed_margin", "ch2.faster_than_gstools_margin_loaded"):
        assert "5 % quantile" in REGISTRY[cid].rule and REGISTRY[cid].design["q05_bar"] == 10.0
        assert REGISTRY[cid].design["bar"] == 20.0
    assert REGISTRY["ch2.faster_than_gstools"].design["bar"] == 10.0
    assert REGISTRY["ch2.matches_gstools_on_real_data"].design["bar"] == 0.0
    assert REGISTRY["ch2.matches_gstools_within_0p05"].design["bar"] == 0.05
    for cid in ("ch2.real_data_coverage", "ch2.stress_coverage"):
        assert REGISTRY[cid].kind == "property" and "0.92" in REGISTRY[cid].rule


def test_registered_choices_are_the_ones_before_each_change():
    cov = REGISTRY["ch2.real_data_coverage"]
    assert cov.analysis(0)["method"] == VARIOGRAM_T_METHOD and cov.analysis()["method"] == METHOD
    acc = REGISTRY["ch2.matches_gstools_on_real_data"]
    assert acc.analysis(0)["method"] == ch2.BEST_OF_METHODS and acc.analysis(0)["scope"] == ch2.EVERY_FOLD
    assert acc.analysis()["scope"] == ch2.COMPARATOR_REFUSALS and acc.analysis()["comparator_budget"] == ch2.REFIT_10X
    speed = REGISTRY["ch2.faster_than_gstools"]
    assert speed.analysis(0)["statistic"] == ch2.UNPAIRED_MEAN_RATIO and speed.analysis(0)["timing"] == ch2.FIRST_RUNS
    # the job schedule cannot be replayed from the rows: applied to both analyses
    assert speed.analysis(0)["job_schedule"] == ch2.ALONE
    stress = REGISTRY["ch2.stress_coverage"]
    assert stress.analysis(0)["draws"] == ch2.BASE_DRAWS and stress.analysis()["draws"] == ch2.HELDOUT_DRAWS
    # registered after every change but the last two: its design holds them; the new timing rule is not replayable
    loaded = REGISTRY["ch2.faster_than_gstools_loaded"]
    assert loaded.design["method"] == METHOD and loaded.design["comparator_budget"] == ch2.REFIT_10X
    assert loaded.design["scope"] == ch2.TRAIN_SIZE_SCOPE
    assert [a.replayable for a in loaded.amendments] == [True, False]
    assert loaded.analysis(0)["timing"] == ch2.INTERLEAVED_RUNS


# ----------------------------------------------------------------------------- both verdicts


def test_all_hold_as_registered_and_as_amended_on_a_clean_comparison():
    c = _real(_rows())
    assert set(c) == set(REAL_CLAIM_IDS)
    for cid, r in c.items():
        assert (r["verdict_registered"], r["verdict_amended"]) == ("holds", "holds"), (cid, r["why"])
        assert r["status"] == r["verdict_registered"] and r["why_verdicts_differ"] is None
        assert len(r["amendments"]) == len(REGISTRY[cid].amendments)
    speed = c["ch2.faster_than_gstools"]["amended"]["measured"]
    assert speed["median paired speed ratio"] == pytest.approx(50.0, rel=0.02)
    acc = c["ch2.matches_gstools_on_real_data"]["measured"]
    assert acc["mean paired RMSE difference (dB)"] == pytest.approx(-0.1, abs=0.02)
    assert c["ch2.faster_than_gstools"]["solves"] == {"solved": 40, "total": 40}


def test_a_registered_choice_changes_only_the_registered_verdict():
    # the declared method is 4x slower in its first 3 runs: the registered timing misses the 20x margin
    slow_first = _real(_rows(ratio=50.0, first_slowdown=4.0))["ch2.faster_than_gstools_margin"]
    assert (slow_first["verdict_registered"], slow_first["verdict_amended"]) == ("fails", "holds")
    assert slow_first["status"] == "fails"  # the headline uses the registered verdict
    timing = slow_first["amendments"][-1]
    assert timing["commit"] == ch2.TIMING_COMMIT and (timing["verdict_before"], timing["verdict_after"]) == (
        "fails", "holds") and timing["moved"] == "toward passing"
    assert "Registered fails, amended holds" in slow_first["why_verdicts_differ"]
    # the same rows with the first runs as fast: only the registered verdict moves
    same = _real(_rows(ratio=50.0))["ch2.faster_than_gstools_margin"]
    assert same["verdict_amended"] == slow_first["verdict_amended"] and same["verdict_registered"] == "holds"
    assert same["amended"]["measured"] == slow_first["amended"]["measured"]


def test_the_beta_check_amendment_on_the_estimator_before_it():
    df = _rows()
    old = df["method"].isin([VARIOGRAM_METHOD, VARIOGRAM_T_METHOD])
    df.loc[old, "rmse_db"] += 0.2  # the estimator before the check is 0.1 dB worse than gstools
    r = _real(df)["ch2.matches_gstools_within_0p05"]
    assert (r["verdict_registered"], r["verdict_amended"]) == ("fails", "holds")
    beta = r["amendments"][0]
    assert beta["commit"] == "9cad7ac" and beta["verdict_before"] == "fails" and beta["verdict_after"] == "holds"
    assert r["details"]["method"] == VARIOGRAM_METHOD and r["amended"]["details"]["method"] == METHOD


def test_registered_accuracy_is_the_best_method_per_group():
    df = _rows(diff=0.03)  # the declared method is 0.03 dB worse than gstools ...
    df.loc[df["method"] == T_INTERVAL_METHOD, "rmse_db"] -= 0.2  # ... another method 0.17 dB better
    r = _real(df)["ch2.matches_gstools_on_real_data"]
    assert (r["verdict_registered"], r["verdict_amended"]) == ("holds", "fails")
    assert set(r["details"]["best_method"].values()) == {T_INTERVAL_METHOD}
    assert r["amendments"][0]["commit"] == "4100217" and r["amendments"][0]["moved"] == "away from passing"


def test_registered_speed_is_a_ratio_of_unpaired_means():
    ratios = [5.0] * 20
    df = _rows(ratios=ratios)
    slow = (df.method == GS) & (df.fold == 0)
    df.loc[slow, ["total_s", "total_first_s"]] = 200.0  # one very slow gstools fold inflates the mean ratio
    r = _real(df)["ch2.faster_than_gstools"]
    assert r["verdict_amended"] == "fails"  # median paired ratio 5x, its interval wholly below 10x
    assert r["verdict_registered"] == "inconclusive"  # unpaired mean ratio > 10x, its interval holds 10x
    m = r["measured"]["ratio of mean times"]
    assert m > 10


def test_the_comparator_budget_amendment():
    df = _rows()
    refit = (df.method == GS) & (df.fold == 3)
    df.loc[refit, "gstools_max_eval"] = 3000
    r = _real(df)["ch2.faster_than_gstools_margin"]
    assert r["verdict_registered"] == "inconclusive" and "only 38 of 40" in r["why"]
    assert r["verdict_amended"] == "holds"
    budget = next(a for a in r["amendments"] if a["commit"] == "8487647")
    assert budget["verdict_before"] == "inconclusive" and budget["verdict_after"] == "holds"
    # rows without the column: the registered analysis is not computed, the amended one is
    r = _real(_rows().drop(columns="gstools_max_eval"))["ch2.faster_than_gstools_margin"]
    assert r["verdict_registered"] == "not computed" and "gstools_max_eval" in r["why"]
    assert r["verdict_amended"] == "holds"


def test_stress_draws_the_registered_design_reads_the_first_draws():
    df = _stress_rows(draws=4)
    df.loc[(df["seed"] >= 3) & (df["method"] != GS), "coverage95"] = 0.5  # the extra draws cover badly
    c = _by_id(stress_claims(df, base_draws=3)[0])["ch2.stress_coverage"]
    assert (c["verdict_registered"], c["verdict_amended"]) == ("holds", "fails")
    assert c["details"]["scale"]["draws"] == {"few": 3, "many": 3}
    assert c["amended"]["details"]["scale"]["draws"] == {"few": 4, "many": 4}
    # base_draws None: every draw in both
    c = _by_id(stress_claims(df, base_draws=None)[0])["ch2.stress_coverage"]
    assert c["verdict_registered"] == "fails"


# ----------------------------------------------------------------------------- the interval rule


@pytest.mark.parametrize("diffs, expected", [
    ([0.03 + (0.3 if f % 2 else -0.3) for f in range(20)], "inconclusive"),  # point 0.03 ≤ 0.05, interval not
    ([-0.1 + 0.001 * f for f in range(20)], "holds"),  # interval wholly below 0.05
    ([0.2 + 0.001 * f for f in range(20)], "fails"),  # interval wholly above 0.05
])
def test_non_inferiority_is_decided_by_the_interval(diffs, expected):
    r = _real(_rows(diffs=diffs))["ch2.matches_gstools_within_0p05"]
    assert r["verdict_amended"] == expected, r["why"]
    if expected == "inconclusive":
        est = r["amended"]["measured"]["mean paired RMSE difference (dB)"]
        assert est == pytest.approx(0.03) and est <= 0.05  # the point estimate passes the bar
        assert "contains 0.05" in r["amended"]["why"]
        assert all(v > 20 for v in r["amended"]["details"]["pairs_needed"].values())
    spread = r["amended"]["spread"]["d/blocked_k5"]
    assert spread["ci95"][0] <= spread["estimate"] <= spread["ci95"][1]


@pytest.mark.parametrize("ratios, expected", [
    ([12.0 + (8.0 if f % 2 else -7.0) for f in range(20)], "inconclusive"),  # median ≥ 10, interval holds 10
    ([15.0 + 0.01 * f for f in range(20)], "holds"),
    ([5.0 + 0.01 * f for f in range(20)], "fails"),
])
def test_speed_bar_is_decided_by_the_interval(ratios, expected):
    r = _real(_rows(ratios=ratios))["ch2.faster_than_gstools"]
    assert r["verdict_amended"] == expected, r["amended"]["why"]


def test_margin_fails_on_a_slow_tail_although_the_median_passes():
    ratios = [30.0] * 17 + [5.0] * 3  # median 30x, 5 % quantile 5x < 10x
    c = _real(_rows(ratios=ratios))
    m = c["ch2.faster_than_gstools_margin"]
    assert m["verdict_amended"] == "fails"
    assert "5 % quantile of the per-fold paired ratio below 10×" in m["amended"]["why"]
    assert m["amended"]["spread"]["d/blocked_k5"]["q05"] == pytest.approx(5.0)
    assert m["amended"]["spread"]["d/blocked_k5"]["verdict"] == "holds"  # the median's interval alone clears 20x
    assert c["ch2.faster_than_gstools"]["verdict_amended"] == "holds"


def test_failed_folds_make_a_pass_inconclusive_and_are_counted():
    df = _fail(_rows(), (_rows().method == GS) & (_rows().fold == 3) & (_rows().scheme == "blocked_k5"))
    c = _real(df)
    for cid in ("ch2.matches_gstools_within_0p05", "ch2.faster_than_gstools_margin"):
        r = c[cid]
        assert r["verdict_amended"] == "inconclusive" and r["amended"]["solves"] == {"solved": 39, "total": 40}
        assert "d/blocked_k5: fast/prob_plsh_cq failed on 0, gstools on 1 of 20 folds" in r["amended"]["why"]
    assert c["ch2.real_data_coverage"]["verdict_amended"] == "holds"  # the method itself solved every fold


# ----------------------------------------------------------------------------- scope by the comparator's refusals


def test_folds_every_method_refused_are_out_of_scope_in_the_amended_analysis_only():
    df = _rows()
    tiny = (df.scheme == "random_5pct") & df.fold.isin([0, 1])
    df.loc[tiny, "n_train"] = 3
    df = _fail(df, tiny & (df.method != GS), REFUSAL, refused=True)
    df = _fail(df, tiny & (df.method == GS), GS_REFUSAL, refused=True)
    c = _real(df)
    for cid in REAL_CLAIM_IDS:
        r = c[cid]
        assert r["verdict_registered"] == "inconclusive", (cid, r["why"])  # every fold: the refusals count
        assert r["verdict_amended"] == "holds", (cid, r["amended"]["why"])
        assert r["amended"]["details"]["out_of_scope_folds"] == {"d/l/random_5pct": 2}
        scope = next(a for a in r["amendments"] if a["commit"] == ch2.SCOPE_COMMIT)
        assert (scope["verdict_before"], scope["verdict_after"]) == ("inconclusive", "holds")
        assert "e75040b" in scope["what"]
    assert c["ch2.faster_than_gstools"]["amended"]["solves"] == {"solved": 38, "total": 38}


def test_a_fold_only_commaware_refuses_counts_against_commaware():
    df = _rows()
    sel = (df.scheme == "random_5pct") & (df.fold == 0) & (df.method != GS)
    df = _fail(df, sel, REFUSAL, refused=True)  # gstools fitted it
    c = _real(df)
    for cid in ("ch2.faster_than_gstools", "ch2.real_data_coverage", "ch2.matches_gstools_within_0p05"):
        r = c[cid]
        assert r["verdict_amended"] == "inconclusive", (cid, r["amended"]["why"])
        assert r["amended"]["solves"]["total"] == 40 and r["amended"]["details"]["out_of_scope_folds"] == {}
    assert "fast/prob_plsh_cq failed on 1, gstools on 0" in c["ch2.faster_than_gstools"]["amended"]["why"]


def test_a_scope_that_leaves_nothing_is_not_computed():
    df = _rows()
    df["n_train"] = 3
    df = _fail(df, df.method != GS, REFUSAL, refused=True)
    df = _fail(df, df.method == GS, GS_REFUSAL, refused=True)
    r = _real(df)["ch2.faster_than_gstools"]
    assert r["verdict_amended"] == "not computed" and "no fold is left" in r["amended"]["why"]
    assert r["verdict_registered"] == "inconclusive"


# ----------------------------------------------------------------------------- stress set, busy machine


def _stress_rows(cov=0.95, ratio=40.0, rmse_diff=0.0, draws=3):
    rows = []
    for camp in ("few", "many"):
        for sch in ("blocked_k5", "heldout"):
            for seed in range(draws):
                for f in range(5 if sch == "blocked_k5" else 1):
                    jitter = 0.001 * (f + 5 * seed)
                    for method in (METHOD, VARIOGRAM_METHOD, GS):
                        gs = method == GS
                        t = 1.0 if gs else 1.0 / (ratio * (1 + jitter))
                        rows.append({"dataset": "stress", "campaign": camp, "scheme": sch, "link": f"{camp}/seed{seed}",
                                     "seed": seed, "fold": f, "method": method,
                                     "rmse_db": 2.0 if gs else 2.0 + rmse_diff + jitter, "coverage95": 0.95 if gs
                                     else cov, "msse": 1.0, "beyond_3p29": 0.001, "fit_s": t, "predict_s": 0.0,
                                     "total_s": t, "total_first_s": t, "timing_runs": 5, "refused": False, "error": "",
                                     "gstools_max_eval": 0 if gs else np.nan, "n_train": 50, "n_test": 20})
    return pd.DataFrame(rows)


def test_stress_claims_group_per_campaign_and_scheme_pooling_draws():
    claims, ps = stress_claims(_stress_rows(), base_draws=3)
    c = _by_id(claims)
    assert set(c) == set(STRESS_CLAIM_IDS)
    for r in claims:
        assert (r["verdict_registered"], r["verdict_amended"]) == ("holds", "holds"), (r["id"], r["why"])
    spread = c["ch2.stress_speed_margin"]["amended"]["spread"]
    assert sorted(spread) == ["stress/few/blocked_k5", "stress/few/heldout", "stress/many/blocked_k5",
                              "stress/many/heldout"]
    assert spread["stress/few/blocked_k5"]["n"] == 15 and spread["stress/few/heldout"]["n"] == 3
    assert len(ps) == 4


def test_stress_claims_fail_with_a_computed_why():
    c = _by_id(stress_claims(_stress_rows(cov=0.85, ratio=8.0, rmse_diff=0.2))[0])
    assert c["ch2.stress_coverage"]["verdict_amended"] == "fails"
    assert "0.8500 below the band" in c["ch2.stress_coverage"]["amended"]["why"]
    assert c["ch2.stress_speed_margin"]["verdict_amended"] == "fails"
    assert c["ch2.stress_accuracy"]["verdict_amended"] == "fails"
    assert "lies wholly on the wrong side of 0.05" in c["ch2.stress_accuracy"]["amended"]["why"]


def test_not_computed_without_rows_through_both_analyses():
    for claims, n in ((real_data_claims(None, "real data absent")[0], len(REAL_CLAIM_IDS)),
                      (stress_claims(None, "stress set off")[0], len(STRESS_CLAIM_IDS))):
        assert len(claims) == n
        for r in claims:
            assert r["verdict_registered"] == r["verdict_amended"] == "not computed"
            assert r["why"] in ("real data absent", "stress set off")


def test_loaded_claims_not_computed_with_a_reason_when_the_load_check_is_off():
    c = _by_id(loaded_claims(None))
    assert set(c) == set(LOADED_CLAIM_IDS)
    for r in c.values():
        assert r["status"] == r["verdict_amended"] == "not computed"
        assert "channel.load_check.enabled" in r["why"]
    assert {r["why"] for r in loaded_claims(None, "no real data")} == {"no real data"}


def test_loaded_claims_on_the_loaded_rows():
    c = _by_id(loaded_claims(_rows(ratio=25.0)))
    assert c["ch2.faster_than_gstools_loaded"]["verdict_registered"] == "holds"
    assert c["ch2.faster_than_gstools_margin_loaded"]["verdict_registered"] == "holds"
    timing = c["ch2.faster_than_gstools_loaded"]["amendments"][-1]
    assert timing["replayable"] is False and timing["moved"].startswith("not recomputed")
    # a busy machine that takes the margin away: the median drops to 15x
    c = _by_id(loaded_claims(_rows(ratio=15.0)))
    assert c["ch2.faster_than_gstools_loaded"]["verdict_registered"] == "holds"
    assert c["ch2.faster_than_gstools_margin_loaded"]["verdict_registered"] == "fails"


def test_one_entry_per_registered_ch2_claim_through_write_stage(tmp_path):
    from commaware.claims import evaluate

    claims = (real_data_claims(_rows(), scale={"links_per_dataset": None})[0]
              + stress_claims(_stress_rows(), base_draws=3)[0] + loaded_claims(None))
    claims += [evaluate(cid, True if cid == "ch2.lemma3_convex" else 0.0) for cid in
               ("ch2.fit_recovers_n_pl", "ch2.fit_recovers_shadowing", "ch2.lemma3_convex")]
    claims += [evaluate(cid, [0.95]) for cid in ("ch2.prob_predictor_calibrated",)]
    claims += [evaluate("ch2.shadowing_predictor_beats_path_loss", [0.5])]
    out = tmp_path / "channel.json"
    write_stage(out, claims)
    import json

    ids = [r["id"] for r in json.loads(out.read_text())]
    assert sorted(ids) == sorted(c for c in REGISTRY if c.startswith("ch2.")) and len(ids) == len(set(ids))


def test_details_say_at_which_scale_and_read_the_speed_curve_at_named_sizes():
    df = _rows()
    df.loc[df.scheme == "random_5pct", "n_train"] = 300
    scale = {"links_per_dataset": None, "max_cv_points": 2000, "max_link_points": 2000, "timing_runs": 5}
    r = _real(df, scale=scale)["ch2.faster_than_gstools"]
    s = r["amended"]["details"]["scale"]
    assert s["links_per_dataset"] is None and s["max_cv_points"] == 2000 and s["timing_runs"] == 5
    assert s["links"] == {"d": 1} and s["timing_runs_observed"] == ["5"] and s["n_train_range"] == [50, 300]
    curve = r["amended"]["details"]["speed_by_size"]
    assert curve["sizes_m"] == list(ch2.SPEED_SIZES_M)
    assert curve["at"]["300"]["n"] == 20 and curve["at"]["300"]["median"] == pytest.approx(50.0, rel=0.02)
    assert curve["at"]["1000"]["size_low"] is None and "no fold" in curve["at"]["1000"]["note"]
    assert "scale" in _real(df, scale=scale)["ch2.real_data_coverage"]["details"]


def test_analyse_is_a_function_of_the_choices():
    """The stage's analysis takes the choices only: an unknown choice value is an error, not a silent default."""
    choices = dict(REGISTRY["ch2.faster_than_gstools"].analysis())
    assert analyse("ch2.faster_than_gstools", _rows(), choices)["status"] == "holds"
    with pytest.raises(ValueError, match="unknown scope"):
        analyse("ch2.faster_than_gstools", _rows(), {**choices, "scope": "some folds"})


# ----------------------------------------------------------------------------- pairing, tables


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


def test_declared_method_is_the_refined_one():
    assert REFINED_METHOD == METHOD


def test_load_slowdown_pairs_folds_with_the_quiet_rows():
    from commaware.channel.real_claims import load_slowdown

    quiet = _rows(n_folds=10, ratio=25.0, schemes=("blocked_k5",), methods=(METHOD, T_INTERVAL_METHOD))
    loaded = quiet.copy()
    loaded["total_s"] = loaded["total_s"] * np.where(loaded["method"] == GS, 1.5, np.linspace(1.0, 3.0, len(loaded)))
    s = load_slowdown(loaded, quiet).set_index("method")
    assert list(s.index) == sorted([METHOD, GS])  # T_INTERVAL_METHOD is not asked for
    assert s.loc[GS, "median_slowdown"] == pytest.approx(1.5) and s.loc[GS, "n_paired"] == 10
    m = loaded[loaded.method == METHOD]["total_s"].to_numpy() / quiet[quiet.method == METHOD]["total_s"].to_numpy()
    assert s.loc[METHOD, "median_slowdown"] == pytest.approx(np.median(m))
    assert s.loc[METHOD, "max_slowdown"] == pytest.approx(m.max())
    loaded.loc[(loaded.method == GS) & (loaded.fold == 0), "total_s"] = np.nan
    assert load_slowdown(loaded, quiet).set_index("method").loc[GS, "n_paired"] == 9
    extra = loaded[loaded.fold == 9].assign(fold=99)
    with pytest.raises(ValueError, match="no quiet twin.*fold 99"):
        load_slowdown(pd.concat([loaded, extra]), quiet)
    with pytest.raises(ValueError, match="missing.*total_s"):
        load_slowdown(loaded, quiet.drop(columns="total_s"))


def test_loaded_table_shows_the_loaded_ratio_and_both_slowdowns():
    from commaware.channel.summary import loaded_table

    quiet = _rows(n_folds=10, ratio=25.0, schemes=("blocked_k5",), methods=(METHOD,))
    quiet["total_s"] = np.where(quiet["method"] == GS, 1.0, 1.0 / 25.0)
    loaded = quiet.copy()
    loaded["total_s"] = loaded["total_s"] * np.where(loaded["method"] == GS, 3.0, 2.0)  # gstools hit harder
    t = loaded_table(loaded, quiet, {"processes": 2})
    assert t["kind"] == "benchmark" and "ch2.faster_than_gstools_loaded" in t["claims"]
    assert "2 background load processes" in t["caption"] and "d: 1" in t["caption"]
    (row,) = t["rows"]
    cols = dict(zip(t["columns"], row))
    assert cols["median ratio (loaded)"] == pytest.approx(25.0 * 1.5)
    assert cols["method slowdown, median"] == pytest.approx(2.0)
    assert cols["gstools slowdown, max"] == pytest.approx(3.0)
