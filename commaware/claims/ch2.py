"""Claims of chapter 2 (channel prediction framework, communication and motion models).

Pass rules fixed before running anything; see :mod:`commaware.claims`.
"""

from . import Claim

CLAIMS = [
    Claim(
        id="ch2.fit_recovers_n_pl",
        source="Lemma 1 (2.1)",
        statement="The least-squares path-loss fit recovers n_PL within ±0.1 on every seed, on simulated "
        "campaigns of 2,000+ samples spread over many decorrelation distances (increasing domain; the exact "
        "standard error of n̂_PL for each design is reported beside it).",
        rule="measured <= 0.1",
        kind="property",
        unit="max |n̂_PL − n_PL| over seeds",
    ),
    Claim(
        id="ch2.fit_recovers_shadowing",
        source="Lemma 1 (2.1)",
        statement="The correlation fit of Lemma 1 recovers ξ² and β within 25 % on average (2,000+ samples).",
        rule="measured <= 0.25",
        kind="property",
        unit="max of the mean relative errors of ξ̂² and β̂",
    ),
    Claim(
        id="ch2.prob_predictor_calibrated",
        source="Lemma 2 (2.2)–(2.3), 3.1",
        statement="The probabilistic path loss/shadowing predictor's ±1.96σ interval covers 90–99 % of the "
        "true simulated field.",
        rule="len(measured) > 0 and 0.9 <= min(measured) and max(measured) <= 0.99",
        kind="property",
        unit="coverage per simulated campaign",
    ),
    Claim(
        id="ch2.shadowing_predictor_beats_path_loss",
        source="3.1",
        statement="Predicting shadowing (Prob PL/SH) gives a lower RMSE than path loss alone (Prob PL) on "
        "correlated channels.",
        rule="len(measured) > 0 and min(measured) > 0",
        kind="property",
        unit="RMSE(Prob PL) − RMSE(Prob PL/SH), dB, per correlated simulated campaign",
    ),
    Claim(
        id="ch2.lemma3_convex",
        source="Lemma 3, (2.17)–(2.20)",
        statement="The motion energy with acceleration (2.17) is convex in t_mo on (0, ∞).",
        rule="measured",
        kind="property",
        unit="second differences ≥ 0 on a log grid 0.01–1000 s, three κ sets, three distances",
    ),
    Claim(
        id="ch2.matches_gstools_on_real_data",
        source="2.1 (goal of the foundation issue)",
        statement="commaware's best predictor is at least as accurate (RMSE) as gstools universal kriging on "
        "every real dataset and validation scheme.",
        rule="measured <= 0",
        kind="property",
        unit="max over datasets/schemes of RMSE(best commaware) − RMSE(gstools), dB",
    ),
    Claim(
        id="ch2.real_data_coverage",
        source="Lemma 2 (2.3)",
        statement="On real data, the refined predictor's 95 % interval (likelihood-fitted Prob PL/SH, "
        "quality.REFINED_METHOD) covers 92–97 % of held-out measurements.",
        rule="len(measured) > 0 and 0.92 <= min(measured) and max(measured) <= 0.97",
        kind="property",
        unit="coverage per dataset and validation scheme",
    ),
    Claim(
        id="ch2.faster_than_gstools",
        source="2.1 (goal of the foundation issue)",
        statement="Fitting and predicting with commaware is at least 10× faster than gstools on the same samples.",
        rule="measured >= 10",
        kind="property",
        unit="min over datasets/schemes of time(gstools) / time(commaware ml)",
    ),
]
