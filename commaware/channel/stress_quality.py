"""The paired comparison of the declared method with gstools on the stress set.

Design (fixed before the comparison first ran; it is also written in the statements of the claims
``ch2.stress_*`` and in ``commaware.claims.ch2.STRESS_DESIGN``): for each campaign of
:func:`commaware.channel.stress.stress_campaigns` and each seed ``s`` (``stress_campaigns(seed=s)``):

* ``blocked_k<k>`` — spatially blocked k-fold CV (`splits.blocked_kfold_splits`) on a seeded subset
  of at most ``max_cv_points`` of the campaign's samples, blocks of `splits.cv_block_size_m` of the
  campaign's TRUE decorrelation distance (the stress set knows it; no fit decides the folds);
* ``heldout`` — train on the campaign's samples (a seeded subset of at most ``max_link_points``),
  test on its held-out truth points (same shadowing field, independent multipath), one fold.

Every method in ``methods`` is run by `quality.evaluate_methods` on the same folds in the same
process (timing as there: wall time of fit + prediction, gstools imported before the first fold,
every part of every method run ``timing_runs`` times, interleaved: the rule of :mod:`.timing`).
The rows carry ``dataset`` = "stress", ``campaign``, ``link`` = "<campaign>/seed<s>" (one draw of
the campaign), ``seed`` and ``scheme``, so `comparison.paired_summary` groups campaign × scheme
and pools the folds of all seeds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..claims.ch2 import METHOD, T_INTERVAL_METHOD, VARIOGRAM_METHOD
from .comparison import GSTOOLS_METHOD
from .splits import BLOCK_FACTOR, MIN_BLOCK_M, blocked_kfold_splits, cv_block_size_m
from .stress import STRESS_NAMES, StressCampaign, stress_campaigns
from .timing import TIMING_RUNS, check_timing_runs
from .types import LinkSamples

__all__ = ["stress_comparison", "stress_folds", "StressFolds", "STRESS_METHODS"]

#: the methods of the stress comparison: the declared one, gstools, the t interval it replaced, and the
#: plain Lemma 2 predictor of the same fit and of Lemma 1 for reference, and the declared method before
#: the beta check of issue 14 (VARIOGRAM_METHOD, for the claims kept on it)
STRESS_METHODS = (METHOD, T_INTERVAL_METHOD, "fast/prob_plsh", VARIOGRAM_METHOD, "lemma1/prob_plsh", GSTOOLS_METHOD)


def _subset(samples: LinkSamples, max_points: int | None, rng: np.random.Generator) -> LinkSamples:
    if max_points is None or samples.m <= max_points:
        return samples
    return samples.subset(np.sort(rng.choice(samples.m, size=int(max_points), replace=False)))


@dataclasses.dataclass(frozen=True)
class StressFolds:
    """The folds of the stress comparison of one campaign draw (the module's design).

    ``blocked``: the ``k`` blocked (train, test) index pairs into ``cv`` (blocks of ``block_m``);
    ``heldout``: the training samples followed by the campaign's held-out truth points, with its one
    split ``heldout_split`` (the first ``n_heldout_train`` rows train)."""

    campaign: StressCampaign
    k: int
    cv: LinkSamples
    block_m: float
    blocked: list
    heldout: LinkSamples
    heldout_split: list
    n_heldout_train: int


def stress_folds(
    name: str,
    seed: int,
    *,
    k: int = 5,
    block_factor: float = BLOCK_FACTOR,
    min_block_m: float = MIN_BLOCK_M,
    scale: float = 1.0,
    max_cv_points: int | None = None,
    max_link_points: int | None = None,
) -> StressFolds:
    """The folds of campaign ``name`` drawn with ``seed`` on which :func:`stress_comparison` runs the
    methods (one seeded generator per draw: the CV subset, the blocked folds, then the held-out subset)."""
    if name not in STRESS_NAMES:
        raise ValueError(f"name: unknown stress campaign {name!r}, expected one of {STRESS_NAMES}")
    if not (isinstance(k, (int, np.integer)) and k >= 2):
        raise ValueError(f"k must be an integer >= 2, got {k!r}")
    for key, val in (("max_cv_points", max_cv_points), ("max_link_points", max_link_points)):
        if val is not None and int(val) < 10:
            raise ValueError(f"{key} must be >= 10 or None, got {val!r}")
    camp = stress_campaigns(seed=int(seed), names=(name,), scale=scale)[name]
    rng = np.random.default_rng([int(seed), STRESS_NAMES.index(name), 14])
    cv = _subset(camp.samples, max_cv_points, rng)
    block_m = cv_block_size_m(camp.params.beta_m, cv.q, k, block_factor, min_block_m)
    blocked = list(blocked_kfold_splits(cv.q, block_m, k, rng))
    train = _subset(camp.samples, max_link_points, rng)
    both = LinkSamples(np.vstack([train.q, camp.test_q]), np.concatenate([train.y_db, camp.test_y_db]), train.q_b,
                       name=train.name)
    split = [(np.arange(train.m), np.arange(train.m, both.m))]
    return StressFolds(camp, int(k), cv, float(block_m), blocked, both, split, int(train.m))


def stress_comparison(
    name: str,
    seed: int,
    *,
    k: int = 5,
    block_factor: float = BLOCK_FACTOR,
    min_block_m: float = MIN_BLOCK_M,
    scale: float = 1.0,
    max_cv_points: int | None = None,
    max_link_points: int | None = None,
    methods: Sequence[str] = STRESS_METHODS,
    timing_runs: int = TIMING_RUNS,
) -> pd.DataFrame:
    """Per-fold rows of the stress comparison of campaign ``name`` drawn with ``seed`` (see the module),
    on the folds of :func:`stress_folds`; ``timing_runs``: see `quality.evaluate_methods`."""
    from .quality import evaluate_methods

    timing_runs = check_timing_runs(timing_runs)
    f = stress_folds(name, seed, k=k, block_factor=block_factor, min_block_m=min_block_m, scale=scale,
                     max_cv_points=max_cv_points, max_link_points=max_link_points)
    frames = []
    df = evaluate_methods(f.cv, f.blocked, methods, timing_runs=timing_runs)
    df.insert(0, "scheme", f"blocked_k{f.k}")
    df["n_link"] = f.cv.m
    df["block_m"] = f.block_m
    frames.append(df)
    df = evaluate_methods(f.heldout, f.heldout_split, methods, timing_runs=timing_runs)
    df.insert(0, "scheme", "heldout")
    df["n_link"] = f.n_heldout_train
    df["block_m"] = np.nan
    frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    out.insert(0, "seed", int(seed))
    out.insert(0, "link", f"{name}/seed{int(seed)}")
    out.insert(0, "campaign", name)
    out.insert(0, "dataset", "stress")
    out["description"] = f.campaign.description
    return out
