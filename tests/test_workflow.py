"""End-to-end runs of the Snakemake workflow on a tiny configuration in a temporary folder.

Checks the incremental-rerun contract: a no-op rerun runs nothing; changing one
campaign's data file reruns exactly that campaign's jobs and the report; changing
one config value reruns exactly the jobs that use it.
"""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import TINY_CHANNEL, copy_workflow, run_snakemake

pytestmark = pytest.mark.workflow

# the channel-only tiny config of conftest plus a second simulated campaign (sim_downtown), so a config
# change in one campaign can be shown to leave the other alone
TINY = copy.deepcopy(TINY_CHANNEL)
TINY["channel"]["simulated"]["sim_downtown"] = {
    "params": {"alpha_db": 94.0, "n_pl": 4.4, "xi2_db": 6.76, "beta_m": 22.6, "rho2_db": 0.0},
    "multipath": "rician", "k_ric": 3.9, "extent_m": [0.0, 40.0, 0.0, 40.0], "step_m": 1.0,
    "q_b": [0.0, 0.0], "fraction": 0.1, "seed": 2,
}


def _snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return run_snakemake(workdir, *args)


def _snapshot(workdir: Path) -> dict[str, int]:
    out = {}
    for top in ("results", "reports"):
        for p in (workdir / top).rglob("*"):
            if p.is_file():
                out[p.relative_to(workdir).as_posix()] = p.stat().st_mtime_ns
    return out


def _changed(before: dict[str, int], after: dict[str, int]) -> set[str]:
    return {k for k, v in after.items() if before.get(k) != v}


def _pages_apart(changed: set[str]) -> set[str]:
    """The changed files with the report's pages folder (one output, ``directory("reports/pages")``,
    rewritten as a whole with the index) counted once, as ``reports/pages``."""
    pages = {k for k in changed if k.startswith("reports/pages/")}
    assert not pages or "reports/pages/channel.html" in pages, sorted(pages)
    return (changed - pages) | ({"reports/pages"} if pages else set())


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    wd = copy_workflow(tmp_path_factory.mktemp("wf"), TINY)
    _snakemake(wd, "all")
    return wd


def test_full_run_produces_report(workdir):
    html = (workdir / "reports" / "index.html").read_text()
    assert '<table id="overview">' in html and 'href="pages/channel.html"' in html
    assert 'id="claim-ch2.' in (workdir / "reports" / "pages" / "channel.html").read_text()
    assert (workdir / "results" / "claims" / "channel.json").is_file()
    assert (workdir / "benchmarks" / "channel" / "fit_example.tsv").is_file()
    assert (workdir / "logs" / "channel" / "fit_example.log").is_file()


def test_noop_rerun_runs_nothing(workdir):
    proc = _snakemake(workdir, "-n", "all")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_changed_campaign_file_reruns_exactly_its_jobs(workdir):
    csv = workdir / "data" / "example" / "example.csv"
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("rssi_dbm")
    row = lines[1].split(",")
    row[col] = f"{float(row[col]) - 1.0:.3f}"
    lines[1] = ",".join(row)
    csv.write_text("\n".join(lines) + "\n")
    before = _snapshot(workdir)
    _snakemake(workdir, "all")
    changed = _pages_apart(_changed(before, _snapshot(workdir)))
    assert changed == {
        "results/channel/campaigns/example.csv", "results/channel/campaigns/example.yaml",
        "results/channel/fit/example.json", "results/channel/figures/fit_example.png",
        "results/channel/predict/example.npz", "results/channel/figures/map_example.png",
        "results/claims/channel.json", "results/report/channel.json",
        "results/channel/figures/quality_real.png",
        "results/channel/quality/table_example.csv",  # the campaign's own hold-out check against gstools
        "reports/index.html", "reports/claims.json", "reports/pages",
    }


def test_changed_config_value_reruns_exactly_what_uses_it(workdir):
    cfg = yaml.safe_load((workdir / "tiny.yaml").read_text())
    cfg["channel"]["simulated"]["sim_downtown"]["fraction"] = 0.12
    (workdir / "tiny.yaml").write_text(yaml.safe_dump(cfg))
    before = _snapshot(workdir)
    _snakemake(workdir, "all")
    changed = _pages_apart(_changed(before, _snapshot(workdir)))
    assert changed == {
        "results/channel/campaigns/sim_downtown.csv", "results/channel/campaigns/sim_downtown.yaml",
        "results/channel/truth/sim_downtown.npz",
        "results/channel/fit/sim_downtown.json", "results/channel/figures/fit_sim_downtown.png",
        "results/channel/predict/sim_downtown.npz", "results/channel/figures/map_sim_downtown.png",
        "results/channel/quality/sim_sim_downtown.csv",
        "results/claims/channel.json", "results/report/channel.json",
        "results/channel/figures/quality_real.png",
        "reports/index.html", "reports/claims.json", "reports/pages",
    }


def test_lint_is_clean(workdir):
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--lint", "--configfile", "tiny.yaml"],  # lint takes no target
                          cwd=workdir, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]


def test_timing_job_puts_blas_back_to_one_thread_and_refuses_after_numpy():
    """A timing job takes every core (threads: TIMING_THREADS) and Snakemake sets the BLAS thread
    variables to that count; timing_job() resets them to one thread (and the malloc settings) in a
    fresh interpreter, and refuses once numpy is loaded (too late for BLAS)."""
    import json
    import os
    import subprocess
    import sys

    import pytest

    from commaware.runlog import JOB_ENV, timing_job

    env = dict(os.environ, OPENBLAS_NUM_THREADS="2", OMP_NUM_THREADS="2", MKL_NUM_THREADS="2")
    env.pop("MALLOC_MMAP_THRESHOLD_", None)
    code = ("import os, json, sys; from commaware.runlog import timing_job; timing_job(); "
            "import numpy; print(json.dumps({k: os.environ.get(k) for k in "
            "('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS', 'MALLOC_MMAP_THRESHOLD_')}))")
    out = json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout)
    assert out == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                   "MALLOC_MMAP_THRESHOLD_": JOB_ENV["MALLOC_MMAP_THRESHOLD_"]}
    import numpy  # noqa: F401 - loaded in this process: too late for BLAS

    with pytest.raises(RuntimeError, match="before numpy"):
        timing_job()
