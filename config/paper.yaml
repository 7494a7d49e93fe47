# The paper's case: Kroll-Rabotin et al., LES of a solid-liquid fluidized bed (Table 1).
# 2 mm glass beads fluidized by water in a 10.16 cm pipe. SI units throughout; the
# conversion to lattice units is solver/units.py (docs/model.md §8). Every key is listed
# in docs/config.md with its unit, default and limits; omitted keys take those defaults.

fluid:
  density: 1000.0              # kg/m3, water                      -> rho_f = 8 (lattice convention)
  kinematic_viscosity: 1.0e-6  # m2/s, water                       -> nu = 9.985e-6 (Table 1: 1e-5)

particles:
  count: 45000                 # beads (paper, Figure 1)
  radius: 1.0e-3               # m, 2 mm diameter                  -> r_p = 0.258
  density: 2540.0              # kg/m3, glass (Hashemi 2012)       -> rho_p = 20.32 (Table 1: 20.3)
  restitution: 0.97            # Table 1 "k", read as a velocity restitution (docs/model.md §11.6)
  restitution_is_energy_ratio: false
  friction: 0.3                # Table 1 f_c (Coulomb)
  stiffness: 16.7              # N/m                               -> sigma = 0.0516 (Table 1)

pipe:
  diameter: 0.1016             # m, 10.16 cm                       -> 26.21 cells, 28 x 28 section, 540 fluid nodes
  height: 0.4961               # m = 128 dx: > 3x the tallest expected bed (about 15 cm, docs/model.md §7.4, 9)

inlet:
  superficial_velocity: 0.1525 # m/s, the paper's middle case      -> U = 5.902e-3 (u_0 = 6.267e-3)
  ramp_time: 0.75              # s = 5000 steps: avoids the start-up acoustic mode (docs/model.md §7.2)

gravity: 9.81                  # m/s2, acting in -z                -> g = 5.695e-5 (Table 1: 5.69e-5)

numerics:
  particle_radius_cells: 0.258 # r_p / dx (Table 1): dx = 3.876 mm
  time_step: 150.0e-6          # s (Table 1: dt = 150 us)
  lattice: D3Q19               # the paper used FCHC18 (Eggels & Somers); D3Q19 is the standard choice
  collision: hybrid            # hybrid regularized, sigma 0.99: stable at tau_0 - 1/2 = 3e-5 (docs/model.md §7.2)
  hybrid_sigma: 0.99
  smagorinsky_constant: 0.1    # paper
  dem_substeps: 2              # 26 sub-steps per pair contact; the bed agrees with 10 to 1 % (README)
  drag_law: richardson_zaki    # chosen a priori over Re_t 10-5000 (docs/model.md §4.1)
  precision: float32           # the bed within 0.5 % of float64, the step 12 % cheaper (README, convergence study)
  exclude_self_volume: false   # the paper keeps a bead's own volume in the hindrance it feels
  outlet: extrapolation        # anchored outlet; the paper's zero gradient drifts (docs/model.md §7.3)
  forces:
    drag: true
    shear_lift: true
    rotation_lift: true
    added_mass: true
    stress_gradient: false     # rho_f Du/Dt: unstable explicit in dense beds (docs/coupling.md)
    gravity: true
    rotational_drag: true

run:
  # 10 s = 66 667 steps. The bed expands from its initial packing on the time scale
  # H / U ~ 1 s (H ~ 11 cm at 15 cm/s) after the 0.75 s ramp; the first 5 s are discarded
  # as start-up, leaving a 5 s averaging window (about 9 fluid residence times in the bed,
  # 333 samples at 15 ms).
  duration: 10.0               # s
  averaging_start: 5.0         # s
  sample_interval: 0.015       # s = 100 steps
  seed: 12345
  snapshot_times: [5.0, 7.5, 10.0]  # s: Figure 1 style central-plane snapshots
  checkpoint_interval: 600.0   # s of wall clock
  threads: 0                   # 0 = all cores
