import base64
import json
import re
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pytest

import commaware.claims as claims_mod
import commaware.report.build as build_mod
from commaware import io
from commaware.claims import Amendment, Claim, decide, evaluate, write_stage
from commaware.report import assumption, figure, table, write_section
from commaware.report import present
from commaware.report.build import build_report, check_against_registry, gather_claims, read_benchmarks, solver_times
from commaware.report.provenance import (artifact_provenance, config_paths, describe_rules, resolve_config_keys,
                                         script_functions)
from commaware.report.site import MAX_ROWS, check_no_issue_numbers

EVIL = '<script>alert("x")</script>'
FAILING = "ch2.lemma3_convex"
AMENDED = "ch3.scope_claim"
CALIBRATES = "ch2.calibrated_xi"
#: A small synthetic registry (one or two claims a chapter): the report's tests do not depend on the real
#: registry's text or size.
SYNTHETIC = [
    Claim(id=FAILING, source="Lemma 3", statement="The fit's objective is convex.", rule="measured"),
    Claim(id="ch2.fit_recovers_n_pl", source="2.2", statement="The fit recovers n_PL.", rule="measured <= 0.1"),
    Claim(id=CALIBRATES, source="2.4", statement="The shadowing power is 3 dB.", rule="abs(measured - paper) <= 0.5",
          kind="number", paper=3.0, unit="dB", role="calibrates"),
    Claim(id=AMENDED, source="Fig. 3.6", statement="At least 90 % of the links connect.", rule="measured >= 0.9",
          kind="number", paper=0.9, design={"scope": "all"},
          amendments=(Amendment(what="Scope narrowed to the long links", why="short links never disconnect",
                                commit="abc1234", change={"scope": "long"}),)),
    Claim(id="ch4.ratio_no_planning", source="Table 4.1", statement="Planning halves the energy.",
          rule="abs(measured - paper) <= 0.1", kind="number", paper=0.5),
    Claim(id="ch5.solve_time", source="Table 5.1", statement="The MILP solves in 120 s.", rule="measured <= paper",
          kind="number", paper=120.0, unit="s"),
    Claim(id="ch6.uniform_ratio", source="Fig. 6.3", statement="The ratio is 1.2.", rule="abs(measured - paper) <= 0.1",
          kind="number", paper=1.2),
]


@pytest.fixture(autouse=True)
def registry(monkeypatch):
    """The synthetic registry, in place of the real one, for the claims module and the report builder."""
    reg = {c.id: c for c in SYNTHETIC}
    monkeypatch.setattr(claims_mod, "REGISTRY", reg)
    monkeypatch.setattr(build_mod, "REGISTRY", reg)
    return reg


def _amended_result(long_share=0.95):
    """ch3.scope_claim decided both ways: 0.8 of all links connect (not reproduced as registered), ``long_share``
    of the long ones (as amended)."""
    share = {"all": 0.8, "long": long_share}
    return decide(AMENDED, lambda ch: evaluate(AMENDED, share[ch["scope"]], spread={"ci95": [share[ch["scope"]] - 0.05,
                                                                                            share[ch["scope"]] + 0.02]},
                                              n_draws=20, rule=ch["rule"],
                                              why=f"{share[ch['scope']]} of the links connect"))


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
                 sorted((tmp_path / "results" / "claims").glob("*.json")),
                 [tmp_path / "results" / "report" / "channel.json"], tmp_path / "benchmarks",
                 config=config if config is not None else {"campaign": EVIL}, root=tmp_path, **kw)
    return tmp_path / "reports"


def _pages(reports):
    return {p.relative_to(reports).as_posix(): p.read_text(encoding="utf-8")
            for p in [reports / "index.html", *sorted((reports / "pages").glob("*.html"))]}


def test_report_is_self_contained_and_escaped(tmp_path, registry):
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
    assert [c["id"] for c in claims] == sorted(registry)  # every registered claim, exactly once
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
    assert re.search(r"0 of \d+ pass as registered \(0 as amended\); .*\(ch2\.lemma3_convex\) fails: the Hessian "
                     r"has a negative eigenvalue", index)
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
    """A timing claim with the dissertation's formulation solved here, beside ours and the dissertation's."""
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
    assert present.chapter_summary(claims) == ("12 of 13 pass as registered (12 as amended; 11 hold, 1 reproduced); "
                                              "Remark 6 (ch3.r6) fails: Lemma 8's threshold does not follow from "
                                              "(3.43).")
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
    from commaware.report.site import match_figures_by_number

    views = {"a": {"id": "a", "stage": "s", "source": "Fig. 3.6, 3.5", "figures": []},
             "b": {"id": "b", "stage": "s", "source": "Lemma 3", "figures": []},
             "c": {"id": "c", "stage": "s", "source": "Fig. 3.6", "figures": [{"id": "declared"}]}}
    pages = {"s": {"figures": [{"id": "f1", "caption": "Fig. 3.6: BER"}, {"id": "f2", "caption": "Fig. 3.60: x"},
                               {"id": "f3", "caption": "Figs. 3.2-3.3"}]}}
    match_figures_by_number(views, pages)
    assert [f["id"] for f in views["a"]["figures"]] == ["f1"]
    assert views["b"]["figures"] == [] and [f["id"] for f in views["c"]["figures"]] == ["declared"]
def test_a_claim_that_does_not_pass_needs_a_why(tmp_path):
    from commaware.report.build import check_against_registry

    bad = evaluate("ch2.fit_recovers_n_pl", 0.5)  # fails, and no why was given: named, never a silent gap
    got = {c["id"]: c for c in check_against_registry([bad])}["ch2.fit_recovers_n_pl"]
    assert got["why_missing"] and "the stage gave no explanation: measured 0.5" in got["why"]
    ok = evaluate("ch2.fit_recovers_n_pl", 0.5, why="the standard error is 0.117 on this design")
    assert {c["id"]: c for c in check_against_registry([ok])}["ch2.fit_recovers_n_pl"]["status"] == "fails"




def _verdict_run(tmp_path, long_share=0.95):
    """The channel artifacts (FAILING holds), a calibrated number, and the amended claim of Ch. 3 (not reproduced
    as registered, ``long_share`` of the long links as amended)."""
    _artifacts(tmp_path, name="ok")
    write_stage(tmp_path / "results" / "claims" / "router.json", [_amended_result(long_share)])
    stage = tmp_path / "results" / "claims" / "channel.json"
    write_stage(stage, io.read_json(stage) + [evaluate(CALIBRATES, 3.2, n_draws=10)])
    return _build(tmp_path)


def test_index_counts_registered_verdicts_with_the_amended_count_beside(tmp_path):
    reports = _verdict_run(tmp_path)
    index = (reports / "index.html").read_text()
    # 7 claims, 1 calibrated apart: FAILING holds both ways, AMENDED passes only as amended
    headline = re.search(r'<p class="verdict" id="headline">(.*?)</p>', index, flags=re.S).group(1)
    assert headline.startswith("1 of 6 claims pass as registered (2 as amended); 1 calibrated, not counted as "
                               "reproductions; amendments change the verdict of 1; ")
    router = re.search(r'<tr data-stage="router">(.*?)</tr>', index, flags=re.S).group(1)
    assert 'data-status="not reproduced" data-count="1"' in router and 'data-amended-pass="1"' in router
    assert "0 of 1 pass as registered (1 as amended)" in router
    assert "(not reproduced as amended)" not in router and "not reproduced (reproduced as amended)" in router
    assert f'<a class="claim-link" href="pages/router.html#claim-{AMENDED}">' in index.split('id="amended"')[1]
    # claims.json: the registered verdict is the status, the amended one beside it, every entry has both
    claims = {c["id"]: c for c in io.read_json(reports / "claims.json")}
    assert all({"verdict_registered", "verdict_amended", "amendments"} <= set(c) for c in claims.values())
    assert (claims[AMENDED]["status"], claims[AMENDED]["verdict_registered"], claims[AMENDED]["verdict_amended"]) \
        == ("not reproduced", "not reproduced", "reproduced")
    assert claims[FAILING]["verdict_amended"] == "holds" and claims[FAILING]["amendments"] == []


def test_card_of_an_amended_claim_shows_both_verdicts_and_the_amendments(tmp_path):
    page = (_verdict_run(tmp_path) / "pages" / "router.html").read_text()
    card = re.search(rf'<article class="claim st-not-reproduced" id="claim-{re.escape(AMENDED)}">(.*?)</article>',
                     page, flags=re.S).group(1)
    assert 'data-registered="not reproduced" data-amended="reproduced"' in card
    assert "<th>as registered</th><th>as amended</th>" in card
    ours = re.search(r"<tr><th>ours</th><td>(.*?)</td><td>(.*?)</td></tr>", card).groups()
    assert ours[0].startswith("0.8 ") and "95 % CI [0.75, 0.82]" in ours[0]
    assert ours[1].startswith("0.95 ") and "95 % CI [0.9, 0.97]" in ours[1]
    verdicts = re.search(r"<tr><th>verdict</th><td>(.*?)</td><td>(.*?)</td></tr>", card).groups()
    assert "st-not-reproduced" in verdicts[0] and "st-reproduced" in verdicts[1]
    item = re.search(r'<ol class="amendments">\s*<li>(.*?)</li>', card, flags=re.S).group(1)
    assert item.startswith("Scope narrowed to the long links — short links never disconnect — commit "
                           "<code>abc1234</code> — ") and "(toward passing)" in item
    assert re.search(r'<p class="differ">Registered not reproduced, amended reproduced: .*abc1234', card)
    assert "<b>Why (as registered):</b> 0.8 of the links connect" in card
    assert "<b>Why (as amended):</b> 0.95 of the links connect" in card
    # a claim without amendments: one column, one verdict
    other = re.search(rf'id="claim-{re.escape(FAILING)}">(.*?)</article>',
                      (tmp_path / "reports" / "pages" / "channel.html").read_text(), flags=re.S).group(1)
    assert "as amended" not in other and "no amendment" in other and "amendments" not in other


def test_an_amendment_that_does_not_move_the_verdict(tmp_path):
    reports = _verdict_run(tmp_path, long_share=0.85)  # not reproduced either way
    card = re.search(rf'id="claim-{re.escape(AMENDED)}">(.*?)</article>', (reports / "pages" / "router.html")
                     .read_text(), flags=re.S).group(1)
    assert 'data-registered="not reproduced" data-amended="not reproduced"' in card
    assert "(no change)" in card and 'class="differ"' not in card
    assert "1 of 6 claims pass as registered (1 as amended)" in (reports / "index.html").read_text()


def test_calibrated_claims_are_apart_and_never_counted_as_reproductions(tmp_path):
    reports = _verdict_run(tmp_path)
    claims = {c["id"]: c for c in io.read_json(reports / "claims.json")}
    assert claims[CALIBRATES]["status"] == "calibrated" and not claims[CALIBRATES].get("why")
    index = (reports / "index.html").read_text()
    channel = re.search(r'<tr data-stage="channel">(.*?)</tr>', index, flags=re.S).group(1)
    assert 'data-status="calibrated" data-count="1"' in channel
    assert 'data-status="reproduced" data-count="0"' in channel and 'data-amended-pass="1"' in channel
    # FAILING holds; the calibrated number is left out of "N of M"; the third claim was not computed
    assert "1 of 2 pass as registered (1 as amended; 1 holds); 1 calibrated, not counted as reproductions; " \
           "1 not computed" in channel
    assert f'href="pages/channel.html#claim-{CALIBRATES}"' in index.split('id="calibrated"')[1]
    assert CALIBRATES not in index.split('id="not-passing"')[1].split("</ul>")[0]
    page = (reports / "pages" / "channel.html").read_text()
    assert f'<article class="claim st-calibrated" id="claim-{CALIBRATES}">' in page
    counts = present.pass_counts(claims.values())
    assert (counts["n"], counts["registered"], counts["calibrated"]) == (6, 1, 1)
    assert "calibrated" in present.STATUS_ORDER and "calibrated" not in present.NOT_PASSING


def test_entries_without_the_verdict_fields_are_registered_only():
    """An older stage file (no verdict fields), and the claims completed as not computed."""
    old = {k: v for k, v in evaluate(FAILING, False, why="not convex").items()}
    assert "verdict_registered" not in old
    out = {c["id"]: c for c in check_against_registry([old])}
    assert (out[FAILING]["verdict_registered"], out[FAILING]["verdict_amended"], out[FAILING]["amendments"]) \
        == ("fails", "fails", [])
    assert out[FAILING]["why_verdicts_differ"] is None and out[FAILING]["design"] == {"rule": "measured"}
    nc = out["ch4.ratio_no_planning"]
    assert (nc["status"], nc["verdict_amended"], nc["amendments"]) == ("not computed", "not computed", [])
    # a claim not computed still discloses its registered amendments, decided neither way
    am = out[AMENDED]
    assert am["verdict_registered"] == am["verdict_amended"] == "not computed"
    assert [(a["commit"], a["moved"]) for a in am["amendments"]] == [("abc1234", "no change")]
    with pytest.raises(ValueError, match="not its registered verdict"):
        check_against_registry([{**old, "verdict_registered": "holds"}])


def test_gathered_old_stage_file(tmp_path):
    path = tmp_path / "channel.json"
    io.write_json(path, [evaluate(FAILING, True)])  # written without write_stage: no verdict fields
    (c,) = gather_claims([path])
    assert (c["verdict_registered"], c["verdict_amended"], c["amendments"], c["amended"]) == ("holds", "holds", [], None)


def test_pages_never_name_issue_numbers(tmp_path, registry, monkeypatch):
    check_no_issue_numbers("x.html", "<p>the tissue 14 and the issues list</p>")  # no number: allowed
    for text in ("changed in issue 14", "Issue 12, point 3", "see issues #3", "the foundation issue"):
        with pytest.raises(ValueError, match="x.html"):
            check_no_issue_numbers("x.html", f"<p>{text}</p>")
    # a registry statement naming an issue stops the build, naming the claim and the page
    monkeypatch.setitem(registry, FAILING, Claim(id=FAILING, source="Lemma 3", rule="measured",
                                                 statement="The objective is convex (changed in issue 14)."))
    _artifacts(tmp_path, name="ok")
    with pytest.raises(ValueError, match=r"pages/channel\.html .*issue 14.*ch2\.lemma3_convex \(statement\)"):
        _build(tmp_path)
    assert not (tmp_path / "reports" / "index.html").exists()
    # a section's text too (no claim to name)
    monkeypatch.setitem(registry, FAILING, SYNTHETIC[0])
    _artifacts(tmp_path, name="ok")
    sec = tmp_path / "results" / "report" / "channel.json"
    io.write_json(sec, {**io.read_json(sec), "intro": "As the foundation issue asked."})
    with pytest.raises(ValueError, match=r"pages/channel\.html .*foundation issue.*not from a claim"):
        _build(tmp_path)
