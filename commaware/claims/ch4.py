"""Claims of chapter 4 (communication–motion co-optimization along a fixed trajectory).

Pass rules fixed before running anything; see :mod:`commaware.claims`. Property claims are
measured as the fraction of solved instances (channel draws × load cases) on which the
property holds, with the numerical tolerance stated in the unit; headline numbers are the
median over channel draws, with spread = {"q05", "q25", "q75", "q95"} over draws. A headline
number is "reproduced" when the dissertation's single-waveform value lies inside the 5–95 %
range of our draws (it is then a plausible draw of the same channel model): the dissertation's
value is one channel realisation, so agreement means "inside the Monte Carlo spread of ours".

The path-loss intercept and the station distance are not in the text: the calibration rule of
the workflow chooses them on the two numbers that do not depend on the ratios (154 s, 1.83 m/s:
``role="calibrates"``); the headline numbers (``role="validates"``) never choose anything.
"A better than B over draws" claims are ``kind="comparison"`` (paired seeded bootstrap).
"""

from . import Claim

_BAND = "spread['q05'] <= paper <= spread['q95']"

CLAIMS = [
    Claim(
        id="ch4.theorem2_monotone",
        source="Theorem 2 (4.3)",
        statement="At the optimum of (4.2) the robot moves slower and transmits at a higher rate where "
        "E{1/Υ} is smaller, and sends nothing above a threshold of E{1/Υ}.",
        rule="measured == 1",
        kind="property",
        unit="fraction of instances (draws × 3 load cases) with v_i <= v_j, R_i >= R_j for every "
        "E_i < E_j (relative gap > 1e-3) and a threshold transmitting set (relative tolerance 1e-3)",
    ),
    Claim(
        id="ch4.theorem2_single_stop",
        source="Theorem 2",
        statement="If the robot stops, it stops only at the sub-trajectory with the best predicted channel.",
        rule="measured == 1",
        kind="property",
        unit="fraction of instances whose stop times (> 1e-6 T_tot) are all at argmin E{1/Υ_i} "
        "(E{1/Υ} within a relative 1e-3 of the minimum counted as a tie)",
    ),
    Claim(
        id="ch4.corollary1_speed",
        source="Corollary 1",
        statement="With v_max > √(κ4/κ1) every optimal speed is >= √(κ4/κ1), with equality at a stop.",
        rule="measured == 1",
        kind="property",
        unit="fraction of instances (relative tolerance 1e-3)",
    ),
    Claim(
        id="ch4.lemma12_general_equals_42",
        source="Lemma 12",
        statement="(4.1), with separate transmit times, has the same optimum as (4.2).",
        rule="measured <= 1e-5",
        kind="property",
        unit="max over draws of |J*(4.1) − J*(4.2)| / J*(4.2)",
    ),
    Claim(
        id="ch4.lemma16_closed_form",
        source="Lemma 16 (4.4)",
        statement="Whenever the conditions of Lemma 16 hold (v_max > √(κ4/κ1), Q_tot/(B T_tot) above the "
        "bound (4.4)), the optimum of (4.2) is the closed form: v_max on every sub-trajectory but the best, "
        "and the rest of the budget, T_tot − (D − d_best)/v_max, at the best one. (Replaces the old "
        "decision of this lemma on the 154 s time, which passed by construction: see ch4.lemma16_heavy_band10.)",
        rule="measured == 1",
        kind="property",
        unit="fraction of heavy-load instances where Lemma 16 applies — draws × intercept offsets of "
        "fixed_path.alpha_offsets_db (conic Clarabel optimum) and the calibration plane (KKT optimum with its "
        "certificate) — whose optimum has speeds within a relative 1e-3 of the closed form and time at the best "
        "sub-trajectory within 1e-3 T_tot",
    ),
    Claim(
        id="ch4.lemma16_heavy",
        source="Lemma 16, Fig. 4.3 (Q/B 1000 bits/Hz, T 200 s)",
        statement="Under a heavy load the robot spends the rest of the time budget, 154 s, at the best "
        "sub-trajectory. This number CALIBRATES: the path-loss intercept and the station distance (not in "
        "the text) are chosen by the calibration rule to match it and the 1.83 m/s of Lemma 17 "
        "(results/fixed_path/calibration.json). Rule changed after seeing results (issue 12 point 6): the "
        "band is ±3 % (was ±10 %, kept as ch4.lemma16_heavy_band10), the tolerance of the calibration, "
        "tight enough to exclude the 161.7 s that Lemma 16's regime fixes by geometry.",
        rule="abs(measured - paper) <= 0.03 * paper",
        kind="number",
        role="calibrates",
        paper=154.0,
        unit="s, median over draws of t_mo + t_st at the best sub-trajectory, at the calibrated setting",
    ),
    Claim(
        id="ch4.lemma16_heavy_band10",
        source="Lemma 16, Fig. 4.3 (Q/B 1000 bits/Hz, T 200 s)",
        statement="Original version of ch4.lemma16_heavy, kept as registered: median time at the best "
        "sub-trajectory within ±10 % of 154 s. Whenever Lemma 16 applies this time is fixed by geometry "
        "(T_tot − 230 m/v_max = 161.7 s), inside the band, so this rule cannot fail there.",
        rule="measured >= 100 and abs(measured - paper) <= 0.1 * paper",
        kind="number",
        role="calibrates",
        paper=154.0,
        unit="s, median over draws of t_mo + t_st at the best sub-trajectory, at the calibrated setting",
    ),
    Claim(
        id="ch4.lemma17_light",
        source="Lemma 17, Fig. 4.4 (Q/B 10 bits/Hz, T 200 s)",
        statement="Under a light load the robot moves at an almost constant speed close to "
        "√(κ4/κ1) = 1.83 m/s. This number CALIBRATES (with the 154 s of ch4.lemma16_heavy) the intercept "
        "and station distance; ±5 % is the tolerance of the calibration.",
        rule="abs(measured - paper) <= 0.05 * paper",
        kind="number",
        role="calibrates",
        paper=1.83,
        unit="m/s, median over draws of the mean speed D/Σ t_mo,i, at the calibrated setting",
    ),
    Claim(
        id="ch4.lemma18_matches_dp",
        source="Lemma 18 (4.8), (4.9)",
        statement="The threshold stop-time policy with nested expectations is the optimum of the "
        "multi-stage stop-time problem.",
        rule="measured == 1",
        kind="property",
        unit="fraction of discretised channels on which every non-tied decision of a brute-force DP "
        "(all splits of the stop time) equals the threshold rule and V_1(τ) = c_N τ",
    ),
    Claim(
        id="ch4.ratio_no_planning",
        source="4.3 (Q/B 250 bits/Hz, T 120 s), (4.1)/(4.2)",
        statement="Without planning (speed D/T, rate Q/(BT)) the robot uses 2.06 times the energy of the "
        "co-optimized strategy. Energy counted as in (4.1)/(4.2): communication + Ẽ_M (motion without "
        "κ2 d). Changed after seeing results (issue 13 point 1): the primary number was the total-energy "
        "ratio incl. κ2 D (kept as ch4.ratio_no_planning_total), and the setting is now the calibrated one.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=2.06,
        unit="ratio of E_C + Ẽ_M on the true simulated channel, median over draws, calibrated setting",
    ),
    Claim(
        id="ch4.ratio_separate",
        source="4.3 (Q/B 250 bits/Hz, T 120 s), (4.1)/(4.2)",
        statement="Separate optimisation (speed D/T, rates optimised) uses 1.76 times the energy of the "
        "co-optimized strategy. Energy counted as in (4.1)/(4.2) (E_C + Ẽ_M). Changed after seeing results "
        "(issue 13 point 1): was the total-energy ratio (kept as ch4.ratio_separate_total); calibrated setting.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=1.76,
        unit="ratio of E_C + Ẽ_M on the true simulated channel, median over draws, calibrated setting",
    ),
    Claim(
        id="ch4.online_saving",
        source="4.2, 4.3",
        statement="Online stop-time adaptation to the measured multipath saves a further 18.4 % of the "
        "energy of the co-optimized strategy. Energy counted as in (4.1)/(4.2) (E_C + Ẽ_M). Changed after "
        "seeing results (issue 13 point 1): was the saving of total energy (kept as ch4.online_saving_total); "
        "calibrated setting.",
        rule="measured > 0 and " + _BAND,
        kind="number",
        paper=18.4,
        unit="%, 1 − (E_C + Ẽ_M)(online stop) / (E_C + Ẽ_M)(stop at a uniformly random point of the stop "
        "sub-trajectory), true simulated channel, median over draws, calibrated setting",
    ),
    Claim(
        id="ch4.ratio_no_planning_total",
        source="4.3 (Q/B 250 bits/Hz, T 120 s)",
        statement="Previous version of ch4.ratio_no_planning (kept): the 2.06 ratio measured on total "
        "energies including κ2 D (≈ 5.9 kJ added to every strategy), at the calibrated setting.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=2.06,
        unit="ratio of total energies (incl. κ2 D) on the true simulated channel, median over draws",
    ),
    Claim(
        id="ch4.ratio_separate_total",
        source="4.3 (Q/B 250 bits/Hz, T 120 s)",
        statement="Previous version of ch4.ratio_separate (kept): the 1.76 ratio on total energies incl. κ2 D.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=1.76,
        unit="ratio of total energies (incl. κ2 D) on the true simulated channel, median over draws",
    ),
    Claim(
        id="ch4.online_saving_total",
        source="4.2, 4.3",
        statement="Previous version of ch4.online_saving (kept): the 18.4 % saving of total energy incl. κ2 D.",
        rule="measured > 0 and " + _BAND,
        kind="number",
        paper=18.4,
        unit="%, saving of total energy (incl. κ2 D), true simulated channel, median over draws",
    ),
    Claim(
        id="ch4.coopt_beats_no_planning",
        source="4.3",
        statement="Co-optimization uses less energy (E_C + Ẽ_M) than no planning, over channel draws.",
        rule="paired 95 % bootstrap interval of the median of E(no planning) − E(co-opt.) excludes 0 above",
        kind="comparison",
        direction=">",
        unit="J, paired difference of E_C + Ẽ_M on the true channel, calibrated setting",
    ),
    Claim(
        id="ch4.coopt_beats_separate",
        source="4.3",
        statement="Co-optimization uses less energy (E_C + Ẽ_M) than separate optimisation, over channel draws.",
        rule="paired 95 % bootstrap interval of the median of E(separate) − E(co-opt.) excludes 0 above",
        kind="comparison",
        direction=">",
        unit="J, paired difference of E_C + Ẽ_M on the true channel, calibrated setting",
    ),
    Claim(
        id="ch4.online_beats_offline",
        source="4.2, 4.3",
        statement="Online stop-time adaptation (Lemma 18) uses less energy than stopping at a uniformly "
        "random point of the stop sub-trajectory, over channel draws.",
        rule="paired 95 % bootstrap interval of the median of E(offline stop) − E(online stop) excludes 0 above",
        kind="comparison",
        direction=">",
        unit="J, paired difference of E_C + Ẽ_M on the true channel, calibrated setting",
    ),
    Claim(
        id="ch4.theorem3_properties",
        source="Theorem 3 (4.12)",
        statement="With online sensing, speeds/rates are monotone in E{1/Υ} inside each area without a "
        "point of interest, and stops happen only at the local best sub-trajectories.",
        rule="measured == 1",
        kind="property",
        unit="fraction of draws (relative tolerance 1e-3)",
    ),
]
