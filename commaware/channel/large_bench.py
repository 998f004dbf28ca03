"""Benchmark of large campaigns: fit + map time, peak memory and accuracy against m; CSV ingestion.

``python -m commaware.channel.large_bench [--sizes 500 2000 20000 200000] [--csv-rows 1000000]
[--exact-max-m 2000] [--repeats 3] [--csv out.csv]`` prints the table (and writes it as CSV).

For every size m:

- a simulated campaign (model (2.1), parameters :data:`BENCH_PARAMS`): the field is drawn exactly
  on a 0.125 m lattice over 100 m x 100 m (:func:`commaware.channel.simulate.simulate_channel`,
  circulant embedding: exact on the lattice, ~641,000 cells, so that 200,000 samples are an
  exact joint draw; :func:`simulate_at_points` would need a 200,000² Cholesky factor); the m
  training samples are random lattice cells, the 100 x 100 map grid is the lattice cells at
  0.5, 1.5, ..., 99.5 m (never a training sample), whose simulated CNR is the held-out truth;
- in a fresh subprocess with one BLAS thread, ``repeats`` times: the fit
  (:func:`commaware.channel.fit_fast`) and the map of the 100 x 100 grid by "prob_plsh"
  (mean (2.2) and variance (2.3) of Lemma 2): the exact :class:`ChannelPredictor` (sharing the
  fit's factor, :func:`fit_predict_fast`) when m <= :data:`commaware.channel.local_predict.EXACT_MAX_M`,
  else :class:`commaware.channel.local_predict.LocalPredictor`; the minimum over the repeats of
  fit_s, map_s and of their sum total_s, and the process's peak resident memory
  (``resource.getrusage(RUSAGE_SELF).ru_maxrss``: interpreter, libraries and data included)
  read right after the timed repeats;
- RMSE and 95 % coverage of the map on the held-out truth (:func:`.metrics.interval_metrics`);
  where m <= ``exact_max_m`` (the exact predictor fits in memory and time) both the exact and
  the local predictor at the same fitted parameters, with the mean absolute difference of their
  means (dB) and of their σ (dB), the RMSE/coverage of each and the time of each map alone
  (exact_map_s, local_map_s: from the samples and the fitted parameters, minimum of the repeats).

Ingestion (``csv_rows`` > 0): a campaign CSV of that many rows (two transmitters, ~5 % repeated
positions of a stationary robot, ~2 % readings at the censor floor) written in a temporary
folder, then, in a fresh subprocess, :func:`commaware.channel.table.read_campaign` — reading and
every validation of a user table, as the ``channel_ingest_table`` step does before it writes the
canonical table — timed (minimum of the repeats; ``write_s``: the canonical write that step also
does, one run).

Targets (:data:`TARGETS_S`, issue 14, one core): fit + map <= 0.2 s at m = 500, 1 s at 2,000,
5 s at 20,000, 60 s at 200,000, peak memory <= :data:`PEAK_MB_TARGET`; ingestion of 1,000,000
rows <= :data:`INGEST_TARGET_S`.  ``meets_target`` is empty for a size without a target.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from .types import ChannelParams

__all__ = [
    "BENCH_PARAMS",
    "DEFAULT_SIZES",
    "TARGETS_S",
    "PEAK_MB_TARGET",
    "INGEST_TARGET_S",
    "COLUMNS",
    "simulate_large_campaign",
    "write_large_csv",
    "run_benchmark",
    "format_table",
    "write_benchmark",
    "main",
]

#: the simulated channel of the benchmark (model (2.1); an indoor-like path loss, beta = 5 m).
BENCH_PARAMS = ChannelParams(alpha_db=35.0, n_pl=2.3, xi2_db=9.0, beta_m=5.0, rho2_db=4.0)
BENCH_Q_B = (-10.0, -10.0)
#: workspace side (m), lattice step of the simulated field (m), map grid cells per side.
SIDE_M = 100.0
LATTICE_STEP_M = 0.125
GRID_CELLS = 100
DEFAULT_SIZES = (500, 2000, 20000, 200000)
DEFAULT_CSV_ROWS = 1_000_000
DEFAULT_EXACT_MAX_M = 2000
DEFAULT_REPEATS = 3
#: fit + map time targets of issue 14 (one core), s.
TARGETS_S = {500: 0.2, 2000: 1.0, 20000: 5.0, 200000: 60.0}
PEAK_MB_TARGET = 4096.0
#: ingestion target of issue 14 for DEFAULT_CSV_ROWS rows, s.
INGEST_TARGET_S = 20.0
#: the map's predictor (Lemma 2 itself: mean (2.2), variance (2.3)).
MAP_PREDICTOR = "prob_plsh"

COLUMNS = [
    "case", "m", "predictor", "fit_s", "map_s", "total_s", "peak_mb", "target_s", "meets_target",
    "rmse_db", "coverage95", "exact_map_s", "local_map_s", "rmse_exact_db", "coverage95_exact", "rmse_local_db",
    "coverage95_local", "mean_absdiff_db", "sd_absdiff_db", "write_s", "repeats",
]


def _check_int(name: str, v, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise ValueError(f"{name}: must be an integer >= {lo}, got {v!r}")
    return int(v)


def simulate_large_campaign(m: int, seed: int = 0) -> dict[str, np.ndarray]:
    """One exact draw of (2.1) on the benchmark lattice, m training cells and the map grid.

    Returns arrays "q" (m, 2), "y_db" (m,), "q_b" (2,), "grid" (GRID_CELLS², 2) and "truth_db"
    (GRID_CELLS²,) (the simulated CNR at the grid points, none of which is a training sample).
    """
    from .simulate import make_grid, simulate_channel

    lattice = make_grid(0.0, SIDE_M, 0.0, SIDE_M, LATTICE_STEP_M)
    ny, nx = lattice.shape
    every = int(round(SIDE_M / GRID_CELLS / LATTICE_STEP_M))  # 8 lattice cells per map cell
    first = every // 2
    gi = first + every * np.arange(GRID_CELLS)
    grid_idx = (gi[:, None] * nx + gi[None, :]).ravel()  # C order: y index major
    n_free = nx * ny - grid_idx.size
    m = _check_int("m", m, 3)
    if m > n_free:
        raise ValueError(f"m: at most {n_free} samples fit on the benchmark lattice, got {m}")
    rng = np.random.default_rng([int(seed), m])
    field = simulate_channel(BENCH_PARAMS, lattice, np.asarray(BENCH_Q_B), rng, multipath="lognormal")
    total = field.total_db.ravel()
    free = np.setdiff1d(np.arange(nx * ny), grid_idx, assume_unique=True)
    idx = np.sort(rng.choice(free, size=m, replace=False))
    pts = lattice.points
    return {
        "q": pts[idx], "y_db": total[idx], "q_b": np.asarray(BENCH_Q_B, dtype=float),
        "grid": pts[grid_idx], "truth_db": total[grid_idx],
    }


def write_large_csv(csv_path, meta_path, rows: int, seed: int = 0) -> None:
    """A campaign CSV of ``rows`` rows (x_m, y_m, rssi_dbm, tx_id, t_s) and its metadata YAML.

    Two transmitters; a robot log over 200 m x 200 m with ~5 % of the rows repeating the
    previous position (stationary robot: merged by ``duplicates: average``) and ~2 % readings at
    the censor floor (-100 dBm: excluded), rssi = 30 dBm - path loss (2.1) + N(0, 4²) dB.
    """
    import yaml

    rows = _check_int("rows", rows, 1)
    rng = np.random.default_rng([int(seed), rows])
    xy = np.round(rng.uniform(0.0, 200.0, size=(rows, 2)), 2)
    stay = rng.random(rows) < 0.05
    stay[0] = False
    src = np.maximum.accumulate(np.where(stay, 0, np.arange(rows)))
    xy = xy[src]
    tx = np.where(rng.random(rows) < 0.5, "a", "b")
    tx_pos = {"a": (-5.0, -5.0), "b": (205.0, 100.0)}
    txy = np.where((tx == "a")[:, None], np.array(tx_pos["a"]), np.array(tx_pos["b"]))
    d = np.maximum(np.linalg.norm(xy - txy, axis=1), 1.0)
    rssi = 30.0 - (40.0 + 23.0 * np.log10(d)) + rng.normal(0.0, 4.0, rows)
    rssi = np.where(rng.random(rows) < 0.02, -100.0, np.maximum(rssi, -99.0))
    frame = pd.DataFrame({"x_m": xy[:, 0], "y_m": xy[:, 1], "rssi_dbm": np.round(rssi, 2), "tx_id": tx,
                          "t_s": np.round(0.1 * np.arange(rows), 1)})
    frame.to_csv(csv_path, index=False, lineterminator="\n")
    meta = {"name": "large_bench", "tx": {k: list(v) for k, v in tx_pos.items()}, "tx_power_dbm": 30.0,
            "noise_dbm": -100.0, "censor_floor_dbm": -100.0, "duplicates": "average",
            "description": "synthetic 1M-row robot log (commaware.channel.large_bench)"}
    Path(meta_path).write_text(yaml.safe_dump(meta, sort_keys=True), encoding="utf-8")


# ---------------------------------------------------------------- workers (fresh subprocesses)

def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def _worker_fit_map(npz: str, repeats: int, exact_max_m: int) -> dict:
    from .fast_fit import fit_fast
    from .local_predict import EXACT_MAX_M, LocalPredictor
    from .metrics import interval_metrics
    from .predict import ChannelPredictor, fit_predict_fast
    from .types import LinkSamples

    with np.load(npz) as f:
        data = {k: f[k] for k in f.files}
    samples = LinkSamples(data["q"], data["y_db"], data["q_b"], name=f"bench_{data['q'].shape[0]}")
    grid, truth = data["grid"], data["truth_db"]
    m = samples.m
    kind = "exact" if m <= EXACT_MAX_M else "local"
    best = {"fit_s": math.inf, "map_s": math.inf, "total_s": math.inf}
    from .kernels import warm_up

    warm_up()  # no timed repeat pays the compilation of the kernels
    for _ in range(repeats):
        t0 = time.perf_counter()
        if kind == "exact":
            fit, predictor = fit_predict_fast(samples)
        else:
            fit = fit_fast(samples)
        t1 = time.perf_counter()
        if kind == "local":
            predictor = LocalPredictor.from_samples(samples, fit.params)
        pred = predictor.predict(grid, MAP_PREDICTOR)
        t2 = time.perf_counter()
        best = {"fit_s": min(best["fit_s"], t1 - t0), "map_s": min(best["map_s"], t2 - t1),
                "total_s": min(best["total_s"], t2 - t0)}
        del predictor
    out = {"m": m, "predictor": kind, **best, "peak_mb": _peak_mb()}
    met = interval_metrics(pred.mean_db, pred.var_db, truth)
    out.update(rmse_db=met["rmse_db"], coverage95=met["coverage95"])
    if m <= exact_max_m:
        times = {"exact": math.inf, "local": math.inf}
        for _ in range(repeats):
            for name, cls in (("exact", ChannelPredictor), ("local", LocalPredictor)):
                t0 = time.perf_counter()
                p = cls.from_samples(samples, fit.params).predict(grid, MAP_PREDICTOR)
                times[name] = min(times[name], time.perf_counter() - t0)
                if name == "exact":
                    ex = p
                else:
                    lo = p
        out.update(exact_map_s=times["exact"], local_map_s=times["local"])
        me, ml = interval_metrics(ex.mean_db, ex.var_db, truth), interval_metrics(lo.mean_db, lo.var_db, truth)
        out.update(
            rmse_exact_db=me["rmse_db"], coverage95_exact=me["coverage95"],
            rmse_local_db=ml["rmse_db"], coverage95_local=ml["coverage95"],
            mean_absdiff_db=float(np.mean(np.abs(lo.mean_db - ex.mean_db))),
            sd_absdiff_db=float(np.mean(np.abs(lo.std_db - ex.std_db))),
        )
    return out


def _worker_ingest(csv_path: str, meta_path: str, repeats: int) -> dict:
    from .table import read_campaign, write_campaign

    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        campaign = read_campaign(csv_path, meta_path)
        best = min(best, time.perf_counter() - t0)
    peak = _peak_mb()
    out_dir = Path(csv_path).parent
    t0 = time.perf_counter()
    write_campaign(campaign, out_dir / "canonical.csv", out_dir / "canonical.yaml")
    write_s = time.perf_counter() - t0
    return {"m": int(campaign.report["rows_read"]), "samples": int(campaign.report["samples"]),
            "total_s": best, "peak_mb": peak, "write_s": write_s}


def _run_worker(*args: str) -> dict:
    from ..runlog import job_environ

    env = job_environ(os.environ)  # one BLAS thread always; the malloc settings unless given
    cmd = [sys.executable, "-m", "commaware.channel.large_bench", "--worker", *args]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark worker {' '.join(args)} failed (exit {proc.returncode}):\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------- driver

def run_benchmark(
    sizes: Sequence[int] = DEFAULT_SIZES,
    csv_rows: int = DEFAULT_CSV_ROWS,
    exact_max_m: int = DEFAULT_EXACT_MAX_M,
    repeats: int = DEFAULT_REPEATS,
    seed: int = 0,
) -> pd.DataFrame:
    """The benchmark table (module docstring), one row per size and one "ingest_csv" row."""
    sizes = [_check_int("sizes", s, 3) for s in sizes]
    csv_rows = _check_int("csv_rows", csv_rows, 0)
    exact_max_m = _check_int("exact_max_m", exact_max_m, 0)
    repeats = _check_int("repeats", repeats, 1)
    rows = []
    with tempfile.TemporaryDirectory(prefix="commaware_large_bench_") as tmp:
        for m in sizes:
            npz = os.path.join(tmp, f"campaign_{m}.npz")
            np.savez(npz, **simulate_large_campaign(m, seed))
            r = {"case": "fit_map", **_run_worker("fit_map", npz, str(repeats), str(exact_max_m))}
            target = TARGETS_S.get(m)
            r["target_s"] = target
            r["meets_target"] = None if target is None else bool(
                r["total_s"] <= target and r["peak_mb"] <= PEAK_MB_TARGET)
            r["repeats"] = repeats
            rows.append(r)
        if csv_rows:
            csv_path, meta_path = os.path.join(tmp, "large.csv"), os.path.join(tmp, "large.yaml")
            write_large_csv(csv_path, meta_path, csv_rows, seed)
            r = {"case": "ingest_csv", "predictor": "", **_run_worker("ingest", csv_path, meta_path, str(repeats))}
            r.pop("samples", None)
            r["target_s"] = INGEST_TARGET_S if csv_rows == DEFAULT_CSV_ROWS else None
            r["meets_target"] = None if r["target_s"] is None else bool(r["total_s"] <= INGEST_TARGET_S)
            r["repeats"] = repeats
            rows.append(r)
    return pd.DataFrame(rows, columns=COLUMNS)


def format_table(frame: pd.DataFrame) -> str:
    """The benchmark table as fixed-width text (times in s, memory in MB, dB)."""
    shown = frame.copy()
    for c in shown.columns:
        if shown[c].dtype == float:
            shown[c] = shown[c].map(lambda v: "" if pd.isna(v) else f"{v:.4g}")
    shown["meets_target"] = frame["meets_target"].map(lambda v: "" if v is None or pd.isna(v) else ("yes" if v else "NO"))
    return shown.fillna("").to_string(index=False)


def write_benchmark(out_csv, sizes: Sequence[int] = DEFAULT_SIZES, csv_rows: int = DEFAULT_CSV_ROWS,
                    exact_max_m: int = DEFAULT_EXACT_MAX_M, repeats: int = DEFAULT_REPEATS, seed: int = 0) -> pd.DataFrame:
    """:func:`run_benchmark`, written atomically to ``out_csv`` (the workflow's step); logs the table."""
    import logging

    from .. import io

    frame = run_benchmark(sizes, csv_rows, exact_max_m, repeats, seed)
    logging.getLogger(__name__).info("large campaigns:\n%s", format_table(frame))
    io.write_csv(out_csv, frame)
    return frame


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--worker"]:
        kind, *rest = argv[1:]
        if kind == "fit_map":
            out = _worker_fit_map(rest[0], int(rest[1]), int(rest[2]))
        elif kind == "ingest":
            out = _worker_ingest(rest[0], rest[1], int(rest[2]))
        else:
            raise ValueError(f"--worker: unknown kind {kind!r}")
        print(json.dumps(out))
        return 0
    ap = argparse.ArgumentParser(prog="python -m commaware.channel.large_bench", description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES), help="campaign sizes m")
    ap.add_argument("--csv-rows", type=int, default=DEFAULT_CSV_ROWS, help="rows of the ingestion CSV (0: skip)")
    ap.add_argument("--exact-max-m", type=int, default=DEFAULT_EXACT_MAX_M,
                    help="largest m at which the exact predictor is also computed for the accuracy columns")
    ap.add_argument("--repeats", type=int, default=DEFAULT_REPEATS, help="timed repeats (the minimum is reported)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", default=None, help="also write the table to this CSV file")
    a = ap.parse_args(argv)
    try:
        frame = run_benchmark(a.sizes, a.csv_rows, a.exact_max_m, a.repeats, a.seed)
    except ValueError as exc:
        ap.error(str(exc))
    print(format_table(frame))
    if a.csv:
        from .. import io

        io.write_csv(a.csv, frame)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
