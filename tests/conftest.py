"""Shared fixtures: repository root and the optional real datasets."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REAL_DATA = (REPO / ".." / "shared" / "data" / "real").resolve()


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def real_data() -> Path:
    if not REAL_DATA.is_dir():
        pytest.skip(f"real datasets not present at {REAL_DATA} (they are read at run time, never copied)")
    return REAL_DATA


# ----------------------------------------------------------------------------- tiny workflow runs
# Shared by tests/test_browser.py, tests/test_faults.py and tests/test_slurm.py: a copy of the
# repository pieces in a temporary folder and a channel-only configuration with real data off.

import copy as _copy
import os as _os
import shutil as _shutil
import subprocess as _subprocess
import sys as _sys

TINY_CHANNEL = {
    "stages": ["channel"],
    "channel": {
        "simulated": {
            "sim_fig38": {
                "params": {"alpha_db": 35.21, "n_pl": 2.32, "xi2_db": 11.68, "beta_m": 1.2, "rho2_db": 9.99},
                "multipath": "lognormal", "extent_m": [-5.0, 5.0, -5.0, 5.0], "step_m": 0.25,
                "q_b": [0.0, 0.0], "fraction": 0.2, "seed": 1,
            },
        },
        "real": {"enabled": False},
        "recovery": {"seeds": 1, "n_samples": 300, "spec": {"extent_m": [-10.0, 10.0, -10.0, 10.0]}, "compare": []},
        "large_benchmark": {"sizes": [500], "csv_rows": 2000, "exact_max_m": 500, "repeats": 1},
        # the stress set and the time-vs-m study (on in config/config.yaml) are off here: the tiny runs stay
        # small, and byte-reproducible (the time-vs-m figure plots wall times)
        "stress": {"enabled": False},
        "scaling": {"enabled": False},
    },
}
WORKFLOW_PIECES = ("Snakefile", "workflow", "config", "data", "commaware", "profiles")


def copy_workflow(dst: Path, config: dict | None = None) -> Path:
    """Copy the workflow pieces of the repository into ``dst`` and write ``tiny.yaml`` there."""
    import yaml

    dst.mkdir(parents=True, exist_ok=True)
    for name in WORKFLOW_PIECES:
        src = REPO / name
        if src.is_dir():
            _shutil.copytree(src, dst / name, ignore=_shutil.ignore_patterns("__pycache__"))
        elif src.exists():
            _shutil.copy2(src, dst / name)
    (dst / "tiny.yaml").write_text(yaml.safe_dump(_copy.deepcopy(config or TINY_CHANNEL)))
    return dst


def snakemake_cmd(*args: str, cores: int = 2) -> list[str]:
    return [_sys.executable, "-m", "snakemake", "--cores", str(cores), *args, "--configfile", "tiny.yaml"]


def run_snakemake(workdir: Path, *args: str, check: bool = True, timeout: float = 900,
                  cores: int = 2) -> _subprocess.CompletedProcess:
    proc = _subprocess.run(snakemake_cmd(*args, cores=cores), cwd=workdir, capture_output=True, text=True,
                           timeout=timeout, env={**_os.environ, "MPLBACKEND": "Agg"})
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    return proc


def artifact_digests(workdir: Path, tops=("results", "reports"), exclude=()) -> dict[str, str]:
    """sha256 of every file under ``tops`` (relative path -> digest), except the ``exclude`` paths."""
    import hashlib

    out = {}
    for top in tops:
        for p in sorted((workdir / top).rglob("*")):
            rel = p.relative_to(workdir).as_posix()
            if p.is_file() and rel not in exclude:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


#: Markup planted in a campaign description; the report must show it as text, never as markup.
EVIL_DESCRIPTION = ("evil <script>window.__pwned = 1; console.error('injected')</script>"
                    "<img src=x onerror=\"window.__pwned=2\"> & \"quotes\"")


@pytest.fixture(scope="session")
def channel_run(tmp_path_factory) -> Path:
    """One finished channel-only workflow run (read-only for the tests that share it); the example
    campaign's description carries :data:`EVIL_DESCRIPTION`."""
    import yaml

    wd = copy_workflow(tmp_path_factory.mktemp("channel_run"))
    meta_path = wd / "data" / "example" / "example.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["description"] = EVIL_DESCRIPTION
    meta_path.write_text(yaml.safe_dump(meta, allow_unicode=True))
    run_snakemake(wd, "all")
    return wd


# ----------------------------------------------------------------------------- the 7-POI visit on a 100 x 100 map
# Issue 11's acceptance case, shared by tests/test_site_visit_causal.py and tests/bench_site_visit.py.
POIS7 = [[44.9, 44.9], [39.2, 35.4], [44.9, 25.9], [35.4, 18.4], [27.8, 26.9], [20.3, 18.4], [12.7, 25.9]]


@pytest.fixture(scope="module")
def map100():
    """A 100 x 100 cell map (0.5 m cells) of path loss only, transmitter at the origin, in 1/W."""
    import numpy as np

    from commaware.channel import ChannelParams
    from commaware.channel.maps import ChannelMap

    x = np.arange(0.0, 49.5 + 1e-9, 0.5)
    X, Y = np.meshgrid(x, x)
    prm = ChannelParams(75.0, 4.4, 6.76, 22.6, 0.0)
    mean = prm.alpha_db - 10 * prm.n_pl * np.log10(np.maximum(np.hypot(X, Y), 0.5))
    m = ChannelMap.from_db(x, x, mean, np.full_like(mean, 4.0), (0.0, 0.0), prm, unit="1/W")
    assert m.shape == (100, 100)
    return m


# ----------------------------------------------------------------------------- the example campaign's map for plans
EXAMPLE_CSV = REPO / "data" / "example" / "example.csv"
EXAMPLE_YAML = REPO / "data" / "example" / "example.yaml"
#: One plan of each task on the example campaign's ap1 map (the task's own keys; ``task`` and ``tx`` added by the test).
EXAMPLE_TASK_SPECS = {
    "relay": {"rx": {"campaign": "example", "tx_id": "ap2"}, "n_routers": 1},
    "drive": {"path_m": [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]], "q_bits_per_hz": 500.0, "t_tot_s": 120.0},
    "visit": {"start_m": [38.0, 28.0], "pois_m": [[30.0, 20.0], [20.0, 25.0], [10.0, 28.0]], "q_bits_per_hz": 50.0,
              "t_tot_s": 200.0},
    "collect": {"layout": {"kind": "uniform", "m_sensors": 20, "seed": 1}},
}


def example_plan_inputs(tmp: Path, csv: bool = False):
    """The example campaign fitted and predicted (prob_plsh) into ``tmp``, as ``run_plan`` reads it.

    Returns (fit json path, map npz path, ``inputs`` of run_plan: campaign -> files; with ``csv`` the readings
    table too)."""
    from commaware.channel.pipeline import fit_campaign, predict_campaign

    fit, npz = tmp / "fit.json", tmp / "map.npz"
    fit_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, None, "example")
    predict_campaign(EXAMPLE_CSV, EXAMPLE_YAML, fit, npz, None, "example", ["prob_plsh"], None, 20)
    files = {"fit": str(fit), "npz": str(npz), "meta": str(EXAMPLE_YAML), "truth": None}
    if csv:
        files["csv"] = str(EXAMPLE_CSV)
    return fit, npz, {"example": files}

