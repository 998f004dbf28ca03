"""Build ``reports/index.html``: one self-contained page from the stages' artifacts.

Inputs are artifacts only (DESIGN.md): the claim results ``results/claims/*.json``,
the report sections ``results/report/*.json`` (with their figures), and the
Snakemake benchmark files. Figures are embedded as ``data:`` URIs, the style
sheet is inlined, so the page works offline; every string goes through
jinja2's autoescaping.
"""

from __future__ import annotations

import base64
import datetime as _dt
import importlib.metadata
import json
import logging
import os
import subprocess
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import jinja2
import pandas as pd

from ..claims import PASSING, REGISTRY, STATUSES, complete
from ..io import atomic_path, read_json, to_jsonable, write_json

log = logging.getLogger(__name__)

__all__ = ["build_report", "gather_claims", "check_against_registry", "read_benchmarks", "provenance", "solver_times"]

_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}
PACKAGES = ("numpy", "scipy", "pandas", "cvxpy", "clarabel", "pyomo", "highspy", "gstools", "matplotlib",
            "jinja2", "snakemake", "python-tsp", "ortools")


def gather_claims(paths: Iterable[str | os.PathLike]) -> list[dict[str, Any]]:
    """Read every stage's claim results, check their shape, and sort by id."""
    claims: list[dict[str, Any]] = []
    seen: dict[str, str] = {}
    for path in sorted(map(str, paths)):
        stage = Path(path).stem
        for entry in read_json(path):
            missing = {"id", "source", "statement", "paper", "measured", "rule", "status"} - set(entry)
            if missing:
                raise ValueError(f"{path}: claim {entry.get('id')!r} lacks {sorted(missing)}")
            if entry["status"] not in STATUSES:
                raise ValueError(f"{path}: claim {entry['id']}: unknown status {entry['status']!r}")
            if entry["id"] in seen:
                raise ValueError(f"claim {entry['id']} reported by both {seen[entry['id']]} and {path}")
            seen[entry["id"]] = path
            claims.append({**entry, "stage": stage})
    return sorted(claims, key=lambda c: c["id"])


#: The stage that computes the claims of each chapter (claim id prefix).
CLAIM_STAGES = {"ch2.": "channel", "ch3.": "router", "ch4.": "fixed_path", "ch5.": "site_visit", "ch6.": "clustering"}


def check_against_registry(claims: Sequence[Mapping[str, Any]], stages_run: Iterable[str] | None = None
                           ) -> list[dict[str, Any]]:
    """Every registered claim, exactly once: the rendered ones, plus the ones no stage computed as
    ``not computed`` with the reason (their stage was not run, or it did not report them)."""
    unknown = sorted(c["id"] for c in claims if c["id"] not in REGISTRY)
    if unknown:
        raise ValueError(f"claims not in the registry: {unknown}")
    no_why = sorted(c["id"] for c in claims if c["status"] not in PASSING and not c.get("why"))
    if no_why:
        raise ValueError(f"claims that neither hold nor reproduce must carry a computed 'why'; these do not: {no_why}")
    run = None if stages_run is None else set(stages_run)
    reasons = {}
    for prefix, stage in CLAIM_STAGES.items():
        if run is not None and stage not in run:
            reasons[prefix] = f"not computed: the stage '{stage}' is not in this run's configuration ('stages')"
        else:
            reasons[prefix] = f"not computed: the stage '{stage}' ran but did not report this claim"
    added = complete(claims, reasons)
    out = [dict(c) for c in added]
    for c in out:
        c.setdefault("stage", next((s for p, s in CLAIM_STAGES.items() if c["id"].startswith(p)), "?"))
    return sorted(out, key=lambda c: c["id"])


def read_benchmarks(directory: str | os.PathLike) -> pd.DataFrame:
    """One row per benchmark file under ``directory``: rule/job, wall seconds, max RSS (MB)."""
    rows = []
    root = Path(directory)
    for path in sorted(root.rglob("*.tsv")) if root.is_dir() else []:
        try:
            df = pd.read_csv(path, sep="\t")
        except (pd.errors.EmptyDataError, pd.errors.ParserError) as exc:
            log.warning("benchmark %s unreadable: %s", path, exc)
            continue
        if df.empty or "s" not in df:
            continue
        rows.append({
            "stage": path.parent.relative_to(root).as_posix(),
            "job": path.stem,
            "s": float(df["s"].mean()),
            "max_rss_mb": float(pd.to_numeric(df.get("max_rss"), errors="coerce").mean())
            if "max_rss" in df else float("nan"),
        })
    return pd.DataFrame(rows, columns=["stage", "job", "s", "max_rss_mb"])


def solver_times(claims: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The timing claims (unit in seconds) with our time beside the dissertation's reported time.

    A claim's measured value is either a number of seconds or a mapping with ``time_s``
    (and optionally ``status``/``gap`` of the solver).
    """
    rows = []
    for c in claims:
        unit = str(c.get("unit", ""))
        if not (unit == "s" or unit.startswith("s,") or unit.startswith("s ")):
            continue
        m = c.get("measured")
        t = m.get("time_s") if isinstance(m, dict) else m
        if not isinstance(t, (int, float)) or isinstance(t, bool):
            continue
        paper = c.get("paper")
        rows.append({
            "id": c["id"], "statement": c["statement"], "ours_s": float(t),
            "paper_s": float(paper) if isinstance(paper, (int, float)) else None,
            "speedup": float(paper) / float(t) if isinstance(paper, (int, float)) and t > 0 else None,
            "solver": ", ".join(f"{k} {_fmt(v)}" for k, v in m.items() if k != "time_s") if isinstance(m, dict) else "",
            "status": c["status"],
        })
    return rows


def _git(root: str | os.PathLike, *args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10,
                              check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(root: str | os.PathLike) -> dict[str, Any]:
    """Git commit (and whether the tree had changes), Python and package versions."""
    import platform

    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return {
        "commit": _git(root, "rev-parse", "HEAD"),
        "dirty": bool(status) and status != "unknown",
        "python": platform.python_version(),
        "packages": versions,
    }


def _data_uri(path: Path) -> str:
    mime = _MIME.get(path.suffix.lower(), "application/octet-stream")
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _fmt(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        if len(value) > 8:
            return "[" + ", ".join(_fmt(v) for v in value[:8]) + f", … ({len(value)} values)]"
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return ", ".join(f"{k}: {_fmt(v)}" for k, v in value.items())
    return str(value)


def _draws(n: Any) -> str:
    """How many random draws stand behind a number or a figure (0: deterministic)."""
    if n is None:
        return "draws not stated"
    if int(n) == 0:
        return "deterministic, no random draw"
    return f"{int(n)} draw{'s' if int(n) != 1 else ''}"


def build_report(
    out_html: str | os.PathLike,
    out_claims: str | os.PathLike,
    claim_paths: Sequence[str | os.PathLike],
    section_paths: Sequence[str | os.PathLike],
    benchmark_dir: str | os.PathLike,
    config: Mapping[str, Any],
    datasets: Sequence[Mapping[str, str]] = (),
    root: str | os.PathLike = ".",
    title: str = "commaware — reproduction report",
) -> None:
    """Render the report page and the gathered claims (both atomically).

    ``datasets``: one mapping per dataset used (name, citation, license, source).
    Figure paths in sections are resolved against ``root``.
    """
    root = Path(root)
    claims = check_against_registry(gather_claims(claim_paths), config.get("stages"))
    sections = sorted((read_json(p) for p in section_paths), key=lambda s: (s["order"], s["stage"]))
    for section in sections:
        for fig in section["figures"]:
            path = root / fig["path"]
            if not path.is_file():
                raise FileNotFoundError(f"section {section['stage']}: figure {fig['path']} does not exist")
            fig["src"] = _data_uri(path)
        for tab in section["tables"]:
            tab["rows"] = [[_fmt(v) for v in row] for row in tab["rows"]]
    bench = read_benchmarks(benchmark_dir)
    per_stage = (bench.groupby("stage").agg(jobs=("job", "size"), s=("s", "sum"), max_rss_mb=("max_rss_mb", "max"))
                 .reset_index() if len(bench) else pd.DataFrame(columns=["stage", "jobs", "s", "max_rss_mb"]))
    counts = {s: sum(c["status"] == s for c in claims) for s in STATUSES}
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("commaware.report", "templates"),
        autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["fmt"] = _fmt
    env.filters["draws"] = _draws
    html = env.get_template("index.html").render(
        title=title,
        css=(Path(__file__).parent / "templates" / "style.css").read_text(encoding="utf-8"),
        claims=claims,
        counts=counts,
        sections=sections,
        bench=bench.sort_values(["stage", "job"]).to_dict("records"),
        per_stage=per_stage.to_dict("records"),
        total_s=float(bench["s"].sum()) if len(bench) else 0.0,
        solver_rows=solver_times(claims),
        prov=provenance(root),
        config_text=json.dumps(to_jsonable(config), indent=2, sort_keys=True),
        datasets=list(datasets),
        generated=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    )
    write_json(out_claims, claims)
    with atomic_path(out_html) as tmp:
        tmp.write_text(html, encoding="utf-8")
