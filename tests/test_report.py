import base64
import json
import re
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pytest

from commaware import io
from commaware.claims import REGISTRY, evaluate, write_stage
from commaware.report import assumption, figure, table, write_section
from commaware.report import present
from commaware.report.build import build_report, gather_claims, read_benchmarks, solver_times
from commaware.report.provenance import (artifact_provenance, config_paths, describe_rules, resolve_config_keys,
                                         script_functions)
from commaware.report.site import MAX_ROWS

EVIL = '<script>alert("x")</script>'
FAILING = "ch2.lemma3_convex"


def _artifacts(tmp_path, name=EVIL, n_rows=1, status_ok=True, fig_claims=None):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    io.save_figure(fig, tmp_path / "results" / "f.png")
    plt.close(fig)
    write_stage(tmp_path / "results" / "claims" / "channel.json",
                [evaluate(FAILING, bool(status_ok), details={"campaign": name},
                          why=None if status_ok else f"the Hessian has a negative eigenvalue {name}")])
    write_section(tmp_path / "results" / "report" / "channel.json", stage="channel", order=2,
                  title=f"Channel {name}", intro=name,
                  figures=[figure("results/f.png", f"caption {name}", 1, claims=fig_claims)],
                  tables=[table(name, ["a", name, "fit_s"], [[1.23456789 + i, name, 0.5] for i in range(n_rows)])],
                  assumptions=[assumption(name, 1, name)])
    (tmp_path / "benchmarks" / "channel").mkdir(parents=True, exist_ok=True)
    (tmp_path / "benchmarks" / "channel" / "fit_x.tsv").write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        "1.5\t0:00:01\t120.5\t200\t100\t100\t0\t0\t50\t0.8\n")


def _build(tmp_path, config=None, **kw):
    build_report(tmp_path / "reports" / "index.html", tmp_path / "reports" / "claims.json",
                 [tmp_path / "results" / "claims" / "channel.json"],
                 [tmp_path / "results" / "report" / "channel.json"], tmp_path / "benchmarks",
                 config=config if config is not None else {"campaign": EVIL}, root=tmp_path, **kw)
    return tmp_path / "reports"


def _pages(reports):
    return {p.relative_to(reports).as_posix(): p.read_text(encoding="utf-8")
            for p in [reports / "index.html", *sorted((reports / "pages").glob("*.html"))]}


def test_report_is_self_contained_and_escaped(tmp_path):
    _artifacts(tmp_path)
    reports = _build(tmp_path, datasets=[{"name": EVIL, "source": "s", "citation": "c", "license": "l"}])
    pages = _pages(reports)
    assert {"index.html", "pages/channel.html", "pages/performance.html", "pages/router.html"} <= set(pages)
    for name, html in pages.items():
        assert EVIL not in html, name
        assert "http://" not in html and "https://" not in html, name
        # every local reference resolves to a file inside reports/
        for ref in re.findall(r'(?:src|href)="([^"#]+)', html):
            assert not ref.startswith(("data:", "//")), (name, ref)
            assert (reports / name).parent.joinpath(ref).resolve().is_file(), (name, ref)
    assert "&lt;script&gt;" in pages["index.html"] and "&lt;script&gt;" in pages["pages/channel.html"]
    # figures are files next to the pages, byte-identical to the artifact
    img = re.findall(r'<img src="([^"]+)"', pages["pages/channel.html"])
    assert img and (reports / "pages" / img[0]).read_bytes() == (tmp_path / "results" / "f.png").read_bytes()
    claims = io.read_json(reports / "claims.json")
    assert [c["id"] for c in claims] == sorted(REGISTRY)  # every registered claim, exactly once
    by_id = {c["id"]: c for c in claims}
    assert by_id[FAILING]["status"] == "holds"
    others = [c for c in claims if c["id"] != FAILING]
    assert all(c["status"] == "not computed" and "did not report" in c["why"] for c in others)
    assert f'id="claim-{FAILING}"' in pages["pages/channel.html"]
    assert "1.5" in pages["pages/performance.html"]  # the benchmark time


def test_overview_counts_equal_the_claims(tmp_path):
    _artifacts(tmp_path, status_ok=False)
    reports = _build(tmp_path)
    index = (reports / "index.html").read_text()
    claims = io.read_json(reports / "claims.json")
    for stage in ("channel", "router", "fixed_path", "site_visit", "clustering"):
        row = re.search(rf'<tr data-stage="{stage}">(.*?)</tr>', index, flags=re.S).group(1)
        shown = dict(re.findall(r'data-status="([^"]+)" data-count="(\d+)"', row))
        want = {s: str(sum(c["stage"] == stage and c["status"] == s for c in claims)) for s in present.STATUS_ORDER}
        assert shown == want, stage
    # a non-zero count links to its status group on the chapter page, and the group holds the card
    assert f'href="pages/channel.html#status-fails"' in index
    page = (reports / "pages" / "channel.html").read_text()
    assert page.index('id="status-fails"') < page.index(f'id="claim-{FAILING}"')
    # the summary sentence is computed from the claims, with the reason
    assert re.search(r"0 of \d+ pass; .*\(ch2\.lemma3_convex\) fails: the Hessian has a negative eigenvalue", index)
    assert f'href="pages/channel.html#claim-{FAILING}"' in index


def test_failing_claim_shows_why_and_its_figure(tmp_path):
    _artifacts(tmp_path, name="ok", status_ok=False, fig_claims=[FAILING])
    page = (_build(tmp_path) / "pages" / "channel.html").read_text()
    card = re.search(rf'<article class="claim st-fails" id="claim-{re.escape(FAILING)}">(.*?)</article>', page,
                     flags=re.S).group(1)
    assert "Why:" in card and "negative eigenvalue" in card
    assert 'class="thumb" href="#fig-channel-1"' in card and 'src="figures/channel/f.png"' in card
    assert "<details><summary>spread and details</summary>" in card  # details folded away


def test_passing_claim_has_no_why_and_links_its_figure(tmp_path):
    _artifacts(tmp_path, name="ok", fig_claims=[FAILING])
    page = (_build(tmp_path) / "pages" / "channel.html").read_text()
    card = re.search(rf'id="claim-{re.escape(FAILING)}">(.*?)</article>', page, flags=re.S).group(1)
    assert "Why:" not in card and "thumb" not in card and 'href="#fig-channel-1"' in card


def test_long_table_is_collapsed_capped_and_downloadable(tmp_path):
    n = MAX_ROWS + 50
    _artifacts(tmp_path, name="ok", n_rows=n)
    reports = _build(tmp_path)
    page = (reports / "pages" / "channel.html").read_text()
    block = re.search(r'<div class="tbl" id="tab-channel-1">(.*?)</table>', page, flags=re.S).group(1)
    assert block.lstrip().startswith("<details><summary>") and f"({n} rows)" in block
    assert block.count("<tr>") == MAX_ROWS + 1  # header + the capped rows
    assert f"showing {MAX_ROWS} of {n} rows" in page
    rows = (reports / "pages" / "tables" / "channel" / "table-1.csv").read_text().splitlines()
    assert len(rows) == n + 1 and rows[0] == "a,ok,fit_s" and rows[1].startswith("1.23456789,")
    # units in headers, the original column name kept for tools; wall-time columns are marked
    assert '<th data-col="fit_s" data-wall-time="1" title="click to sort">fit (s)</th>' in page
    assert 'data-v="1.23456789" class="num">1.235</td>' in page


def test_page_sizes(tmp_path):
    _artifacts(tmp_path, name="ok", n_rows=5000)
    pages = _pages(_build(tmp_path))
    assert len(pages["index.html"].encode()) < 300_000
    assert all(len(h.encode()) < 1_500_000 for h in pages.values()), {k: len(v) for k, v in pages.items()}


def test_claims_of_stages_not_run_are_not_computed(tmp_path):
    _artifacts(tmp_path)
    reports = _build(tmp_path, config={"stages": ["channel"]})
    claims = {c["id"]: c for c in io.read_json(reports / "claims.json")}
    assert claims["ch4.ratio_no_planning"]["status"] == "not computed"
    assert "'fixed_path' is not in this run" in claims["ch4.ratio_no_planning"]["why"]
    assert "ch4.ratio_no_planning" in (reports / "pages" / "fixed_path.html").read_text()


def test_missing_figure_is_an_error(tmp_path):
    _artifacts(tmp_path, name="ok")
    (tmp_path / "results" / "f.png").unlink()
    with pytest.raises(FileNotFoundError, match="f.png"):
        _build(tmp_path, config={})
    reports = tmp_path / "reports"
    assert not (reports / "index.html").exists() and not (reports / "pages").exists()
    assert not reports.exists() or list(reports.iterdir()) == []  # no half-written leftovers


def test_duplicate_claims_across_stages_refused(tmp_path):
    _artifacts(tmp_path, name="ok")
    src = tmp_path / "results" / "claims" / "channel.json"
    dup = tmp_path / "results" / "claims" / "other.json"
    dup.write_bytes(src.read_bytes())
    with pytest.raises(ValueError, match="reported by both"):
        gather_claims([src, dup])


def test_benchmarks_table(tmp_path):
    _artifacts(tmp_path, name="ok")
    df = read_benchmarks(tmp_path / "benchmarks")
    assert df.to_dict("records") == [{"stage": "channel", "job": "fit_x", "s": 1.5, "max_rss_mb": 120.5}]


def test_benchmark_csv_tables_on_the_performance_page(tmp_path):
    """A CSV under benchmarks/ (a benchmark script's table) is shown on the performance page, escaped,
    with the caption of a known file; an unreadable one is skipped."""
    from commaware.report.build import BENCHMARK_CAPTIONS, read_benchmark_tables

    _artifacts(tmp_path, name="ok")
    (tmp_path / "benchmarks" / "channel" / "large_campaigns.csv").write_text(
        f"case,m,total_s,note\nfit_map,500,0.1875,{EVIL}\nfit_map,2000,0.75,\n")
    (tmp_path / "benchmarks" / "channel" / "empty.csv").write_text("")
    tables = read_benchmark_tables(tmp_path / "benchmarks")
    assert [t["path"] for t in tables] == ["channel/large_campaigns.csv"]
    assert tables[0]["rows"] == [["fit_map", 500, 0.1875, EVIL], ["fit_map", 2000, 0.75, None]]
    perf = (_build(tmp_path) / "pages" / "performance.html").read_text()
    assert "benchmarks/channel/large_campaigns.csv" in perf and BENCHMARK_CAPTIONS["channel/large_campaigns.csv"][:40] in perf
    assert 'data-v="0.1875"' in perf and EVIL not in perf


def test_solver_times_table():
    claims = [
        {"id": "ch5.t", "statement": "s", "unit": "s", "paper": 100.0, "status": "reproduced",
         "measured": {"time_s": 0.5, "status": "optimal", "gap": 0.0}},
        {"id": "ch6.runtime", "statement": "s", "unit": "s, wall", "paper": 10.0, "status": "reproduced",
         "measured": 2.0},
        {"id": "ch2.x", "statement": "s", "unit": "dB", "paper": None, "status": "holds", "measured": 1.0},
        {"id": "ch4.lemma16_heavy", "statement": "mission time", "unit": "s", "paper": 154.0, "status": "holds",
         "measured": 153.8},
    ]
    rows = solver_times(claims)
    assert [r["id"] for r in rows] == ["ch5.t", "ch6.runtime"]
    assert rows[0]["speedup"] == 200.0 and "optimal" in rows[0]["solver"]
    assert rows[1]["speedup"] == 5.0 and rows[1]["same_s"] is None and rows[1]["same_over_ours"] is None


def test_same_formulation_beside_ours(tmp_path, monkeypatch):
    """Issue 12 point 11: a timing claim with the dissertation's formulation solved here."""
    crafted = {"id": "ch5.solve_time_x", "source": "Table 5.1", "statement": "solve time", "unit": "s",
               "paper": 120.0, "status": "reproduced", "rule": "measured < paper", "kind": "number",
               "measured": {"time_s": 0.4, "same_formulation_s": 6.0, "status": "optimal",
                            "same_formulation": "plain (5.26) in Pyomo + HiGHS"}}
    row = solver_times([crafted])[0]
    assert row["speedup"] == pytest.approx(300.0)  # 2016 / ours: hardware + solver + algorithm
    assert row["paper_over_same"] == pytest.approx(20.0)  # 2016 / same problem here: hardware + solver
    assert row["same_over_ours"] == pytest.approx(15.0)  # same machine: the algorithm
    assert row["speedup"] == pytest.approx(row["paper_over_same"] * row["same_over_ours"])
    assert row["solver"] == "status optimal"
    # rendered side by side on the performance page
    import commaware.report.build as b

    _artifacts(tmp_path, name="ok")
    real = b.check_against_registry
    monkeypatch.setattr(b, "check_against_registry", lambda c, s=None: real(c, s) + [{**crafted, "stage": "site_visit"}])
    perf = (_build(tmp_path) / "pages" / "performance.html").read_text()
    tr = re.search(r'<tr><td><a href="site_visit.html#claim-ch5.solve_time_x">(.*?)</tr>', perf, flags=re.S).group(1)
    cells = [re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td\b[^>]*>(.*?)</td>", tr, flags=re.S)]
    assert cells[0:7] == ["solve time", "120", "0.4", "300", "plain (5.26) in Pyomo + HiGHS", "6", "20"]
    assert cells[7] == "15"


def _fake_metadata(root, path, record):
    meta = root / ".snakemake" / "metadata"
    meta.mkdir(parents=True, exist_ok=True)
    (meta / base64.urlsafe_b64encode(path.encode()).decode()).write_text(json.dumps(record))


def test_provenance_panel_from_job_metadata(tmp_path):
    _artifacts(tmp_path, name="ok")
    (tmp_path / "workflow" / "scripts").mkdir(parents=True)
    (tmp_path / "workflow" / "scripts" / "channel_fig.py").write_text(
        "from commaware.runlog import logged\nfrom commaware.channel.pipeline import fit_figure, other\n")
    (tmp_path / "results" / "in.csv").write_text("x\n1\n")
    _fake_metadata(tmp_path, "results/f.png", {"rule": "channel_fig", "input": ["results/in.csv"],
                                               "code": '        "../scripts/channel_fig.py"\n'})
    params = SimpleNamespace(items=lambda: [("n_draws", 7), ("spec", {"seed": 11, "step_m": 0.25}),
                                            ("per_job", lambda wc: 1)])
    rules = describe_rules([SimpleNamespace(name="channel_fig", script="../scripts/channel_fig.py", params=params)])
    assert rules["channel_fig"]["params"]["per_job"] == "<computed per job>"
    config = {"channel": {"draws": 7, "sim": {"seed": 11, "step_m": 0.25}}}
    page = (_build(tmp_path, config=config, rules=rules) / "pages" / "channel.html").read_text()
    panel = re.search(r'<figure id="fig-channel-1">.*?<details class="prov">(.*?)</details>', page, flags=re.S).group(1)
    assert '<dd class="prov-rule"><code>channel_fig</code> <small>(Snakemake job metadata)</small>' in panel
    assert "workflow/scripts/channel_fig.py" in panel
    assert "commaware.channel.pipeline.fit_figure" in panel and "commaware.runlog" not in panel
    assert "param <code>n_draws</code> ← config <code>channel.draws</code> = <code>7</code>" in panel
    assert "← config <code>channel.sim</code>" in panel and "&lt;computed per job&gt;" in panel
    assert "seed <code>11</code> (spec.seed)" in panel
    h = artifact_provenance("results/in.csv", "channel", root=tmp_path, config={}, rules={}, commit="c")["sha256"]
    assert f"<code>results/in.csv</code> <code class=\"h\">{h}</code>" in panel and len(h) == 12
    commit = re.search(r'<dd class="prov-commit"><code>([^<]*)</code>', panel).group(1)
    assert commit == io.read_json(tmp_path / "reports" / "pages" / "provenance.json")["fig-channel-1"]["commit"]


def test_provenance_without_metadata_shows_what_can_be_derived(tmp_path):
    _artifacts(tmp_path, name="ok")
    p = artifact_provenance("results/f.png", "channel", root=tmp_path, config={"channel": {"seed": 3}}, rules={},
                            commit="abc")
    assert p["rule"] is None and "no Snakemake job metadata" in p["rule_source"]
    assert p["stage_config"] == {"seed": 3} and p["seed"] == {"value": 3, "from": "the stage's seed"}
    assert len(p["sha256"]) == 12 and p["commit"] == "abc"


def test_declared_config_keys_are_resolved_and_checked(tmp_path):
    cfg = {"fixed_path": {"n_draws": 3, "cases": {"heavy": {"t_tot_s": 200.0}}}}
    assert resolve_config_keys(cfg, ["fixed_path.n_draws", "fixed_path.cases.heavy"], "w") == {
        "fixed_path.n_draws": 3, "fixed_path.cases.heavy": {"t_tot_s": 200.0}}
    with pytest.raises(ValueError, match="config key 'fixed_path.nope' does not exist"):
        resolve_config_keys(cfg, ["fixed_path.nope"], "w")
    assert config_paths(cfg, 3, "fixed_path") == ["fixed_path.n_draws"]
    assert config_paths(cfg, True) == [] and config_paths(cfg, 99) == []


def test_script_functions(tmp_path):
    s = tmp_path / "s.py"
    s.write_text("import os\nfrom commaware.runlog import logged\nfrom commaware.x.pipeline import a, b\n")
    assert script_functions(s) == ["commaware.x.pipeline.a", "commaware.x.pipeline.b"]
    assert script_functions(tmp_path / "absent.py") == []


@pytest.mark.parametrize("value, text", [(1.23456789, "1.235"), (1234.5678, "1235"), (0.000012, "1.200e-05"),
                                         (2e7, "2.000e+07"), (0.5, "0.5"), (100.0, "100"), (float("nan"), "NaN")])
def test_number_rounding(value, text):
    assert present.number(value) == text


def test_headers_rules_intervals():
    assert present.header("fit_s") == "fit (s)" and present.header("rssi_dbm") == "rssi (dBm)"
    assert present.header("xi_db") == "xi (dB)" and present.header("time (s)") == "time (s)"
    assert present.rule_in_words("abs(measured - paper) <= 0.1") == "|ours − dissertation| ≤ 0.1"
    assert present.interval({"ci95": [0.1, 0.3]}) == "95 % CI [0.1, 0.3]"
    assert present.interval({"q25": 1.0, "q75": 2.0}) == "25–75 % [1, 2]"
    assert present.interval({"mean": 1.0}) is None and present.interval([1, 2]) is None


def test_chapter_summary():
    claims = [{"id": f"c{i}", "status": "holds", "source": "x"} for i in range(11)]
    claims += [{"id": "ch3.r6", "status": "fails", "source": "Remark 6",
                "why": "Lemma 8's threshold does not follow from (3.43). More text."},
               {"id": "ch3.q", "status": "reproduced", "source": "y"}]
    assert present.chapter_summary(claims) == ("12 of 13 pass (11 hold, 1 reproduced); Remark 6 (ch3.r6) fails: "
                                              "Lemma 8's threshold does not follow from (3.43).")
    assert present.chapter_summary([]) == "No claims registered for this part."


@pytest.mark.workflow
def test_snakemake_report_from_a_finished_run(channel_run, tmp_path):
    """`snakemake --report` works on a finished run: the stages' report(...) outputs, by chapter."""
    import shutil
    import zipfile

    from conftest import run_snakemake

    wd = tmp_path / "wd"
    shutil.copytree(channel_run, wd, symlinks=True)
    run_snakemake(wd, "all", "--report", "reports/workflow.zip", cores=1)  # with the target: Snakemake 9 needs it
    names = zipfile.ZipFile(wd / "reports" / "workflow.zip").namelist()
    assert any(n.endswith("report.html") for n in names), names[:20]
    assert any(n.endswith("fit_example.png") for n in names), names
    assert any(n.endswith("decomposition.png") for n in names), names
    # the run itself is untouched: nothing is rerun
    proc = run_snakemake(wd, "-n", "all")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_claim_without_declared_figure_gets_the_figure_its_source_names(tmp_path):
    """ch2.lemma3_convex's source names no figure: nothing matched; a figure number in both matches."""
    from commaware.report.site import _match_figures_by_number

    views = {"a": {"id": "a", "stage": "s", "source": "Fig. 3.6, 3.5", "figures": []},
             "b": {"id": "b", "stage": "s", "source": "Lemma 3", "figures": []},
             "c": {"id": "c", "stage": "s", "source": "Fig. 3.6", "figures": [{"id": "declared"}]}}
    pages = {"s": {"figures": [{"id": "f1", "caption": "Fig. 3.6: BER"}, {"id": "f2", "caption": "Fig. 3.60: x"},
                               {"id": "f3", "caption": "Figs. 3.2-3.3"}]}}
    _match_figures_by_number(views, pages)
    assert [f["id"] for f in views["a"]["figures"]] == ["f1"]
    assert views["b"]["figures"] == [] and [f["id"] for f in views["c"]["figures"]] == ["declared"]
def test_a_claim_that_does_not_pass_needs_a_why(tmp_path):
    from commaware.report.build import check_against_registry

    bad = evaluate("ch2.fit_recovers_n_pl", 0.5)  # fails, and no why was given: named, never a silent gap
    got = {c["id"]: c for c in check_against_registry([bad])}["ch2.fit_recovers_n_pl"]
    assert got["why_missing"] and "the stage gave no explanation: measured 0.5" in got["why"]
    ok = evaluate("ch2.fit_recovers_n_pl", 0.5, why="the standard error is 0.117 on this design")
    assert {c["id"]: c for c in check_against_registry([ok])}["ch2.fit_recovers_n_pl"]["status"] == "fails"


