"""Measured prediction quality of the channel predictors of ch. 2.1 / 3.1.

What is measured
----------------
* On simulated campaigns (`simulated_quality`): each fitted parameter set (Lemma 1,
  likelihood-based, or the true parameters) × each predictor of 3.1 (``det_pl``
  (2.4) with variance 0, ``prob_pl`` (2.4)-(2.5), ``det_plsh`` (2.2) with variance 0,
  ``prob_plsh`` (2.2)-(2.3)) against the *true* simulated field at every unsampled
  grid point. The truth is ``total_db`` (path loss + shadowing + multipath), i.e. what
  a new measurement would read; the variance (2.3) includes rho²_dB, so the ±1.96σ
  interval is an interval for a new measurement.
* On measured campaigns (`evaluate_methods` with the splits below): spatially blocked
  k-fold cross-validation and random hold-outs in which a small random fraction
  (the dissertation's a-priori 5 % / 10 %) is the training set and the rest is the test
  set, with gstools universal kriging (`kriging_baseline`) on the same samples.

Metrics (`interval_metrics`): RMSE, MAE, bias (mean of prediction − truth), the
empirical coverage of the interval mean ± z·σ (z = 1.96: nominal 95 %), the mean
predicted σ and the number of test points. For the deterministic predictors
(variance 0) the "interval" is the point itself, so their coverage is the fraction of
exact hits — essentially 0 on continuous data. It is reported as is, not hidden.

Refined method: ``REFINED_METHOD`` = "fast/prob_plsh_cq" — `fit.fit_fast` (variogram beta, checked
by REML when its sill is extrapolated (issue 14; "fastvario/..." is the estimator before the check) +
exact/block-composite REML for the nugget ratio, GLS drift; run through
`predict.fit_predict_fast`, which shares the fit's Cholesky factor with Lemma 2) and the
predictor "prob_plsh_cq": Lemma 2's mean, and the universal-kriging interval widened to the
conformal quantile of the samples' own normalised leave-one-out residuals (the t interval of
"prob_plsh_ukt" below 19 samples).  It is the method declared in the claims registry
(``commaware.claims.ch2.METHOD``), on which accuracy, coverage and speed are all evaluated.
History (disclosed in the claim ``ch2.real_data_coverage``): until this was added the refined
predictor was "prob_plsh_ukt" (variance (2.3) + the drift term, scaled by (t_{0.975, m-2}/1.96)²),
whose settings had been chosen on simulated campaigns.  On the real hold-outs it covered 0.92 to
0.95, the lowest group just below the issue's 0.92 bound, and `interval_metrics`' tail diagnostics
showed tails heavier than Gaussian.  The switch to the conformal interval was therefore made AFTER
seeing the real-data coverage (it was then checked on simulated Gaussian and heavy-tailed channels,
m = 20-240: coverage 0.93-0.96, before the real data were run again).  The original t interval
stays in DEFAULT_METHODS: it is the registered interval of ``ch2.real_data_coverage``, whose amendment is the
switch to the conformal one (both verdicts on the same rows).  The coverage and speed goals are checked on REFINED_METHOD (``goal_check(summary, method=REFINED_METHOD)``).

Timing: ``fit_s`` is the wall time of the parameter fit plus building the predictor
(the conditioning system of Lemma 2 / the kriging system); ``predict_s`` is the wall
time of evaluating the prediction at the test points; ``total_s`` is the wall time of both,
taken by `evaluate_methods` itself with the same clock (``time.perf_counter``) around each
method's calls, in the same process, on the same training set (gstools is imported and the
compiled kernels are warmed up before the first fold, so no fold pays either); each is timed by the
one rule of :mod:`.timing` (stated there): every part of every method run exactly ``timing_runs`` times
(5 by default, config ``channel.quality.timing_runs``), interleaved across the methods, the minimum
kept; ``total_first_s`` is the same sum over the first 3 runs.  The speed claim uses the per-fold ratio of
``total_s`` (`commaware.channel.comparison`). Both methods do small dense
linear algebra: measure with single-threaded BLAS (``OPENBLAS_NUM_THREADS=1``) — on a
shared machine multi-threaded OpenBLAS slows the small Cholesky/SVD calls by 10-30x
and the speed ratio becomes noise.  The workflow's jobs also keep freed memory in glibc's heap
(``MALLOC_MMAP_THRESHOLD_``/``MALLOC_TRIM_THRESHOLD_``, ``commaware.runlog.JOB_ENV``): the same process
setting for both methods, so that neither pays a page fault per page of every large temporary.

Driver: `run_real_comparison` (per dataset: every link, blocked 5-fold CV with blocks
`cv_block_size_m` = 3 fitted decorrelation distances clipped to [max(1 m, extent/20),
extent/4], and 5 % / 10 % random hold-outs; links capped at MAX_LINK_POINTS samples and
the CV at MAX_CV_POINTS for the runtime budget, same samples for every method; these are the
command line's defaults: the workflow takes ``channel.quality.max_link_points``/``max_cv_points``
from the config, 2,000 in the default run, the whole link in config/paper.yaml,
and runs one job per link, `quality_steps.real_link_quality_step`),
`summarise` (per dataset/scheme/method, with the speed ratio and the paired RMSE
difference to gstools), `goal_check` (the issue's goal: RMSE <= gstools, coverage in
[0.92, 0.97], >= 10x faster), and ``python -m commaware.channel.quality [--simulated]``.

Layout: the metrics live in :mod:`.metrics`, the validation designs in :mod:`.splits`, the
simulated-campaign evaluation in :mod:`.quality_sim` and the paired comparison of the declared
method with gstools in :mod:`.comparison`; this module re-exports them (its public names are
unchanged) and holds the evaluation of methods on measured campaigns and its summaries.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..claims.ch2 import METHOD as _CLAIM_METHOD
from .comparison import GSTOOLS_METHOD, is_refusal
from .metrics import FIT_FAILURES, TAIL_NOMINAL, TAIL_Z, interval_metrics  # noqa: F401 - re-exported
from .quality_sim import (  # noqa: F401 - re-exported
    SIMULATED_CASES,
    run_simulated,
    simulated_campaign_quality,
    simulated_quality,
)
from .quality_summary import goal_check, summarise  # noqa: F401 - re-exported
from .splits import (  # noqa: F401 - re-exported
    BLOCK_FACTOR,
    MIN_BLOCK_M,
    as_generator,
    blocked_kfold_splits,
    cv_block_size_m,
    random_holdout_splits,
)
from .timing import FIRST_RUNS, TIMING_RUNS, InterleavedRuns, check_timing_runs, elapsed  # noqa: F401 - re-exported
from .types import ChannelParams, LinkSamples

__all__ = [
    "interval_metrics",
    "blocked_kfold_splits",
    "random_holdout_splits",
    "cv_block_size_m",
    "evaluate_methods",
    "simulated_quality",
    "simulated_campaign_quality",
    "summarise",
    "goal_check",
    "subsample_link",
    "run_link_comparison",
    "run_real_comparison",
    "GSTOOLS_METHOD",
    "REFINED_METHOD",
    "FITTERS",
    "run_simulated",
    "SIMULATED_CASES",
    "main",
]


#: the parameter fitters a method name may start with ("<fitter>/<predictor>"); "fast" is
#: ``fit.fit_fast`` (evaluated through ``predict.fit_predict_fast``: one factorisation shared by
#: the fit and Lemma 2); "fastvario" is the same with ``beta_rule="variogram"`` — the estimator
#: before the beta check of issue 14, kept in the comparison: the registered method of the ch2 claims whose amendment is the beta check.
FITTERS = ("lemma1", "ml", "fast", "fastvario")
#: the keyword arguments of fit_predict_fast behind each fast fitter
FAST_FITTER_KWARGS = {"fast": {}, "fastvario": {"beta_rule": "variogram"}}
#: the refined estimator + predictor that the real-data claims (accuracy, coverage, speed) are
#: checked on: the method declared in the claims registry, ``commaware.claims.ch2.METHOD`` — fit_fast
#: (variogram beta + exact/block REML tau) with the conformal leave-one-out interval "prob_plsh_cq".
#: That interval replaced the t interval "prob_plsh_ukt" after the latter's real-data coverage had
#: been seen (see the module docstring); it was not chosen on simulated campaigns only.
REFINED_METHOD = _CLAIM_METHOD

_ROW_COLUMNS = [
    "method",
    "fitter",
    "predictor",
    "fold",
    "rmse_db",
    "mae_db",
    "bias_db",
    "coverage95",
    "msse",
    "beyond_3p29",
    "mean_sd_db",
    "fit_s",
    "predict_s",
    "total_s",
    "total_first_s",
    "timing_runs",
    "gstools_max_eval",
    "n_train",
    "n_test",
    "alpha_db",
    "n_pl",
    "xi2_db",
    "beta_m",
    "rho2_db",
    "refused",
    "error",
]


# --------------------------------------------------------------------------- methods


def _fitter(name: str, extra: Mapping | None = None):
    if extra and name in extra:
        return extra[name]
    from . import fit as _fit

    if name == "lemma1":
        return _fit.fit_lemma1
    if name == "ml":
        return _fit.fit_ml
    if name in FAST_FITTER_KWARGS:
        return functools.partial(_fit.fit_fast, **FAST_FITTER_KWARGS[name])
    raise ValueError(f"methods: unknown fitter {name!r}, expected one of {FITTERS}")


def _parse_methods(methods: Sequence[str], extra: Mapping | None = None) -> list[tuple[str, str, str]]:
    from .predict import ALL_PREDICTORS as PREDICTORS

    if isinstance(methods, str) or len(methods) == 0:
        raise ValueError("methods must be a non-empty sequence of method names")
    known = tuple(FITTERS) + tuple(extra or ())
    parsed = []
    for name in methods:
        if name == GSTOOLS_METHOD:
            parsed.append((name, "gstools", "uk"))
            continue
        fitter, _, predictor = str(name).partition("/")
        if fitter not in known or predictor not in PREDICTORS:
            raise ValueError(
                f"methods: unknown method {name!r}; expected '<fitter>/<predictor>' with fitter in "
                f"{known} and predictor in {tuple(PREDICTORS)}, or {GSTOOLS_METHOD!r}"
            )
        parsed.append((name, fitter, predictor))
    return parsed


def _row(method, fitter, predictor, fold, n_train, n_test, **kw) -> dict:
    row = dict.fromkeys(_ROW_COLUMNS, np.nan)
    row.update(method=method, fitter=fitter, predictor=predictor, fold=fold, n_train=n_train, n_test=n_test, error="",
               refused=False)
    row.update(kw)
    return row


def _error(exc: Exception) -> dict:
    """The ``error`` and ``refused`` columns of a method that raised ``exc`` on a fold."""
    msg = f"{type(exc).__name__}: {exc}"
    return {"error": msg, "refused": is_refusal(msg)}


def _params_cols(params: ChannelParams) -> dict:
    return params.as_dict()


def evaluate_methods(
    samples: LinkSamples,
    splits: Sequence[tuple[np.ndarray, np.ndarray]],
    methods: Sequence[str],
    z: float = 1.96,
    fitters: Mapping | None = None,
    timing_runs: int = TIMING_RUNS,
) -> pd.DataFrame:
    """Fit on each split's training samples, predict its test samples, score.

    Parameters
    ----------
    samples: one link's samples.
    splits: ``(train_idx, test_idx)`` pairs (from `blocked_kfold_splits` or
        `random_holdout_splits`).
    methods: ``"lemma1/<predictor>"``, ``"ml/<predictor>"``, ``"fast/<predictor>"`` (predictor
        in ``commaware.channel.predict.ALL_PREDICTORS``: the four of 3.1 and the refined
        "prob_plsh_uk"/"prob_plsh_ukt"/"prob_plsh_cq") and/or ``"gstools/uk"``.
    fitters: optional extra fitters, name -> callable(LinkSamples) -> object with
        ``.params`` (a ChannelFit), usable as ``"<name>/<predictor>"`` (e.g. a new estimator
        under evaluation); they may also override "lemma1"/"ml".
    timing_runs: how many times every part of every method is run on a fold (the rule of
        :mod:`.timing`; an integer >= ``timing.FIRST_RUNS``, default ``TIMING_RUNS`` = 5).

    Returns
    -------
    One row per (method, fold): method, fitter, predictor, fold, rmse_db, mae_db,
    bias_db, coverage95, mean_sd_db, fit_s, predict_s, total_s, total_first_s, timing_runs, refused,
    n_train, n_test, the fitted ChannelParams (NaN for gstools) and ``error`` (empty, or the message
    of a fit or prediction that failed on that fold — its metrics are then NaN; failures are
    recorded, never dropped). The parameter fit is shared by a fitter's predictors, so their
    ``fit_s`` is the same number.

    Timing: the rule of :mod:`.timing` — on each fold every part (a fitter's fit, each method's
    prediction, each gstools call) is run exactly ``timing_runs`` times, interleaved across the
    methods in the order of ``methods``; ``fit_s``/``predict_s`` are the minima over the runs,
    ``total_s`` their sum, ``total_first_s`` the same sum over the first ``FIRST_RUNS`` runs, and
    ``timing_runs`` (an integer, the same on every row of a fold) the count.  Each run of a
    prediction runs on a fresh copy of the predictor (nothing it caches, such as the leave-one-out
    scores of "prob_plsh_cq", is reused).  Metrics come from the first run (the runs are
    identical); a part that failed in its first run is not run again.

    Column ``refused`` (bool): the method refused the fold as one it cannot fit — too few training
    samples (`comparison.is_refusal` of its ``error``: commaware's fitters below
    ``fit_base.MIN_SAMPLES``, gstools below the 4 samples universal kriging needs); False when it ran
    or failed for another reason.  Column ``gstools_max_eval`` (gstools rows): 0 when its variogram fit
    converged within gstools' default budget, else the budget of the second fit
    (`kriging_baseline.gstools_kriging_refit`; issue 14).
    """
    timing_runs = check_timing_runs(timing_runs)

    from . import kriging_baseline
    from .predict import ChannelPredictor, fit_predict_fast

    parsed = _parse_methods(methods, fitters)
    if any(f == "gstools" for _, f, _ in parsed):
        import gstools  # noqa: F401 - imported before any timing: no fold pays the import
    from .kernels import warm_up

    warm_up()  # likewise the compiled kernels: no fold pays their compilation or loading
    rows: list[dict] = []
    for fold, (train_idx, test_idx) in enumerate(splits):
        train_idx = np.asarray(train_idx)
        test_idx = np.asarray(test_idx)
        if train_idx.size == 0 or test_idx.size == 0:
            raise ValueError(f"splits[{fold}]: empty training or test set")
        if np.intersect1d(train_idx, test_idx).size:
            raise ValueError(f"splits[{fold}]: training and test sets overlap")
        train = samples.subset(train_idx)
        test = samples.subset(test_idx)
        n_tr, n_te = train.m, test.m
        runs = InterleavedRuns(timing_runs)
        # run 1 of every part, in the order of the methods: metrics, errors, and the parts to run again
        fitted: dict[str, tuple | Exception] = {}  # fitter -> (predictor object, params, fit task) or exception
        pending: list[tuple] = []  # per method, in order: (kind, base, payload) resolved after the runs
        for method, fitter, predictor in parsed:
            base = dict(method=method, fitter=fitter, predictor=predictor, fold=fold, n_train=n_tr, n_test=n_te,
                        timing_runs=timing_runs)
            if fitter == "gstools":
                try:
                    mean, var, fit_s, pred_s, max_eval = kriging_baseline.gstools_kriging_refit(train, test.q)
                    met = interval_metrics(mean, var, test.y_db, z)
                except FIT_FAILURES as exc:
                    pending.append(("row", _row(**base, **_error(exc)), None))
                    continue
                # one gstools call runs both parts: the call is the task, its two clocks the parts
                task = runs.add((fit_s, pred_s), lambda train=train, q=test.q, max_eval=max_eval: (
                    kriging_baseline.gstools_universal_kriging(train, q, max_eval=max_eval)[2:]))
                met.pop("n")
                pending.append(("gstools", base, (met, task, 0 if max_eval is None else max_eval)))
                continue
            if fitter not in fitted:
                if fitter in FAST_FITTER_KWARGS and not (fitters and fitter in fitters):
                    # fit + Lemma 2 factorisation in one pass (one O(m³) step shared)
                    def run_fit(train=train, kw=FAST_FITTER_KWARGS[fitter]):
                        return fit_predict_fast(train, **kw)
                else:
                    def run_fit(train=train, fitter=fitter):
                        fit = _fitter(fitter, fitters)(train)
                        return fit, ChannelPredictor.from_samples(train, fit.params)
                t0 = time.perf_counter()
                try:
                    fit, pred_obj = run_fit()
                    t = time.perf_counter() - t0
                    fitted[fitter] = (pred_obj, fit.params, runs.add((t,), lambda run_fit=run_fit: elapsed(run_fit)))
                except FIT_FAILURES as exc:
                    fitted[fitter] = exc
            entry = fitted[fitter]
            if isinstance(entry, Exception):
                pending.append(("row", _row(**base, **_error(entry)), None))
                continue
            pred_obj, params, fit_task = entry
            fresh = dataclasses.replace(pred_obj)  # nothing cached by another predictor's call
            t1 = time.perf_counter()
            try:
                p = fresh.predict(test.q, predictor)
                t = time.perf_counter() - t1
                met = interval_metrics(p.mean_db, p.var_db, test.y_db, z)
            except FIT_FAILURES as exc:
                pending.append(("failed_prediction", {**base, **_params_cols(params), **_error(exc)}, fit_task))
                continue
            task = runs.add((t,), lambda pred_obj=pred_obj, q=test.q, predictor=predictor: elapsed(
                lambda: dataclasses.replace(pred_obj).predict(q, predictor)))
            met.pop("n")
            pending.append(("commaware", base, (met, params, fit_task, task)))
        times = runs.run()  # runs 2..timing_runs of every part, interleaved
        for kind, base, payload in pending:
            if kind == "row":
                rows.append(base)
            elif kind == "failed_prediction":
                rows.append(_row(**base, fit_s=times[payload][0].best))
            elif kind == "gstools":
                met, task, max_eval = payload
                fit_t, pred_t = times[task]
                rows.append(_row(**base, **met, fit_s=fit_t.best, predict_s=pred_t.best, total_s=fit_t.best + pred_t.best,
                                 total_first_s=fit_t.first + pred_t.first, gstools_max_eval=max_eval))
            else:
                met, params, fit_task, task = payload
                (fit_t,), (pred_t,) = times[fit_task], times[task]
                rows.append(_row(**base, **met, **_params_cols(params), fit_s=fit_t.best, predict_s=pred_t.best,
                                 total_s=fit_t.best + pred_t.best, total_first_s=fit_t.first + pred_t.first))
    return pd.DataFrame(rows, columns=_ROW_COLUMNS)


# --------------------------------------------------------------------------- real-data driver


def subsample_link(samples: LinkSamples, max_points: int | None, rng) -> LinkSamples:
    """At most ``max_points`` of the samples (seeded random subset, original order kept).

    Used to keep gstools' O(m³) kriging system within the runtime budget on the largest
    links; every method is then evaluated on the same subset.
    """
    if max_points is None or samples.m <= max_points:
        return samples
    if max_points < 10:
        raise ValueError(f"max_points must be >= 10, got {max_points}")
    idx = np.sort(as_generator(rng).choice(samples.m, size=max_points, replace=False))
    return samples.subset(idx)


#: default cap of a link's samples for every scheme (runtime budget ~60 s per dataset on one
#: core: gstools' kriging system is O(m³) and its prediction O(n m²)); None = all samples.
MAX_LINK_POINTS = 1000
#: default cap of the samples the blocked CV draws its folds from (training sets ~80 % of it).
MAX_CV_POINTS = 300

DEFAULT_METHODS = (
    "lemma1/det_pl",
    "lemma1/prob_pl",
    "lemma1/det_plsh",
    "lemma1/prob_plsh",
    "ml/det_pl",
    "ml/prob_pl",
    "ml/det_plsh",
    "ml/prob_plsh",
    "ml/prob_plsh_ukt",
    "fast/det_plsh",
    "fast/prob_plsh",
    "fast/prob_plsh_uk",
    "fast/prob_plsh_ukt",
    "fast/prob_plsh_cq",
    "fastvario/prob_plsh_ukt",
    "fastvario/prob_plsh_cq",
    GSTOOLS_METHOD,
)


def run_link_comparison(
    samples: LinkSamples,
    *,
    methods: Sequence[str] = DEFAULT_METHODS,
    k: int = 5,
    block_factor: float = BLOCK_FACTOR,
    min_block_m: float = MIN_BLOCK_M,
    train_fractions: Sequence[float] = (0.05, 0.10),
    n_repeats: int = 3,
    max_cv_points: int | None = MAX_CV_POINTS,
    max_link_points: int | None = MAX_LINK_POINTS,
    seed=0,
    fitters: Mapping | None = None,
    timing_runs: int = TIMING_RUNS,
    on_scheme=None,
) -> pd.DataFrame:
    """Blocked k-fold CV and random hold-outs of one link, every method on the same samples.

    * The link is first reduced to ``max_link_points`` (seeded random subset; None: all).
    * Blocked CV runs on a seeded random subset of at most ``max_cv_points`` samples (its
      training sets are ~(k-1)/k of the link, and gstools' kriging system is O(m³)); the
      block side is `cv_block_size_m` of the decorrelation distance fitted by ``fit_ml`` on
      that subset (Lemma 1's beta if the likelihood fit fails; column ``beta_source``).
    * Random hold-outs use the whole (reduced) link: train on round(f·m) random samples
      for each f in ``train_fractions``, test on all the others, ``n_repeats`` times.

    Adds columns scheme ("blocked_k<k>", "random_<f>pct"), block_m, beta_full_m,
    beta_source and n_link (samples the scheme drew from). ``fitters``, ``timing_runs``: see
    `evaluate_methods`. ``on_scheme``: optional callable(scheme, n_link, splits, elapsed_s), called as each
    scheme's folds are done (progress; the rows do not depend on it).
    """
    timing_runs = check_timing_runs(timing_runs)
    g = np.random.default_rng(seed)
    link = subsample_link(samples, max_link_points, g)
    cv_link = subsample_link(link, max_cv_points, g)
    beta_source = "ml"
    try:
        beta = float(_fitter("ml")(cv_link).params.beta_m)
    except FIT_FAILURES:
        beta_source = "lemma1"
        beta = float(_fitter("lemma1")(cv_link).params.beta_m)
    block_m = cv_block_size_m(beta, cv_link.q, k, block_factor, min_block_m)
    frames = []
    schemes = [(f"blocked_k{k}", cv_link, lambda: blocked_kfold_splits(cv_link.q, block_m, k, g))] + [
        (f"random_{round(100 * f):d}pct", link, functools.partial(random_holdout_splits, link.m, f, n_repeats, g))
        for f in train_fractions]
    for scheme, data, draw in schemes:  # the splits drawn in this order from g: blocked, then each fraction
        t0 = time.perf_counter()
        splits = draw()
        df = evaluate_methods(data, splits, methods, fitters=fitters, timing_runs=timing_runs)
        df.insert(0, "scheme", scheme)
        df["n_link"] = data.m
        frames.append(df)
        if on_scheme is not None:
            on_scheme(scheme, data.m, splits, time.perf_counter() - t0)
    out = pd.concat(frames, ignore_index=True)
    out["block_m"] = block_m
    out["beta_full_m"] = beta
    out["beta_source"] = beta_source
    return out


def run_real_comparison(
    links: Mapping[str, LinkSamples],
    dataset: str,
    seed: int = 0,
    progress=None,
    **kwargs,
) -> pd.DataFrame:
    """`run_link_comparison` on every link of a dataset (seed per link: [seed, i]).

    ``progress``: optional callable receiving one line of text per finished link.
    """
    frames = []
    for i, (name, s) in enumerate(sorted(links.items())):
        t0 = time.perf_counter()
        df = run_link_comparison(s, seed=[seed, i], **kwargs)
        if progress is not None:
            progress(f"{dataset}/{name}: m = {s.m}, {time.perf_counter() - t0:.1f} s")
        df.insert(0, "link", name)
        df.insert(0, "dataset", dataset)
        frames.append(df)
    if not frames:
        raise ValueError(f"{dataset}: no links")
    return pd.concat(frames, ignore_index=True)


def _load_real(root: Path) -> dict[str, dict[str, LinkSamples]]:
    from . import adapters

    out = {}
    for name, loader, sub in (
        ("danis", adapters.load_danis, "danis_ble_tetam"),
        ("powder", adapters.load_powder, "powder_frs_outdoor"),
    ):
        path = root / sub
        if not path.exists():
            continue
        campaigns = loader(path)
        links = {}
        for cname, camp in campaigns.items():
            for lname, s in camp.links().items():
                links[f"{cname}/{lname}"] = s
        out[name] = links
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Print the real-data comparison table (``python -m commaware.channel.quality``)."""
    import argparse
    import sys
    import warnings

    warnings.filterwarnings("ignore", module="scipy.optimize")  # gstools' curve_fit chatter

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_root = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "real"
    ap.add_argument("--root", type=Path, default=default_root, help="folder with the real datasets")
    ap.add_argument("--max-cv-points", type=int, default=MAX_CV_POINTS)
    ap.add_argument("--max-link-points", type=int, default=MAX_LINK_POINTS, help="0: no cap")
    ap.add_argument("--n-repeats", type=int, default=3)
    ap.add_argument("--k", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timing-runs", type=int, default=TIMING_RUNS, help="runs of every part of every method per fold")
    ap.add_argument("--datasets", nargs="*", default=None)
    ap.add_argument("--csv", type=Path, default=None, help="also write the per-fold rows here")
    ap.add_argument("--simulated", action="store_true", help="simulated campaigns vs the true field instead")
    ap.add_argument("--n-draws", type=int, default=3)
    args = ap.parse_args(argv)
    fmt = {"float_format": lambda v: f"{v:.3g}", "index": False}
    if args.simulated:
        df = run_simulated(n_draws=args.n_draws, seed=args.seed)
        if args.csv is not None:
            from commaware.io import write_csv

            write_csv(args.csv, df)
        cols = ["rmse_db", "coverage95", "mean_sd_db", "fit_s", "predict_s"]
        tab = df.groupby(["case", "fraction", "method"], sort=True)[cols].mean().reset_index()
        with pd.option_context("display.width", 200, "display.max_rows", 500):
            print(tab.to_string(**fmt))
        errs = sorted(set(e for e in df["fit_errors"] if e))
        for e in errs:
            print("fit failure:", e)
        return 0
    data = _load_real(args.root)
    if not data:
        raise SystemExit(f"no real datasets under {args.root}")
    frames = []
    for name, links in data.items():
        if args.datasets and name not in args.datasets:
            continue
        t0 = time.perf_counter()
        df = run_real_comparison(
            links,
            name,
            seed=args.seed,
            max_cv_points=args.max_cv_points or None,
            max_link_points=args.max_link_points or None,
            n_repeats=args.n_repeats,
            k=args.k,
            timing_runs=args.timing_runs,
            progress=lambda msg: print(msg, file=sys.stderr, flush=True),
        )
        print(f"# {name}: {len(links)} links, {time.perf_counter() - t0:.1f} s", flush=True)
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    if args.csv is not None:
        from commaware.io import write_csv

        write_csv(args.csv, df)
    summ = summarise(df)
    with pd.option_context("display.width", 200, "display.max_columns", 30, "display.max_rows", 500):
        print(summ.to_string(**fmt))
        print()
        print(goal_check(summ).to_string(**fmt))
        print()
        print(goal_check(summ, method=REFINED_METHOD).to_string(**fmt))
        print()
        from .comparison import paired_summary

        print(f"# {REFINED_METHOD} paired fold by fold with {GSTOOLS_METHOD} (what the claims use)")
        print(paired_summary(df, REFINED_METHOD).to_string(**fmt))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
