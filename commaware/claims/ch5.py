"""Claims of chapter 5 (co-optimisation with trajectory planning). Rules fixed before running."""

from . import Claim

CLAIMS = [
    Claim(
        id="ch5.lemma20_closed_form",
        source="Lemma 20, (5.3)-(5.6)",
        statement="The optimal value of the LP (5.2) is J_nComm* = a_l* Q/B - b_l* T, using the two adjacent "
                  "rates around Q/(BT).",
        rule="measured <= 1e-6",
        kind="property",
        unit="max relative difference closed form vs LP",
    ),
    Claim(
        id="ch5.theorem4_properties",
        source="Theorem 4, (5.1), N_acpt reduction of 5.1.1",
        statement="In the optimum of (5.1) the final sub-route beats all before it, the robot moves at v_max, "
                  "stops only there, sends faster where the channel is better; the N_acpt-reduced problem has "
                  "the same optimum as the full (5.1).",
        rule="measured['violations'] == 0 and measured['checked'] > 0",
        kind="property",
        unit="count",
    ),
    Claim(
        id="ch5.theorem5_conditions",
        source="Theorem 5 (5.21)-(5.23), Lemma 22 (5.24)",
        statement="When (5.21) holds the robot stays; when (5.22) holds for N_j it moves at least to N_j; "
                  "Lemma 22 decides moving closer under the fixed average-rate strategy.",
        rule="measured['violations'] == 0 and measured['stay_holds'] > 0 and measured['move_holds'] > 0",
        kind="property",
        unit="count",
    ),
    Claim(
        id="ch5.low_demand_min_length",
        source="Theorem 7.1, Fig. 5.2 (left), 5.3",
        statement="With low demand (Q_i/B = 20, T = 300 s) the optimal trajectory is a minimum-length one and "
                  "the robot does not move beyond the last POI (80.1 m in the dissertation).",
        rule="measured['excess_m'] <= 1e-6 and measured['final_m'] <= 1e-9",
        kind="property",
        paper=80.1,
        unit="m",
    ),
    Claim(
        id="ch5.low_demand_length",
        source="Fig. 5.2 (left), 5.3",
        statement="With low demand (Q_i/B = 20, T = 300 s) the optimal trajectory is the minimum-length one, "
                  "80.1 m: no detour beyond the minimum. Agreement: the excess of our length over our POI "
                  "chain's minimum length (the POIs are read off the figure) equals the paper's (0 m) within half a "
                  "sub-route (tol_m = max_sub_m/2, the quantisation of the final point). Used to calibrate "
                  "alpha_PL,dB and the minimum station distance (issue 13.2).",
        rule="abs((measured['length_m'] - measured['min_length_m']) - (paper - 80.1)) <= measured['tol_m']",
        kind="number",
        role="calibrates",
        paper=80.1,
        unit="m",
    ),
    Claim(
        id="ch5.high_demand_deviates",
        source="Fig. 5.2 (right), 5.3",
        statement="With high demand (Q_i/B = 100, T = 300 s) the optimal trajectory is 94.9 m, a detour of "
                  "94.9 - 80.1 = 14.8 m beyond the minimum length. Agreement: our excess over our POI chain's "
                  "minimum length equals 14.8 m within half a sub-route (tol_m = max_sub_m/2). Used to calibrate "
                  "alpha_PL,dB and the minimum station distance (issue 13.2). (Rule changed by issue 12.7: the "
                  "earlier rule, 'longer than the minimum and moves beyond the last POI', never used 94.9; it is "
                  "kept as ch5.high_demand_longer_than_min.)",
        rule="abs((measured['length_m'] - measured['min_length_m']) - (paper - 80.1)) <= measured['tol_m'] "
             "and measured['final_m'] > 0",
        kind="number",
        role="calibrates",
        paper=94.9,
        unit="m",
    ),
    Claim(
        id="ch5.high_demand_longer_than_min",
        source="Fig. 5.2 (right), Theorem 7.2",
        statement="With high demand the optimal trajectory is longer than the minimum and moves beyond the last "
                  "POI towards the best channel (the rule of ch5.high_demand_deviates before issue 12.7).",
        rule="measured['high_m'] > measured['min_m'] + 1e-6 and measured['final_m'] > 0",
        kind="property",
        unit="m",
    ),
    Claim(
        id="ch5.theorem6_properties",
        source="Theorem 6",
        statement="tau_mo = l/v_max on every sub-route; stops only where the channel beats the rest of the "
                  "trajectory; between two POIs faster sending where the channel is better.",
        rule="measured['violations'] == 0 and measured['checked'] > 0",
        kind="property",
        unit="count",
    ),
    Claim(
        id="ch5.online_saving",
        source="5.2.2, (5.29)-(5.30), 5.3",
        statement="Online adaptation of the high-demand solution to the true channel saves 13.3 % of the "
                  "total energy 'in this example' (one channel). Measured: the median over multipath redraws "
                  "of the per-draw saving of total energy, the final stop held at the first point of the final "
                  "sub-route (footnote of 5.1), at the calibrated intercept and station distance. Agreement: the "
                  "dissertation's single example is a typical draw, i.e. lies inside our interquartile range of "
                  "per-draw savings (rule changed by issue 12.7 from the 1/2x-2x band, kept as "
                  "ch5.online_saving_halfdouble).",
        rule="spread['q25'] <= paper <= spread['q75']",
        kind="number",
        role="validates",
        paper=13.3,
        unit="%",
    ),
    Claim(
        id="ch5.online_saving_halfdouble",
        source="5.2.2, (5.29)-(5.30), 5.3",
        statement="The pre-issue-12 rule of ch5.online_saving: the saving of the mean energies over the "
                  "multipath redraws within 1/2x to 2x of 13.3 % (same run, same stop model and calibration).",
        rule="paper / 2 <= measured <= paper * 2",
        kind="number",
        role="validates",
        paper=13.3,
        unit="%",
    ),
    Claim(
        id="ch5.go_saves_at_high_demand",
        source="Fig. 5.4",
        statement="Moving for connectivity saves little or nothing at low Q_tot/B and considerably at high "
                  "Q_tot/B, compared with sending everything at the start (400 m, T = 100 s).",
        rule="measured['saving_high_q'] >= 0.1 and measured['saving_high_q'] > measured['saving_low_q']",
        kind="property",
        unit="fraction of energy saved (Pioneer 3DX)",
    ),
    Claim(
        id="ch5.solve_time_high",
        source="Remark 12",
        statement="(5.26) for the high-demand case took 2396.0 s with CPLEX on a 3.4 GHz CPU. Agreement (a stated "
                  "tolerance: one wall time on a shared machine, a one-sided band): our fast path proves the "
                  "optimum (relative gap <= 1e-4) in no more than the dissertation's time; the plain (5.26) in "
                  "Pyomo + HiGHS on the same instance and machine is shown beside it (same_formulation_s). (Rule "
                  "changed by issue 12.7; the earlier 'under 5 s' target is ch5.solve_time_high_target.)",
        rule="measured['status'] == 'optimal' and measured['gap'] <= 1e-4 and measured['time_s'] <= paper",
        kind="number",
        paper=2396.0,
        unit="s",
    ),
    Claim(
        id="ch5.solve_time_low",
        source="Remark 12",
        statement="(5.26) for the low-demand case took 34.7 s with CPLEX on a 3.4 GHz CPU. Agreement as for "
                  "ch5.solve_time_high: proven optimal (gap <= 1e-4) in no more than 34.7 s; the plain (5.26) in "
                  "Pyomo + HiGHS shown beside it. (Rule changed by issue 12.7; the earlier 'under 1 s' target is "
                  "ch5.solve_time_low_target.)",
        rule="measured['status'] == 'optimal' and measured['gap'] <= 1e-4 and measured['time_s'] <= paper",
        kind="number",
        paper=34.7,
        unit="s",
    ),
    Claim(
        id="ch5.solve_time_high_target",
        source="Remark 12",
        statement="Our target for the high-demand (5.26): proven optimal (relative gap <= 1e-4) in under 5 s "
                  "(the rule of ch5.solve_time_high before issue 12.7).",
        rule="measured['status'] == 'optimal' and measured['gap'] <= 1e-4 and measured['time_s'] < 5.0",
        kind="property",
        unit="s",
    ),
    Claim(
        id="ch5.solve_time_low_target",
        source="Remark 12",
        statement="Our target for the low-demand (5.26): proven optimal (relative gap <= 1e-4) in under 1 s "
                  "(the rule of ch5.solve_time_low before issue 12.7).",
        rule="measured['status'] == 'optimal' and measured['gap'] <= 1e-4 and measured['time_s'] < 1.0",
        kind="property",
        unit="s",
    ),
    Claim(
        id="ch5.fast_equals_plain",
        source="(5.26), Theorems 4 and 6",
        statement="The exact decomposition (fixed tau_mo = l/v_max, order branch and bound, fixed-order LPs) "
                  "reaches the optimum of the plain MILP (5.26), on the instances where both are proven optimal; "
                  "an instance not proven optimal by either makes the claim inconclusive through the solve count "
                  "(issue 12.9; the earlier rule, which failed instead, is ch5.fast_equals_plain_all_optimal).",
        rule="measured['max_rel_diff'] <= 1e-5 and measured['n'] > 0",
        kind="property",
        unit="relative energy difference",
    ),
    Claim(
        id="ch5.fast_equals_plain_all_optimal",
        source="(5.26), Theorems 4 and 6",
        statement="The rule of ch5.fast_equals_plain before issue 12.9: equal optima and every plain MILP proven "
                  "optimal.",
        rule="measured['max_rel_diff'] <= 1e-5 and measured['n'] > 0 and measured['plain_optimal'] == measured['n']",
        kind="property",
        unit="relative energy difference",
    ),
]
