"""Chapter 5: co-optimisation of communication and motion with trajectory planning.

- :mod:`.ncomm` — Lemma 19/20 (J_nComm closed form, (5.2)-(5.6)), Lemma 21 (fixed average rate);
- :mod:`.go_or_not` — "To Go or Not to Go" (5.1) as a Pyomo/HiGHS MILP, its Theorem-4
  reduction and exact enumeration, Theorem 5 (5.21)-(5.23), Lemma 22 (5.24);
- :mod:`.problem` — data of the site-visiting MILP (5.26) and trajectories of fixed orders;
- :mod:`.milp` — the plain (5.26) in Pyomo/HiGHS;
- :mod:`.order_lp`, :mod:`.fast` — the exact fast path: fixed-order LPs (highspy) inside a
  branch and bound over visiting orders with Lagrangian/Held-Karp bounds;
- :mod:`.large`, :mod:`.large_bound` — beyond the exact search (up to 30 POIs): a local search over
  visiting orders, each valued by its fixed-order LP, and a certified lower bound on (5.26)
  (Lagrangian with a Held-Karp 1-tree in place of the Held-Karp table, and a time-pressure bound);
- :mod:`.causal_bound` — the causality-aware leaf bound of the fast path (stop budget priced,
  the rest an exact polymatroid greedy; equals the fixed-order LP at the optimal price);
- :mod:`.online` — online adaptation LP (5.29)-(5.30) (and its one-step lookahead guard);
- :mod:`.replan` — a visit plan executed on a revealed channel: as planned, re-planned online (the
  fixed-order LP after each POI on the conditioned map, (5.29) per chunk), and in hindsight;
- :mod:`.properties` — checks of Theorems 4, 6, 7;
- :mod:`.pipeline` — the workflow steps.
"""

from .fast import SiteVisitSolution, solve_site_visit
from .large import solve_site_visit_large
from .go_or_not import (
    CommSetup,
    FinalRouteProblem,
    FinalRouteSolution,
    LinearMotion,
    acceptable_indices,
    ber_k,
    cost_stay,
    greedy_comm,
    lemma22_move_closer,
    lemma22_threshold,
    m_eq_ch,
    pathloss_einv,
    solve_final_route,
    solve_final_route_milp,
    theorem5_move,
    theorem5_stay,
)
from .milp import build_milp, solve_site_visit_milp
from .ncomm import fixed_average_rate, j_ncomm, ncomm_lp, ncomm_times, rate_coefficients
from .online import OnlineResult, channel_levels, online_chunk_lp, run_online
from .problem import Route, SiteVisitProblem, Trajectory, build_problem, trajectory

__all__ = [
    "CommSetup", "FinalRouteProblem", "FinalRouteSolution", "LinearMotion", "OnlineResult", "Route",
    "SiteVisitProblem", "SiteVisitSolution", "Trajectory", "acceptable_indices", "ber_k", "build_milp",
    "build_problem", "channel_levels", "cost_stay", "fixed_average_rate", "greedy_comm", "j_ncomm",
    "lemma22_move_closer", "lemma22_threshold", "m_eq_ch", "ncomm_lp", "ncomm_times", "online_chunk_lp",
    "pathloss_einv", "rate_coefficients", "run_online", "solve_final_route", "solve_final_route_milp",
    "solve_site_visit", "solve_site_visit_large", "solve_site_visit_milp", "theorem5_move", "theorem5_stay", "trajectory",
]

from .plan import VisitPlan, plan_visit  # noqa: E402  (ch. 5 on measured maps)

__all__ += ["VisitPlan", "plan_visit"]
