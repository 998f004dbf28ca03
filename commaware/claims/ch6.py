"""Claims of chapter 6 (clustering and path planning with space-filling curves). Rules fixed before any run."""

from . import Claim

CLAIMS = [
    Claim(
        id="ch6.sfc_locality",
        source="6.1, (6.1)",
        statement="The Sierpinski curve satisfies ||SF(phi1) - SF(phi2)|| <= C_SF S mu(phi1, phi2) with C_SF = 2.",
        rule="measured <= paper * (1 + 1e-9) and measured >= 0.97 * paper",
        kind="property",
        paper=2.0,
        unit="sampled max of ||x1 - x2|| / (S mu)",
    ),
    Claim(
        id="ch6.lemma24_uniform",
        source="Lemma 24",
        statement="Sensors uniform in the square are uniform on the curve domain C after SF^-1.",
        rule="measured > 0.001",
        kind="property",
        unit="Kolmogorov-Smirnov p-value of SF^-1(uniform points) against U[0, 1)",
    ),
    Claim(
        id="ch6.lemma25_monotone",
        source="Lemma 25, (6.8)-(6.10)",
        statement="The optimal value of (6.8) increases with the tour length and equals (6.9)/(6.10).",
        rule="measured",
        kind="property",
        unit="all checks true (monotone in d_tot; closed forms = numeric optimum within 1e-6)",
    ),
    Claim(
        id="ch6.theorem8_bound_holds",
        source="Theorem 8, (6.19)-(6.20)",
        statement="The optimal cost of the curve approach is below the bound (6.19) (ratio to no clustering below (6.20)).",
        rule="measured < 1",
        kind="property",
        unit="max over uniform configurations of E*_tot,SF,unif / bound (6.19)",
    ),
    Claim(
        id="ch6.uniform_ratio",
        source="6.6, Fig. 6.4 (left)",
        statement=(
            "Uniform sensors: the predicted total cost is 1.2 % of the cost without clustering. Rule changed after "
            "the first results were seen (issue 12, point 7): the ratio is deterministic given p(x), so agreement "
            "is the printed value's rounding (half a unit of its last digit, 0.0005) plus our quadrature error "
            "(the change on a grid of half the resolution); the earlier factor-of-two rule is kept as "
            "ch6.uniform_ratio_factor2."
        ),
        rule="abs(measured - paper) <= spread['tolerance'] + spread['quadrature_error']",
        kind="number",
        paper=0.012,
        unit="E_tot / E_tot,noCl (predicted, density p(x))",
        role="validates",
    ),
    Claim(
        id="ch6.uniform_ratio_factor2",
        source="6.6, Fig. 6.4 (left)",
        statement="Uniform sensors: the predicted total cost is 1.2 % of no clustering (original rule: within a "
                  "factor of two; superseded by ch6.uniform_ratio, kept for the record).",
        rule="0.5 * paper <= measured <= 2 * paper",
        kind="number",
        paper=0.012,
        unit="E_tot / E_tot,noCl (predicted, density p(x))",
        role="validates",
    ),
    Claim(
        id="ch6.nonuniform_ratio",
        source="6.6, Fig. 6.4 (right)",
        statement=(
            "Non-uniform sensors (three Gaussian blobs, rho = 80 kbps): the predicted total cost is 9.7 % of no "
            "clustering. Rule changed after the first results were seen (issue 12, point 7): agreement is the "
            "printed value's rounding (0.0005) plus our quadrature error; the earlier factor-of-two rule is kept "
            "as ch6.nonuniform_ratio_factor2."
        ),
        rule="abs(measured - paper) <= spread['tolerance'] + spread['quadrature_error']",
        kind="number",
        paper=0.097,
        unit="E_tot / E_tot,noCl,non-unif (predicted, density p(x))",
        role="validates",
    ),
    Claim(
        id="ch6.nonuniform_ratio_factor2",
        source="6.6, Fig. 6.4 (right)",
        statement="Non-uniform sensors: the predicted total cost is 9.7 % of no clustering (original rule: within a "
                  "factor of two; superseded by ch6.nonuniform_ratio, kept for the record).",
        rule="0.5 * paper <= measured <= 2 * paper",
        kind="number",
        paper=0.097,
        unit="E_tot / E_tot,noCl,non-unif (predicted, density p(x))",
        role="validates",
    ),
    Claim(
        id="ch6.more_clusters_where_dense",
        source="6.5, 6.6, Fig. 6.4 (right)",
        statement="Algorithms 3 + 2 place more stops where the sensor density is higher.",
        rule="measured > 0.5",
        kind="property",
        unit="fraction of stops in the denser half of W (by area, split at the median of p(x))",
    ),
    Claim(
        id="ch6.trends_fig65_67",
        source="Figs. 6.5-6.7",
        statement=(
            "The benefit over no clustering grows with the communication cost (sensing rate, channel variance); "
            "the benefit over visiting every sensor grows as the motion cost dominates (lower rate/variance)."
        ),
        rule="measured == 1.0",
        kind="property",
        unit="fraction of the 8 trends (2 cases x 2 sweeps x 2 baselines) with Spearman rho of the right sign, |rho| >= 0.8",
    ),
    Claim(
        id="ch6.nmax_covers_optimum",
        source="6.3.2 (N_max = ceil(N_c*) of (6.15))",
        statement="Algorithm 1 may stop at N_max = ceil(N_c*): with high probability no N > N_max is cheaper "
                  "(checked by Algorithm 1 up to 2 N_max, then Algorithm 2, on every uniform configuration).",
        rule="measured >= 0.9",
        kind="property",
        unit="fraction of uniform configurations where more than N_max stops are not cheaper after Algorithm 2",
    ),
    Claim(
        id="ch6.sfc_tour_ratio",
        source="6.1 ([127]: 'roughly 35 % away from the optimum' for many i.i.d. points)",
        statement=(
            "Curve tours of many i.i.d. uniform points are roughly 35 % longer than the optimal tour. Rule and method "
            "changed after the first results were seen (issue 12, point 8): the text says 35 %, not 25-35 %, and the "
            "reference is now a tour proven optimal (DFJ integer program with subtour elimination, HiGHS) instead of "
            "a 2 s OR-Tools heuristic; 'roughly' is read as +-5 percentage points, and agreement means the 95 % "
            "bootstrap interval of the mean ratio at the largest proven size meets [1.30, 1.40]. The earlier rule is "
            "kept as ch6.sfc_tour_ratio_v1."
        ),
        rule="spread['ci95'][0] <= paper + 0.05 and spread['ci95'][1] >= paper - 0.05",
        kind="number",
        paper=1.35,
        unit="curve tour / proven-optimal tour, mean over seeded instances at the largest proven N",
        role="validates",
    ),
    Claim(
        id="ch6.sfc_tour_ratio_v1",
        source="6.1 ([127])",
        statement="Original rule (superseded by ch6.sfc_tour_ratio): curve tours are 15-45 % above the reference "
                  "(paper value read as 1.3). Its OR-Tools reference was time-limited and not deterministic; it is "
                  "now the deterministic 2-opt improvement of the curve tour (an upper bound of the optimum).",
        rule="1.15 <= measured <= 1.45",
        kind="number",
        paper=1.3,
        unit="curve tour / 2-opt tour at the largest heuristic-reference N",
        role="validates",
    ),
    Claim(
        id="ch6.runtime",
        source="6.6 (MATLAB: 83.9 s for Fig. 6.4 left)",
        statement=(
            "Planning the uniform 6.6 example (Algorithm 1, then Algorithm 2) took 83.9 s in MATLAB. Rule changed "
            "(issue 12, points 7 and 11): a timing has no Monte Carlo spread, so agreement is one-sided: both our "
            "planner and our straightforward general-purpose implementation of the same formulation finish within "
            "the dissertation's time on this machine. The earlier rule (under 5 s) is kept as ch6.runtime_under_5s."
        ),
        rule="measured['time_s'] <= paper and measured['same_formulation_s'] <= paper",
        kind="number",
        paper=83.9,
        unit="s, wall time of the uniform example (ours; same formulation with general-purpose solvers)",
        role="validates",
    ),
    Claim(
        id="ch6.runtime_nonuniform",
        source="6.6 (MATLAB: 73.2 s for Fig. 6.4 right)",
        statement="Planning the non-uniform 6.6 example (Algorithm 3, then Algorithm 2) took 73.2 s in MATLAB; "
                  "agreement as for ch6.runtime (one-sided, both implementations within the dissertation's time).",
        rule="measured['time_s'] <= paper and measured['same_formulation_s'] <= paper",
        kind="number",
        paper=73.2,
        unit="s, wall time of the non-uniform example (ours; same formulation with general-purpose solvers)",
        role="validates",
    ),
    Claim(
        id="ch6.runtime_under_5s",
        source="6.6 (MATLAB: 83.9 s uniform, 73.2 s non-uniform)",
        statement="Original rule (superseded by ch6.runtime): planning the 6.6 examples takes under 5 s each here.",
        rule="measured < 5.0",
        kind="number",
        paper=83.9,
        unit="s, max of the uniform and non-uniform planning wall times",
        role="validates",
    ),
]
