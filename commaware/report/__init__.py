"""The HTML reproduction report: per-stage sections and the page builder.

Each workflow stage writes a *section* (``results/report/<stage>.json``) with
:func:`write_section`; :func:`commaware.report.build.build_report` renders all
sections, the claims table, provenance and run times into ``reports/index.html``.
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping

from ..io import write_json

__all__ = ["write_section", "figure", "table", "assumption"]


def figure(path: str | os.PathLike, caption: str, n_draws: int | None = None) -> dict[str, Any]:
    """A figure entry of a section: the PNG/SVG path (as written by the workflow) and its caption."""
    return {"path": os.fspath(path), "caption": caption, "n_draws": n_draws}


def table(caption: str, columns: Iterable[str], rows: Iterable[Iterable[Any]]) -> dict[str, Any]:
    """A table entry: a caption, column names and rows of plain values."""
    return {"caption": caption, "columns": list(columns), "rows": [list(r) for r in rows]}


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
