"""Chapter 4: communication–motion co-optimization along a fixed trajectory.

- :mod:`.coopt` — (4.2) as an exponential-cone program (and (4.1), Lemma 12), a KKT solver,
  the baselines of 4.3, Lemma 16's closed form, checks of Theorem 2 and Corollaries 1–2;
- :mod:`.online` — stop-time online adaptation (4.8)–(4.11), Lemma 18 (also with one law per chunk),
  brute-force DP;
- :mod:`.replan` — a drive plan executed on a revealed channel: as planned, re-planned online ((4.2) per
  sub-trajectory on the conditioned map, Lemma 18's stop), and in hindsight;
- :mod:`.sensing` — online sensing (4.12), Theorem 3;
- :mod:`.scenario` — the 4.3 set-up: channel along the path, prediction, true-channel energies;
- :mod:`.pipeline` — the workflow edge (files in, files out).
"""

from .checks import check_corollary1, check_corollary2, check_theorem2
from .coopt import (
    FixedPathProblem,
    FixedPathSolution,
    heavy_load_solution,
    heavy_load_threshold,
    no_planning,
    separate_optimization,
    solution_from_times,
    solve_coopt,
    solve_coopt_general,
    water_filling_rates,
)
from .kkt import solve_coopt_kkt
from .online import (
    brute_force_dp,
    discrete_nested_expectations,
    expected_min_inverse,
    expected_online_energy,
    nested_expectations,
    stop_chunk,
    stop_thresholds,
    threshold_decisions,
)
from .sensing import SensingProblem, check_theorem3, local_areas, solve_online_sensing

__all__ = [
    "FixedPathProblem", "FixedPathSolution", "solve_coopt", "solve_coopt_general", "solve_coopt_kkt",
    "no_planning", "separate_optimization", "water_filling_rates", "solution_from_times",
    "heavy_load_threshold", "heavy_load_solution", "check_theorem2", "check_corollary1", "check_corollary2",
    "expected_min_inverse", "nested_expectations", "stop_thresholds", "stop_chunk", "expected_online_energy",
    "discrete_nested_expectations", "brute_force_dp", "threshold_decisions",
    "SensingProblem", "solve_online_sensing", "local_areas", "check_theorem3",
]

from .plan import DrivePlan, plan_drive  # noqa: E402  (ch. 4 on measured maps)

__all__ += ["DrivePlan", "plan_drive"]
