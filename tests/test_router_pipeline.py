"""Draw counts of the router report figures (issue 7): every figure states how many draws it rests on."""

import pytest

from commaware.router.pipeline import figure_draws

STEPS = {"fig3_2_3_3": 0, "fig3_4": 0, "fig3_9": 0, "fig3_10": 0, "fig3_11": 0, "fig3_12": 0, "fig3_13": 0, "fig3_5": 7}


def test_given_count_wins_and_steps_fill_the_rest():
    figs = [{"path": "results/router/figures/fig3_5.png", "caption": "", "n_draws": 5},
            {"path": "results/router/figures/fig3_4.png", "caption": ""},
            {"path": "results/router/figures/fig3_13.png", "caption": "", "n_draws": None}]
    assert figure_draws(figs, STEPS) == [5, 0, 0]


def test_mc_figure_without_count_takes_the_aggregate():
    assert figure_draws([{"path": "a/b/fig3_5.png", "caption": ""}], STEPS) == [7]


def test_every_figure_gets_an_integer():
    figs = [{"path": f"results/router/figures/{k}.png", "caption": ""} for k in STEPS]
    out = figure_draws(figs, STEPS)
    assert all(isinstance(n, int) and n >= 0 for n in out)


def test_unknown_figure_without_count_raises():
    with pytest.raises(ValueError, match="fig9_9.png"):
        figure_draws([{"path": "results/router/figures/fig9_9.png", "caption": ""}], STEPS)


def test_negative_count_raises():
    with pytest.raises(ValueError, match="n_draws"):
        figure_draws([{"path": "x/fig3_4.png", "caption": "", "n_draws": -1}], STEPS)


def test_flow_status_counts_only_converged_flows_with_optimal_lps():
    import numpy as np

    from commaware.router import formation as FM
    from commaware.router import objectives as O
    from commaware.router.pipeline import flow_status

    env = FM.Environment((-50.0, 50.0, -50.0, 50.0))
    q0 = np.array([[0.0, 0.0], [3.0, 8.0], [20.0, 0.0]])

    def obj(q):
        return O.chain_objective(q, 2500.0, 2.0, 0.5)

    def grad(q):
        return O.chain_gradient(q, 2500.0, 2.0, 0.5)

    short = flow_status(FM.simulate_formation(q0, env, obj, grad, n_steps=2, max_step_m=0.5))
    assert short == {"converged": False, "lp_failures": 0, "steps": 2, "solved": False}  # ran out of steps
    full = flow_status(FM.simulate_formation(q0, env, obj, grad, n_steps=2000, max_step_m=0.5, tol_m=1e-4))
    assert full["converged"] and full["solved"] and full["lp_failures"] == 0 and 2 < full["steps"] < 2000
    failed = FM.Trajectory(positions=np.zeros((4, 3, 2)), objective=np.zeros(4), lp_status=np.array([0, 0, 8]),
                           n_constraints=np.zeros(3, dtype=int), converged=False)
    assert flow_status(failed) == {"converged": False, "lp_failures": 1, "steps": 3, "solved": False}
