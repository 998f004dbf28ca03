"""Validation designs for measured campaigns: spatially blocked k-fold cross-validation and random
hold-outs of the dissertation's a-priori sample fraction (5 % / 10 %, ch. 3.1 and 5.3).
"""

from __future__ import annotations

import math

import numpy as np

from .types import ChannelError

__all__ = ['BLOCK_FACTOR', 'MIN_BLOCK_M', 'blocked_kfold_splits', 'random_holdout_splits', 'cv_block_size_m', 'as_generator']

#: default blocked-CV block side in decorrelation distances
BLOCK_FACTOR = 3.0

#: absolute floor of the block side, m (below this a block holds ~one sample point)
MIN_BLOCK_M = 1.0


def as_generator(rng) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


def blocked_kfold_splits(q, block_m: float, k: int, rng) -> list[tuple[np.ndarray, np.ndarray]]:
    """Spatially blocked k-fold cross-validation splits.

    The horizontal plane (first two coordinates of ``q``) is cut into square blocks of
    side ``block_m`` anchored at the minimum corner of the samples; the occupied blocks
    are visited in a random order (``rng``) and each is assigned to the fold that so far
    holds the fewest samples, so that folds are random, whole-block and balanced in
    sample count. Fold i tests on its blocks and trains on all the others.

    Returns ``k`` pairs ``(train_idx, test_idx)`` of sorted int arrays; the test sets
    are disjoint and together cover every sample.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.ndim != 2 or q.shape[0] == 0:
        raise ValueError(f"q must be a non-empty (m, d) array, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("q: non-finite position")
    if not (isinstance(k, (int, np.integer)) and k >= 2):
        raise ValueError(f"k must be an integer >= 2, got {k!r}")
    if not (math.isfinite(block_m) and block_m > 0):
        raise ValueError(f"block_m must be positive and finite, got {block_m}")
    xy = q[:, : min(2, q.shape[1])]
    cell = np.floor((xy - xy.min(axis=0)) / block_m).astype(np.int64)
    _, block_of = np.unique(cell, axis=0, return_inverse=True)
    block_of = block_of.reshape(-1)
    n_blocks = int(block_of.max()) + 1
    if n_blocks < k:
        raise ChannelError(
            f"block_m = {block_m:g} m gives only {n_blocks} occupied blocks, fewer than k = {k} folds"
        )
    sizes = np.bincount(block_of, minlength=n_blocks)
    order = as_generator(rng).permutation(n_blocks)
    fold_of_block = np.empty(n_blocks, dtype=np.int64)
    load = np.zeros(k, dtype=np.int64)
    for b in order:
        f = int(np.argmin(load))
        fold_of_block[b] = f
        load[f] += sizes[b]
    fold = fold_of_block[block_of]
    idx = np.arange(q.shape[0])
    return [(idx[fold != f], idx[fold == f]) for f in range(k)]


def random_holdout_splits(m: int, train_fraction: float, n_repeats: int, rng) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random hold-outs: train on round(train_fraction·m) random samples, test on the rest.

    ``train_fraction`` is the dissertation's a-priori sample fraction (e.g. 0.05, 0.10).
    Returns ``n_repeats`` pairs ``(train_idx, test_idx)`` of sorted int arrays.
    """
    if not (isinstance(m, (int, np.integer)) and m >= 2):
        raise ValueError(f"m must be an integer >= 2, got {m!r}")
    if not (0.0 < train_fraction < 1.0):
        raise ValueError(f"train_fraction must be in (0, 1), got {train_fraction}")
    if not (isinstance(n_repeats, (int, np.integer)) and n_repeats >= 1):
        raise ValueError(f"n_repeats must be an integer >= 1, got {n_repeats!r}")
    n_train = int(round(train_fraction * m))
    if not (1 <= n_train <= m - 1):
        raise ValueError(f"train_fraction = {train_fraction} of m = {m} gives {n_train} training samples")
    g = as_generator(rng)
    out = []
    for _ in range(n_repeats):
        perm = g.permutation(m)
        out.append((np.sort(perm[:n_train]), np.sort(perm[n_train:])))
    return out


def cv_block_size_m(
    beta_m: float,
    q,
    k: int = 5,
    factor: float = BLOCK_FACTOR,
    min_block_m: float = MIN_BLOCK_M,
) -> float:
    """Block side for blocked CV: ``factor`` decorrelation distances, clipped.

    block = clip(factor·beta_m, floor, cap) with floor = max(min_block_m, extent/20)
    and cap = extent/ceil(sqrt(2k)), where extent is the larger side of the horizontal
    bounding box of ``q``. The floor keeps blocks wider than the sample spacing when
    the fitted beta is tiny (blocked CV would degenerate into random CV); the cap keeps
    at least ~2k blocks when beta is comparable to the site, so that k folds exist.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    xy = q[:, : min(2, q.shape[1])]
    extent = float(np.max(xy.max(axis=0) - xy.min(axis=0)))
    if not extent > 0:
        raise ValueError("q: all samples at one position, no blocks can be formed")
    if not (math.isfinite(beta_m) and beta_m >= 0):
        raise ValueError(f"beta_m must be finite and >= 0, got {beta_m}")
    floor = max(min_block_m, extent / 20.0)
    cap = extent / math.ceil(math.sqrt(2 * k))
    return float(min(max(factor * beta_m, floor), max(cap, floor)))
