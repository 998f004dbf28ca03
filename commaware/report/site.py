"""The report's pages: an index with the verdicts, one page per chapter/stage, a performance page.

Layout of ``reports/`` (all relative links, so the folder works from disk with no network)::

    index.html                overview: claims by status per chapter, one-sentence summaries, run provenance
    claims.json               every registered claim (written by :func:`commaware.report.build.build_report`)
    pages/<stage>.html        one page per chapter/stage: claim cards, figures, tables, assumptions
    pages/performance.html    job times and memory, benchmark tables, solver times side by side
    pages/figures/<stage>/    the figures, copied from results/ (lazily loaded)
    pages/tables/<stage>/     every table as CSV (the artifact it comes from, or its rows)
    pages/provenance.json     the full provenance record of every figure, table and claim

Style and the sort script are inlined into each page (no external file, font or script).

A claim card shows the claim as registered and, when it has amendments, as amended (value, interval,
verdict), its amendments (what, why, commit, which way each moved the verdict) and the reasons. No
rendered page may name the project's own issue numbers (``issue 14``, "the foundation issue"): the
text comes from the registry, the stages and the templates, and :func:`check_no_issue_numbers` stops
the build when one does.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any, Mapping, Sequence

import jinja2

from ..claims import MET
from . import present
from .provenance import artifact_provenance

__all__ = ["write_site", "CHAPTERS", "page_name", "check_no_issue_numbers", "ISSUE_NUMBER", "rel_path", "match_figures_by_number"]

#: Chapter of each stage (the dissertation's numbering); other stages show their section title.
CHAPTERS = {"channel": "Ch. 2", "router": "Ch. 3", "fixed_path": "Ch. 4", "site_visit": "Ch. 5", "clustering": "Ch. 6"}
#: Tables with more rows are collapsed by default; beyond MAX_ROWS only the CSV holds the rest.
COLLAPSE_ROWS = 12
MAX_ROWS = 400
TEMPLATES = Path(__file__).parent / "templates"
#: The project's own issue numbers ("issue 14", "issues #3") and "the foundation issue": never on a page.
ISSUE_NUMBER = re.compile(r"\bissues?\s*#?\d+\b|\bfoundation issue\b", re.IGNORECASE)


def page_name(stage: str) -> str:
    """File name of a stage's page (under ``pages/``)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", stage) + ".html"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", str(text)).strip("-").lower() or "x"


def rel_path(path: str | os.PathLike, root: Path) -> str:
    p = Path(path)
    if p.is_absolute():
        try:
            return p.resolve().relative_to(root.resolve()).as_posix()
        except ValueError:
            return p.as_posix()
    return p.as_posix()


def _env() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["fmt"] = present.fmt
    env.filters["draws"] = present.draws_text
    env.filters["header"] = present.header
    env.filters["slug"] = _slug
    env.filters["rule_words"] = present.rule_in_words
    env.filters["interval"] = present.interval
    env.globals["met"] = MET  # statuses whose rule was met (no why needed; calibrated among them)
    env.filters["jsonpretty"] = lambda v: json.dumps(v, indent=1, sort_keys=True, ensure_ascii=False, default=str)
    return env


def _csv_text(columns: Sequence[Any], rows: Sequence[Sequence[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([str(c) for c in columns])
    for r in rows:
        w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in r])
    return buf.getvalue()


def _cell(v: Any) -> dict[str, Any]:
    """A table cell: its text and, for numbers, the raw value the sort script orders by."""
    raw = v if isinstance(v, (int, float)) and not isinstance(v, bool) and v == v else None
    return {"text": present.fmt(v), "v": raw}


def _prepare_section(section: dict[str, Any], section_path: str, claims_by_id: Mapping[str, dict],
                     ctx: Mapping[str, Any], out: Path) -> dict[str, Any]:
    stage = section["stage"]
    root: Path = ctx["root"]
    prov = ctx["prov"]
    figs = []
    used: set[str] = set()
    for i, f in enumerate(section.get("figures", [])):
        src = root / f["path"]
        if not src.is_file():
            raise FileNotFoundError(f"section {stage}: figure {f['path']} does not exist")
        name = Path(f["path"]).name
        if name in used:
            name = f"{i}_{name}"
        used.add(name)
        dest = out / "figures" / stage / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dest)
        fid = f"fig-{_slug(stage)}-{i + 1}"
        p = artifact_provenance(f["path"], stage, root=root, config=ctx["config"], rules=ctx["rules"],
                                commit=ctx["commit"], declared=f, n_draws=f.get("n_draws"))
        prov[fid] = p
        ids = [c for c in (f.get("claims") or []) if c in claims_by_id]
        figs.append({**f, "id": fid, "src": f"figures/{stage}/{name}", "prov": p, "claim_ids": ids,
                     "number": i + 1})
        for cid in ids:
            claims_by_id[cid].setdefault("figures", []).append(figs[-1])
    tabs = []
    for i, t in enumerate(section.get("tables", [])):
        tid = f"tab-{_slug(stage)}-{i + 1}"
        rows = [list(r) for r in t.get("rows", [])]
        columns = list(t.get("columns", []))
        artifact = t.get("csv")
        dest = out / "tables" / stage / (Path(artifact).name if artifact else f"table-{i + 1}.csv")
        dest.parent.mkdir(parents=True, exist_ok=True)
        if artifact and (root / artifact).is_file():
            shutil.copyfile(root / artifact, dest)
            prov_path = artifact
        else:
            dest.write_text(_csv_text(columns, rows), encoding="utf-8")
            prov_path = section_path
        p = artifact_provenance(prov_path, stage, root=root, config=ctx["config"], rules=ctx["rules"],
                                commit=ctx["commit"], declared=t, n_draws=t.get("n_draws"))
        prov[tid] = p
        tabs.append({
            "id": tid, "caption": t.get("caption", ""), "number": i + 1,
            "columns": [{"name": str(c), "label": present.header(c), "wall": present.is_timing_column(c)}
                        for c in columns],
            "rows": [[_cell(v) for v in r] for r in rows[:MAX_ROWS]],
            "n_rows": len(rows), "collapsed": len(rows) > COLLAPSE_ROWS, "csv": f"tables/{stage}/{dest.name}",
            "kind": t.get("kind"), "prov": p, "page": page_name(stage), "claim_ids": [c for c in (t.get("claims") or []) if c in claims_by_id],
        })
    return {**section, "figures": figs, "tables": tabs, "page": page_name(stage)}


def _claim_view(c: dict[str, Any], ctx: Mapping[str, Any]) -> dict[str, Any]:
    stage = c.get("stage", "?")
    path = f"results/claims/{stage}.json"
    p = artifact_provenance(path, stage, root=ctx["root"], config=ctx["config"], rules=ctx["rules"],
                            commit=ctx["commit"], n_draws=c.get("n_draws"))
    ctx["prov"][f"claim-{c['id']}"] = p
    return {**c, "page": page_name(stage), "prov": p, "figures": [], "interval_text": present.interval(c.get("spread")),
            "rule_text": present.rule_in_words(c.get("rule", ""), c.get("kind")),
            "verdict_amended": present.verdict(c, "amended"), "amendments": list(c.get("amendments") or []),
            "amended_view": _amended_view(c)}


def _amended_view(c: Mapping[str, Any]) -> dict[str, Any] | None:
    """The amended analysis of a claim as its card shows it (None: the claim has no amendments)."""
    am = c.get("amended")
    if not isinstance(am, Mapping):
        return None
    why = am.get("why")
    return {**am, "interval_text": present.interval(am.get("spread")),
            "rule_text": present.rule_in_words(am.get("rule") or c.get("rule", ""), c.get("kind")),
            "why_differs": bool(why) and why != c.get("why")}


def check_no_issue_numbers(page: str, html: str, claims: Sequence[Mapping[str, Any]] = ()) -> None:
    """Refuse a rendered page that names the project's own issue numbers (:data:`ISSUE_NUMBER`).

    Parameters
    ----------
    page: the page's name (for the message).
    html: its rendered text.
    claims: the claims that may have put the text there (the first ones that carry it are named).

    Raises
    ------
    ValueError: the page matches; the message names the page, the text and the claims (and field) it comes from.
    """
    found = sorted(set(m.group(0) for m in ISSUE_NUMBER.finditer(html)))
    if not found:
        return
    sources = []
    for c in claims:
        for key, value in c.items():
            if key not in ("prov", "figures") and ISSUE_NUMBER.search(json.dumps(value, ensure_ascii=False,
                                                                                 default=str)):
                sources.append(f"{c.get('id')} ({key})")
    where = f"; from claim {', '.join(sources[:6])}" + (f" and {len(sources) - 6} more" if len(sources) > 6 else "") \
        if sources else "; not from a claim (a section's text, a caption, or a template)"
    raise ValueError(f"report page {page} names the project's own issue numbers ({', '.join(found[:5])}){where}: "
                     "write what changed and why instead")


def write_site(
    out_index: str | os.PathLike,
    pages_dir: str | os.PathLike,
    *,
    claims: Sequence[dict[str, Any]],
    sections: Sequence[tuple[str, dict[str, Any]]],
    root: Path,
    config: Mapping[str, Any],
    rules: Mapping[str, Any],
    run: Mapping[str, Any],
    performance: Mapping[str, Any],
    datasets: Sequence[Mapping[str, str]],
    title: str,
) -> None:
    """Render every page into a temporary folder, then move the folder and the index in place."""
    out_index = Path(out_index)
    pages_dir = Path(pages_dir)
    pages_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".pages-", dir=pages_dir.parent))
    try:
        ctx = {"root": root, "config": config, "rules": rules, "commit": run["commit"], "prov": {}}
        views = {c["id"]: _claim_view(c, ctx) for c in claims}
        pages: dict[str, dict[str, Any]] = {}
        for path, sec in sections:
            pages[sec["stage"]] = _prepare_section(dict(sec), path, views, ctx, tmp)
        for c in views.values():  # a stage with claims but no section (not run) still gets its page
            st = c.get("stage", "?")
            if st not in pages:
                order = 2 + list(CHAPTERS).index(st) if st in CHAPTERS else 90
                pages[st] = {"stage": st, "title": f"{CHAPTERS.get(st, st)} — {st}", "order": order,
                             "intro": f"The stage '{st}' wrote no report section in this run; its registered "
                                      "claims are listed with the reason they were not computed.",
                             "figures": [], "tables": [], "assumptions": [], "page": page_name(st), "nav": st}
        ordered = sorted(pages.values(), key=lambda s: (s["order"], s["stage"]))
        match_figures_by_number(views, pages)
        for s in ordered:
            s["chapter"] = CHAPTERS.get(s["stage"], "")
            s["claims"] = sorted((c for c in views.values() if c.get("stage") == s["stage"]),
                                 key=lambda c: (present.STATUS_ORDER.index(c["status"]), c["id"]))
            s["counts"] = present.counts_by_status(s["claims"])
            s["amended_pass"] = present.pass_counts(s["claims"])["amended"]
            s["summary"] = present.chapter_summary(s["claims"])
            s["groups"] = [(st, [c for c in s["claims"] if c["status"] == st]) for st in present.STATUS_ORDER]
        nav = [{"href": s["page"], "label": (s["chapter"] + " " if s["chapter"] else "") + s.get("nav", _short(s))}
               for s in ordered] + [{"href": "performance.html", "label": "Performance"}]
        env = _env()
        css = (TEMPLATES / "style.css").read_text(encoding="utf-8")
        js = (TEMPLATES / "sort.js").read_text(encoding="utf-8")
        common = {"title": title, "css": css, "js": js, "nav": nav, "run": run, "statuses": present.STATUS_ORDER}
        for s in ordered:
            html = env.get_template("page.html").render(**common, prefix="", home="../index.html", s=s,
                                                        current=s["page"])
            check_no_issue_numbers(f"pages/{s['page']}", html, s["claims"])
            (tmp / s["page"]).write_text(html, encoding="utf-8")
        bench_tables = [(s, t) for s in ordered for t in s["tables"] if _is_benchmark(t)]
        html = env.get_template("performance.html").render(**common, prefix="", home="../index.html",
                                                           current="performance.html", perf=performance,
                                                           bench_tables=bench_tables)
        check_no_issue_numbers("pages/performance.html", html, list(views.values()))
        (tmp / "performance.html").write_text(html, encoding="utf-8")
        by_id = sorted(views.values(), key=lambda c: c["id"])
        index = env.get_template("index.html").render(
            **common, prefix="pages/", home="index.html", current="index", pages=ordered,
            totals=present.counts_by_status(by_id), headline=present.headline(by_id),
            not_passing=[c for st in present.NOT_PASSING for c in by_id if c["status"] == st],
            not_computed=[c for c in by_id if c["status"] == "not computed"],
            calibrated=[c for c in by_id if "calibrated" in (c["status"], c["verdict_amended"])],
            amended=[c for c in by_id if c["amendments"]],
            n_claims=len(views), datasets=list(datasets),
            config_text=json.dumps(config, indent=2, sort_keys=True, default=str))
        check_no_issue_numbers("index.html", index, by_id)
        (tmp / "provenance.json").write_text(json.dumps(ctx["prov"], indent=1, sort_keys=True, default=str) + "\n",
                                             encoding="utf-8")
        index_tmp = out_index.with_name(f".{out_index.name}.tmp")
        index_tmp.write_text(index, encoding="utf-8")
        if pages_dir.exists():
            shutil.rmtree(pages_dir)
        os.chmod(tmp, 0o755)
        os.replace(tmp, pages_dir)
        os.replace(index_tmp, out_index)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


_FIG_NUMBER = re.compile(r"Figs?\.\s*(\d+\.\d+)")


def match_figures_by_number(views: Mapping[str, dict[str, Any]], pages: Mapping[str, dict[str, Any]]) -> None:
    """A claim no figure declares (``figure(..., claims=[...])``) gets the figures of its stage whose
    caption names a figure number its source names (source "Fig. 3.6" -> caption "Fig. 3.6: ...")."""
    for c in views.values():
        if c["figures"]:
            continue
        wanted = set(_FIG_NUMBER.findall(str(c.get("source", ""))))
        page = pages.get(c.get("stage"))
        if not wanted or page is None:
            continue
        for f in page["figures"]:
            if wanted & set(_FIG_NUMBER.findall(str(f.get("caption", "")))):
                c["figures"].append({**f, "matched": "by figure number"})


_TIME_HEADER = re.compile(r"\b(time|times|wall|runtime)\b.*\((s|ms)\)", re.I)


def _is_benchmark(t: Mapping[str, Any]) -> bool:
    """A table for the performance page: declared ``kind="benchmark"``, or (undeclared) one with a
    measured-time column (``fit_s``, ``time (s)``, ...)."""
    if t.get("kind") is not None:
        return t["kind"] == "benchmark"
    return any(c["wall"] or _TIME_HEADER.search(c["name"]) for c in t["columns"])


def _short(section: Mapping[str, Any]) -> str:
    """A short navigation label: the section title after its dash, else the stage name."""
    title = str(section.get("title", section["stage"]))
    for dash in (" — ", " - ", ": "):
        if dash in title:
            title = title.split(dash, 1)[1]
            break
    words = title.split()
    return " ".join(words[:4]) + ("…" if len(words) > 4 else "")
