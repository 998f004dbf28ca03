"""A stress set of simulated campaigns for the channel estimators.

Inputs of very different character, all drawn from the model (2.1) with
:func:`simulate.simulate_at_points` (exact joint draw of the shadowing at arbitrary positions), so
that every estimator change is measured on them and not only on the shipped data:

* ``robot_log`` — a moving robot logging along straight legs with stops: many exactly repeated
  and near-coincident (1 cm) positions;
* ``clustered`` — samples in a few tight clusters with empty space between them;
* ``corridor`` — a long, narrow corridor (100 m × 2 m);
* ``outdoor_sparse`` — a large, sparsely sampled outdoor area (2 km × 2 km);
* ``strong_shadowing`` / ``weak_shadowing`` — xi² = 100 dB² and 0.25 dB²;
* ``few`` / ``many`` — 20 and 3,000 samples on the indoor parameters of Fig. 3.8.

Each campaign comes with held-out truth points drawn jointly with the samples (same shadowing
field, independent multipath), so accuracy and coverage can be scored against the model's truth.
No timing lives here: the benchmark (``tests/bench_stress.py``) times the same campaigns.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .simulate import simulate_at_points
from .types import ChannelParams, LinkSamples

__all__ = ["StressCampaign", "stress_campaigns", "stress_draws", "STRESS_NAMES", "STRESS_SIZES"]

#: indoor parameters (Fig. 3.8 fit of 3.3.3)
_INDOOR = dict(alpha_db=35.21, n_pl=2.32, xi2_db=11.68, beta_m=1.20, rho2_db=9.99)
#: outdoor parameters (downtown of 5.3, log-normal multipath of the Rician K = 3.9 variance)
_OUTDOOR = dict(alpha_db=94.0, n_pl=4.4, xi2_db=6.76, beta_m=22.6, rho2_db=2.0)

STRESS_NAMES = ("robot_log", "clustered", "corridor", "outdoor_sparse", "strong_shadowing", "weak_shadowing",
                "few", "many")


@dataclasses.dataclass(frozen=True)
class StressCampaign:
    """One stress campaign: the samples, held-out truth points and the parameters that drew them."""

    name: str
    samples: LinkSamples
    test_q: np.ndarray
    test_y_db: np.ndarray
    params: ChannelParams
    description: str


def _robot_log(rng, m):
    """Legs between random waypoints in a 30 m × 20 m hall, 0.1 m steps, a 5-reading stop every 3 m."""
    pts = []
    p = np.array([2.0, 2.0])
    while len(pts) < m:
        w = rng.uniform([1.0, 1.0], [29.0, 19.0])
        n = max(2, int(np.linalg.norm(w - p) / 0.1))
        for i, x in enumerate(np.linspace(p, w, n)):
            pts.append(x)
            if i % 30 == 0:  # a stop: repeated readings at the same spot, some 1 cm apart
                pts += [x.copy() for _ in range(3)] + [x + rng.normal(0.0, 0.01, 2) for _ in range(2)]
        p = w
    return np.asarray(pts[:m])


def _layout(name: str, rng, m: int):
    if name == "robot_log":
        return _robot_log(rng, m), np.array([15.0, -3.0]), _INDOOR, "robot log with stops: repeated positions"
    if name == "clustered":
        centres = rng.uniform(0.0, 40.0, size=(5, 2))
        q = centres[rng.integers(0, 5, m)] + rng.normal(0.0, 0.7, size=(m, 2))
        return q, np.array([-5.0, 20.0]), _INDOOR, "five tight clusters in a 40 m square"
    if name == "corridor":
        q = np.column_stack([rng.uniform(0.0, 100.0, m), rng.uniform(0.0, 2.0, m)])
        return q, np.array([-2.0, 1.0]), dict(_INDOOR, beta_m=3.0), "100 m x 2 m corridor"
    if name == "outdoor_sparse":
        q = rng.uniform(0.0, 2000.0, size=(m, 2))
        return q, np.array([-100.0, 1000.0]), dict(_OUTDOOR, beta_m=50.0), "2 km x 2 km, sparse"
    if name == "strong_shadowing":
        q = rng.uniform(0.0, 60.0, size=(m, 2))
        return q, np.array([-5.0, 30.0]), dict(_OUTDOOR, xi2_db=100.0, beta_m=10.0), "xi² = 100 dB²"
    if name == "weak_shadowing":
        q = rng.uniform(0.0, 60.0, size=(m, 2))
        return q, np.array([-5.0, 30.0]), dict(_OUTDOOR, xi2_db=0.25, beta_m=10.0), "xi² = 0.25 dB²"
    if name in ("few", "many"):
        q = rng.uniform(-15.0, 15.0, size=(m, 2))
        return q, np.array([0.0, 0.0]) + 0.5, _INDOOR, f"{m} samples, Fig. 3.8 parameters"
    raise ValueError(f"name: unknown stress campaign {name!r}, expected one of {STRESS_NAMES}")


#: samples per campaign (the held-out set has min(m, N_TEST) more points of the same layout)
STRESS_SIZES = {"robot_log": 800, "clustered": 400, "corridor": 600, "outdoor_sparse": 150, "strong_shadowing": 300,
          "weak_shadowing": 300, "few": 20, "many": 3000}
N_TEST = 400


def _check_scale(scale: float) -> None:
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be positive and finite, got {scale!r}")


def _size(name: str, scale: float) -> int:
    """The sample count of campaign ``name`` at ``scale`` (at least 10)."""
    if name not in STRESS_SIZES:
        raise ValueError(f"names: unknown stress campaign {name!r}, expected one of {STRESS_NAMES}")
    return max(10, int(round(STRESS_SIZES[name] * scale)))


def stress_draws(name: str, seeds: int, *, scale: float = 1.0, max_cv_points: int | None = None,
                 min_heldout_values: int = 0) -> int:
    """How many draws (``stress_campaigns(seed=0..n-1)``) of campaign ``name`` the stress comparison runs.

    ``seeds`` draws, or more until each validation scheme pools at least ``min_heldout_values``
    held-out values over the draws: the blocked CV tests each of the min(m,
    ``max_cv_points``) CV samples once per draw, the held-out scheme min(m, N_TEST) truth points.  A
    group's coverage is a binomial estimate: at 60 values (the 20-sample campaign, 3 draws) its standard
    error is 0.028 and a calibrated 95 % interval lands inside a 0.92-0.97 band only ~60 % of the time;
    at 1,000 values the error is 0.007.  A rule on the design alone (sample counts, never results).
    """
    _check_scale(scale)
    if not (isinstance(seeds, (int, np.integer)) and seeds >= 1):
        raise ValueError(f"seeds must be an integer >= 1, got {seeds!r}")
    if not (isinstance(min_heldout_values, (int, np.integer)) and min_heldout_values >= 0):
        raise ValueError(f"min_heldout_values must be an integer >= 0, got {min_heldout_values!r}")
    m = _size(name, scale)
    per_draw = min(m if max_cv_points is None else min(m, int(max_cv_points)), min(m, N_TEST))
    return max(int(seeds), -(-int(min_heldout_values) // per_draw))


def stress_campaigns(seed: int = 0, names=STRESS_NAMES, scale: float = 1.0) -> dict[str, StressCampaign]:
    """The stress set: ``names`` -> :class:`StressCampaign`, seeded per campaign ([seed, index]).

    ``scale`` multiplies every sample count (e.g. 0.25 for a quick test run; at least 10 samples).
    """
    _check_scale(scale)
    out = {}
    for name in names:
        m = _size(name, scale)
        rng = np.random.default_rng([int(seed), STRESS_NAMES.index(name)])
        n_test = min(m, N_TEST)
        q_all, q_b, spec, text = _layout(name, rng, m + n_test)
        params = ChannelParams(**spec)
        draw = simulate_at_points(params, q_all, q_b, rng, multipath="lognormal")
        perm = rng.permutation(q_all.shape[0])
        tr, te = np.sort(perm[:m]), np.sort(perm[m:])
        y = draw["total_db"]
        out[name] = StressCampaign(name, LinkSamples(q_all[tr], y[tr], q_b, name=f"stress/{name}"), q_all[te], y[te],
                                   params, text)
    return out
