"""Workflow edge of the channel stage's quality checks at real size (issue 14, points 2-3).

* :func:`real_link_quality_step` — one real link per job (`quality.run_link_comparison` with the
  seed ``[channel.quality.seed, i]`` that `quality.run_real_comparison` gives the i-th link of the
  sorted dataset, so the rows are those of the per-dataset run), written to
  ``results/channel/quality/real/<dataset>/<link>.csv``;
* :func:`concat_quality_step` — the per-link (or per stress campaign × seed) rows concatenated in
  the given order into one CSV (``results/channel/quality/real_<dataset>.csv``, ``stress.csv``);
* :func:`stress_quality_step` — one stress campaign × seed (`stress_quality.stress_comparison`).

Each writes atomically (:mod:`commaware.io`) and logs one progress line.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from .. import io

log = logging.getLogger(__name__)

__all__ = ["real_link_quality_step", "concat_quality_step", "stress_quality_step", "link_kwargs"]


def link_kwargs(quality: Mapping[str, Any]) -> dict[str, Any]:
    """The keyword arguments of `quality.run_link_comparison` from the ``channel.quality`` config."""
    return dict(k=int(quality["kfold"]), block_factor=float(quality["block_betas"]),
                min_block_m=float(quality["min_block_m"]),
                train_fractions=tuple(float(f) for f in quality["holdout_fractions"]),
                n_repeats=int(quality["holdout_repeats"]),
                max_cv_points=quality.get("max_cv_points"), max_link_points=quality.get("max_link_points"))


def real_link_quality_step(csv_path, meta_path, out_csv, dataset: str, link: str, index: int,
                           quality: Mapping[str, Any]) -> None:
    """Blocked k-fold CV and random hold-outs of every method on one link of a real dataset.

    ``index``: the link's position in the dataset's sorted link list (its seed is ``[seed, index]``).
    """
    from .pipeline import _load_links
    from .quality import run_link_comparison

    links = _load_links(csv_path, meta_path)
    if len(links) != 1:
        raise ValueError(f"{csv_path}: a real link's table must hold exactly one transmitter, found {len(links)}")
    (samples,) = links.values()
    t0 = time.perf_counter()
    df = run_link_comparison(samples, seed=[int(quality["seed"]), int(index)], **link_kwargs(quality))
    df.insert(0, "link", link)
    df.insert(0, "dataset", dataset)
    io.write_csv(out_csv, df)
    log.info("%s/%s: m = %d, %d fold rows, %.1f s", dataset, link, samples.m, len(df), time.perf_counter() - t0)


def concat_quality_step(inputs: Sequence[str], out_csv) -> None:
    """Concatenate per-fold row files in the given order (an empty input set is an error)."""
    if not inputs:
        raise ValueError(f"{out_csv}: no per-fold row files to concatenate")
    frames = [pd.read_csv(p, keep_default_na=True) for p in inputs]
    io.write_csv(out_csv, pd.concat(frames, ignore_index=True))
    log.info("%s: %d files, %d rows", out_csv, len(frames), sum(len(f) for f in frames))


def stress_quality_step(out_csv, name: str, seed: int, stress: Mapping[str, Any],
                        quality: Mapping[str, Any]) -> None:
    """The paired comparison on stress campaign ``name`` drawn with ``seed`` (`stress_quality`)."""
    from .stress_quality import stress_comparison

    t0 = time.perf_counter()
    df = stress_comparison(name, int(seed), k=int(quality["kfold"]), block_factor=float(quality["block_betas"]),
                           min_block_m=float(quality["min_block_m"]), scale=float(stress["scale"]),
                           max_cv_points=stress.get("max_cv_points"), max_link_points=stress.get("max_link_points"))
    io.write_csv(out_csv, df)
    log.info("stress/%s seed %d: m = %d, %d fold rows, %.1f s", name, int(seed), int(df["n_link"].max()), len(df),
             time.perf_counter() - t0)
