# The paper's campaign (Kroll-Rabotin et al., Figure 2): 2 mm glass beads fluidized by water
# in a 10.16 cm pipe, 45 000 beads, at eight superficial velocities from 6 to 22 cm/s, each run
# for 10 s of simulated time and time-averaged over its last 5 s; then the Richardson-Zaki fit
# U = u_t (1 - phi)^n against Zenit et al. (n = 2.4) and the paper's own fit (n = 2.15).
# Checked against workflow/schemas/config.schema.yaml (which documents every key).
#
#   snakemake -j2                   # this campaign (hours: docs/workflow.md)
#   snakemake -j2 --configfile config/smoke.yaml   # a smoke test of the pipeline (a minute)

# run configuration shared by every run (SI; docs/config.md lists its keys)
base_config: config/paper.yaml

# reference exponents, correlations and their citations
literature: config/literature.yaml

# superficial velocities, cm/s; includes the paper's three cases (9.45, 15.25, 18.14).
# With u_t = 0.27 m/s and n = 2.4 they span phi = 0.47 (6 cm/s) to 0.08 (22 cm/s); the bed
# (H = 2.33 cm / phi) stays below 30 cm of the 49.6 cm pipe.
velocities: [6.0, 8.0, 9.45, 12.0, 15.25, 18.14, 20.0, 22.0]

# overrides of base_config for every run (dotted keys, passed as `fluidbed run --set`).
# The bed expands from its initial packing within ~1-2 s after the 0.75 s inlet ramp;
# 5 s of start-up are discarded and the last 5 s averaged (333 samples at 15 ms).
set:
  run.duration: 10.0
  run.averaging_start: 5.0
  run.sample_interval: 0.015
  run.snapshot_times: [5.0, 7.5, 10.0]

# numba threads per simulation job: -j2 on two cores runs two runs side by side
threads: 1

fit:
  weighted: true           # weight by each point's time-averaging standard error
  exclude_velocities: []   # cm/s, left out of the fit but still plotted

plots:
  snapshot_velocities: [9.45, 15.25, 18.14]   # the paper's Figure 1
