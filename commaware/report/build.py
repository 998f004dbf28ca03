"""Build the report ``reports/``: the index with the verdicts, one page per chapter/stage, performance.

Inputs are artifacts only (DESIGN.md): the claim results ``results/claims/*.json``,
the report sections ``results/report/*.json`` (with their figures), the Snakemake
benchmark files and Snakemake's job metadata (provenance, :mod:`commaware.report.provenance`).
Claims are checked against the registry; the pages are rendered by :mod:`commaware.report.site`
(figures as files beside the pages, style and the sort script inlined, so the folder works
offline; every string goes through jinja2's autoescaping).
"""

from __future__ import annotations

import datetime as _dt
import importlib.metadata
import logging
import os
import re
import subprocess
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pandas as pd

from ..claims import MET, REGISTRY, STATUSES, complete, decide, verdicts_differ
from ..io import read_json, to_jsonable, write_json
from . import present
from .site import rel_path, write_site

log = logging.getLogger(__name__)

__all__ = ["build_report", "gather_claims", "check_against_registry", "with_verdicts", "read_benchmarks", "provenance",
           "solver_times", "machine"]

PACKAGES = ("numpy", "scipy", "pandas", "cvxpy", "clarabel", "pyomo", "highspy", "gstools", "matplotlib",
            "jinja2", "snakemake", "python-tsp", "ortools")


def with_verdicts(entry: Mapping[str, Any]) -> dict[str, Any]:
    """A claim entry with the verdict fields of :func:`commaware.claims.decide`.

    An entry without them (an older stage file, or a claim completed as ``not computed``) was decided as
    registered only: both verdicts are its ``status``, no amendment (as :func:`commaware.claims.registered_only`).

    Parameters
    ----------
    entry: one claim result.

    Returns
    -------
    A copy with ``verdict_registered``, ``verdict_amended``, ``amended``, ``amendments`` and
    ``why_verdicts_differ``.

    Raises
    ------
    ValueError: a verdict is not a status, or the registered verdict is not the entry's ``status``.
    """
    out = dict(entry)
    amended = out.get("amended")
    out.setdefault("verdict_registered", out["status"])
    out.setdefault("verdict_amended", amended["status"] if isinstance(amended, Mapping) else out["status"])
    out.setdefault("amended", None)
    out["amendments"] = [dict(a) for a in out.get("amendments") or []]
    for key in ("verdict_registered", "verdict_amended"):
        if out[key] not in STATUSES:
            raise ValueError(f"claim {out.get('id')}: {key} {out[key]!r} not one of {STATUSES}")
    if out["verdict_registered"] != out["status"]:
        raise ValueError(f"claim {out.get('id')}: status {out['status']!r} is not its registered verdict "
                         f"{out['verdict_registered']!r}")
    if out.get("why_verdicts_differ") is None:
        out["why_verdicts_differ"] = verdicts_differ(out)
    return out


def gather_claims(paths: Iterable[str | os.PathLike]) -> list[dict[str, Any]]:
    """Read every stage's claim results, check their shape (:func:`with_verdicts`), and sort by id."""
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
            try:
                claims.append({**with_verdicts(entry), "stage": stage})
            except ValueError as exc:
                raise ValueError(f"{path}: {exc}") from None
    return sorted(claims, key=lambda c: c["id"])


def _no_why(result: Mapping[str, Any]) -> str:
    return f"the stage gave no explanation: measured {result.get('measured')!r} against the rule `{result.get('rule')}`"


def _explained(c: Mapping[str, Any]) -> dict[str, Any]:
    """A claim whose verdict (registered or amended) is not met carries a why: the stage's, else a named gap."""
    out = dict(c)
    if out["status"] not in MET and not out.get("why"):
        out.update(why=_no_why(out), why_missing=True)
    am = out.get("amended")
    if isinstance(am, Mapping) and am.get("status") not in MET and not am.get("why"):
        out["amended"] = {**am, "why": _no_why(am)}
        out["why_missing"] = True
    return out


def _registry_fields(c: Mapping[str, Any]) -> dict[str, Any]:
    """The registered design of a claim, and, for one completed as ``not computed``, its registered amendments
    (disclosed though nothing was decided); a computed entry whose amendments are not the registry's says how
    many the registry lists (``amendments_registered``)."""
    claim = REGISTRY[c["id"]]
    out = dict(c)
    if claim.amendments and not out["amendments"] and out["status"] == "not computed":
        out = with_verdicts(decide(claim, lambda _choices: c))
    elif len(out["amendments"]) != len(claim.amendments):
        out["amendments_registered"] = len(claim.amendments)
    out.setdefault("design", to_jsonable(claim.analysis(0)))
    return out


#: The stage that computes the claims of each chapter (claim id prefix).
CLAIM_STAGES = {"ch2.": "channel", "ch3.": "router", "ch4.": "fixed_path", "ch5.": "site_visit", "ch6.": "clustering"}


def check_against_registry(claims: Sequence[Mapping[str, Any]], stages_run: Iterable[str] | None = None
                           ) -> list[dict[str, Any]]:
    """Every registered claim, exactly once: the rendered ones, plus the ones no stage computed as
    ``not computed`` with the reason (their stage was not run, or it did not report them).

    Parameters
    ----------
    claims: the stages' results (:func:`gather_claims`); entries without the verdict fields are claims
        decided as registered only (:func:`with_verdicts`).
    stages_run: the stages of this run's configuration (None: all).

    Returns
    -------
    One entry per registered claim, sorted by id, each with its ``stage``, both verdicts, ``amended``,
    ``amendments``, ``why_verdicts_differ`` and the registered ``design``.
    """
    unknown = sorted(c["id"] for c in claims if c["id"] not in REGISTRY)
    if unknown:
        raise ValueError(f"claims not in the registry: {unknown}")
    # a claim that does not pass carries its stage's computed why; a stage that gave none is named, and the
    # reader sees the measured value against the rule instead of a silent gap (the report is still built)
    claims = [_explained(with_verdicts(c)) for c in claims]
    missing = sorted(c["id"] for c in claims if c.get("why_missing"))
    if missing:
        log.warning("claims without a computed why from their stage: %s", missing)
    run = None if stages_run is None else set(stages_run)
    reasons = {}
    for prefix, stage in CLAIM_STAGES.items():
        if run is not None and stage not in run:
            reasons[prefix] = f"not computed: the stage '{stage}' is not in this run's configuration ('stages')"
        else:
            reasons[prefix] = f"not computed: the stage '{stage}' ran but did not report this claim"
    out = [_registry_fields(with_verdicts(c)) for c in complete(claims, reasons)]
    undecided = sorted(c["id"] for c in out if "amendments_registered" in c)
    if undecided:
        log.warning("claims whose stage did not apply the registry's amendments: %s", undecided)
    for c in out:
        # a claim of a prefix outside CLAIM_STAGES (e.g. a new stage's "plans.x") belongs to its prefix
        c.setdefault("stage", next((s for p, s in CLAIM_STAGES.items() if c["id"].startswith(p)),
                                   c["id"].split(".", 1)[0]))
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


#: what the benchmark tables written as CSV under benchmarks/ measure (shown above each on the
#: performance page; a CSV not listed here is shown with its path only)
BENCHMARK_CAPTIONS = {
    "channel/large_campaigns.csv": (
        "Large campaigns: fit_fast + a 100 × 100 map per campaign size m (exact Lemma 2 up "
        "to local_predict.EXACT_MAX_M samples, local kriging above), one BLAS thread, minimum of the repeats, "
        "peak memory of a fresh process; targets ≤ 0.2 s (m = 500), ≤ 1 s (2,000), ≤ 5 s (20,000), ≤ 60 s "
        "(200,000), ≤ 4 GB; RMSE/coverage on held-out simulated truth and the local map against the exact one "
        "where both are computed; and the ingestion (read + validation) of a large CSV campaign (≤ 20 s at "
        "1,000,000 rows). Same table: python -m commaware.channel.large_bench."),
}


def read_benchmark_tables(directory: str | os.PathLike, max_rows: int = 200) -> list[dict[str, Any]]:
    """The CSV tables under ``directory`` (benchmark scripts and timing studies, wall times allowed
    there): one dict per file with its path (relative), caption, columns and rows (at most
    ``max_rows`` shown; ``n_rows`` is the full count).  Unreadable files are logged and skipped."""
    root = Path(directory)
    out = []
    for path in sorted(root.rglob("*.csv")) if root.is_dir() else []:
        rel = path.relative_to(root).as_posix()
        try:
            df = pd.read_csv(path)
        except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            log.warning("benchmark table %s unreadable: %s", path, exc)
            continue
        rows = [[None if (isinstance(v, float) and v != v) else (v.item() if hasattr(v, "item") else v) for v in r]
                for r in df.head(max_rows).itertuples(index=False, name=None)]
        out.append({"path": rel, "caption": BENCHMARK_CAPTIONS.get(rel, ""), "columns": [str(c) for c in df.columns],
                    "rows": rows, "n_rows": int(len(df))})
    return out


def solver_times(claims: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The timing claims (unit in seconds): our time, the dissertation's, and the same formulation here.

    A claim's measured value is a mapping with ``time_s`` (ours: the fast
    path) and optionally ``same_formulation_s`` + ``same_formulation`` (the dissertation's own
    formulation solved here on the same machine) and solver ``status``/``gap``, or a
    plain number of seconds when the claim's id names a time (``..._time_...``, ``runtime``).
    Ratios: ``speedup`` = 2016 time / ours (hardware + solver + algorithm),
    ``paper_over_same`` = 2016 time / same formulation here (hardware + solver: same problem),
    ``same_over_ours`` = same formulation here / ours (the algorithm alone: same machine).
    """
    rows = []
    for c in claims:
        unit = str(c.get("unit", ""))
        if not (unit == "s" or unit.startswith("s,") or unit.startswith("s ")):
            continue
        m = c.get("measured")
        t = m.get("time_s") if isinstance(m, dict) else m
        if not _is_number(t):
            continue
        if not isinstance(m, dict) and not re.search(r"time|runtime|speed", c["id"]):
            continue  # a plain number of seconds that is not a computing time (e.g. a mission time)
        paper = c.get("paper")
        p = float(paper) if _is_number(paper) else None
        same = m.get("same_formulation_s") if isinstance(m, dict) else None
        same = float(same) if _is_number(same) else None
        t = float(t)
        rows.append({
            "id": c["id"], "statement": c["statement"], "stage": c.get("stage"), "ours_s": t,
            "paper_s": p,
            "speedup": p / t if p is not None and t > 0 else None,
            "same_s": same,
            "same_what": str(m.get("same_formulation", "")) if isinstance(m, dict) else "",
            "paper_over_same": p / same if p is not None and same else None,
            "same_over_ours": same / t if same is not None and t > 0 else None,
            "solver": ", ".join(f"{k} {_fmt(v)}" for k, v in m.items()
                                if k not in ("time_s", "same_formulation_s", "same_formulation"))
            if isinstance(m, dict) else "",
            "status": c["status"],
        })
    return rows


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x == x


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


def _fmt(value: Any) -> str:
    return present.fmt(value)


def machine() -> dict[str, Any]:
    """The machine the report (and, in one run, the benchmarks) ran on: CPU model, cores, memory, OS."""
    import platform

    cpu = platform.processor() or platform.machine()
    mem_gb = None
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
        with open("/proc/meminfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    mem_gb = round(int(line.split()[1]) / 1024 ** 2, 1)
                    break
    except OSError:
        pass
    return {"cpu": cpu, "logical_cores": os.cpu_count(), "memory_gb": mem_gb,
            "os": f"{platform.system()} {platform.release()}"}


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
    pages_dir: str | os.PathLike | None = None,
    rules: Mapping[str, Any] | None = None,
) -> None:
    """Render the report (index + pages, :mod:`commaware.report.site`) and the gathered claims.

    ``datasets``: one mapping per dataset used (name, citation, license, source).
    Figure paths in sections are resolved against ``root``. ``pages_dir`` (default: ``pages``
    beside ``out_html``) receives the chapter pages, figures, table CSVs and provenance.
    ``rules``: :func:`commaware.report.provenance.describe_rules` of the workflow (scripts and
    params per rule), used with Snakemake's job metadata for the provenance panels.
    """
    root = Path(root)
    config = to_jsonable(dict(config))
    claims = check_against_registry(gather_claims(claim_paths), config.get("stages"))
    sections = sorted(((rel_path(p, root), read_json(p)) for p in section_paths),
                      key=lambda ps: (ps[1]["order"], ps[1]["stage"]))
    bench = read_benchmarks(benchmark_dir)
    per_stage = (bench.groupby("stage").agg(jobs=("job", "size"), s=("s", "sum"), max_rss_mb=("max_rss_mb", "max"))
                 .reset_index() if len(bench) else pd.DataFrame(columns=["stage", "jobs", "s", "max_rss_mb"]))
    run = {**provenance(root), "generated": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    performance = {
        "bench": bench.sort_values(["stage", "job"]).to_dict("records"),
        "per_stage": per_stage.to_dict("records"),
        "total_s": float(bench["s"].sum()) if len(bench) else 0.0,
        "solver_rows": solver_times(claims),
        "csv_tables": read_benchmark_tables(benchmark_dir),
        "machine": machine(),
    }
    write_site(out_html, Path(pages_dir) if pages_dir is not None else Path(out_html).parent / "pages",
               claims=claims, sections=sections, root=root, config=config, rules=dict(rules or {}), run=run,
               performance=performance, datasets=datasets, title=title)
    write_json(out_claims, claims)

