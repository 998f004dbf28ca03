"""Tests of commaware.fixed_path.sensing: (4.12) and Theorem 3."""

import numpy as np
import pytest

from commaware.fixed_path.coopt import solution_from_times, solve_coopt
from commaware.fixed_path.sensing import SensingProblem, check_theorem3, local_areas, solve_online_sensing
from commaware.motion import MotionParams

MOTION = MotionParams(kappa1=4.39, kappa2=24.67, kappa4=14.77, v_max=6.0)


def make(seed=3, n=24, idx=(6, 14, 20), bits=(150.0, 300.0, 200.0), q0=50.0, t=200.0):
    rng = np.random.default_rng(seed)
    e = 10 ** rng.normal(1.3, 0.3, n)
    return SensingProblem.build(np.full(n, 10.0), e, t, MOTION, list(idx), list(bits), q0)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_theorem3_and_causality(seed):
    sp = make(seed=seed)
    s = solve_online_sensing(sp)
    assert s.status == "optimal"
    r = check_theorem3(sp, s, rtol=1e-3)
    assert r["holds"], r
    cum = np.concatenate([[0.0], np.cumsum(s.bits_per_hz)])
    gathered = sp.q0_bits_per_hz + np.concatenate([[0.0], np.cumsum(sp.poi_bits_per_hz)])
    for j, idx in enumerate(sp.poi_index):
        assert cum[idx] <= gathered[j] * (1 + 1e-6) + 1e-6
    assert s.bits_per_hz.sum() == pytest.approx(sp.base.q_bits_per_hz, rel=1e-6)
    # the causality constraints can only cost energy
    assert s.objective_j >= solve_coopt(sp.base).objective_j * (1 - 1e-7)


def test_several_stops_possible():
    sp = make(seed=3)
    s = solve_online_sensing(sp)
    assert check_theorem3(sp, s, rtol=1e-3)["n_stops"] >= 2


def test_all_bits_at_start_reduces_to_42():
    sp = make(seed=4, idx=(0,), bits=(600.0,), q0=100.0)
    a = solve_online_sensing(sp)
    b = solve_coopt(sp.base)
    assert a.objective_j == pytest.approx(b.objective_j, rel=1e-6)


def test_local_areas():
    areas = local_areas(10, [0, 3, 7])
    assert [a.tolist() for a in areas] == [[0, 1, 2], [3, 4, 5, 6], [7, 8, 9]]
    assert [a.tolist() for a in local_areas(4, [])] == [[0, 1, 2, 3]]


def test_theorem3_check_detects_stop_outside_k_best():
    sp = make(seed=3)
    s = solve_online_sensing(sp)
    st = np.zeros(sp.base.n)
    area = local_areas(sp.base.n, sp.poi_index)[1]
    worst = area[np.argmax(sp.base.einv_w[area])]
    st[worst] = 3.0
    bad = solution_from_times(sp.base, s.rate, s.t_mo_s, st)
    assert not check_theorem3(sp, bad)["stops_in_k_best"]


def test_errors():
    with pytest.raises(ValueError, match="strictly increasing"):
        make(idx=(6, 6, 20))
    with pytest.raises(ValueError, match="poi_index must lie"):
        make(idx=(6, 14, 24))
    with pytest.raises(ValueError, match="poi_bits_per_hz must be finite and > 0"):
        make(bits=(0.0, 1.0, 2.0))
    with pytest.raises(ValueError, match="q0_bits_per_hz"):
        make(q0=-1.0)
    sp = make()
    with pytest.raises(ValueError, match="must equal"):
        SensingProblem(sp.base, sp.poi_index, sp.poi_bits_per_hz, 0.0)
