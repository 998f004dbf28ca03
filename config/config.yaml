# commaware default configuration: sized so `snakemake --cores 2 all` runs on one laptop.
# Each stage owns one top-level section, validated by workflow/schemas/stage_<stage>.schema.yaml.
# Paper-scale Monte Carlo sizes: config/paper.yaml (use with --configfile config/paper.yaml).

report:
  title: "commaware — reproduction report of Yan (2016)"

channel:
  seed: 2016
  # Simulated campaigns (the defaults): channel parameters, workspace, sampling fraction.
  simulated:
    sim_fig38:
      description: "Parameters fitted to the UNM basement measurements of Fig. 3.8 (3.3.3)"
      params: {alpha_db: 35.21, n_pl: 2.32, xi2_db: 11.68, beta_m: 1.20, rho2_db: 9.99}
      multipath: lognormal
      extent_m: [-15.0, 15.0, -15.0, 15.0]
      step_m: 0.25
      q_b: [0.0, 0.0]
      fraction: 0.05
      seed: 1
    sim_downtown:
      description: "Downtown parameters of 5.3 (n_PL 4.4, xi 2.6 dB, beta 22.6 m, Rician K 3.9)"
      params: {alpha_db: 94.0, n_pl: 4.4, xi2_db: 6.76, beta_m: 22.6, rho2_db: 0.0}
      multipath: rician
      k_ric: 3.9
      extent_m: [0.0, 100.0, 0.0, 100.0]
      step_m: 1.0
      q_b: [0.0, 0.0]
      fraction: 0.05
      seed: 2
  # User campaigns: a canonical RSSI table and its metadata YAML (see data/README.md).
  tables:
    example:
      csv: data/example/example.csv
      meta: data/example/example.yaml
  # Real datasets, read at run time (never copied); used when the folder exists.
  real:
    root: ../shared/data/real
    datasets: [danis_ble_tetam, powder_frs_outdoor]
  predict:
    predictors: [det_pl, prob_pl, det_plsh, prob_plsh]
    real_grid_cells: 80
  recovery:
    seeds: 6
    n_samples: 2500
  quality:
    seed: 7
    kfold: 5
    block_betas: 3.0
    min_block_m: 2.0
    holdout_fractions: [0.05, 0.10]
    holdout_repeats: 3
