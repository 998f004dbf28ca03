"""Workflow edge of the report stage."""

from __future__ import annotations

import os
from typing import Any, Mapping, Sequence

import yaml

from .build import build_report

__all__ = ["report_step", "datasets_from_metas"]


def datasets_from_metas(meta_paths: Sequence[str | os.PathLike]) -> list[dict[str, str]]:
    """One row per distinct (citation, license) among the campaigns' metadata files."""
    seen: dict[tuple[str, str], dict[str, str]] = {}
    for path in sorted(map(str, meta_paths)):
        with open(path, encoding="utf-8") as fh:
            meta = yaml.safe_load(fh) or {}
        key = (str(meta.get("citation", "")), str(meta.get("license", "")))
        entry = seen.setdefault(key, {"name": "", "source": str(meta.get("description", "")),
                                      "citation": key[0], "license": key[1], "campaigns": []})
        entry["campaigns"].append(str(meta.get("name", os.path.basename(path))))
    out = []
    for entry in seen.values():
        names = entry.pop("campaigns")
        entry["name"] = names[0] if len(names) == 1 else f"{names[0]} … ({len(names)} campaigns)"
        out.append(entry)
    return sorted(out, key=lambda d: d["name"])


def report_step(out_html, out_claims, claim_paths, section_paths, meta_paths, benchmark_dir,
                config: Mapping[str, Any], title: str, pages_dir=None, rules: Mapping[str, Any] | None = None) -> None:
    """Build the report from the stage artifacts (see :func:`commaware.report.build.build_report`)."""
    build_report(out_html, out_claims, claim_paths, section_paths, benchmark_dir, config,
                 datasets=datasets_from_metas(meta_paths), root=".", title=title, pages_dir=pages_dir,
                 rules=rules)
