"""Sierpinski curve (6.1), Lemma 24, and curve tours vs exact / strong heuristic tours."""

import numpy as np
import pytest
from scipy import stats

from commaware.clustering import (
    C_SF_SIERPINSKI,
    MAX_DEPTH,
    Workspace,
    curve_mu,
    curve_polyline,
    curve_tour,
    exact_tour,
    locality_ratio,
    sf,
    sf_inverse,
    tour_length_m,
    two_opt,
)


def test_known_points_and_closed_curve():
    pts = sf(np.array([0.0, 0.25, 0.5, 0.75]), depth=10)
    np.testing.assert_allclose(pts, [[0, 0], [1, 0], [1, 1], [0, 1]], atol=0)
    # closed: SF(1 - eps) -> SF(0)
    assert np.linalg.norm(sf(1 - 2.0**-40, 40) - sf(0.0, 40)) < 1e-5


@pytest.mark.parametrize("depth", [10, 30, MAX_DEPTH])
def test_round_trip_within_triangle_bound(depth):
    rng = np.random.default_rng(0)
    ws = Workspace(1000.0, -500.0, 20.0)
    x = ws.from_unit(rng.random((5000, 2)))
    phi = sf_inverse(x, depth, ws)
    assert np.all((phi >= 0) & (phi < 1))
    err = np.linalg.norm(sf(phi, depth, ws) - x, axis=1)
    bound = 2.0 ** (1 - depth / 2) * ws.side_m
    assert err.max() <= bound * (1 + 1e-9)
    if depth == MAX_DEPTH:
        assert err.max() < 1e-4  # m, in a 1 km square


def test_dyadic_parameters_are_exact():
    k = np.arange(2**12)
    phi = k / 2**12
    p = sf(phi, 12)
    # exact dyadic rationals: scaling by 2^6 gives integers
    np.testing.assert_array_equal(p * 2**6, np.round(p * 2**6))
    # consecutive triangle end points at arc 2^-12 are exactly 2 sqrt(2^-12) apart or closer
    d = np.linalg.norm(np.diff(np.vstack([p, p[:1]]), axis=0), axis=1)
    assert d.max() <= 2 * np.sqrt(2.0**-12) + 1e-15


def test_locality_bound_c_sf_2():
    rng = np.random.default_rng(1)
    ratios = []
    for k in range(1, 25):
        phi = rng.random(20000)
        ratios.append(locality_ratio(phi, phi + 2.0**-k, depth=MAX_DEPTH).max())
    ratios.append(locality_ratio(rng.random(200000), rng.random(200000), depth=MAX_DEPTH).max())
    top = max(ratios)
    assert top <= C_SF_SIERPINSKI * (1 + 1e-9)
    assert top > 0.99 * C_SF_SIERPINSKI  # the constant is tight


def test_locality_wraps_around_the_circle():
    assert curve_mu(0.01, 0.99) == pytest.approx(np.sqrt(0.02))
    r = locality_ratio(np.array([0.999]), np.array([0.001]))
    assert r[0] <= 2.0


def test_lemma24_uniform_square_to_uniform_circle():
    rng = np.random.default_rng(2)
    phi = sf_inverse(rng.random((20000, 2)), 40)
    assert stats.kstest(phi, "uniform").pvalue > 1e-3
    # and a non-uniform density is not mapped to uniform
    x = np.clip(0.5 + 0.1 * rng.standard_normal((20000, 2)), 0, 1)
    assert stats.kstest(sf_inverse(x, 40), "uniform").pvalue < 1e-6


def test_polyline_visits_every_triangle_once():
    poly = curve_polyline(4)
    assert poly.shape == (17, 2)
    np.testing.assert_allclose(poly[0], poly[-1])
    # centroids are distinct
    assert len({tuple(np.round(p, 9)) for p in poly[:-1]}) == 16


def test_error_paths():
    with pytest.raises(ValueError, match="depth"):
        sf(0.3, depth=0)
    with pytest.raises(ValueError, match="depth"):
        sf_inverse(np.zeros((1, 2)), depth=MAX_DEPTH + 1)
    with pytest.raises(ValueError, match="inside the workspace"):
        sf_inverse(np.array([[1.5, 0.2]]))
    with pytest.raises(ValueError, match="shape"):
        sf_inverse(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="side_m"):
        Workspace(-1.0)
    with pytest.raises(ValueError, match="finite"):
        sf(np.nan)


def test_curve_tour_vs_exact_small():
    rng = np.random.default_rng(3)
    ws = Workspace(1.0)
    ratios = []
    for _ in range(5):
        p = rng.random((9, 2))
        o = curve_tour(p, ws)
        perm, opt = exact_tour(p)
        L = tour_length_m(p, o)
        assert L >= opt - 1e-12
        assert tour_length_m(p, perm) == pytest.approx(opt)
        ratios.append(L / opt)
    assert np.mean(ratios) < 1.6


def test_two_opt_improves_and_keeps_permutation():
    rng = np.random.default_rng(4)
    p = rng.random((120, 2))
    o = curve_tour(p, Workspace(1.0))
    o2 = two_opt(p, o)
    assert sorted(o2.tolist()) == list(range(120))
    assert tour_length_m(p, o2) <= tour_length_m(p, o)
    with pytest.raises(ValueError, match="permutation"):
        tour_length_m(p, np.zeros(120, dtype=int))
