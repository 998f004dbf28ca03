$schema: "https://json-schema.org/draft/2020-12/schema"
title: Metadata of a measured RSSI campaign (commaware.channel.table.CampaignMeta)
description: >-
  The YAML beside a campaign CSV. Transmit power and receiver noise power turn RSSI into the
  channel-to-noise ratio the dissertation works with: CNR_dB = rssi_dbm - tx_power_dbm - noise_dbm
  (received SNR = CNR x transmit power, 2.2). When the transmit power is unknown, 1 W (30 dBm) is
  assumed as in 4.3; when the noise power is unknown, 0 dBm, so CNR_dB = rssi_dbm - tx_power_dbm
  (a constant offset that only shifts the fitted path-loss intercept alpha).
type: object
properties:
  name:
    type: string
    pattern: "^[A-Za-z0-9_.-]+$"
    description: "campaign identifier (letters, digits, '_', '.', '-'); used in file names and messages"
  tx:
    type: object
    minProperties: 1
    description: "transmitter id -> position [x, y] or [x, y, z], m, in the frame of the table's x_m, y_m[, z_m]"
    propertyNames: {minLength: 1}
    additionalProperties:
      type: array
      items: {type: number}
      minItems: 2
      maxItems: 3
  tx_power_dbm: {type: number, default: 30.0, description: "transmit power, dBm (default 1 W = 30 dBm, as in 4.3)"}
  noise_dbm: {type: number, default: 0.0, description: "receiver noise power, dBm (default 0: CNR = rssi - tx power)"}
  frequency_hz:
    type: [number, "null"]
    exclusiveMinimum: 0
    default: null
    description: "carrier frequency, Hz (informative)"
  censor_floor_dbm:
    type: [number, "null"]
    default: null
    description: "readings with rssi_dbm <= this value are censored (not received): excluded and counted"
  duplicates:
    enum: [average, refuse, keep]
    default: average
    description: >-
      rows with the same tx_id and position: 'average' merges them into one row whose rssi_dbm is
      the arithmetic mean in dB (t_s the earliest) and counts them; 'refuse' rejects the file;
      'keep' keeps every row (raw time series)
  description: {type: string, default: ""}
  citation: {type: string, default: ""}
  license: {type: string, default: ""}
required: [name, tx]
additionalProperties: false
