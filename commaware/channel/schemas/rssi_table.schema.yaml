$schema: "https://json-schema.org/draft/2020-12/schema"
title: Canonical RSSI table — one row (commaware.channel.table)
description: >-
  One row of a measured campaign's CSV (dissertation 2.1: an a priori channel sample of a
  transmitter/receiver link). UTF-8, comma-separated, one header line; row numbers in error
  messages count the header as row 1. Columns not listed here are ignored (and reported).
  Positions are in metres in a local Cartesian frame shared with the transmitter positions
  of the campaign's metadata YAML (campaign_meta.schema.yaml); 2-D tables have no z_m column,
  3-D tables have one and 3-D transmitter positions. cnr_db is derived, never read:
  cnr_db = rssi_dbm - tx_power_dbm - noise_dbm.
type: object
properties:
  x_m: {type: number, description: "receiver (sample) position x, m"}
  y_m: {type: number, description: "receiver (sample) position y, m"}
  z_m: {type: number, description: "receiver (sample) position z, m (optional; 3-D campaigns)"}
  rssi_dbm: {type: number, description: "received signal strength, dBm (readings <= censor_floor_dbm are censored)"}
  tx_id:
    type: string
    minLength: 1
    description: "transmitter id, a key of the metadata's tx mapping (optional when the metadata lists one transmitter)"
  t_s: {type: number, description: "measurement time, s (optional; any fixed epoch)"}
  cnr_db:
    type: number
    readOnly: true
    description: "derived: channel-to-noise ratio, dB = rssi_dbm - tx_power_dbm - noise_dbm (written by validation, not read)"
required: [x_m, y_m, rssi_dbm]
