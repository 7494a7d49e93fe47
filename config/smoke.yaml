# A smoke test of the pipeline, not a measurement: every rule of the campaign runs with the real
# solver in about a minute on 2 cores (CI and the workflow tests):
#
#   snakemake -j2 --configfile config/smoke.yaml
#
# Snakemake merges this file over config/config.yaml: keys given here replace the campaign's,
# and `set` entries are added to (or replace) the campaign's `set`. The bead, fluid, grid
# spacing and time step stay the paper's; 500 beads in a 3.1 cm (8-cell) pipe, 0.8 s each.
# The bed is a few bead layers deep and has not reached a steady state by 0.8 s, so the fitted
# n means nothing: richardson_zaki.json and the fluidization figure say so (`purpose`).

purpose: smoke test

velocities: [6.0, 8.0, 9.45, 12.0, 15.25, 18.14, 22.0]

set:
  particles.count: 500         # beads (paper: 45 000)
  pipe.diameter: 0.031         # m = 8.0 cells (paper: 10.16 cm)
  pipe.height: 0.2326          # m = 60 cells: above the tallest bed (about 3 cm here)
  inlet.ramp_time: 0.2         # s
  run.duration: 0.8            # s = 5333 steps
  run.averaging_start: 0.4     # s
  run.sample_interval: 0.015   # s
  run.snapshot_times: [0.8]    # s

# Unweighted: a bed that has not fluidized in 0.8 s (6 and 8 cm/s in this pipe) has a
# time-averaging standard error near 1e-6 and would carry the whole weighted fit.
fit:
  weighted: false
