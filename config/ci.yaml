# Tiny configuration for CI and the workflow tests: same shape as config/config.yaml, small sizes.
# Used as `snakemake --cores 2 all --configfile config/ci.yaml` (values here override the defaults).

channel:
  simulated:
    sim_fig38:
      description: "Parameters fitted to the UNM basement measurements of Fig. 3.8 (3.3.3)"
      params: {alpha_db: 35.21, n_pl: 2.32, xi2_db: 11.68, beta_m: 1.20, rho2_db: 9.99}
      multipath: lognormal
      extent_m: [-8.0, 8.0, -8.0, 8.0]
      step_m: 0.25
      q_b: [0.0, 0.0]
      fraction: 0.05
      seed: 1
    sim_downtown:
      description: "Downtown parameters of 5.3 (n_PL 4.4, xi 2.6 dB, beta 22.6 m, Rician K 3.9)"
      params: {alpha_db: 94.0, n_pl: 4.4, xi2_db: 6.76, beta_m: 22.6, rho2_db: 0.0}
      multipath: rician
      k_ric: 3.9
      extent_m: [0.0, 60.0, 0.0, 60.0]
      step_m: 1.0
      q_b: [0.0, 0.0]
      fraction: 0.10
      seed: 2
  recovery:
    seeds: 3
    n_samples: 2000
  quality:
    seed: 7
    kfold: 3
    block_betas: 3.0
    min_block_m: 2.0
    holdout_fractions: [0.05, 0.10]
    holdout_repeats: 1
