# Metadata of the worked-example campaign (schema: commaware/channel/schemas/campaign_meta.schema.yaml).
name: example
description: >-
  Simulated worked example (data/example/make_example.py): a robot logs the RSSI of two access
  points in a 40 m x 30 m yard; path loss n_PL = 3.0, shadowing xi = 4.0 dB, beta = 3.0 m,
  multipath rho = 2.0 dB, readings below -95 dBm reported as -95 (censored).
tx:                      # transmitter id -> position [x, y] (or [x, y, z]), m, same frame as the CSV
  ap1: [5.0, 5.0]
  ap2: [32.0, 24.0]
tx_power_dbm: 20.0       # 100 mW access points (if unknown, leave out: 30 dBm = 1 W is assumed)
noise_dbm: -95.0         # receiver noise power (if unknown, leave out: 0 dBm)
frequency_hz: 2.412e9
censor_floor_dbm: -95.0  # readings <= -95 dBm are "not received": excluded and counted
duplicates: average      # same tx_id and position: mean in dB (or: refuse, keep)
citation: "commaware worked example (simulated, seed 2016)"
license: CC0-1.0
