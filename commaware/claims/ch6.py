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
        statement="Uniform sensors: the predicted total cost is 1.2 % of the cost without clustering.",
        rule="0.5 * paper <= measured <= 2 * paper",
        kind="number",
        paper=0.012,
        unit="E_tot / E_tot,noCl (predicted, density p(x))",
    ),
    Claim(
        id="ch6.nonuniform_ratio",
        source="6.6, Fig. 6.4 (right)",
        statement="Non-uniform sensors (three Gaussian blobs, rho = 80 kbps): the predicted total cost is 9.7 % of no clustering.",
        rule="0.5 * paper <= measured <= 2 * paper",
        kind="number",
        paper=0.097,
        unit="E_tot / E_tot,noCl,non-unif (predicted, density p(x))",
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
        id="ch6.sfc_tour_ratio",
        source="6.1 ([127]: about 25-35 % above optimal for many i.i.d. points)",
        statement="Curve tours of many i.i.d. uniform points are roughly 25-35 % longer than optimal.",
        rule="1.15 <= measured <= 1.45",
        kind="number",
        paper=1.3,
        unit="curve tour / reference tour (OR-Tools guided local search) at the largest N studied",
    ),
    Claim(
        id="ch6.runtime",
        source="6.6 (MATLAB: 83.9 s uniform, 73.2 s non-uniform)",
        statement="Planning the 6.6 examples (Algorithm 1 or 3, then Algorithm 2) takes under 5 s each here.",
        rule="measured < 5.0",
        kind="number",
        paper=83.9,
        unit="s, max of the uniform and non-uniform planning wall times",
    ),
]
