$schema: "https://json-schema.org/draft/2020-12/schema"
description: Plans stage — plans on the channel stage's measured/predicted maps, one per entry.
type: object
$defs:
  point: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  points: {type: array, items: {$ref: "#/$defs/point"}}
  end:
    type: object
    description: "a transmitter of a campaign: the campaign id and one of its tx_ids"
    properties:
      campaign: {type: string, minLength: 1}
      tx_id: {type: string, minLength: 1}
    required: [campaign, tx_id]
    additionalProperties: false
  validation:
    type: object
    description: >-
      how a plan on a measured campaign is checked against the campaign's own readings (commaware.plans.validate):
      each end's readings cut into spatially blocked folds, each fold held out in turn, the plan re-made on a map
      built from the other folds (same fit method, predictor and planner) and that map's predicted CNR compared
      with the fold's readings near what the plan uses, pooled over the folds; validated_on_measurements in
      plan.json. Defaults (set at the stage level, plans.validation): enabled true, folds 5, folds_checked null,
      radius_m null, seed 0
    properties:
      enabled: {type: boolean, description: "run the check (plans on simulated campaigns are checked on their true field instead)"}
      folds:
        type: integer
        minimum: 2
        description: "number k of spatially blocked folds of each link's readings (blocks of three fitted decorrelation distances); each map is built from about 1 - 1/k of them"
      folds_checked:
        type: [integer, "null"]
        minimum: 1
        description: "how many of the folds are held out in turn (the first ones; at most folds, checked at run time); null: all k; 1: a single split, k times cheaper"
      radius_m:
        type: [number, "null"]
        exclusiveMinimum: 0
        description: "held-out readings within this horizontal distance (m) of the plan's path, route or measured hops are compared with it; null: the larger of 2 m and the map cell"
      seed: {type: integer, minimum: 0, description: "seed of the blocked folds (numpy default_rng([seed, end]), end 0 = tx, 1 = rx)"}
    additionalProperties: false
  plan:
    type: object
    properties:
      task: {enum: [relay, drive, visit, collect]}
      description: {type: string}
      real: {type: boolean, default: false, description: "uses a real dataset: skipped when ../shared/data/real is absent"}
      tx: {$ref: "#/$defs/end"}
      rx: {$ref: "#/$defs/end"}
      assume:
        type: object
        description: "replace a campaign's unknown tx power / noise (the CNR moves by the differences)"
        properties:
          tx_power_dbm: {type: number}
          noise_dbm: {type: number}
        additionalProperties: false
      # relay (ch. 3)
      n_routers: {type: integer, minimum: 1}
      M: {type: integer, minimum: 2}
      window_m: {type: number, exclusiveMinimum: 0}
      search:
        enum: [global, window]
        description: "global: the best plan over the whole map (default); window: the localized window search of 3.3.3"
      min_spacing_m: {type: number, minimum: 0, description: "least router-router and router-end distance, m (default 1)"}
      n_starts: {type: integer, minimum: 1, description: "starts of the global multi-router search (default 10)"}
      seed: {type: integer, minimum: 0, description: "seed of the random starts (default 0)"}
      tx_power_dbm: {type: number}
      # drive (ch. 4) / visit (ch. 5)
      path_m: {$ref: "#/$defs/points"}
      start_m: {$ref: "#/$defs/point"}
      pois_m: {$ref: "#/$defs/points"}
      q_bits_per_hz: {oneOf: [{type: number}, {type: array, items: {type: number}}]}
      q_start_bits_per_hz: {type: number, minimum: 0}
      t_tot_s: {type: number}
      p_b_th: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.2}
      segment_m: {type: number, exclusiveMinimum: 0}
      max_sub_m: {type: number, exclusiveMinimum: 0}
      min_station_dist_m: {type: number, minimum: 0}
      rates: {type: array, items: {type: number, minimum: 0}, minItems: 2}
      motion:
        type: object
        properties:
          kappa1: {type: number, minimum: 0}
          kappa2: {type: number, minimum: 0}
          kappa4: {type: number, minimum: 0}
          v_max: {type: number, exclusiveMinimum: 0}
        additionalProperties: false
      online:
        type: boolean
        default: false
        description: >-
          drive and visit only: also execute the plan on the channel revealed along the way (a simulated
          campaign's true field; a measured campaign's readings near the robot, else the prediction), re-planning
          as the map is conditioned on what was measured (4.2: (4.2) per sub-trajectory with Lemma 18's stop;
          5.2.2: the fixed-order LP of (5.26) per POI with (5.29) per chunk); plan.json's online block gives the
          offline, online and hindsight energies on that channel
      online_radius_m:
        type: number
        exclusiveMinimum: 0
        description: "online on a measured campaign: a reading within this distance of a chunk is what the robot measures there, m (default: one map cell)"
      # collect (ch. 6)
      sensors_m: {$ref: "#/$defs/points"}
      layout:
        type: object
        properties:
          kind: {enum: [uniform, nonuniform], default: uniform}
          m_sensors: {type: integer}
          seed: {type: integer, default: 0}
          means_m: {$ref: "#/$defs/points"}
          sigma_m: {type: number, exclusiveMinimum: 0}
        required: [m_sensors]
        additionalProperties: false
      extent_m: {type: array, items: {type: number}, minItems: 4, maxItems: 4}
      rate_bits: {type: number, exclusiveMinimum: 0}
      bandwidth_hz: {type: number, exclusiveMinimum: 0}
      sensing_rate_bps: {type: number, exclusiveMinimum: 0}
      varpi: {type: number, exclusiveMinimum: 0}
      kappa: {type: array, items: {type: number, minimum: 0}, minItems: 4, maxItems: 4}
      max_iter: {type: integer, minimum: 1}
      validation: {$ref: "#/$defs/validation", description: "this plan's own check settings, key by key over plans.validation"}
    required: [task, tx]
    additionalProperties: false
properties:
  predictor: {enum: [det_pl, prob_pl, det_plsh, prob_plsh], default: prob_plsh}
  validation:
    description: "the stage's check of plans on measured campaigns against held-out readings (a plan's own validation overrides it key by key)"
    default: {}
    allOf: [{$ref: "#/$defs/validation"}]
    properties:
      enabled: {default: true}
      folds: {default: 5}
      folds_checked: {default: null}
      radius_m: {default: null}
      seed: {default: 0}
  plans:
    type: object
    default: {}
    additionalProperties: {$ref: "#/$defs/plan"}
additionalProperties: false
