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
  # Parameter recovery of Lemma 1 over seeds, Fig. 3.8 parameters. The claims are evaluated on the
  # first design: 10 % of the cells of the dissertation's 0.4 m grid on a 150 x 150 m workspace
  # (~14,000 samples; exact SE of n̂_PL ~0.034, so ±0.1 is a 3-sigma statement). `compare` designs
  # are fitted the same way and shown beside it: on the 40 x 40 m workspace of Figs 3.5-3.7 the SE
  # of n̂_PL is ~0.12 whatever the number of samples (only ~180 independent shadowing patches).
  recovery:
    seeds: 6
    name: wide_150m
    description: "Fig. 3.8 parameters, 150 x 150 m, 0.4 m grid, 10 % of the cells sampled"
    n_samples: 14000
    spec:
      params: {alpha_db: 35.21, n_pl: 2.32, xi2_db: 11.68, beta_m: 1.20, rho2_db: 9.99}
      multipath: lognormal
      extent_m: [-75.0, 75.0, -75.0, 75.0]
      step_m: 0.4
      q_b: [0.0, 0.0]
      fraction: 0.1
      seed: 5
    compare:
      - name: workspace_40m
        description: "the 40 x 40 m workspace of Figs 3.5-3.7, 0.4 m grid, 25 % of the cells sampled"
        n_samples: 2500
        spec:
          params: {alpha_db: 35.21, n_pl: 2.32, xi2_db: 11.68, beta_m: 1.20, rho2_db: 9.99}
          multipath: lognormal
          extent_m: [-20.0, 20.0, -20.0, 20.0]
          step_m: 0.4
          q_b: [0.0, 0.0]
          fraction: 0.25
          seed: 5
  # The comparison against gstools (ch2 accuracy, coverage and speed claims), at the default run's declared
  # scale: the first 2 links of every real dataset (sorted), at most 400 samples per link and per blocked-CV
  # subset, every part of both methods timed 5 times, interleaved (commaware.channel.timing). Every claim says
  # at which scale it was decided; config/paper.yaml runs every link at 2,000 samples.
  quality:
    seed: 7
    kfold: 5
    block_betas: 3.0
    min_block_m: 2.0
    holdout_fractions: [0.05, 0.10]
    holdout_repeats: 3
    links_per_dataset: 2
    max_link_points: 400
    max_cv_points: 400
    timing_runs: 5
    # user campaigns (channel.tables) get the same comparison, shown per campaign in the report, each link on
    # at most table_max_points samples (and at most max_link_points / max_cv_points), however large the campaign
    tables: true
    table_max_points: 1000
  # Large campaigns (fit + 100 x 100 map up to 200,000 samples, 1M-row CSV): a benchmark of the library, not of
  # the dissertation; config/paper.yaml runs it (python -m commaware.channel.large_bench does the same).
  large_benchmark:
    enabled: false
  # The busy-machine rerun of the real-data speed claims: config/paper.yaml runs it.
  load_check:
    enabled: false
  # Stress set: every campaign of commaware.channel.stress at half size, 2 seeds, small campaigns drawn until
  # each scheme pools 100 held-out values, at most 300 samples per scheme (config/paper.yaml: full size).
  stress:
    enabled: true
    seeds: 2
    min_heldout_values: 100
    scale: 0.5
    max_cv_points: 300
    max_link_points: 300
  # Time against m on nested subsets of the largest real link: config/paper.yaml runs it. The default run's
  # speed evidence is the per-fold time-vs-training-size curve of the comparison itself (channel.speed_curve).
  scaling:
    enabled: false

fixed_path:
  # Chapter 4 (4.3 set-up). The channel along the 240 m path is simulated with the downtown
  # parameters of 5.3; alpha_db and the station position are not in the dissertation. The values
  # below are the reference setting (station 200 m from the path, path-loss CNR 0 dB at its closest
  # point); the draws use the setting chosen by the calibration rule (see 'calibration' below).
  seed: 2016
  n_draws: 30
  draws_per_job: 10
  path: {length_m: 240.0, segment_m: 10.0, step_m: 0.5, station_xy_m: [120.0, -200.0]}
  channel: {alpha_db: 101.2, n_pl: 4.4, xi_db: 2.6, beta_m: 22.6, k_ric: 3.9}
  noise_dbm: -80.0
  sample_fraction: 0.1
  predictor: prob_plsh
  fit: reml
  p_b_th: 1.0e-6
  motion: {kappa1: 4.39, kappa2: 24.67, kappa4: 14.77, v_max: 6.0}
  cases:
    default: {q_bits_per_hz: 250.0, t_tot_s: 120.0}
    heavy: {q_bits_per_hz: 1000.0, t_tot_s: 200.0}
    light: {q_bits_per_hz: 10.0, t_tot_s: 200.0}
  sensing: {poi_m: [60.0, 120.0, 180.0], q0_bits_per_hz: 62.5, poi_bits_per_hz: [62.5, 62.5, 62.5], t_tot_s: 120.0}
  alpha_offsets_db: [-20.0, -10.0, 0.0, 10.0]
  dp: {n_values: 12, n_units: 8, n_random: 20}
  # calibration: station distance x path-loss CNR at the closest point; alpha_db and
  # station_xy_m above are the reference (pre-calibration) setting, shown in the report and figure
  calibration: {seed: 4016, n_draws: 5, station_distance_m: [25.0, 50.0, 100.0, 200.0, 400.0], cnr_closest_db: [-12.0, -11.0, -10.0, -9.0, -8.0, -7.0, -6.0, -5.0, -4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0, 16.0, 17.0, 18.0]}

clustering:
  seed: 6
  n_draws: 5
  draws_per_job: 5
  n_grid: 80
  depth: 40
  tour_method: sfc_2opt
  max_iter: 30
  sensitivity_gain_1m_db: [-10.0, -5.0, 5.0, 10.0]
  setup:
    side_m: 1000.0
    m_sensors: 500
    n_pl: 4.57
    chi2_db: 64.0
    path_gain_1m_db: 0.0      # not in the text: channel gain normalised to 0 dB at 1 m (alpha_PL,dB = 117 dB)
    noise_dbw_per_hz: -204.0
    rate_bits: 2.0
    p_b_th: 1.0e-6
    bandwidth_hz: 5.0e+8
    t_tot_s: 3600.0
    varpi: 0.1
    kappa: [0.77, 10.1, 5.47, 4.24]
  uniform:
    sensing_rate_bps: 8.0e+5
  nonuniform:
    sensing_rate_bps: 8.0e+4
    means_m: [[250.0, 250.0], [750.0, 250.0], [250.0, 750.0]]
    sigma_m: 125.0            # the text's covariance "125" read as a standard deviation of 125 m
  sweep:
    uniform: {rates_bps: [1.0e+5, 2.0e+5, 4.0e+5, 8.0e+5, 1.6e+6], chi2_db: [16.0, 32.0, 48.0, 64.0, 80.0], rate_for_chi2_bps: 8.0e+5}
    nonuniform: {rates_bps: [4.0e+4, 8.0e+4, 2.0e+5, 5.0e+5, 1.0e+6], chi2_db: [16.0, 32.0, 48.0, 64.0, 80.0], rate_for_chi2_bps: 1.0e+6}
  curve: {depth: 52, n_pairs: 20000, n_uniform: 20000, fig_level: 4, fig_points: 12}
  tours: {exact_sizes: [10, 25, 50], heuristic_sizes: [100, 200], large_sizes: [2000, 10000], reps: 8}

router:
  # Chapter 3 (robotic router formation). Default sizes aim at a stage of a few minutes on 2 cores.
  # Paper scale (config/paper.yaml): window.n_draws: 100, window.common.n_starts: 20 (step_m stays 0.4).
  seed: 2012
  M: 4
  obstacles:  # Figs 3.2-3.4: path loss only, alpha_SNR,PL 2500, r 1 m, r-bar 35.4 m (3.2.3)
    env: {bounds_m: [0.0, 50.0, -20.0, 20.0], rectangles: [[18.0, 30.0, -6.0, 20.0], [8.0, 14.0, -20.0, -13.0]]}
    tx_m: [0.0, 0.0]
    rx_m: [50.0, 0.0]
    routers0_m: [[4.0, -10.0], [16.0, -16.0], [26.0, -14.0], [36.0, -12.0]]
    alpha_snr: 2500.0
    n_pl: 2.0
    r_sat_m: 1.0
    r_cut_m: 35.4
    n_steps: 1500  # the BER flow converges (step < 1e-4 m) after ~1200 steps; 600 left it unconverged
    max_step_m: 0.5
  fading_obstacles:  # Figs 3.9-3.10 and footnote 3: parameters fitted in 3.3.3
    env: {bounds_m: [0.0, 16.0, 0.0, 12.0], rectangles: [[3.0, 16.0, 3.0, 12.0]]}
    tx_m: [1.5, 11.0]
    rx_m: [15.0, 1.5]
    routers0_m: [[0.8, 7.5], [2.2, 4.0], [6.0, 1.0], [10.5, 2.2]]
    routers0_three_m: [[1.0, 7.0], [3.5, 1.5], [9.5, 2.0]]
    layout2:  # a second obstacle layout (two offset walls) for the three-router comparison
      env: {bounds_m: [0.0, 20.0, 0.0, 14.0], rectangles: [[5.0, 8.0, 0.0, 9.0], [12.0, 15.0, 5.0, 14.0]]}
      tx_m: [1.5, 12.0]
      rx_m: [18.5, 2.0]
      routers0_three_m: [[3.0, 5.0], [9.5, 12.0], [14.0, 2.5]]
    alpha_snr: 3320.0
    n_pl: 2.32
    xi2_db: 11.68
    rho2_db: 9.99
    r_sat_m: 1.0
    r_cut_m: 35.4
    n_steps: 400
    max_step_m: 0.25
  closed_forms:
    lemma9_cases:
      - {alpha_pl: [1.0e-3, 2.0e-3, 0.5e-3, 1.5e-3], p_b_th: [1.0e-3, 1.0e-4, 1.0e-3, 1.0e-5], n_pl: 2.0, D_m: 80.0}
      - {alpha_pl: [1.0e-3, 2.0e-3, 0.5e-3, 1.5e-3], p_b_th: [1.0e-3, 1.0e-4, 1.0e-3, 1.0e-5], n_pl: 2.5, D_m: 80.0}
      - {alpha_pl: [1.0e-3, 1.0e-3, 1.0e-3], p_b_th: [1.0e-3, 1.0e-3, 1.0e-3], n_pl: 3.0, D_m: 40.0}
      - {alpha_pl: [3.0e-3, 1.0e-3, 2.0e-3, 1.0e-3, 0.7e-3], p_b_th: [1.0e-4, 1.0e-3, 1.0e-3, 1.0e-6, 1.0e-3], n_pl: 4.0, D_m: 100.0}
    fig311_spec: {p_b_end_th: 1.0e-3, n_pl: [2.0, 3.0, 4.0], m_min: 2, m_max: 10}
    fig312_spec: {p_b_th: 1.0e-3, c: 0.5, sigma12_range_db: [0.0, 8.0], n_points: 41, sigma23_db: [2.0, 4.0, 6.0, 8.0]}
    fig313_spec:
      T_s: 10.0
      n_t: 201
      tx_m: [0.0, 0.0]
      rx_m: [40.0, 0.0]
      routers0_m: [[5.0, 15.0], [20.0, -12.0], [30.0, 10.0]]
      cases:
        - {M: 4, p_b_th: 1.0e-3, alpha_pl: 1.0e-3, varpi: 5.0e+6}
        - {M: 16, p_b_th: 1.0e-6, alpha_pl: 1.0e-3, varpi: 1.0e+3}
    lemma56_spec: {D_m: 40.0, n_routers: 3, n_runs: 3, alpha_snr: 2500.0, n_steps: 2000, alpha_unequal: [2500.0, 1200.0, 4000.0]}
    remark_spec: {n_pl: 2.32, xi2_db: 11.68, rho2_db: 9.99}
  window:  # Figs 3.5-3.7, 3.16: one router, localized window search, one job per channel draw
    # 20 channel draws: at 5, four of the ch3 comparisons were inconclusive with about 7-18 draws estimated to
    # decide them (the rest need more: config/paper.yaml, 100)
    n_draws: 20
    draws_per_job: 10  # a laptop: several draws per job (profiles/slurm and a cluster: 1)
    common:
      alpha_snr_db: 35.21
      n_pl: 2.0
      beta_m: 10.0
      extent_m: [0.0, 40.0, 0.0, 40.0]
      step_m: 0.4
      tx_m: [5.0, 20.0]
      rx_m: [35.0, 20.0]
      fraction: 0.05
      M: 4
      n_starts: 10
      max_steps: 80
    experiments:
      fig3_5:
        figure: fig3_5
        index: 0
        xi_db: 10.0
        k_ric: 5.0
        strategies:
          - {name: det_pl, predictor: det_pl, window_m: 16.0}
          - {name: prob_pl, predictor: prob_pl, window_m: 16.0}
          - {name: prob_plsh, predictor: prob_plsh, window_m: 16.0}
          - {name: prob_pl_exact, predictor: prob_pl, window_m: 16.0, law: lognormal}
          - {name: prob_plsh_exact, predictor: prob_plsh, window_m: 16.0, law: lognormal}
      fig3_6:
        figure: fig3_6
        index: 1
        xi_db: 8.0
        k_ric: 5.0
        strategies:
          - {name: det_plsh_small, predictor: det_plsh, window_m: 8.0}
          - {name: prob_plsh_small, predictor: prob_plsh, window_m: 8.0}
          - {name: det_plsh_large, predictor: det_plsh, window_m: 16.0}
          - {name: prob_plsh_large, predictor: prob_plsh, window_m: 16.0}
          - {name: prob_plsh_exact_small, predictor: prob_plsh, window_m: 8.0, law: lognormal}
          - {name: prob_plsh_exact_large, predictor: prob_plsh, window_m: 16.0, law: lognormal}
      fig3_7:
        figure: fig3_7
        index: 2
        xi_db: 4.0
        k_ric: 2.0
        strategies:
          - {name: prob_plsh, predictor: prob_plsh, window_m: 16.0}
          - {name: prob_plsh_jitter, predictor: prob_plsh, window_m: 16.0, jitter_m: 1.6}
      fig3_16_shadowing:
        figure: fig3_16
        index: 3
        label: "xi 8 dB, K_ric 20 (multipath negligible)"
        xi_db: 8.0
        k_ric: 20.0
        strategies:
          - {name: prob_plsh, predictor: prob_plsh, window_m: 16.0}
        localization_m: [0.0, 0.4, 0.8, 1.2, 1.6, 2.0]
        localization_strategy: prob_plsh
      fig3_16_multipath:
        figure: fig3_16
        index: 4
        label: "xi 2 dB, K_ric 0 (multipath dominated)"
        xi_db: 2.0
        k_ric: 0.0
        strategies:
          - {name: prob_plsh, predictor: prob_plsh, window_m: 16.0}
        localization_m: [0.0, 0.4, 0.8, 1.2, 1.6, 2.0]
        localization_strategy: prob_plsh

site_visit:
  # Chapter 5 (5.3 set-up). POI positions, alpha_db and the target BER are not in the dissertation
  # (see the report's assumptions). Node 0 of pois_m is the initial position p_1.
  seed: 2016
  draws_per_job: 10
  channel: {alpha_db: 75.0, n_pl: 4.4, xi_db: 2.6, beta_m: 22.6, k_ric: 3.9}
  workspace: {extent_m: [0.0, 50.0, 0.0, 50.0], step_m: 0.5, q_b: [0.0, 0.0], sample_fraction: 0.05,
              predictor: prob_plsh, min_station_dist_m: 1.0}
  rates: [0, 2, 4, 6, 8]
  bandwidth_hz: 10000000.0
  noise_dbm: -104.0
  p_b_th: 1.0e-6
  motion: {kappa2: 7.4, kappa4: 0.29, v_max: 1.0}
  pois_m: [[44.9, 44.9], [39.2, 35.4], [44.9, 25.9], [35.4, 18.4], [27.8, 26.9], [20.3, 18.4], [12.7, 25.9], [8.9, 14.6]]
  q1_bits_per_hz: 0.0
  max_sub_m: 2.0
  cases:
    low: {q_bits_per_hz: 20.0, t_tot_s: 300.0}
    high: {q_bits_per_hz: 100.0, t_tot_s: 300.0}
  online: {n_ch: 8, n_mp_draws: 40}
  calibration: {alpha_db: [55.0, 60.0, 62.5, 65.0, 67.5, 70.0, 75.0], min_station_dist_m: [1.0, 2.0, 3.0]}
  equivalence: {q_bits_per_hz: [20.0, 100.0, 250.0], n_pois: 4, t_tot_s: 200.0, max_sub_m: 5.0,
                mip_rel_gap: 1.0e-7, time_limit_s: 300.0, include_5_3: true}
  speed: {n_instances: 10, n_pois: 7, q_bits_per_hz: [20.0, 100.0, 300.0], t_tot_s: 300.0,
          n_large: 1, large_pois: 10, large_q_bits_per_hz: 100.0, time_limit_s: 600.0}
  go:
    n_draws: 50
    alpha_db: 120.0
    start_xy_m: [400.0, 0.0]
    sub_m: 5.0
    step_m: 1.0
    sample_fraction: 0.05
    t_fixed_s: 100.0
    q_sweep: [10.0, 25.0, 50.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]
    q_fixed: 300.0
    t_sweep: [40.0, 60.0, 80.0, 100.0, 150.0, 200.0, 300.0]
    n_milp_checks: 2
    milp_check_q: [25.0, 300.0]
  motion_sets:
    pioneer3dx: {kappa2: 7.4, kappa4: 0.29, v_max: 1.0}
    ch4_linear: {kappa2: 24.67, kappa4: 14.77, v_max: 6.0}

plans:
  # Plans on measured maps: each plan reads the channel stage's fit and predicted map of
  # its campaign(s) and runs one chapter's planner. Every parameter not given takes the library's
  # named default (the dissertation's value, see commaware/<chapter>/plan.py), listed in plan.json.
  predictor: prob_plsh
  # A plan on a measured campaign (no true field) is also checked against the campaign's own readings: cut into
  # spatially blocked folds, each held out in turn, the plan re-made on a map of the other folds and compared with
  # the held-out readings near what it uses, pooled over the folds (validated_on_measurements in plan.json;
  # commaware/plans/validate.py). A plan may override these keys under its own `validation:`.
  validation:
    enabled: true
    folds: 5            # k blocked folds: each map is built from about 4/5 of the readings
    folds_checked: null # how many folds are held out in turn; null: all k (1: a single split, k times cheaper)
    radius_m: null      # held-out readings within this distance of the plan, m; null: the larger of 2 m and the map cell
    seed: 0
  plans:
    example_relay:
      task: relay
      description: "one robotic router between the two 100 mW access points of the example yard (ap1 <-> ap2), M = 4"
      tx: {campaign: example, tx_id: ap1}
      rx: {campaign: example, tx_id: ap2}
      n_routers: 1
    example_drive:
      task: drive
      description: "a Pioneer drives along the north and east fences of the yard and uploads 500 bits/Hz to ap1 within 120 s"
      tx: {campaign: example, tx_id: ap1}
      path_m: [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]]
      q_bits_per_hz: 500.0
      t_tot_s: 120.0
      online: true  # also executed on the campaign's readings along the fences, re-planned as it measures (4.2)
    example_visit:
      task: visit
      description: "a Pioneer visits 7 points of interest of the yard, gathers 50 bits/Hz at each and sends all to ap1 within 300 s"
      tx: {campaign: example, tx_id: ap1}
      start_m: [38.0, 28.0]
      pois_m: [[33.0, 18.0], [26.0, 26.0], [20.0, 16.0], [14.0, 26.0], [8.0, 20.0], [24.0, 8.0], [36.0, 8.0]]
      q_bits_per_hz: 50.0
      t_tot_s: 300.0
      online: true  # re-planned after each POI, (5.29) along each sub-route (5.2.2)
    example_visit_20:
      task: visit
      description: >-
        a Pioneer visits 20 points of interest spread over the yard, gathers 50 bits/Hz at each and sends all
        to ap1 within 300 s; beyond the exact order search, so a local search over visiting orders with a
        certified lower bound on the optimum (status feasible, gap = (energy - bound) / energy)
      tx: {campaign: example, tx_id: ap1}
      start_m: [38.0, 28.0]
      pois_m: [[34.0, 22.0], [30.0, 26.5], [25.0, 22.0], [21.0, 27.0], [16.0, 23.5], [10.0, 26.0], [4.5, 22.0],
               [8.0, 16.0], [14.0, 18.5], [19.5, 14.0], [25.5, 16.5], [31.0, 14.0], [36.5, 10.0], [30.5, 6.0],
               [24.0, 9.5], [18.0, 4.5], [12.5, 10.0], [6.0, 9.0], [27.0, 2.5], [36.0, 3.0]]
      q_bits_per_hz: 50.0
      t_tot_s: 300.0
    example_collect:
      task: collect
      description: "collect from 50 uniformly placed sensors of the yard; n_PL and chi^2 from the ap1 link (Lemma 1), 6.6 parameters"
      tx: {campaign: example, tx_id: ap1}
      layout: {kind: uniform, m_sensors: 50, seed: 1}
    sim_downtown_drive:
      task: drive
      description: "drive on the simulated downtown campaign (5.3 parameters): predicted vs realised energy on the true field"
      tx: {campaign: sim_downtown, tx_id: tx}
      path_m: [[10.0, 50.0], [50.0, 50.0], [50.0, 10.0]]
      q_bits_per_hz: 200.0
      t_tot_s: 150.0
      online: true  # executed on the true field: offline vs re-planned vs hindsight
    danis_relay:
      task: relay
      real: true
      description: >-
        indoor (Danis BLE room, about 20 m x 17 m): one robot relays between two fixed BLE sensors on opposite
        walls (sensor12 <-> sensor32). The beacon's power and the noise are not in the dataset: BLE at its
        low-power setting (-20 dBm) and a -100 dBm receiver noise floor (thermal noise of a 2 MHz channel plus a
        10 dB noise figure) are assumed, so the direct link is marginal and a router matters.
      tx: {campaign: danis_sensor12, tx_id: sensor12}
      rx: {campaign: danis_sensor32, tx_id: sensor32}
      assume: {tx_power_dbm: -20.0, noise_dbm: -100.0}
      n_routers: 1
      window_m: 6.0
    powder_drive:
      task: drive
      real: true
      description: >-
        outdoor (POWDER campus, 462.7 MHz FRS, 1 W): a Pioneer crosses the campus (about 1.1 km) towards the rooftop
        receiver cbrssdr1-honors-comp and uploads 2000 bits/Hz (25 kbit in a 12.5 kHz FRS channel) within
        1500 s. The RSS is uncalibrated: the noise is taken at the radio's floor (-101, where readings stop
        being received), so the CNR is the margin above that floor; sub-trajectories of 50 m (the map cell is
        about 40 m).
      tx: {campaign: powder_cbrssdr1-honors-comp, tx_id: cbrssdr1-honors-comp}
      assume: {noise_dbm: -101.0}
      path_m: [[-600.0, -400.0], [-100.0, -100.0], [400.0, 100.0]]
      q_bits_per_hz: 2000.0
      t_tot_s: 1500.0
      segment_m: 50.0
