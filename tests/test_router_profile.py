"""Expected end-to-end BER along the TX-RX segment (the Fig. 3.5 mechanism, commaware.router.profile)."""

import numpy as np
import pytest

from commaware.router import end_to_end_ber
from commaware.router.profile import segment_profile


def test_zero_sigma_is_det_pl_and_symmetric():
    p = segment_profile(30.0, 2.0, 0.0, 30.0, 4)
    np.testing.assert_allclose(p.curves["prob_pl_gamma"], p.curves["det_pl"], rtol=1e-12)
    np.testing.assert_allclose(p.curves["prob_pl_lognormal"], p.curves["det_pl"], rtol=1e-9)
    np.testing.assert_allclose(p.curves["det_pl"], p.curves["det_pl"][::-1], rtol=1e-12)  # equal links: symmetric
    assert p.t_best["det_pl"] == pytest.approx(0.5)
    d = np.array([[0.5 * 30.0, 0.5 * 30.0]])
    assert p.curves["det_pl"][p.t.size // 2] == pytest.approx(float(end_to_end_ber(10**3.0 / d**2, 0.5)[0]))


def test_more_fading_flattens_the_objective():
    ranges = [segment_profile(30.0, 2.0, s, 30.0, 4).range_decades["prob_pl_gamma"] for s in (0.0, 2.0, 5.0, 9.0)]
    assert all(a > b for a, b in zip(ranges, ranges[1:]))
    p = segment_profile(30.0, 2.0, 9.0, 30.0, 4)
    assert p.sigma_db > p.lemma7_sigma_bound_db  # beyond Lemma 7's concavity bound
    assert np.all(p.curves["prob_pl_gamma"] >= p.curves["prob_pl_lognormal"])  # the gamma law is conservative here


@pytest.mark.parametrize("kw, msg", [(dict(D_m=0.0), "D_m"), (dict(n_pl=-1.0), "n_pl"), (dict(sigma_db=-1.0), "sigma_db"),
                                     (dict(t_lo=0.6, t_hi=0.4), "t_lo"), (dict(n_points=2), "n_points")])
def test_bad_input(kw, msg):
    args = dict(alpha_snr_db=30.0, n_pl=2.0, sigma_db=5.0, D_m=30.0, M=4)
    args.update(kw)
    with pytest.raises(ValueError, match=msg):
        segment_profile(**args)


def test_run_profile_reads_the_fig35_estimates_and_names_a_missing_experiment(tmp_path):
    from commaware import io as cio
    from commaware.router.pipeline import run_profile

    agg = {"experiments": {"fig3_5": {"n_draws": 2, "fit_tx_mean": {"alpha_db": 30.0, "n_pl": 2.0},
                                      "fit_rx_mean": {"alpha_db": 32.0, "n_pl": 2.2},
                                      "sigma_prob_pl_db": [[9.0, 8.0], [10.0, 9.0]]}}}
    cio.write_json(tmp_path / "fig3_5.json", agg)
    common = {"tx_m": [5.0, 20.0], "rx_m": [35.0, 20.0], "M": 4}
    run_profile(tmp_path / "p.json", tmp_path / "p.png", fig35_json=tmp_path / "fig3_5.json", experiment="fig3_5", common=common)
    out = cio.read_json(tmp_path / "p.json")
    assert out["alpha_db_hat"] == pytest.approx(31.0) and out["n_pl_hat"] == pytest.approx(2.1)
    assert out["sigma_hat_db_mean"] == pytest.approx(9.0) and out["D_m"] == pytest.approx(30.0)
    assert out["range_decades"] == pytest.approx(segment_profile(31.0, 2.1, 9.0, 30.0, 4).range_decades)
    with pytest.raises(ValueError, match="experiment 'fig3_9' not found"):
        run_profile(tmp_path / "q.json", tmp_path / "q.png", fig35_json=tmp_path / "fig3_5.json", experiment="fig3_9",
                    common=common)
    assert not (tmp_path / "q.json").exists()
