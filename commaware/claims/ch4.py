"""Claims of chapter 4 (communication–motion co-optimization along a fixed trajectory).

Pass rules fixed before running anything; see :mod:`commaware.claims`. Property claims are
measured as the fraction of solved instances (channel draws × load cases) on which the
property holds, with the numerical tolerance stated in the unit; headline numbers are the
median over channel draws, with spread = {"q05", "q25", "q75", "q95"} over draws. A headline
number is "reproduced" when the dissertation's single-waveform value lies inside the 5–95 %
range of our draws (it is then a plausible draw of the same channel model).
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
        id="ch4.lemma16_heavy",
        source="Lemma 16, Fig. 4.3 (Q/B 1000 bits/Hz, T 200 s)",
        statement="Under a heavy load the robot passes the other sub-trajectories at v_max and spends the "
        "rest of the time budget (154 s in the dissertation) at the best one.",
        rule="measured >= 100 and abs(measured - paper) <= 0.1 * paper",
        kind="number",
        paper=154.0,
        unit="s, median over draws of t_mo + t_st at the best sub-trajectory (most of T_tot = 200 s)",
    ),
    Claim(
        id="ch4.lemma17_light",
        source="Lemma 17, Fig. 4.4 (Q/B 10 bits/Hz, T 200 s)",
        statement="Under a light load the robot moves at an almost constant speed close to "
        "√(κ4/κ1) = 1.83 m/s.",
        rule="abs(measured - paper) <= 0.05 * paper",
        kind="number",
        paper=1.83,
        unit="m/s, median over draws of the mean speed D/Σ t_mo,i",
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
        source="4.3 (Q/B 250 bits/Hz, T 120 s)",
        statement="Without planning (speed D/T, rate Q/(BT)) the robot uses 2.06 times the energy of the "
        "co-optimized strategy.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=2.06,
        unit="ratio of total energies on the true simulated channel, median over draws",
    ),
    Claim(
        id="ch4.ratio_separate",
        source="4.3 (Q/B 250 bits/Hz, T 120 s)",
        statement="Separate optimisation (speed D/T, rates optimised) uses 1.76 times the energy of the "
        "co-optimized strategy.",
        rule="measured > 1 and " + _BAND,
        kind="number",
        paper=1.76,
        unit="ratio of total energies on the true simulated channel, median over draws",
    ),
    Claim(
        id="ch4.online_saving",
        source="4.2, 4.3",
        statement="Online stop-time adaptation to the measured multipath saves a further 18.4 % of the "
        "energy of the co-optimized strategy.",
        rule="measured > 0 and " + _BAND,
        kind="number",
        paper=18.4,
        unit="%, 1 − E(online stop) / E(stop at a uniformly random point of the stop sub-trajectory), "
        "true simulated channel, median over draws",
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
