"""The HTML reproduction report: per-stage sections and the page builder.

Each workflow stage writes a *section* (``results/report/<stage>.json``) with
:func:`write_section`; :func:`commaware.report.build.build_report` renders the index
(verdicts per chapter), one page per section with its claims, figures and tables, and the
performance page into ``reports/`` (:mod:`commaware.report.site`).

Provenance (:mod:`commaware.report.provenance`) is derived from Snakemake's job metadata and
the workflow's rules; a figure or table may also declare it (``rule``, ``functions``,
``config_keys``), and may name the claims it illustrates (``claims``): a claim that does not
pass shows those figures beside its reason.
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping

from ..io import write_json

__all__ = ["write_section", "figure", "table", "assumption"]


def _optional(claims, rule, functions, config_keys) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if claims is not None:
        out["claims"] = [str(c) for c in claims]
    if rule is not None:
        out["rule"] = str(rule)
    if functions is not None:
        out["functions"] = [str(f) for f in functions]
    if config_keys is not None:
        out["config_keys"] = [str(k) for k in config_keys]
    return out


def figure(path: str | os.PathLike, caption: str, n_draws: int | None = None, *,
           claims: Iterable[str] | None = None, rule: str | None = None,
           functions: Iterable[str] | None = None, config_keys: Iterable[str] | None = None) -> dict[str, Any]:
    """A figure entry of a section: the PNG/SVG path (as written by the workflow) and its caption.

    Optional: ``claims`` — ids of the claims the figure shows (a claim that does not pass shows it
    beside its reason); ``rule``/``functions``/``config_keys`` — provenance the job metadata cannot
    give (dotted config keys, e.g. ``"fixed_path.n_draws"``, resolved against the run's config).
    """
    return {"path": os.fspath(path), "caption": caption, "n_draws": n_draws,
            **_optional(claims, rule, functions, config_keys)}


def table(caption: str, columns: Iterable[str], rows: Iterable[Iterable[Any]], *,
          csv: str | os.PathLike | None = None, kind: str | None = None, n_draws: int | None = None,
          claims: Iterable[str] | None = None, rule: str | None = None,
          functions: Iterable[str] | None = None, config_keys: Iterable[str] | None = None) -> dict[str, Any]:
    """A table entry: a caption, column names and rows of plain values.

    Optional: ``csv`` — the CSV artifact the rows come from (offered for download and hashed; else
    the rows are written as CSV); ``kind="benchmark"`` — also shown on the performance page;
    ``claims``, ``rule``, ``functions``, ``config_keys`` as in :func:`figure`.
    """
    out: dict[str, Any] = {"caption": caption, "columns": list(columns), "rows": [list(r) for r in rows]}
    if csv is not None:
        out["csv"] = os.fspath(csv)
    if kind is not None:
        out["kind"] = str(kind)
    if n_draws is not None:
        out["n_draws"] = int(n_draws)
    return {**out, **_optional(claims, rule, functions, config_keys)}


def assumption(parameter: str, value: Any, why: str) -> dict[str, Any]:
    """An assumption: a parameter the dissertation omits, the value we chose, and why."""
    return {"parameter": parameter, "value": value, "why": why}


def write_section(
    path: str | os.PathLike,
    stage: str,
    title: str,
    order: int,
    intro: str = "",
    figures: Iterable[Mapping[str, Any]] = (),
    tables: Iterable[Mapping[str, Any]] = (),
    assumptions: Iterable[Mapping[str, Any]] = (),
) -> None:
    """Write one stage's report section as JSON (atomically).

    ``order`` sorts the sections on the page (2 = channel, 3..6 = chapters).
    Text is plain (it is HTML-escaped when rendered).
    """
    write_json(
        path,
        {
            "stage": stage,
            "title": title,
            "order": int(order),
            "intro": intro,
            "figures": list(figures),
            "tables": list(tables),
            "assumptions": list(assumptions),
        },
    )
