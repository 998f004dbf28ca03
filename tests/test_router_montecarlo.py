"""One window-search Monte Carlo draw (Figs 3.5-3.7, 3.16) on a tiny grid, and its aggregation."""

import numpy as np
import pytest

from commaware import io as cio
from commaware.router import Strategy, WindowExperiment, run_window_draw
from commaware.router.pipeline import aggregate_mc, run_mc_draw


def _exp(**kw):
    base = dict(
        alpha_snr_db=35.21, n_pl=2.0, xi2_db=36.0, beta_m=5.0, k_ric=2.0, extent_m=(0.0, 24.0, 0.0, 24.0), step_m=1.0,
        tx_m=(2.0, 12.0), rx_m=(22.0, 12.0), fraction=0.15, M=4,
        strategies=(Strategy("det_pl", "det_pl", 8.0), Strategy("prob_plsh", "prob_plsh", 8.0),
                    Strategy("prob_plsh_jitter", "prob_plsh", 8.0, jitter_m=2.0)),
        n_starts=4, max_steps=25, localization_m=(0.0, 2.0), localization_strategy="prob_plsh",
    )
    base.update(kw)
    return WindowExperiment(**base)


def test_window_draw_properties_and_determinism():
    exp = _exp()
    a = run_window_draw(exp, np.random.default_rng([1, 2, 3]))
    b = run_window_draw(exp, np.random.default_rng([1, 2, 3]))
    for name in ("det_pl", "prob_plsh", "prob_plsh_jitter"):
        np.testing.assert_array_equal(a["ber_final"][name], b["ber_final"][name])
        assert a["ber_path"][name].shape == (4, 26)
        assert np.all(a["ber_final"][name] >= a["ber_best"] - 1e-300)
        assert np.all((a["ber_path"][name] >= 0) & (a["ber_path"][name] <= 1))
    # jitter moves within its square (half-width round(1.0 / 1.0) = 1 cell) around the converged cell of the same search
    jump = np.abs(a["final_cells"]["prob_plsh_jitter"] - a["final_cells"]["prob_plsh"])
    assert np.all(jump <= 1)
    assert a["converged"]["prob_plsh"].dtype == bool and a["converged"]["prob_plsh"].shape == (4,)
    assert a["ber_localization"].shape == (2, 4)
    np.testing.assert_allclose(a["ber_localization"][0], a["ber_final"]["prob_plsh"])  # zero error = planned cell


def test_jitter_readings_do_not_change_the_other_strategies():
    """The jitter readings come from a child stream: dropping the jitter strategy leaves the others' draws as they were."""
    with_j = run_window_draw(_exp(), np.random.default_rng([4, 5]))
    without = run_window_draw(_exp(strategies=(Strategy("det_pl", "det_pl", 8.0), Strategy("prob_plsh", "prob_plsh", 8.0))),
                              np.random.default_rng([4, 5]))
    for name in ("det_pl", "prob_plsh"):
        np.testing.assert_array_equal(with_j["ber_final"][name], without["ber_final"][name])
    np.testing.assert_array_equal(with_j["ber_localization"], without["ber_localization"])


def test_experiment_validation():
    with pytest.raises(ValueError, match="localization_strategy"):
        _exp(localization_strategy="nope")
    with pytest.raises(ValueError, match="distinct"):
        _exp(strategies=(Strategy("a", "det_pl", 8.0), Strategy("a", "prob_pl", 8.0)))
    with pytest.raises(ValueError, match="n_starts"):
        _exp(n_starts=0)


def test_draw_and_aggregate_files(tmp_path):
    common = dict(alpha_snr_db=35.21, n_pl=2.0, beta_m=5.0, extent_m=[0, 20, 0, 20], step_m=1.0, tx_m=[2, 10],
                  rx_m=[18, 10], fraction=0.15, M=4, n_starts=2, max_steps=10)
    spec = dict(figure="fig3_7", index=2, xi_db=4.0, k_ric=2.0,
                strategies=[dict(name="prob_plsh", predictor="prob_plsh", window_m=8.0),
                            dict(name="prob_plsh_jitter", predictor="prob_plsh", window_m=8.0, jitter_m=1.6)])
    paths = []
    for d in range(2):
        p = tmp_path / f"draw_{d}.json"
        run_mc_draw(p, experiment="fig3_7", draw=d, seed=5, spec=spec, common=common)
        paths.append(str(p))
    first = (tmp_path / "draw_0.json").read_bytes()
    run_mc_draw(tmp_path / "again.json", experiment="fig3_7", draw=0, seed=5, spec=spec, common=common)
    assert (tmp_path / "again.json").read_bytes() == first  # byte-identical
    aggregate_mc(paths, tmp_path / "agg.json", tmp_path / "fig.png", figure="fig3_7", experiments={"fig3_7": spec})
    agg = cio.read_json(tmp_path / "agg.json")
    s = agg["experiments"]["fig3_7"]["strategies"]
    assert agg["n_draws"] == 2
    for name in ("prob_plsh", "prob_plsh_jitter"):
        per_draw = [float(np.mean(cio.read_json(p)["ber_final"][name])) for p in paths]
        np.testing.assert_allclose(s[name]["ber_final_per_draw"], per_draw, rtol=1e-12)  # paired by draw order
        assert s[name]["draws"] == [0, 1]
        assert s[name]["searches"] == 4 and 0 <= s[name]["searches_converged"] <= 4
        np.testing.assert_allclose(s[name]["ber_final_mean"], np.mean(per_draw), rtol=1e-12)
    sig = np.asarray(agg["experiments"]["fig3_7"]["sigma_prob_pl_db"])
    assert sig.shape == (2, 2) and np.all(sig > 0)
    assert (tmp_path / "fig.png").stat().st_size > 0


def test_assumptions_and_config_sections_are_complete():
    import yaml

    from commaware.router.pipeline import router_assumptions

    for path in ("config/config.yaml",):
        cfg = yaml.safe_load(open(path))["router"]
        rows = router_assumptions(cfg)
        assert len(rows) >= 15
        assert all(set(r) == {"parameter", "value", "why"} and r["why"] for r in rows)
        exps = cfg["window"]["experiments"]
        assert {e["figure"] for e in exps.values()} == {"fig3_5", "fig3_6", "fig3_7", "fig3_16"}
        assert len({e["index"] for e in exps.values()}) == len(exps)  # distinct seed streams
