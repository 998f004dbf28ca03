import base64
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pytest

from commaware import io
from commaware.claims import REGISTRY, evaluate, write_stage
from commaware.report import assumption, figure, table, write_section
from commaware.report.build import build_report, gather_claims, read_benchmarks

EVIL = '<script>alert("x")</script>'


def _artifacts(tmp_path, name=EVIL):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    io.save_figure(fig, tmp_path / "results" / "f.png")
    write_stage(tmp_path / "results" / "claims" / "channel.json",
                [evaluate("ch2.lemma3_convex", True, details={"campaign": name})])
    write_section(tmp_path / "results" / "report" / "channel.json", stage="channel", order=2,
                  title=f"Channel {name}", intro=name,
                  figures=[figure("results/f.png", f"caption {name}")],
                  tables=[table(name, ["a", name], [[1.23456789, name]])],
                  assumptions=[assumption(name, 1, name)])
    (tmp_path / "benchmarks" / "channel").mkdir(parents=True)
    (tmp_path / "benchmarks" / "channel" / "fit_x.tsv").write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        "1.5\t0:00:01\t120.5\t200\t100\t100\t0\t0\t50\t0.8\n")


def test_report_is_self_contained_and_escaped(tmp_path):
    _artifacts(tmp_path)
    build_report(tmp_path / "reports" / "index.html", tmp_path / "reports" / "claims.json",
                 [tmp_path / "results" / "claims" / "channel.json"],
                 [tmp_path / "results" / "report" / "channel.json"], tmp_path / "benchmarks",
                 config={"campaign": EVIL},
                 datasets=[{"name": EVIL, "source": "s", "citation": "c", "license": "l"}], root=tmp_path)
    html = (tmp_path / "reports" / "index.html").read_text()
    assert EVIL not in html
    assert "&lt;script&gt;" in html
    # images are embedded, nothing is fetched from outside
    srcs = re.findall(r'src="([^"]+)"', html)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    base64.b64decode(srcs[0].split(",", 1)[1])
    assert "http://" not in html and "https://" not in html.replace("https://json-schema.org", "")
    assert 'id="claims-table"' in html and "ch2.lemma3_convex" in html and "holds" in html
    assert "1.5" in html  # the benchmark time
    claims = io.read_json(tmp_path / "reports" / "claims.json")
    assert [c["id"] for c in claims] == sorted(REGISTRY)  # every registered claim, exactly once
    by_id = {c["id"]: c for c in claims}
    assert by_id["ch2.lemma3_convex"]["status"] == "holds"
    others = [c for c in claims if c["id"] != "ch2.lemma3_convex"]
    assert all(c["status"] == "not computed" and "did not report" in c["why"] for c in others)
    assert "not computed" in html


def test_claims_of_stages_not_run_are_not_computed(tmp_path):
    _artifacts(tmp_path)
    build_report(tmp_path / "reports" / "index.html", tmp_path / "reports" / "claims.json",
                 [tmp_path / "results" / "claims" / "channel.json"],
                 [tmp_path / "results" / "report" / "channel.json"], tmp_path / "benchmarks",
                 config={"stages": ["channel"]}, root=tmp_path)
    claims = {c["id"]: c for c in io.read_json(tmp_path / "reports" / "claims.json")}
    assert claims["ch4.ratio_no_planning"]["status"] == "not computed"
    assert "'fixed_path' is not in this run" in claims["ch4.ratio_no_planning"]["why"]


def test_missing_figure_is_an_error(tmp_path):
    _artifacts(tmp_path, name="ok")
    (tmp_path / "results" / "f.png").unlink()
    with pytest.raises(FileNotFoundError, match="f.png"):
        build_report(tmp_path / "index.html", tmp_path / "claims.json",
                     [tmp_path / "results" / "claims" / "channel.json"],
                     [tmp_path / "results" / "report" / "channel.json"], tmp_path / "benchmarks", config={},
                     root=tmp_path)
    assert not (tmp_path / "index.html").exists()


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


def test_solver_times_table():
    from commaware.report.build import solver_times

    claims = [
        {"id": "ch5.t", "statement": "s", "unit": "s", "paper": 100.0, "status": "reproduced",
         "measured": {"time_s": 0.5, "status": "optimal", "gap": 0.0}},
        {"id": "ch6.t", "statement": "s", "unit": "s, wall", "paper": 10.0, "status": "reproduced", "measured": 2.0},
        {"id": "ch2.x", "statement": "s", "unit": "dB", "paper": None, "status": "holds", "measured": 1.0},
    ]
    rows = solver_times(claims)
    assert [r["id"] for r in rows] == ["ch5.t", "ch6.t"]
    assert rows[0]["speedup"] == 200.0 and "optimal" in rows[0]["solver"]
    assert rows[1]["speedup"] == 5.0


def test_a_claim_that_does_not_pass_needs_a_why(tmp_path):
    from commaware.report.build import check_against_registry

    bad = evaluate("ch2.fit_recovers_n_pl", 0.5)  # fails, and no why was given
    with pytest.raises(ValueError, match="ch2.fit_recovers_n_pl"):
        check_against_registry([bad])
    ok = evaluate("ch2.fit_recovers_n_pl", 0.5, why="the standard error is 0.117 on this design")
    assert {c["id"]: c for c in check_against_registry([ok])}["ch2.fit_recovers_n_pl"]["status"] == "fails"
