# The paper's campaign made small, so the whole pipeline runs in minutes on 2 cores (CI):
#
#   snakemake -j2 --configfile config/quick.yaml
#
# Snakemake merges this file over config/config.yaml: keys given here replace the campaign's,
# and `set` entries are added to (or replace) the campaign's `set`. The bead, fluid, grid
# spacing and time step stay the paper's; fewer beads in a narrower, shorter pipe, run for a
# short time. The bed is then only a few bead layers deep and barely steady: the fitted n is a
# smoke test of the pipeline, not a result.

velocities: [6.0, 8.0, 9.45, 12.0, 15.25, 18.14, 22.0]

set:
  particles.count: 2000        # beads (paper: 45 000)
  pipe.diameter: 0.031         # m = 8.0 cells (paper: 10.16 cm)
  pipe.height: 0.2326          # m = 60 cells: above the tallest bed (2000 beads: 1.2 cm / phi)
  inlet.ramp_time: 0.2         # s
  run.duration: 1.5            # s
  run.averaging_start: 0.75    # s
  run.sample_interval: 0.015   # s
  run.snapshot_times: [1.5]    # s
