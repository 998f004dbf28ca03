# Paper-scale Monte Carlo sizes: an overlay on config/config.yaml,
#   snakemake --cores N all --configfile config/paper.yaml
#   snakemake --workflow-profile profiles/slurm all --configfile config/paper.yaml   (a cluster; docs/cluster.md)
# Only the Monte Carlo sizes change; every model parameter stays as in config/config.yaml. Where the
# dissertation gives no count, the 100 runs it states for Fig. 5.4 are used (noted per key).
# Cost and how it spreads over nodes: docs/cluster.md.

router:
  window:
    # Figs 3.5-3.7 and 3.16 are "averaged over several runs of different channel samples ... as well as
    # random initial router position" (3.3.1, 3.4): 100 channel draws x 20 random starts, step 0.4 m.
    n_draws: 100
    common: {n_starts: 20}

fixed_path:
  # Ch. 4 uses one measured downtown waveform (4.3); the reproduction draws channels with the same
  # statistics and reports the spread: 100 draws, as for Fig. 5.4.
  n_draws: 100

site_visit:
  go:
    # Fig. 5.4: "we average the performance over 100 runs of independent channel samples" (5.3).
    n_draws: 100

clustering:
  # Ch. 6 gives no count of sensor placements; 100 per configuration, as for Fig. 5.4 (the figures'
  # expected costs then carry a 95 % interval of about +-2 % of their spread).
  n_draws: 100

channel:
  # Issue 14, point 3: the real datasets evaluated at full size (every sample of every link, blocked CV on
  # the whole link; gstools too), and the stress set without caps.
  quality:
    max_link_points: null
    max_cv_points: null
  stress:
    max_cv_points: null
    max_link_points: null
  scaling:
    gstools_max_m: null
