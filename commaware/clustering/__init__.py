"""Chapter 6: clustering and path planning for robotic data collection with space-filling curves.

- :mod:`.sfc`: the Sierpinski curve SF and SF^-1 (6.1), Lemma 24.
- :mod:`.tours`: curve tours, 2-opt, exact (DP and a proven-optimal integer program) and OR-Tools reference tours.
- :mod:`.motion_times`: exact optimal motion times of (6.11)/(6.22), the bound (6.7) and Lemma 25 (6.9)-(6.10).
- :mod:`.cost`: problem parameters, sensor densities, the communication cost over Voronoi cells (6.2)-(6.4).
- :mod:`.bounds`: (6.6), (6.12)-(6.16), Theorem 8 (6.17)-(6.20).
- :mod:`.algorithms`: Algorithms 1, 2 and 3 and the baselines (no clustering, visiting every sensor).
- :mod:`.pipeline`: the functions the workflow scripts call; :mod:`.aggregate`: figures and the report section;
  :mod:`.verdicts`: the ch. 6 claims decided from the stage's artifacts.

The workspace W is the square of the text or a rectangle (:class:`Workspace`, :meth:`Workspace.from_bounds`).
"""

from .algorithms import (
    TOUR_METHODS,
    Plan,
    algorithm1,
    algorithm2,
    algorithm3,
    evaluate_plan,
    no_clustering_plan,
    SingleStop,
    optimal_single_stop,
    optimize_stops,
    single_stop,
    visit_all_plan,
)
from .bounds import (
    Theorem8,
    comm_upper_j,
    kappa_m1,
    kappa_m2,
    motion_upper_j,
    n_c_star,
    n_star_upper,
    theorem8,
    total_upper_j,
)
from .cost import (
    ClusteringParams,
    Demand,
    assign_cells,
    c1_constant,
    comm_cost_j,
    density_demand,
    gaussian_mixture_density,
    no_clustering_cost_uniform_j,
    sample_sensors,
    sensor_demand,
    uniform_density,
)
from .motion_times import (
    MOTION_SOLVERS,
    MotionTimes,
    generic_motion_times,
    solve_motion_times,
    energy_accel_j,
    energy_accel_upper_j,
    lemma25_optimal_value_j,
    optimal_motion_times,
    upper_bound_times,
)
from .sfc import C_SF_SIERPINSKI, MAX_DEPTH, Workspace, curve_mu, curve_polyline, locality_ratio, sf, sf_inverse
from .tours import (
    BHH_CONSTANT,
    curve_tour,
    exact_tour,
    optimal_tour,
    ortools_tour,
    tour_legs_m,
    tour_length_m,
    two_opt,
)

__all__ = [name for name in dir() if not name.startswith("_")]
from .plan import CollectPlan, plan_collect, sensor_layout  # noqa: E402  (ch. 6 on measured maps)

__all__ += ["CollectPlan", "plan_collect", "sensor_layout"]
