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
