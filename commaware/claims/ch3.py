"""Checkable claims of chapter 3 (robotic router formation). Rules fixed before any run."""

from . import Claim

CLAIMS = [
    Claim(
        id="ch3.lemma5_collinear",
        source="Lemma 5",
        statement="Without obstacles, the optimum of (3.14) has all routers on the segment between TX and RX.",
        rule="measured <= 0.05",
        kind="property",
        unit="m (largest distance of a router from the TX-RX segment after the gradient flow, over random starts)",
    ),
    Claim(
        id="ch3.lemma6_spacing",
        source="Lemma 6",
        statement="Equal alpha_SNR,PL: equally spaced routers; a larger alpha gives a longer hop.",
        rule="measured[0] <= 0.01 and measured[1]",
        kind="property",
        unit="[max relative deviation from equal spacing, ordering of hops by alpha holds]",
    ),
    Claim(
        id="ch3.lemma9_closed_form",
        source="Lemma 9, (3.49)-(3.50)",
        statement="The closed form (3.50) solves the power minimisation (3.49).",
        rule="measured <= 1e-4",
        kind="property",
        unit="max relative difference of hop lengths and powers, (3.50) vs a Clarabel solve of (3.49)",
    ),
    Claim(
        id="ch3.lemma10_inverse",
        source="Lemma 10",
        statement="The closed form of Z^-1 inverts Z.",
        rule="measured <= 1e-9",
        kind="property",
        unit="max relative difference vs numpy.linalg.inv",
    ),
    Claim(
        id="ch3.limit_368_equals_lemma9",
        source="(3.68)-(3.69), 3.4.3",
        statement="As C/varpi -> infinity the optimal trajectory (3.68) ends at the Lemma 9 configuration (n_PL = 2).",
        rule="measured <= 1e-6",
        kind="property",
        unit="max relative difference of the hop lengths",
    ),
    Claim(
        id="ch3.remark4_threshold_db",
        source="Remark 4",
        statement="Lemma 4's sufficient condition holds if min SNR >= 4.57 dB for n_PL = 2.32, M = 4.",
        rule="abs(measured - paper) <= 0.005",
        kind="number",
        paper=4.57,
        unit="dB",
        role="validates",
    ),
    Claim(
        id="ch3.remark6_lemma7_db",
        source="Remark 6, Lemma 7 (3.39)/(3.41)",
        statement=(
            "For n_PL = 2.32 and sigma = 4.66 dB, the second condition of Lemma 7 holds if the mean SNR >= 13.58 dB "
            "(split from ch3.remark6_threshold_db by issue 13: this claim is the Lemma 7 threshold alone)."
        ),
        rule="abs(measured - paper) <= 0.25",
        kind="number",
        paper=13.58,
        unit="dB ((3.39) at sigma = sqrt(11.68 + 9.99) dB, M = 4)",
        role="validates",
    ),
    Claim(
        id="ch3.remark6_lemma8_db",
        source="Remark 6, Lemma 8 part 2 (3.43)/(3.48)",
        statement=(
            "For n_PL = 2.32 and sigma = 4.66 dB, the condition (3.43) of Lemma 8 part 2 holds if the mean SNR >= 13.58 dB "
            "(split from ch3.remark6_threshold_db by issue 13: this claim is the threshold of (3.43) as printed)."
        ),
        rule="abs(measured - paper) <= 0.25",
        kind="number",
        paper=13.58,
        unit="dB ((3.43) as printed, at sigma = sqrt(11.68 + 9.99) dB, M = 4)",
        role="validates",
    ),
    Claim(
        id="ch3.ber_vs_fiedler_order",
        source="Fig. 3.4, 3.2.3",
        statement="Minimising the BER gives about an order of magnitude lower end-to-end BER than maximising the Fiedler eigenvalue.",
        rule="measured >= 0.5",
        kind="number",
        paper=1.0,
        unit="decades: log10(BER_Fiedler / BER_ours) at the final configurations",
        role="validates",
    ),
    Claim(
        id="ch3.predictor_ordering",
        source="Fig. 3.5",
        statement="Det PL performs worst, Prob PL better, Prob PL/SH best (average end-to-end BER).",
        rule="measured[0] > measured[1] > measured[2]",
        kind="property",
        unit="[mean final BER Det PL, Prob PL, Prob PL/SH] over draws and starts",
    ),
    Claim(
        id="ch3.prob_pl_beats_det_pl",
        source="Fig. 3.5",
        statement=("Prob PL gives a lower average end-to-end BER than Det PL (added beside ch3.predictor_ordering by "
                   "issue 13: the same ordering decided by the paired bootstrap rule of issue 12)."),
        rule=("paired over channel draws: d = log10 BER(Det PL) - log10 BER(Prob PL), BER = the draw's average final "
              "BER over the random starts; mean of d, seeded 95 % bootstrap interval; holds if it lies above 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction=">",
        unit="decades (mean paired difference of log10 average BER)",
    ),
    Claim(
        id="ch3.prob_plsh_beats_prob_pl",
        source="Fig. 3.5",
        statement=("Prob PL/SH gives a lower average end-to-end BER than Prob PL (added beside ch3.predictor_ordering "
                   "by issue 13: the same ordering decided by the paired bootstrap rule of issue 12)."),
        rule=("paired over channel draws: d = log10 BER(Prob PL) - log10 BER(Prob PL/SH), BER = the draw's average final "
              "BER over the random starts; mean of d, seeded 95 % bootstrap interval; holds if it lies above 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction=">",
        unit="decades (mean paired difference of log10 average BER)",
    ),
    Claim(
        id="ch3.prob_beats_det_small_window",
        source="Fig. 3.6",
        statement=("Prob PL/SH beats Det PL/SH with the small (8 x 8 m) window (first half of the Fig. 3.6 sentence, "
                   "split out by issue 12 so that each half is decided by the paired bootstrap rule)."),
        rule=("paired over channel draws: d = log10 BER(Det PL/SH) - log10 BER(Prob PL/SH), small window, BER = the "
              "draw's average final BER over the random starts; mean of d, seeded 95 % bootstrap interval above 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction=">",
        unit="decades (mean paired difference of log10 average BER)",
    ),
    Claim(
        id="ch3.prob_beats_det_large_window",
        source="Fig. 3.6",
        statement=("Prob PL/SH beats Det PL/SH with the large (16 x 16 m) window (first half of the Fig. 3.6 sentence, "
                   "split out by issue 12 so that each half is decided by the paired bootstrap rule)."),
        rule=("paired over channel draws: d = log10 BER(Det PL/SH) - log10 BER(Prob PL/SH), large window, BER = the "
              "draw's average final BER over the random starts; mean of d, seeded 95 % bootstrap interval above 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction=">",
        unit="decades (mean paired difference of log10 average BER)",
    ),
    Claim(
        id="ch3.prob_beats_det_grows_with_window",
        source="Fig. 3.6",
        statement=("The improvement of Prob PL/SH over Det PL/SH increases with the search window. Rule changed by "
                   "issue 12: it was one strict inequality between two noisy log-ratios of means "
                   "(measured[0] > 0 and measured[1] > measured[0]); it is now the paired bootstrap rule on the growth."),
        rule=("paired over channel draws: g_w = log10 BER(Det PL/SH, w) - log10 BER(Prob PL/SH, w), BER = the draw's "
              "average final BER over the random starts; d = g_large - g_small; mean of d, seeded 95 % bootstrap "
              "interval; holds if it lies above 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction=">",
        unit="decades (mean paired growth of the log10 improvement, 16 m vs 8 m window)",
    ),
    Claim(
        id="ch3.jitter_helps",
        source="Fig. 3.7",
        statement=("Adding the jitter strategy lowers the average end-to-end BER. Design changed by issue 12: jitter used "
                   "to pick the best *true* BER of a square containing its cell and be scored on that same BER, so it "
                   "could only tie or win (rule measured[1] < measured[0] on the means); now each jitter reading is a "
                   "noisy, independent measurement (path loss + shadowing + a fresh multipath draw) and the gain is "
                   "decided by the paired bootstrap rule. The old version is not kept: it could not fail."),
        rule=("paired over channel draws: d = log10 BER(with jitter) - log10 BER(without), BER = the draw's average "
              "final true BER over the random starts; mean of d, seeded 95 % bootstrap interval; holds if it lies below 0; fewer than 5 paired draws: inconclusive"),
        kind="comparison",
        direction="<",
        unit="decades (mean paired difference of log10 average BER)",
    ),
    Claim(
        id="ch3.three_routers_ber",
        source="Footnote 3 (3.3.3)",
        statement="With 3 routers, average end-to-end BER: Fiedler 1.5e-3, ours (Prob PL) 3.1e-4 - ours better.",
        rule="measured[1] < measured[0]",
        kind="property",
        paper=[1.5e-3, 3.1e-4],
        unit="[average BER Fiedler, average BER ours] (layout 1, the project's L-shaped corridor)",
    ),
    Claim(
        id="ch3.three_routers_ber_layout2",
        source="Footnote 3 (3.3.3)",
        statement=("The footnote-3 comparison on a second obstacle layout (added by issue 13): with 3 routers, ours "
                   "(Prob PL, (3.38)) gives a lower average end-to-end BER than the Fiedler baseline."),
        rule="measured[1] < measured[0]",
        kind="property",
        paper=[1.5e-3, 3.1e-4],
        unit="[average BER Fiedler, average BER ours] (layout 2, two offset walls)",
    ),
    Claim(
        id="ch3.fig313_ratios",
        source="Fig. 3.13, 3.4.3",
        statement="The two cases have C/varpi = 2.1e-3 and 122.1.",
        rule="abs(measured[0] - paper[0]) <= 0.05e-3 and abs(measured[1] - paper[1]) <= 0.05",
        kind="number",
        paper=[2.1e-3, 122.1],
        unit="C/varpi",
        role="validates",
    ),
    Claim(
        id="ch3.power_ratio_decreasing",
        source="(3.54), Fig. 3.11",
        statement="The router-to-direct power ratio is below 1 and decreases as n_PL or m increases.",
        rule="measured",
        kind="property",
        unit="all ratios < 1 and strictly decreasing in n_PL and m over the plotted grid",
    ),
    Claim(
        id="ch3.fig312_equal_sigma",
        source="(3.55)-(3.62), Fig. 3.12",
        statement="Ignoring fading costs nothing only when sigma_12 = sigma_23; otherwise the BER is higher.",
        rule="measured[0] <= 1e-9 and measured[1]",
        kind="property",
        unit="[max relative gap on the diagonal, gap > 0 off the diagonal]",
    ),
    Claim(
        id="ch3.localization_interplay",
        source="Fig. 3.16, 3.5.1",
        statement="A multipath-dominated channel (xi 2 dB, K 0) is far less sensitive to localization error than a shadowing-dominated one (xi 8 dB, K 20).",
        rule="measured[0] > 0 and measured[1] < 0.5 * measured[0]",
        kind="property",
        unit="[log10(BER at the largest localization error / BER without) shadowing case, multipath case]",
    ),
]
