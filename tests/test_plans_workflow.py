"""Plans stage in real Snakemake runs on a tiny configuration: outputs and the incremental-rerun contract.

One full run (channel + plans), then dry-run job lists after each edit (the edit is undone after):
a campaign's CSV reruns exactly its ingest -> fit -> predict -> the plans that use it -> summary/report,
and no plan of another campaign; one plan's config reruns exactly that plan and the report; a
chapter's library code reruns the plans (the plans step's import closure holds every chapter's planner)
and nothing upstream.
"""

from __future__ import annotations

import copy
import json
import os
import re
from pathlib import Path

import pytest
import yaml

from conftest import TINY_CHANNEL, copy_workflow, run_snakemake

pytestmark = pytest.mark.workflow

TINY = copy.deepcopy(TINY_CHANNEL)
TINY["stages"] = ["channel", "plans"]
TINY["channel"]["simulated"]["sim_downtown"] = {
    "params": {"alpha_db": 94.0, "n_pl": 4.4, "xi2_db": 6.76, "beta_m": 22.6, "rho2_db": 0.0},
    "multipath": "rician", "k_ric": 3.9, "extent_m": [0.0, 40.0, 0.0, 40.0], "step_m": 1.0,
    "q_b": [0.0, 0.0], "fraction": 0.1, "seed": 2,
}
# the default plans (config/config.yaml), made tiny; the real-data plans are skipped (real data off)
TINY["plans"] = {"plans": {
    "example_visit": {"pois_m": [[30.0, 20.0], [20.0, 25.0]], "t_tot_s": 200.0},
    "example_collect": {"layout": {"kind": "uniform", "m_sensors": 10, "seed": 1}},
    "sim_downtown_drive": {"path_m": [[5.0, 30.0], [30.0, 30.0], [30.0, 5.0]], "t_tot_s": 100.0},
}}
EXAMPLE_PLANS = {"example_relay", "example_drive", "example_visit", "example_visit_20", "example_collect"}
# the drive and visit plans on the measured example campaign get a figure of their check against held-out readings
ROUTE_CHECKED = {("plans_validation_figure", f"plan={p}") for p in ("example_drive", "example_visit", "example_visit_20")}


def _jobs(proc) -> set[tuple[str, str]]:
    """(rule, wildcards) of every job a dry run would execute (the target rule 'all' left out)."""
    text = proc.stdout + proc.stderr
    jobs = set()
    for m in re.finditer(r"^(?:local)?rule (\w+):\n((?:[ \t]+.*\n?)*)", text, flags=re.M):
        wc = re.search(r"^\s+wildcards: (.*)$", m.group(2), flags=re.M)
        if m.group(1) != "all":
            jobs.add((m.group(1), wc.group(1).strip() if wc else ""))
    return jobs


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    wd = copy_workflow(tmp_path_factory.mktemp("plans_wf"), TINY)
    run_snakemake(wd, "all")
    return wd


class _Edit:
    """Change a file, then restore its content and modification time."""

    def __init__(self, path: Path, new_text: str):
        self.path, self.new = path, new_text

    def __enter__(self):
        self.old = self.path.read_text()
        self.stat = self.path.stat()
        self.path.write_text(self.new)
        return self

    def __exit__(self, *exc):
        self.path.write_text(self.old)
        os.utime(self.path, ns=(self.stat.st_atime_ns, self.stat.st_mtime_ns))


def test_every_default_plan_runs(workdir):
    for plan in sorted(EXAMPLE_PLANS | {"sim_downtown_drive"}):
        doc = json.loads((workdir / "results" / "plans" / plan / "plan.json").read_text())
        assert doc["plan"] == plan and doc["status"] in ("optimal", "window optimum", "converged", "feasible")
        assert (workdir / "results" / "plans" / plan / "plan.csv").stat().st_size > 0
        assert (workdir / "results" / "plans" / plan / "plan.png").stat().st_size > 0
        assert (workdir / "benchmarks" / "plans" / f"run_{plan}.tsv").is_file()
    drive = json.loads((workdir / "results" / "plans" / "sim_downtown_drive" / "plan.json").read_text())
    assert set(drive["realised_on_true_field"]) == {"plan", "no planning (4.3)", "separate optimization (4.3)"}
    assert drive["validated_on_measurements"] is None  # simulated: checked on its true field
    for plan in sorted(EXAMPLE_PLANS):  # measured: checked against held-out readings
        doc = json.loads((workdir / "results" / "plans" / plan / "plan.json").read_text())
        v = doc["validated_on_measurements"]
        assert v["folds"] == v["folds_checked"] == 5 and v["positions"] == v["positions_near"] + v["left_out"] >= 1, plan
        assert v["heldout_count"] == len(v["points"]) and len(v["per_fold"]) == 5, plan
        assert (workdir / "results" / "plans" / plan / "validation.png").is_file() == (
            ("plans_validation_figure", f"plan={plan}") in ROUTE_CHECKED)
    assert not (workdir / "results" / "plans" / "danis_relay").exists()  # real data off: skipped, no error
    section = json.loads((workdir / "results" / "report" / "plans.json").read_text())
    assert section["title"] == "Plans on measured maps" and len(section["figures"]) == 6 + 3
    assert [r[0] for r in section["tables"][-1]["rows"]] == sorted(EXAMPLE_PLANS)
    assert "danis_relay" in section["intro"] and "Plans on measured maps" in (workdir / "reports" / "index.html").read_text()


def test_noop_rerun_runs_nothing(workdir):
    proc = run_snakemake(workdir, "-n", "all")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_campaign_csv_edit_reruns_its_chain_and_its_plans_only(workdir):
    csv = workdir / "data" / "example" / "example.csv"
    lines = csv.read_text().splitlines()
    col = lines[0].split(",").index("rssi_dbm")
    row = lines[1].split(",")
    row[col] = f"{float(row[col]) - 1.0:.3f}"
    with _Edit(csv, "\n".join([lines[0], ",".join(row), *lines[2:]]) + "\n"):
        jobs = _jobs(run_snakemake(workdir, "-n", "all"))
    expected = {("channel_ingest_table", "campaign=example"), ("channel_fit", "campaign=example"),
                ("channel_predict", "campaign=example"), ("channel_quality_table", "campaign=example"),
                ("channel_summary", ""), ("plans_summary", ""),
                ("report", "")} | {("plans_run", f"plan={p}") for p in EXAMPLE_PLANS} | ROUTE_CHECKED
    assert jobs == expected


def test_one_plan_config_edit_reruns_that_plan_and_the_report(workdir):
    cfg_path = workdir / "tiny.yaml"
    cfg = yaml.safe_load(cfg_path.read_text())
    cfg["plans"]["plans"]["example_drive"] = {"t_tot_s": 110.0}
    with _Edit(cfg_path, yaml.safe_dump(cfg)):
        jobs = _jobs(run_snakemake(workdir, "-n", "all"))
    assert jobs == {("plans_run", "plan=example_drive"), ("plans_validation_figure", "plan=example_drive"),
                    ("plans_summary", ""), ("report", "")}


def _all_plans() -> set[tuple[str, str]]:
    """Every plan's job and what follows it (the validation figures, the summary, the report)."""
    return {("plans_run", f"plan={p}") for p in EXAMPLE_PLANS | {"sim_downtown_drive"}} | ROUTE_CHECKED | {("plans_summary", ""), ("report", "")}


def test_chapter_code_edit_reruns_the_plans_not_the_channel(workdir):
    """A chapter's plan module is in the import closure of the plans step (commaware.plans.pipeline dispatches
    to every task), not of the channel rules: an edit reruns the plans and nothing upstream."""
    code = workdir / "commaware" / "fixed_path" / "plan.py"
    with _Edit(code, code.read_text() + "\n# an edit\n"):
        jobs = _jobs(run_snakemake(workdir, "-n", "all"))
    assert jobs == _all_plans()


def test_shared_solver_module_edit_reruns_the_plans_that_import_it(workdir):
    """commaware/highs.py is imported by router and site_visit (their LPs), so it is in the plans step's
    closure and in no channel rule's: an edit reruns the plans, not the channel."""
    code = workdir / "commaware" / "highs.py"
    with _Edit(code, code.read_text() + "\n# an edit\n"):
        jobs = _jobs(run_snakemake(workdir, "-n", "all"))
    assert jobs == _all_plans()
