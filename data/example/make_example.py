"""Generate the worked-example campaign ``data/example/example.{csv,yaml}`` (see data/README.md).

A robot drives through a 40 m x 30 m yard and logs the RSSI of two access points, "ap1" and
"ap2". The readings are simulated with the channel model of the dissertation (2.1):

    rssi_dbm(q) = P_1m - 10 n_PL log10(||q - q_b||) + shadowing(q) + multipath(q),

shadowing zero-mean Gaussian with covariance xi² exp(-||q_i - q_j|| / beta), multipath
independent zero-mean Gaussian (log-normal in power) with variance rho². The file carries what
real logs carry, so that the example exercises the validation: readings below the radio's
sensitivity reported as the floor value -95 dBm (censored), a few positions measured twice
(averaged), an extra column that is ignored, and a time stamp.

Run: ``python data/example/make_example.py`` (writes next to this script; ``--out DIR`` to
write elsewhere). Same seed -> byte-identical files.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

SEED = 2016
TX = {"ap1": (5.0, 5.0), "ap2": (32.0, 24.0)}
P_1M_DBM = -46.0  # received power at 1 m, dBm
N_PL = 3.0
XI_DB = 4.0  # shadowing standard deviation, dB
BETA_M = 3.0  # shadowing decorrelation distance, m
RHO_DB = 2.0  # multipath standard deviation, dB
FLOOR_DBM = -95.0  # radio sensitivity: weaker readings are reported as -95
N_POINTS = 140  # sample positions (each measured for both APs)
N_REPEATS = 4  # positions measured a second time

META = """\
# Metadata of the worked-example campaign (schema: commaware/channel/schemas/campaign_meta.schema.yaml).
name: example
description: >-
  Simulated worked example (data/example/make_example.py): a robot logs the RSSI of two access
  points in a 40 m x 30 m yard; path loss n_PL = {n_pl}, shadowing xi = {xi} dB, beta = {beta} m,
  multipath rho = {rho} dB, readings below -95 dBm reported as -95 (censored).
tx:                      # transmitter id -> position [x, y] (or [x, y, z]), m, same frame as the CSV
  ap1: [{ap1[0]}, {ap1[1]}]
  ap2: [{ap2[0]}, {ap2[1]}]
tx_power_dbm: 20.0       # 100 mW access points (if unknown, leave out: 30 dBm = 1 W is assumed)
noise_dbm: -95.0         # receiver noise power (if unknown, leave out: 0 dBm)
frequency_hz: 2.412e9
censor_floor_dbm: -95.0  # readings <= -95 dBm are "not received": excluded and counted
duplicates: average      # same tx_id and position: mean in dB (or: refuse, keep)
citation: "commaware worked example (simulated, seed {seed})"
license: CC0-1.0
"""


def simulate(seed: int = SEED) -> list[tuple]:
    """Rows (x_m, y_m, rssi_dbm, tx_id, t_s, operator) of the example log."""
    rng = np.random.default_rng(seed)
    # a lawn-mower drive: positions along rows of the yard, jittered
    t = np.sort(rng.uniform(0.0, 1.0, N_POINTS))
    lanes = 7
    lane = np.minimum((t * lanes).astype(int), lanes - 1)
    frac = t * lanes - lane
    x = np.where(lane % 2 == 0, frac, 1.0 - frac) * 38.0 + 1.0 + rng.normal(0, 0.3, N_POINTS)
    y = 2.0 + lane * (26.0 / (lanes - 1)) + rng.normal(0, 0.3, N_POINTS)
    q = np.round(np.column_stack([x, y]), 2)
    t_s = np.round(t * 600.0, 1)
    d_qq = np.linalg.norm(q[:, None, :] - q[None, :, :], axis=2)
    chol = np.linalg.cholesky(XI_DB**2 * np.exp(-d_qq / BETA_M) + 1e-9 * np.eye(N_POINTS))
    rows = []
    for tx_id, q_b in TX.items():
        d = np.linalg.norm(q - np.asarray(q_b), axis=1)
        rssi = P_1M_DBM - 10 * N_PL * np.log10(d) + chol @ rng.standard_normal(N_POINTS)
        rssi = rssi + rng.normal(0.0, RHO_DB, N_POINTS)
        rssi = np.maximum(np.round(rssi, 1), FLOOR_DBM)
        rows += [(q[i, 0], q[i, 1], rssi[i], tx_id, t_s[i], "robot1") for i in range(N_POINTS)]
        # a few positions measured again later (same position, new multipath draw)
        again = rng.choice(np.flatnonzero(rssi > FLOOR_DBM), N_REPEATS, replace=False)
        for i in sorted(again):
            r2 = max(round(float(rssi[i] + rng.normal(0.0, RHO_DB)), 1), FLOOR_DBM)
            rows.append((q[i, 0], q[i, 1], r2, tx_id, round(t_s[i] + 600.0, 1), "robot1"))
    return rows


def write(out: Path, seed: int = SEED) -> tuple[Path, Path]:
    out.mkdir(parents=True, exist_ok=True)
    rows = simulate(seed)
    lines = ["x_m,y_m,rssi_dbm,tx_id,t_s,operator"]
    lines += [f"{x:.2f},{y:.2f},{r:.1f},{tx},{t:.1f},{op}" for x, y, r, tx, t, op in rows]
    csv_path, meta_path = out / "example.csv", out / "example.yaml"
    csv_path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    meta_path.write_text(
        META.format(n_pl=N_PL, xi=XI_DB, beta=BETA_M, rho=RHO_DB, ap1=TX["ap1"], ap2=TX["ap2"], seed=seed),
        encoding="utf-8",
    )
    return csv_path, meta_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args()
    csv_path, meta_path = write(args.out, args.seed)
    from commaware.channel.table import read_campaign

    camp = read_campaign(csv_path, meta_path)
    r = camp.report
    print(f"wrote {csv_path} ({r['rows_read']} rows) and {meta_path}")
    print(f"validated: {r['samples']} samples, {r['censored_excluded']} censored, "
          f"{r['duplicates_merged']} duplicates merged, ignored columns {r['ignored_columns']}")


if __name__ == "__main__":
    main()
