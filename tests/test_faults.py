"""Faults: interrupted runs, failing jobs and run-to-run determinism of the workflow artifacts.

All on the tiny channel-only configuration (``conftest.TINY_CHANNEL``) in temporary copies of
the repository:

(a) SIGINT / SIGTERM to the snakemake process while a job runs, then a plain rerun: the
    artifacts are identical to those of an uninterrupted run;
(b) a malformed campaign CSV: the ingestion job fails with a message naming the file, row and
    column, and none of its outputs exist (nor anything downstream of it);
(c) two clean runs give byte-identical artifacts, except the files listed in
    :data:`WALL_TIME_FILES`, which carry measured wall times: those are compared with the
    timing fields masked, and must agree on everything else.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest

from commaware.channel.table import CampaignError
from commaware.report.present import is_timing_column  # the report's own rule for a wall-time column
from conftest import artifact_digests, copy_workflow, run_snakemake, snakemake_cmd

pytestmark = pytest.mark.workflow

#: Artifacts that carry measured wall times (and why); everything else must be byte-identical.
WALL_TIME_FILES = {
    "reports/index.html": "names the run's folder (the absent real-data folder <workdir>/../shared)",
    "reports/pages/channel.html": "the section tables repeat predict_s / fit_s, and the provenance panels show "
                                  "the content hashes of inputs that carry wall times (the section)",
    "reports/pages/performance.html": "tabulates each job's benchmark wall time and memory and says when the "
                                      "report was generated",
    "reports/pages/provenance.json": "content hashes of inputs that carry wall times",
    "reports/pages/tables/channel/table-3.csv": "column predict_s of the simulated-campaign quality table",
    "reports/pages/tables/channel/table-4.csv": "per user campaign: median times and speed ratios of the "
                                                "declared method against gstools",
    "results/channel/quality/table_example.csv": "columns fit_s / predict_s / total_s of each hold-out fold",
    "results/channel/quality/sim_sim_downtown.csv": "column predict_s: wall time of each prediction",
    "results/channel/quality/sim_sim_fig38.csv": "column predict_s: wall time of each prediction",
    "results/report/channel.json": "the quality tables carry predict_s / fit_s",
}



def _mask_json(obj):
    if isinstance(obj, dict):
        cols = obj.get("columns")
        if isinstance(cols, list) and isinstance(obj.get("rows"), list):  # a report table
            idx = [i for i, c in enumerate(cols) if isinstance(c, str) and is_timing_column(c)]
            obj = dict(obj, rows=[[None if i in idx else v for i, v in enumerate(r)] for r in obj["rows"]])
        return {k: (None if is_timing_column(str(k)) else _mask_json(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_mask_json(v) for v in obj]
    return obj


def _mask_html_table(m: re.Match) -> str:
    table = m.group(0)
    ths = re.findall(r"<th\b([^>]*)>(.*?)</th>", table, flags=re.S)
    heads = [re.sub(r"<[^>]+>", "", h).strip() for _, h in ths]
    idx = {i for i, (attrs, h) in enumerate(zip([a for a, _ in ths], heads))
           if is_timing_column(h) or "data-wall-time" in attrs}
    if not idx:
        return table

    def row(r: re.Match) -> str:
        cells = re.findall(r"<td\b[^>]*>.*?</td>", r.group(0), flags=re.S)
        return "<tr>" + "".join("<td>-</td>" if i in idx else c for i, c in enumerate(cells)) + "</tr>"

    return re.sub(r"<tr>(?:(?!</tr>).)*<td\b.*?</tr>", row, table, flags=re.S)


def _masked(path: Path, workdir: Path):
    """A wall-time file with its timing fields blanked (JSON keys / CSV columns named like ``fit_s``)
    and the run's folder (the report names the absent real-data folder ``<workdir>/../shared``)
    replaced by a placeholder."""
    text = path.read_text(encoding="utf-8").replace(str(workdir.parent), "<parent>")
    if path.name == "provenance.json":  # the report's provenance: content hashes of wall-time inputs
        text = re.sub(r'"sha256": "[0-9a-f]{12}"', '"sha256": "<hash>"', text)
    if path.suffix == ".json":
        return _mask_json(json.loads(text))
    if path.suffix == ".csv":
        rows = list(csv.reader(io.StringIO(text)))
        idx = [i for i, c in enumerate(rows[0]) if is_timing_column(c)]
        assert idx, f"{path}: listed as carrying wall times but has no timing column"
        return [rows[0]] + [[None if i in idx else v for i, v in enumerate(r)] for r in rows[1:]]
    if path.suffix == ".html":  # the Performance section and the timing columns of the section tables
        text = re.sub(r'<h2 id="performance">.*?(?=<h2 |</body>)', "", text, flags=re.S)
        text = re.sub(r"generated \d{4}-\d\d-\d\d \d\d:\d\d(:\d\d)? UTC", "generated <time>", text)
        text = re.sub(r"Total job time: [^ ]+ s", "Total job time: <s> s", text)
        text = re.sub(r'(<code class="h">|sha256 <code>)[0-9a-f]{12}</code>', r"\1<hash></code>", text)
        return re.sub(r"<table\b.*?</table>", _mask_html_table, text, flags=re.S)
    raise AssertionError(f"no masking rule for {path}")


def assert_same_artifacts(a: Path, b: Path) -> None:
    da = artifact_digests(a, exclude=WALL_TIME_FILES)
    db = artifact_digests(b, exclude=WALL_TIME_FILES)
    assert sorted(da) == sorted(db), f"different file sets: {sorted(set(da) ^ set(db))}"
    differ = sorted(k for k in da if da[k] != db[k])
    assert not differ, f"artifacts that differ byte-for-byte: {differ}"
    for rel in WALL_TIME_FILES:
        pa, pb = a / rel, b / rel
        assert pa.is_file() and pb.is_file(), f"{rel} missing"
        assert _masked(pa, a) == _masked(pb, b), f"{rel} differs beyond its wall-time fields"


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    wd = copy_workflow(tmp_path_factory.mktemp("ref"))
    run_snakemake(wd, "all")
    return wd


def test_two_clean_runs_are_identical(reference, tmp_path):
    wd = copy_workflow(tmp_path / "again")
    run_snakemake(wd, "all")
    assert_same_artifacts(reference, wd)
    # the exemption list is not stale: every listed file exists and really carries timings
    for rel in WALL_TIME_FILES:
        assert (wd / rel).is_file(), f"{rel} listed in WALL_TIME_FILES but not produced"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_then_rerun_matches(reference, tmp_path, sig):
    wd = copy_workflow(tmp_path / "interrupted")
    log = open(tmp_path / "interrupted.log", "wb")
    # SIGINT back to its default in the child: a test runner started in the background (`cmd &` in a
    # non-interactive shell) ignores SIGINT, its children inherit that, and Python then installs no
    # KeyboardInterrupt handler, so the interrupt would never reach Snakemake
    proc = subprocess.Popen(snakemake_cmd("all"), cwd=wd, stdout=log, stderr=subprocess.STDOUT,
                            env={**os.environ, "MPLBACKEND": "Agg"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # interrupt while a fit job of the first campaign runs (its log exists, its output not yet)
    started = wd / "logs" / "channel" / "fit_sim_fig38.log"
    deadline = time.monotonic() + 300
    while not started.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    time.sleep(0.5)
    proc.send_signal(sig)
    try:
        rc = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        log.close()
    assert rc != 0, "snakemake reported success although it was interrupted"
    assert not (wd / "reports" / "index.html").exists(), "the interrupted run still produced the report"
    run_snakemake(wd, "all")  # a plain rerun picks up where it stopped (incomplete jobs rerun)
    assert_same_artifacts(reference, wd)


def test_failing_job_leaves_no_partial_output(tmp_path):
    wd = copy_workflow(tmp_path / "bad")
    csv_path = wd / "data" / "example" / "example.csv"
    lines = csv_path.read_text().splitlines()
    col = lines[0].split(",").index("rssi_dbm")
    row = lines[4].split(",")
    row[col] = "strong"
    lines[4] = ",".join(row)  # row 5 of the file (header = row 1)
    csv_path.write_text("\n".join(lines) + "\n")
    proc = run_snakemake(wd, "all", "--keep-going", check=False)
    assert proc.returncode != 0
    log = (wd / "logs" / "channel" / "ingest_example.log").read_text()
    expected = "data/example/example.csv: row 5, column 'rssi_dbm': 'strong' is not a number"
    assert expected in log, log[-3000:]
    assert expected in proc.stdout + proc.stderr, "the failure message is not shown on the console"
    # the error the job ends with is the validation error itself, not an internal exception
    error_class = f"{CampaignError.__module__}.{CampaignError.__qualname__}"
    assert log.strip().splitlines()[-1] == f"{error_class}: {expected}", log[-1500:]
    for out in ("results/channel/campaigns/example.csv", "results/channel/campaigns/example.yaml",
                "results/channel/fit/example.json", "results/channel/predict/example.npz",
                "reports/index.html"):
        assert not (wd / out).exists(), f"{out} exists after the failed ingestion"
    # no temporary leftovers of atomic writes next to the outputs
    leftovers = [p.name for p in (wd / "results" / "channel" / "campaigns").iterdir()
                 if p.name.startswith("example") or p.name.startswith(".")]
    assert leftovers == [], leftovers
    # the other campaigns went through (--keep-going): the failure is confined to its job
    assert (wd / "results" / "channel" / "fit" / "sim_fig38.json").is_file()
