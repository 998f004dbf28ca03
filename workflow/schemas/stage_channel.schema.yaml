$schema: "https://json-schema.org/draft/2020-12/schema"
description: Channel stage (dissertation ch. 2.1, 3.1) — campaigns, fit, prediction, quality.
type: object
$defs:
  params:
    type: object
    properties:
      alpha_db: {type: number, description: "path-loss intercept alpha_PL,dB (CNR at 1 m), dB"}
      n_pl: {type: number, minimum: 0, description: "path-loss exponent"}
      xi2_db: {type: number, minimum: 0, description: "shadowing variance, dB^2"}
      beta_m: {type: number, exclusiveMinimum: 0, description: "shadowing decorrelation distance, m"}
      rho2_db: {type: number, minimum: 0, description: "multipath variance (lognormal multipath), dB^2"}
    required: [alpha_db, n_pl, xi2_db, beta_m, rho2_db]
    additionalProperties: false
  simulated:
    type: object
    properties:
      description: {type: string, default: ""}
      params: {$ref: "#/$defs/params"}
      multipath: {enum: [rician, lognormal, none], default: lognormal}
      k_ric: {type: [number, "null"], minimum: 0, default: null}
      extent_m:
        type: array
        items: {type: number}
        minItems: 4
        maxItems: 4
        description: "[x_min, x_max, y_min, y_max], m"
      step_m: {type: number, exclusiveMinimum: 0}
      q_b:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
      fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      seed: {type: integer, minimum: 0}
      tx_power_dbm: {type: number, default: 30.0}
      noise_dbm: {type: number, default: -104.0}
    required: [params, extent_m, step_m, q_b, fraction, seed]
    additionalProperties: false
properties:
  seed: {type: integer, minimum: 0, default: 2016}
  simulated:
    type: object
    additionalProperties: {$ref: "#/$defs/simulated"}
    default: {}
  tables:
    type: object
    additionalProperties:
      type: object
      properties:
        csv: {type: string}
        meta: {type: string}
      required: [csv, meta]
      additionalProperties: false
    default: {}
  real:
    type: object
    properties:
      root: {type: string, default: "../shared/data/real"}
      datasets:
        type: array
        items: {enum: [danis_ble_tetam, powder_frs_outdoor]}
        default: [danis_ble_tetam, powder_frs_outdoor]
      enabled: {type: boolean, default: true, description: "use the real datasets when the folder exists"}
      min_samples: {type: integer, minimum: 5, default: 30, description: "links with fewer uncensored samples are left out"}
    default: {}
  predict:
    type: object
    properties:
      predictors:
        type: array
        items: {enum: [det_pl, prob_pl, det_plsh, prob_plsh]}
        default: [det_pl, prob_pl, det_plsh, prob_plsh]
      real_grid_cells: {type: integer, minimum: 10, default: 80}
      max_samples: {type: integer, minimum: 50, default: 1500, description: "links with more samples are mapped by local (neighbourhood) kriging, commaware.channel.local_predict; exact Lemma 2 up to this many"}
    default: {}
  recovery:
    type: object
    properties:
      seeds: {type: integer, minimum: 1, default: 6}
      name: {type: string, pattern: "^[A-Za-z0-9_]+$", default: main, description: "name of the design the recovery claims are evaluated on"}
      description: {type: string}
      n_samples: {type: integer, minimum: 100, default: 14000}
      spec: {$ref: "#/$defs/simulated"}
      compare:
        type: array
        description: "further sampling designs fitted the same way and shown beside the claim design"
        items:
          type: object
          properties:
            name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
            description: {type: string}
            n_samples: {type: integer, minimum: 100}
            spec: {$ref: "#/$defs/simulated"}
          required: [name, n_samples, spec]
          additionalProperties: false
        default: []
    required: [spec]
  quality:
    type: object
    properties:
      seed: {type: integer, minimum: 0, default: 7}
      kfold: {type: integer, minimum: 2, default: 5}
      block_betas: {type: number, exclusiveMinimum: 0, default: 3.0}
      min_block_m: {type: number, exclusiveMinimum: 0, default: 2.0}
      holdout_fractions:
        type: array
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        default: [0.05, 0.10]
      holdout_repeats: {type: integer, minimum: 1, default: 3}
      max_link_points: {type: [integer, "null"], minimum: 50, default: 2000, description: "each real link is reduced to a seeded subset of this size before validation (null: full size)"}
      max_cv_points: {type: [integer, "null"], minimum: 50, default: 2000, description: "blocked CV runs on a seeded subset of this size (gstools' kriging is O(m^3); null: the whole link)"}
      tables: {type: boolean, default: true, description: "also run the blocked / random hold-out comparison (declared method against gstools) on every user campaign of channel.tables"}
      table_max_points: {type: [integer, "null"], minimum: 50, default: 1000, description: "bound of a user campaign's quality check (channel.tables): each of its links is checked on a seeded subset of at most this many samples, for the random hold-outs and for the blocked CV (so every fold trains on fewer), however large the campaign and whatever max_link_points / max_cv_points allow (null: those two alone); the report's channel page states the size each user campaign was checked at. The real datasets' and the stress set's checks do not read it"}
      timing_runs: {type: integer, minimum: 3, default: 5, description: "the timing rule of every speed comparison (commaware.channel.timing): on each fold every part of every compared method (fit, prediction; gstools' whole call) is run exactly this many times, interleaved across the methods, its time the minimum; total_first_s keeps the minimum of the first 3"}
      links_per_dataset: {type: [integer, "null"], minimum: 1, default: null, description: "the real-data comparison runs on the first this many links of every real dataset, in sorted link order (null: every link); the load check's links are taken from these"}
    additionalProperties: false
    default: {}
  large_benchmark:
    type: object
    description: "benchmark of large campaigns (commaware.channel.large_bench): fit + 100 x 100 map per size, ingestion of a large CSV"
    properties:
      enabled: {type: boolean, default: false, description: "run the benchmark (off unless the config turns it on: config/paper.yaml does)"}
      sizes:
        type: array
        items: {type: integer, minimum: 3, maximum: 631601}
        minItems: 1
        default: [500, 2000, 20000, 200000]
        description: "simulated campaign sizes m"
      csv_rows: {type: integer, minimum: 0, default: 1000000, description: "rows of the ingested CSV campaign (0: no ingestion row)"}
      exact_max_m: {type: integer, minimum: 0, default: 2000, description: "largest m at which the exact Lemma 2 map is also computed, for the accuracy of the local predictor"}
      repeats: {type: integer, minimum: 1, default: 3, description: "timed repeats per size (the minimum is reported)"}
      seed: {type: integer, minimum: 0, default: 0}
    additionalProperties: false
  stress:
    type: object
    description: "the stress set of simulated campaigns (commaware.channel.stress), declared method against gstools; the defaults are a quick run, config/config.yaml sets the default run's sizes"
    properties:
      enabled: {type: boolean, default: false, description: "run the stress comparison (its claims are 'not computed' when off); off unless the config turns it on (config/config.yaml does), so the tiny test configurations stay small"}
      names:
        type: array
        items: {enum: [robot_log, clustered, corridor, outdoor_sparse, strong_shadowing, weak_shadowing, few, many]}
        minItems: 1
        uniqueItems: true
        default: [robot_log, clustered, corridor, outdoor_sparse, strong_shadowing, weak_shadowing, few, many]
      seeds: {type: integer, minimum: 1, default: 1, description: "draws of every campaign (stress_campaigns(seed=0..seeds-1)), one job each; the stress claims' registered analysis uses these draws only (their amendment adds the extra draws of min_heldout_values)"}
      min_heldout_values: {type: integer, minimum: 0, default: 0, description: "a campaign is drawn more than `seeds` times until each scheme pools at least this many held-out values (commaware.channel.stress.stress_draws; a group's coverage is a binomial estimate from them)"}
      scale: {type: number, exclusiveMinimum: 0, default: 0.1, description: "multiplies every campaign's sample count (at least 10 samples)"}
      max_cv_points: {type: [integer, "null"], minimum: 10, default: 300, description: "blocked CV on a seeded subset of at most this many samples"}
      max_link_points: {type: [integer, "null"], minimum: 10, default: 1000, description: "the heldout scheme trains on at most this many samples"}
    default: {}
  load_check:
    type: object
    description: "the real-data comparison rerun on a busy machine (claims ch2.faster_than_gstools*_loaded): the rows of channel.quality on the first links of every real dataset, beside background load processes (commaware.channel.background_load)"
    properties:
      enabled: {type: boolean, default: false, description: "off unless the config turns it on (config/config.yaml does); its claims are 'not computed' when off"}
      links_per_dataset: {type: integer, minimum: 1, default: 1, description: "the first this many links of every real dataset, in sorted link order"}
      processes: {type: integer, minimum: 1, default: 2, description: "background load processes (one BLAS thread each) running beside the comparison: one per core of the 2-core reference machine"}
    additionalProperties: false
    default: {}
  scaling:
    type: object
    description: "time against m of the declared method and gstools on nested subsets of the largest real link of each dataset (a simulated campaign when the real data are absent), both methods timed together at each m by the rule of channel.quality.timing_runs; the defaults are a quick run, config/config.yaml sets the default run's sizes"
    properties:
      enabled: {type: boolean, default: false, description: "off unless the config turns it on (config/config.yaml does): its figure plots wall times, so a run with it is not byte-reproducible"}
      n_test: {type: integer, minimum: 10, default: 100, description: "fixed held-out test samples"}
      m_min: {type: integer, minimum: 10, default: 50, description: "smallest training set"}
      per_decade: {type: integer, minimum: 1, default: 2, description: "points of the log grid of m per decade"}
      gstools_max_m: {type: [integer, "null"], minimum: 10, default: 300, description: "gstools is timed up to this m only (null: every m)"}
      seed: {type: integer, minimum: 0, default: 3}
      sim_samples: {type: integer, minimum: 100, default: 600, description: "samples of the simulated campaign (stress campaign 'many', resized) timed when the real data are absent"}
    default: {}
  speed_curve:
    type: object
    description: "time against training size (commaware.channel.speed_curve): per fold of the real-data and stress comparisons, the declared method's and gstools' times against n_train, and their paired ratio binned by training size; figure results/channel/figures/speed_curve.png, table benchmarks/channel/speed_by_size.csv (wall times)"
    properties:
      size_edges:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        default: [5, 20, 50, 100, 200, 500, 1000, 2000, 5000]
        description: "edges of the training-size bins (increasing; a bin holds low <= n_train < high)"
      seed: {type: integer, minimum: 0, default: 0, description: "seed of the bootstrap interval of each bin's median ratio (bin i: seed + i)"}
      n_boot: {type: integer, minimum: 100, default: 2000, description: "bootstrap resamples of each bin's median ratio"}
    additionalProperties: false
    default: {}
required: [simulated]
