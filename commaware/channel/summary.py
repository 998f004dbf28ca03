"""The channel stage's claims and report section (ch. 2): :func:`summarise_stage`.

Evaluates the ch. 2 claims — parameter recovery (Lemma 1), calibration of the predictors of 3.1 on
simulated campaigns, convexity of the motion energy (Lemma 3), and the real-data claims on the one
declared method (:mod:`.real_claims`) — and writes the report section: fitted parameters, quality on
simulated and real campaigns, the paired comparison with gstools, the quality check of every user
campaign and the assumptions.  Called through :mod:`.pipeline` (``summarise_stage`` is re-exported
there for the workflow script).
"""

from __future__ import annotations

import logging
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .. import io
from ..claims import evaluate, write_stage
from ..report import assumption, figure, table, write_section
from .quality import REFINED_METHOD

log = logging.getLogger(__name__)

__all__ = ["summarise_stage", "user_campaign_quality", "checked_size", "fit_flag_table", "loaded_table", "scaling_table"]



def _lemma3_convexity_check() -> dict[str, Any]:
    from ..motion import MotionParams, energy_accel

    ok = True
    worst = np.inf
    t = np.logspace(-2, 3, 400)
    for kappa in ((4.39, 24.67, 5.47, 14.77), (0.77, 10.1, 5.47, 4.24), (7.4, 0.29, 1.0, 0.5)):
        p = MotionParams(kappa1=kappa[0], kappa2=kappa[1], kappa3=kappa[2], kappa4=kappa[3])
        for d in (0.5, 10.0, 240.0):
            e = energy_accel(d, t, p)
            # second differences on a log grid -> convexity in t needs the non-uniform formula
            h1, h2 = np.diff(t)[:-1], np.diff(t)[1:]
            second = 2 * (h1 * e[2:] - (h1 + h2) * e[1:-1] + h2 * e[:-2]) / (h1 * h2 * (h1 + h2))
            scale = np.abs(e[1:-1]) / t[1:-1] ** 2
            rel = second / scale
            worst = min(worst, float(rel.min()))
            ok &= bool(np.all(rel > -1e-9))
    return {"convex": ok, "min_scaled_second_difference": worst}


def _plot_real_quality(path, summary: pd.DataFrame | None, refined: str) -> None:
    """RMSE and per-fold time of each method, per dataset and validation scheme (real campaigns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    if summary is None or not len(summary):
        for ax in axes:
            ax.text(0.5, 0.5, "no real campaigns (dataset folder absent)", ha="center", va="center")
            ax.set_axis_off()
        io.save_figure(fig, path)
        return
    methods = ["lemma1/prob_plsh", "ml/prob_plsh", refined, "gstools/uk"]
    groups = sorted({(d, s) for d, s in zip(summary.dataset, summary.scheme)})
    width = 0.8 / len(methods)
    x = np.arange(len(groups))
    for k, method in enumerate(methods):
        sub = summary[summary.method == method].set_index(["dataset", "scheme"])
        rmse = [float(sub.mean_rmse_db.get(g, np.nan)) for g in groups]
        t = [float(sub.mean_total_s.get(g, np.nan)) * 1e3 for g in groups]
        axes[0].bar(x + (k - 1.5) * width, rmse, width, label=method)
        axes[1].bar(x + (k - 1.5) * width, t, width, label=method)
    labels = [f"{d.split('_')[0]}\n{s}" for d, s in groups]
    for ax, ylabel in zip(axes, ("mean RMSE on held-out samples (dB)", "fit + predict time per fold (ms)")):
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_ylabel(ylabel)
    axes[0].set_ylim(bottom=max(0.0, float(np.nanmin(summary.mean_rmse_db)) - 1.0))
    axes[1].set_yscale("log")
    axes[0].legend(fontsize=8)
    axes[0].set_title("accuracy: commaware vs gstools universal kriging")
    axes[1].set_title("speed (same samples and folds)")
    fig.tight_layout()
    io.save_figure(fig, path)


def user_campaign_quality(table_quality: Mapping[str, str], campaigns: Sequence[str]):
    """The quality check of every user campaign: the report table (declared method and
    gstools per campaign and scheme) and one measured sentence per campaign for the section's intro."""
    from .comparison import paired_summary

    frames = [pd.read_csv(p) for _, p in sorted(table_quality.items())]
    frames = [f for f in frames if len(f)]
    unchecked = sorted(set(campaigns) - set(table_quality))
    note = ""
    if unchecked:
        note += (f" User campaigns without a quality check (channel.quality.tables is off): {', '.join(unchecked)}.")
    if not frames:
        return None, note
    rows = pd.concat(frames, ignore_index=True)
    paired = paired_summary(rows, REFINED_METHOD)
    for name, g in paired.groupby("dataset", sort=True):
        parts = [f"{s}: RMSE {r.mean_rmse_method_db:.2f} dB (gstools {r.mean_rmse_gstools_db:.2f} dB), 95 % coverage "
                 f"{r.coverage_method:.3f} (gstools {r.coverage_gstools:.3f}) over {int(r.n_paired)} of "
                 f"{int(r.n_folds)} folds" for s, r in zip(g.scheme, g.itertuples())]
        note += (f" User campaign {name}, how far to trust its map ({REFINED_METHOD}): " + "; ".join(parts) + ". "
                 + checked_size(rows[rows["dataset"] == name]))
    tab = _paired_table(paired.rename(columns={"dataset": "campaign"}),
                        "User campaigns (channel.tables), quality check before planning on their maps: the "
                        f"declared method {REFINED_METHOD} and gstools on the same blocked-CV and random hold-out "
                        "folds as the real datasets")
    return tab, note


def checked_size(rows: pd.DataFrame) -> str:
    """The size one user campaign was checked at, from its rows (`quality_steps.table_quality_step`): the sizes
    in force and the bound, then per link each scheme's subset out of the link's samples and the largest
    training set."""
    def cap(col):
        v = rows[col].dropna() if col in rows else pd.Series(dtype=float)
        return f"{int(v.iloc[0]):,}" if len(v) else "all"

    head = (f"Its check ran on at most {cap('max_link_points')} samples per link for the hold-outs and "
            f"{cap('max_cv_points')} for the blocked CV (max_link_points / max_cv_points, bounded for user "
            f"campaigns by channel.quality.table_max_points = {cap('table_max_points')})")
    parts = []
    for link, g in rows.groupby("link", sort=True):
        total = f" of {int(g['n_samples_link'].iloc[0]):,}" if "n_samples_link" in g else ""
        used = ", ".join(f"{s} on {int(h['n_link'].max()):,}" for s, h in g.groupby("scheme", sort=True))
        parts.append(f"{link}: {used}{total} samples, at most {int(g['n_train'].max()):,} training samples per fold")
    return head + ": " + "; ".join(parts) + "."


def scaling_table(accuracy_csvs: Sequence[str], time_csvs: Sequence[str], gstools_max_m: int | None):
    """Per source, m and method: RMSE and 95 % coverage on the fixed test set, and the minimum wall time."""
    acc = pd.concat([pd.read_csv(p, keep_default_na=False, na_values=[""]) for p in accuracy_csvs], ignore_index=True)
    keys = ["source", "m", "method"]
    if time_csvs:
        t = pd.concat([pd.read_csv(p) for p in time_csvs], ignore_index=True)[keys + ["total_s"]]
        acc = acc.merge(t, on=keys, how="left")
    else:
        acc = acc.assign(total_s=np.nan)
    acc = acc.sort_values(keys, kind="stable")
    cols = ["source", "link", "m", "method", "n_test", "rmse_db", "coverage95", "total_s", "error"]
    cap = "every m" if gstools_max_m is None else f"m ≤ {int(gstools_max_m)}"
    return table(
        "Time against m: per source (largest link of each real dataset), number of training "
        f"samples m (nested seeded subsets) and method ({REFINED_METHOD}, gstools/uk for {cap}): RMSE (dB) and 95 % "
        "coverage on the same held-out test samples for every m, and the minimum fit + prediction wall time (s) "
        "over the repeats (one BLAS thread, same process)",
        cols, acc[cols].round(4).astype(object).where(acc[cols].notna(), None).values.tolist())


def _paired_table(paired: pd.DataFrame, title: str):
    """Report table of `comparison.paired_summary`: per group, RMSE, coverage and paired speed of both."""
    keys = [c for c in ("dataset", "campaign", "scheme") if c in paired.columns]
    cols = keys + ["n_folds", "n_paired", "n_failed_method", "n_failed_gstools", "mean_rmse_method_db",
                   "mean_rmse_gstools_db", "paired_mean_rmse_diff_db", "rmse_diff_ci_low", "rmse_diff_ci_high",
                   "coverage_method", "coverage_gstools", "median_speed_ratio", "q05_speed_ratio",
                   "median_time_method_s", "median_time_gstools_s"]
    return table(
        f"{title}: folds (paired = both succeeded; failures counted per method), mean RMSE of each over the "
        "paired folds (dB), mean paired RMSE difference (method − gstools, dB) with its seeded 95 % bootstrap "
        "interval, mean 95 % coverage of each over its own successful folds, and the per-fold paired speed ratio "
        "time(gstools)/time(method) (median and 5 % quantile) with the median time per fold of each (s)",
        cols, paired[cols].round(4).values.tolist())


def loaded_table(loaded: pd.DataFrame, quiet: pd.DataFrame, load_check: Mapping[str, Any]):
    """The busy-machine rerun: per dataset x scheme, each method's slowdown against the quiet rows (paired
    by fold) and the declared method's paired speed ratio on the loaded rows."""
    from .comparison import GSTOOLS_METHOD, paired_summary
    from .real_claims import load_slowdown

    slow = load_slowdown(loaded, quiet).set_index(["dataset", "scheme", "method"])
    ps = paired_summary(loaded, REFINED_METHOD)
    rows = []
    for _, r in ps.iterrows():
        get = lambda m, c: (round(float(slow.loc[(r.dataset, r.scheme, m), c]), 3)  # noqa: E731
                            if (r.dataset, r.scheme, m) in slow.index else "")
        rows.append([r.dataset, r.scheme, int(r.n_folds), int(r.n_paired), round(float(r.median_speed_ratio), 2),
                     round(float(r.q05_speed_ratio), 2), get(REFINED_METHOD, "median_slowdown"),
                     get(REFINED_METHOD, "max_slowdown"), get(GSTOOLS_METHOD, "median_slowdown"),
                     get(GSTOOLS_METHOD, "max_slowdown")])
    n_links = loaded.groupby("dataset")["link"].nunique().to_dict()
    return table(
        f"Busy machine (claims ch2.faster_than_gstools_loaded, ch2.faster_than_gstools_margin_loaded): the real-data "
        f"comparison rerun on the first links of every real dataset ({', '.join(f'{d}: {n}' for d, n in n_links.items())}) "
        f"beside {int(load_check.get('processes', 2))} background load processes (commaware.channel.background_load), "
        f"the declared method {REFINED_METHOD} paired fold by fold with gstools on those rows, and each method's "
        "slowdown time(loaded)/time(quiet), paired by fold with the default comparison's rows (wall times)",
        ["dataset", "scheme", "folds", "paired", "median ratio (loaded)", "5 % quantile (loaded)",
         "method slowdown, median", "method slowdown, max", "gstools slowdown, median", "gstools slowdown, max"], rows,
        kind="benchmark", claims=["ch2.faster_than_gstools_loaded", "ch2.faster_than_gstools_margin_loaded"],
        config_keys=["channel.load_check"])


def _calibration_note(summary: pd.DataFrame | None, method: str) -> str:
    """Measured sentences on the real-data calibration of ``method`` (and of the t interval
    fast/prob_plsh_ukt it replaced): coverage range, mean squared standardised error, tails."""
    if summary is None or not len(summary):
        return ""
    from .quality import TAIL_NOMINAL

    parts = []
    for name in dict.fromkeys([method, "fast/prob_plsh_ukt"]):
        sub = summary[summary.method == name].dropna(subset=["mean_coverage95"])
        if not len(sub):
            continue
        worst = sub.loc[sub.mean_coverage95.idxmin()]
        tails = float(sub.mean_beyond_3p29.median())
        verdict = ("heavier tails than the Gaussian model (2.1) assumes" if tails > 2 * TAIL_NOMINAL
                   else "tails consistent with a Gaussian predictor")
        parts.append(
            f" {name} on the real hold-outs: 95 % coverage {sub.mean_coverage95.min():.4f}–"
            f"{sub.mean_coverage95.max():.4f} (lowest: {worst.dataset}/{worst.scheme}); mean squared "
            f"standardised error {sub.mean_msse.min():.2f}–{sub.mean_msse.max():.2f} (1 if calibrated); "
            f"{100 * sub.mean_beyond_3p29.min():.2f}–{100 * sub.mean_beyond_3p29.max():.2f} % of held-out values "
            f"beyond ±3.29σ (a calibrated Gaussian predictor: {100 * TAIL_NOMINAL:.1f} %), i.e. {verdict}.")
    return "".join(parts)


def fit_flag_table(fits: Mapping[str, str]):
    """The fit checks of every campaign, link and fit (:mod:`.diagnostics`): one row per flag, one row saying
    "no flags" for a fit without any ("not checked" for an artifact without checks)."""
    from .diagnostics import (N_PL_MAX, N_PL_MIN, N_PL_SE_MAX, RHO2_MAX_DB2, RHO2_MIN_DB2, XI2_MAX_DB2, XI2_MIN_DB2,
                              flag_rows)

    rows = []
    for campaign, path in sorted(fits.items()):
        for link_id, entry in sorted(io.read_json(path)["links"].items()):
            for method in ("lemma1", "ml", "fast"):
                e = entry.get(method, {})
                if not e.get("ok"):
                    continue
                se = e.get("n_pl_se")
                head = [campaign, link_id, method, entry["n_samples"], "" if se is None else round(float(se), 4)]
                rows += [head + r for r in flag_rows(e.get("fit_flags"))]
    return table(
        "Fit checks per campaign, link and fit (commaware.channel.diagnostics): every parameter outside its "
        f"plausible range (n_PL in [{N_PL_MIN:g}, {N_PL_MAX:g}]; β between the median sample spacing and the samples' "
        f"extent; ξ² in [{XI2_MIN_DB2:g}, {XI2_MAX_DB2:.3g}] dB², ρ² in [{RHO2_MIN_DB2:g}, {RHO2_MAX_DB2:.3g}] dB²) "
        "and a path loss the samples' distances do not identify (SE(n̂_PL) > "
        f"{N_PL_SE_MAX:g}, the standard error of Lemma 1's slope for independent residuals: a lower bound); "
        "'severe': the map's path-loss part is not meaningful away from the samples. Plans copy the flags of their "
        "maps' fits.",
        ["campaign", "link", "fit", "m", "SE(n̂_PL)", "severity", "flag", "value", "plausible range", "meaning"], rows)


def _recovery_errors(rec: pd.DataFrame) -> tuple[pd.Series, pd.Series, pd.Series]:
    """|n̂_PL − n_PL|, |ξ̂²/ξ² − 1| and |β̂/β − 1| per row of the recovery table."""
    return ((rec.est_n_pl - rec.true_n_pl).abs(),
            (rec.est_xi2_db - rec.true_xi2_db).abs() / rec.true_xi2_db,
            (rec.est_beta_m - rec.true_beta_m).abs() / rec.true_beta_m)


def _recovery_table(rec: pd.DataFrame):
    """Per design and fitter: samples, the exact SE of n̂_PL, and the measured errors over seeds."""
    rows = []
    for (design, method), g in rec.groupby(["design", "method"], sort=False):
        n_err, xi_rel, beta_rel = _recovery_errors(g)
        rows.append([design, "yes" if bool(g.claim.iloc[0]) else "no", method, len(g), int(g.n_samples.median()),
                     round(float(g.se_n_pl.mean()), 4), round(float(n_err.max()), 4), round(float(n_err.mean()), 4),
                     round(float(xi_rel.mean()), 4), round(float(beta_rel.mean()), 4)])
    return table(
        "Parameter recovery over seeds (simulated, Fig. 3.8 parameters). SE(n̂_PL) is the exact standard "
        "error of Lemma 1's least-squares n̂_PL for the design, (H^T H)^-1 H^T Σ H (H^T H)^-1: inside a fixed "
        "workspace it does not shrink with more samples, because the shadowing is averaged over only "
        "(workspace area)/(2π β²) independent patches. The claims are evaluated on the design marked "
        "'claim'; the full per-seed rows are in results/channel/recovery.csv.",
        ["design", "claim", "fitter", "seeds", "samples", "SE(n̂_PL)", "max |n̂−n|", "mean |n̂−n|",
         "mean |ξ̂²/ξ²−1|", "mean |β̂/β−1|"], rows)


def summarise_stage(
    out_claims, out_section, fits: Mapping[str, str], sim_quality: Mapping[str, str],
    real_quality: Mapping[str, str], recovery_csv, figures: Sequence[Mapping[str, str]],
    sim_specs: Mapping[str, Any], real_root: str, real_present: bool, out_quality_fig=None,
    table_quality: Mapping[str, str] | None = None, user_campaigns: Sequence[str] = (),
    stress_quality: str | None = None, scaling: Sequence[str] = (), scaling_times: Sequence[str] = (),
    scaling_fig: str | None = None, gstools_max_m: int | None = 2000, stress_base_draws: int | None = None,
    loaded_quality: str | None = None, load_check: Mapping[str, Any] | None = None,
    scale: Mapping[str, Any] | None = None, speed_curve: Mapping[str, Any] | None = None,
) -> None:
    """Evaluate the ch. 2 claims and write the channel section of the report.

    ``table_quality``: user campaign -> its hold-out comparison rows (`table_quality_step`), shown per
    campaign (declared method and gstools: RMSE and coverage); ``user_campaigns``: every user campaign of the
    run (those without a comparison are listed as not checked); ``stress_quality``: the per-fold rows of the
    stress comparison (`quality_steps.stress_quality_step`; None: the stress set is off, its claims are
    ``not computed``); ``scaling``/``scaling_times``/``scaling_fig``: accuracy per m, wall times per m
    and the log-log figure of time against m (`quality_steps.scaling_step`), gstools timed up to
    ``gstools_max_m``; ``stress_base_draws``: channel.stress.seeds, the draws of every campaign in the
    stress claims' registered design (their registered analysis uses draws 0..n-1; None: every draw);
    ``loaded_quality``: the per-fold rows of the busy-machine rerun (rule channel_quality_loaded_link,
    ``load_check`` its config; None: it did not run, the claims ``ch2.*_loaded`` are ``not computed``);
    ``scale``: the configured sizes of the comparisons (``{"quality": {...}, "stress": {...}, "load_check":
    {...}}``, from the config), shown in each comparison claim's ``details["scale"]``; ``speed_curve``:
    channel.speed_curve (the training-size bins the speed claims read their ratio at sizes off).

    Every registered ch2 claim gets exactly one entry; the comparisons with gstools are decided as
    registered and as amended (:mod:`.real_claims`)."""
    user_campaigns = list(user_campaigns)
    claims = []
    # --- recovery of the parameters (Lemma 1) over seeds
    rec = pd.read_csv(recovery_csv)
    lem = rec[(rec.method == "lemma1") & rec.claim.astype(bool)]
    n_err, xi_rel, beta_rel = _recovery_errors(lem)
    claims.append(evaluate("ch2.fit_recovers_n_pl", float(n_err.max()),
                           spread={"mean": float(n_err.mean()), "se_n_pl": float(lem.se_n_pl.mean())},
                           n_draws=len(lem),
                           details={"n_samples": int(lem.n_samples.iloc[0]), "design": str(lem.design.iloc[0])},
                           why=(f"on the design '{lem.design.iloc[0]}' ({int(lem.n_samples.iloc[0])} samples, "
                                f"{len(lem)} seed{'s' if len(lem) != 1 else ''}) the exact standard error of "
                                f"Lemma 1's n̂_PL is {float(lem.se_n_pl.mean()):.3g}: the worst seed misses by "
                                f"{float(n_err.max()):.3g} (mean {float(n_err.mean()):.3g}), "
                                f"{float(n_err.max()) / max(float(lem.se_n_pl.mean()), 1e-12):.2g} standard errors; "
                                "±0.1 on every seed needs a design whose SE is well below 0.1 / 2.5")))
    claims.append(evaluate("ch2.fit_recovers_shadowing",
                           float(max(xi_rel.mean(), beta_rel.mean())),
                           spread={"xi2_mean_rel_err": float(xi_rel.mean()),
                                   "beta_mean_rel_err": float(beta_rel.mean())},
                           n_draws=len(lem), details={"design": str(lem.design.iloc[0])},
                           why=(f"mean relative error of ξ̂² {float(xi_rel.mean()):.3g} and of β̂ "
                                f"{float(beta_rel.mean()):.3g} over {len(lem)} seed{'s' if len(lem) != 1 else ''} "
                                f"of {int(lem.n_samples.iloc[0])} samples on the design '{lem.design.iloc[0]}' "
                                "(the dissertation's statement is for 2,000+ samples; the empirical correlation "
                                "of Lemma 1 is noisy on fewer)")))
    # --- predictor quality on the simulated campaigns
    qrows = []
    for name, path in sorted(sim_quality.items()):
        df = pd.read_csv(path)
        df.insert(0, "campaign", name)
        qrows.append(df)
    simq = pd.concat(qrows, ignore_index=True) if qrows else pd.DataFrame()
    cov, gain = [], []
    for name, df in simq.groupby("campaign") if len(simq) else []:
        ml = df[df.fitter == "ml"]
        get = lambda pred, col: float(ml.loc[ml.predictor == pred, col].iloc[0])  # noqa: E731
        cov.append(get("prob_plsh", "coverage95"))
        spec = sim_specs[name]
        if spec["params"]["xi2_db"] > 0 and spec["params"]["beta_m"] > 0:
            gain.append(get("prob_pl", "rmse_db") - get("prob_plsh", "rmse_db"))
    names = sorted(sim_quality)
    shadowed = [n for n in sorted(simq.campaign.unique()) if sim_specs[n]["params"]["xi2_db"] > 0
                and sim_specs[n]["params"]["beta_m"] > 0] if len(simq) else []
    claims.append(evaluate(
        "ch2.prob_predictor_calibrated", cov, n_draws=len(cov), details={"campaigns": names},
        why=(f"95 % coverage of Prob PL/SH per simulated campaign: "
             + ", ".join(f"{n} {c:.3f}" for n, c in zip(sorted(simq.campaign.unique()), cov))
             + " (band 0.90-0.99; one hold-out split per campaign, so a small campaign's coverage is a "
               "binomial estimate from few held-out points)") if cov else
            "no simulated campaign was evaluated (channel.simulated is empty)"))
    claims.append(evaluate(
        "ch2.shadowing_predictor_beats_path_loss", gain, n_draws=len(gain),
        why=(f"RMSE(Prob PL) − RMSE(Prob PL/SH) per simulated campaign with shadowing: "
             + ", ".join(f"{n} {g:+.3f} dB" for n, g in zip(shadowed, gain))
             + "; the gain needs samples closer than the decorrelation distance β to the predicted points, "
               "so a sparse or tiny campaign can show none") if gain else
            "no simulated campaign with shadowing (ξ² > 0 and β > 0) was evaluated"))
    convexity = _lemma3_convexity_check()
    claims.append(evaluate("ch2.lemma3_convex", convexity["convex"], details=convexity, n_draws=0,
                           why=None if convexity["convex"] else f"the numeric convexity check of (2.17) failed: {convexity}"))
    # --- the comparisons with gstools (real data, stress set, busy machine): one claim each, decided as
    # registered and as amended (commaware.channel.real_claims)
    from .quality import summarise
    from .real_claims import loaded_claims, real_data_claims, stress_claims

    frames = [pd.read_csv(p) for _, p in sorted(real_quality.items())]
    frames = [f for f in frames if len(f)]
    real_table = paired_table = None
    summary = None
    folds = pd.concat(frames, ignore_index=True) if frames else None

    no_real = ("no real-data cross-validation ran: the real datasets are absent or disabled "
               "(channel.real.enabled), so there is nothing to compare against gstools")
    no_stress = "the stress comparison did not run: channel.stress.enabled is off in this configuration"
    scale = dict(scale or {})
    stress_folds = pd.read_csv(stress_quality) if stress_quality else None
    real_claims, paired = real_data_claims(folds, no_real, scale=scale.get("quality"), speed_curve=speed_curve)
    s_claims, stress_paired = stress_claims(stress_folds, no_stress, base_draws=stress_base_draws,
                                            scale=scale.get("stress"), speed_curve=speed_curve)
    loaded_folds = pd.read_csv(loaded_quality) if loaded_quality else None
    claims += real_claims + s_claims + loaded_claims(loaded_folds, no_real if folds is None else "",
                                                     scale={**(scale.get("quality") or {}),
                                                            "load_check": scale.get("load_check")},
                                                     speed_curve=speed_curve)
    if folds is not None:
        summary = summarise(folds)
        cols = ["dataset", "scheme", "method", "n_folds", "n_failed", "mean_rmse_db", "paired_rmse_minus_gstools_db",
                "mean_coverage95", "mean_msse", "mean_beyond_3p29", "mean_total_s", "speedup_vs_gstools"]
        real_table = table(
            "Real campaigns, every method against gstools universal kriging on the same samples and folds "
            "(comparison table; only the declared method " f"{REFINED_METHOD} enters a claim): mean "
            "RMSE (dB), paired RMSE difference to gstools (dB, ≤ 0: at least as accurate), 95 % coverage, mean "
            "squared standardised error (1 if calibrated), fraction of held-out values beyond ±3.29σ (0.001 "
            "for a Gaussian predictor: far above it means heavier tails than model (2.1)), mean "
            "fit+predict time per fold (s) and the ratio of unpaired mean times to gstools'",
            cols, summary[cols].round(4).values.tolist())
        if paired is not None:
            paired_table = _paired_table(paired, f"Real campaigns, the declared method {REFINED_METHOD} paired fold "
                                         "by fold with gstools")
    write_stage(out_claims, claims)
    figures = list(figures)
    if out_quality_fig is not None:
        _plot_real_quality(out_quality_fig, summary, REFINED_METHOD)
        n_folds = int(summary[summary.method == REFINED_METHOD].n_folds.sum()) if summary is not None else 0
        figures.append({"path": str(out_quality_fig), "n_draws": n_folds,
                        "caption": "Real campaigns: mean RMSE and fit+predict time per fold of Lemma 1, the "
                                   f"likelihood fit and the refined estimator ({REFINED_METHOD}) against gstools "
                                   "universal kriging, per dataset and validation scheme (draws = validation "
                                   "folds over all links)."})

    if scaling_fig:
        cap = "every m" if gstools_max_m is None else f"m ≤ {int(gstools_max_m)} (channel.scaling.gstools_max_m)"
        figures.append({"path": str(scaling_fig), "n_draws": 0, "claims": ["ch2.faster_than_gstools_margin"],
                        "caption": f"Fit + prediction wall time against the number of training samples m (log-log), "
                                   f"{REFINED_METHOD} and gstools universal kriging on nested seeded subsets of the "
                                   "largest real link of each dataset (a simulated campaign when the real data are "
                                   "absent), a fixed set of held-out test samples, one BLAS thread, both in the same "
                                   f"process, minimum of a few repeats; gstools timed for {cap} only. Wall times: "
                                   "benchmarks/channel/scaling_<source>.csv; accuracy per m in the table below."})

    # --- report section
    fit_rows = []
    for campaign, path in sorted(fits.items()):
        res = io.read_json(path)
        for link_id, entry in sorted(res["links"].items()):
            for method in ("lemma1", "ml", "fast"):
                e = entry.get(method, {})
                if e.get("ok"):
                    p = e["params"]
                    fit_rows.append([campaign, link_id, method, entry["n_samples"],
                                     round(p["alpha_db"], 2), round(p["n_pl"], 3), round(p["xi2_db"], 2),
                                     round(p["beta_m"], 2), round(p["rho2_db"], 2)])
                else:
                    fit_rows.append([campaign, link_id, method, entry["n_samples"], "failed: " + e.get("error", ""),
                                     "", "", "", ""])
    tables = [table("Fitted channel parameters per campaign and link: Lemma 1, the likelihood (REML) fit and "
                    "the fast refined fit",
                    ["campaign", "link", "method", "m", "α (dB)", "n_PL", "ξ² (dB²)", "β (m)", "ρ² (dB²)"],
                    fit_rows), fit_flag_table(fits)]
    if len(simq):
        tables.append(table("Simulated campaigns: prediction quality against the true field "
                            "(all unsampled grid points)", ["campaign", *[c for c in simq.columns if c != "campaign"]],
                            simq.round(4).values.tolist()))
    if paired_table is not None:
        tables.append(paired_table)
    user_table, user_note = user_campaign_quality(table_quality or {}, user_campaigns)
    if user_table is not None:
        tables.append(user_table)
    if real_table is not None:
        tables.append(real_table)
    if scaling:
        tables.append(scaling_table(scaling, scaling_times, gstools_max_m))
    if loaded_folds is not None and len(loaded_folds) and folds is not None:
        tables.append(loaded_table(loaded_folds, folds, load_check or {}))
    if stress_paired is not None:
        tables.append(_paired_table(
            stress_paired.drop(columns="dataset"),
            f"Stress set (commaware.channel.stress: simulated campaigns of very different character), the declared "
            f"method {REFINED_METHOD} paired fold by fold with gstools; per campaign x scheme the folds of all seeds "
            "are pooled, 'heldout' = trained on the samples, tested on the campaign's held-out truth points"))
    tables.append(_recovery_table(rec))
    assumptions = [
        assumption("α_PL,dB of the Fig. 3.8 campaign", sim_specs.get("sim_fig38", {}).get("params", {}).get("alpha_db"),
                   "10 log10(α̂_SNR,PL = 3320) of 3.3.3: the SNR intercept used as CNR intercept (1 W)."),
        assumption("α_PL,dB of the downtown campaign", sim_specs.get("sim_downtown", {}).get("params", {}).get("alpha_db"),
                   "Not in the text; chosen so that CNR stays in 0–60 dB over the workspace with noise −104 dBm."),
        assumption("Rician multipath in dB", "10 log10|h|², E|h|² = 1",
                   "Multipath of Figs 3.5–3.7 and 5.3 is uncorrelated Rician with factor K_ric."),
        assumption("Correlation bins of Lemma 1", "see commaware.channel.fit.fit_lemma1 defaults",
                   "Distances are continuous, so A(l) is taken over distance bins."),
    ]
    assumptions.append(assumption(
        "Declared method of the real-data claims (commaware.claims.ch2.METHOD)", REFINED_METHOD,
        "Lemma 2's mean with the universal-kriging interval widened to the conformal quantile of the samples' "
        "own leave-one-out residuals (commaware.channel.predict). Accuracy, coverage and speed are all "
        "evaluated on this one method. It replaced the t interval fast/prob_plsh_ukt AFTER that one's "
        "real-data coverage had been seen (just below 0.92 in one group, with heavy-tailed errors); it was "
        "checked on simulated Gaussian and heavy-tailed channels before the real data were run again. The t "
        "interval stays in the table; it is the registered interval of the claim ch2.real_data_coverage, "
        "decided on both (the switch is that claim's amendment)."))
    if not real_present:
        assumptions.append(assumption("real datasets", f"absent ({real_root})",
                                      "The real-data claims were not evaluated: the folder is not present."))
    write_section(
        out_section, stage="channel", order=2,
        title="Chapter 2 — probabilistic channel prediction",
        intro=("Channel parameters are fitted with Lemma 1 (least squares) and with a likelihood estimator, "
               "and the CNR is predicted at unvisited points with Lemma 2, for each predictor of 3.1. "
               "Quality is measured against the true field on simulated campaigns and by blocked "
               "cross-validation and random 5 %/10 % hold-outs on real campaigns, side by side with gstools "
               "universal kriging." + _calibration_note(summary, REFINED_METHOD) + user_note),
        figures=[figure(f["path"], f["caption"], f.get("n_draws"), claims=f.get("claims")) for f in figures],
        tables=tables,
        assumptions=assumptions,
    )
