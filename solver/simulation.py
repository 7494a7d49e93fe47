"""The fluidized bed: four-way coupled LES-LBM + DEM time loop (docs/model.md §3.6) and its runner.

``FluidizedBed`` owns the state (fluid, particles, coupling fields) and advances it one fluid
step at a time in the order of docs/model.md §3.6:

  (1) deposit phi^n from x_p^n; (2) f_phi; (3) interpolate u, curl u, Du/Dt, phi to the particles
  and evaluate the fluid forces; (4) assemble the fluid force field (back-coupling; the inlet plane
  is overridden inside the fluid kernel); (5) collide, stream, boundaries; (6) N_sub DEM
  sub-steps with the fluid forces frozen; (7) keep u^n for the next Du/Dt.

``run`` drives a configured bed to the end with the callbacks a long run needs: progress
(steps, simulated seconds, bed height, ETA), sampling of the time averages, snapshots, a
watchdog that stops an unstable run with when and where, and checkpoints that make a killed run
resumable bit-for-bit. It returns the result as an xarray Dataset (SI units) and writes it
atomically.
"""

from __future__ import annotations

import json
import logging
import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import boundaries, checkpoint, contacts, coupling, diagnostics, forces, packing, particles
from .errors import OutputWriteError
from .fluid import FluidSolver
from .runlock import OutputLock

logger = logging.getLogger(__name__)

# config drag-form names -> the particle module's codes (docs/model.md §4.1)
DRAG_FORMS = {"superficial": "DF", "paper": "paper", "mixed": "mixed"}

# watchdog limits (docs/model.md §2 guards; issue 4/7)
DENSITY_BAND = 0.02
MACH_LIMIT = 0.1


class SimulationUnstable(RuntimeError):
    """The watchdog found a fatal condition; the message says what, when and where."""


@dataclass
class StepRecord:
    """What the last step measured that the watchdog and the progress line use."""

    max_overlap_ratio: float = 0.0
    clipped_particles: int = 0
    slot_overflow: int = 0


class FluidizedBed:
    """Fluid + particles + coupling in lattice units, advanced by :meth:`step`.

    ``params`` is a :class:`solver.units.LatticeParameters`. ``position`` (N, 3) optionally
    replaces the seeded initial packing (tests use it). Unless ``particle_sort_interval`` is 0
    the beads are kept in the lattice's memory order, so ``particles.position[i]`` is the bead
    that started as row ``particles.particle_id[i]``."""

    def __init__(self, params, position=None):
        self.params = params
        p = params
        geometry = boundaries.stepped_pipe(p.pipe_diameter_cells, p.nz, inlet_plane=p.inlet_plane)
        if geometry.fluid_nodes_per_section != p.fluid_node_count:
            raise RuntimeError("pipe geometry and unit conversion disagree on the fluid-node count "
                               f"({geometry.fluid_nodes_per_section} != {p.fluid_node_count})")
        self.geometry = geometry
        self.lattice_cs2 = p.cs2
        inlet = boundaries.InletForcing.for_pipe(geometry, p.superficial_velocity,
                                                 ramp_steps=p.ramp_steps, lattice=p.lattice)
        outlet = boundaries.Outlet(closure=p.outlet, density=p.rho_f)
        self.fluid = FluidSolver(geometry.solid_mask, p.nu, lattice=p.lattice,
                                 collision=p.collision, smagorinsky_constant=p.smagorinsky_constant,
                                 hybrid_sigma=p.hybrid_sigma, inlet=inlet, outlet=outlet,
                                 density=p.rho_f, dtype=p.dtype)
        self.walls = contacts.PipeWalls(geometry.axis[0], geometry.axis[1], geometry.wall_radius,
                                          geometry.particle_floor, geometry.particle_ceiling)
        switches = dict(p.forces)
        self.particle_parameters = particles.ParticleParameters(
            radius=p.r_p, particle_density=p.rho_p, fluid_density=p.rho_f, viscosity=p.nu,
            normal_stiffness=p.k_n, restitution=p.restitution, friction=p.friction,
            added_mass_coefficient=p.added_mass_coefficient, gravity_acceleration=p.gravity_vector,
            drag=switches["drag"], shear_lift=switches["shear_lift"],
            rotation_lift=switches["rotation_lift"], added_mass=switches["added_mass"],
            stress_gradient=switches["stress_gradient"], gravity=switches["gravity"],
            rotational_drag=switches["rotational_drag"], drag_form=DRAG_FORMS[p.drag_form],
            mass_model="virtual", dem_substeps=p.dem_substeps)
        if position is None:
            position = packing.pack_beads(p.particle_count, p.r_p, self.walls, seed=p.seed)
        self.particles = particles.ParticleState(position)
        n = self.particles.n
        self.volume = np.full(n, self.particle_parameters.volume)
        # beads kept in the lattice's memory order (a relabelling; particle_id tracks them)
        self.particle_sort_interval = int(p.particle_sort_interval)
        if self.particle_sort_interval > 0:
            self.sort_particles()
        self.coupling = coupling.CouplingWorkspace(geometry.solid_mask, n, dtype=p.dtype,
                                                   inlet_plane=geometry.inlet_plane)
        # per-particle interpolated fields (structure of arrays)
        self.u_p = np.zeros((n, 3))
        self.vorticity_p = np.zeros((n, 3))
        self.material_acceleration_p = np.zeros((n, 3))
        self.phi_p = np.zeros(n)
        self.self_phi_p = np.zeros(n)
        self.mixture_phi_p = np.zeros(n)
        self.forces_out = forces.FluidParticleForces(np.zeros((n, 3)), np.zeros((n, 3)),
                                                     np.zeros((n, 3)), 0)
        self.step_index = 0
        self.acceleration_filter_steps = float(p.acceleration_filter_steps)
        self.coupling_smoothing = float(p.coupling_smoothing)
        pp = self.particle_parameters
        # which acceleration terms of F_h the fluid does not receive (coupling.exchange_force)
        self.stress_gradient_removed = 1.0 if pp.stress_gradient else 0.0
        self.added_mass_removed = (pp.added_mass_coefficient
                                   if pp.added_mass and not p.added_mass_reaction else 0.0)
        self.reaction_buffer = np.zeros((n, 3))
        self.last = StepRecord()
        # phi^(n-1) = phi^n at the start: no spurious f_phi from an empty previous field
        self.coupling.update_weights(self.particles.position)
        self.coupling.deposit(self.volume)
        self.coupling.phi_previous[...] = self.coupling.phi
        # u^(n-1) = u^n at the start (no spurious Du/Dt); from then on the fluid's second
        # velocity buffer holds it: the velocity each step read for its finite-difference strain
        self.fluid.previous_velocity[...] = self.fluid.velocity
        # the slab of layers the coupling's grid passes cover (coupling.active_layers)
        self.coupling_layer_margin = COUPLING_LAYER_MARGIN
        self._bead_layers = coupling.bead_layers(self.particles.position[:, 2])
        self.active_layers = (0, geometry.solid_mask.shape[2])

    # ------------------------------------------------------------------ one fluid step
    def step(self):
        """One fluid step, phase by phase in the order of docs/model.md §3.6."""
        for _, phase in self.phases():
            phase()
        self.step_index += 1

    def phases(self):
        """(name, callable) of each phase of a step; benchmarks/coupled.py times them."""
        return (("deposit", self._deposit), ("mass_source", self._mass_source),
                ("fields", self._fields), ("interpolate", self._interpolate),
                ("forces", self._forces), ("back_coupling", self._back_coupling),
                ("fluid", self.fluid.step), ("dem", self._dem))

    def _deposit(self):
        # (1) phi^n from x^n (the first step reuses the initial deposit)
        if self.step_index > 0:
            if self.particle_sort_interval and self.step_index % self.particle_sort_interval == 0:
                self.sort_particles()
            self.coupling.update_weights(self.particles.position)
            self.coupling.deposit(self.volume)
        now = coupling.bead_layers(self.particles.position[:, 2])
        self.active_layers = coupling.active_layers(now, self._bead_layers,
                                                    self.coupling_layer_margin,
                                                    self.coupling.phi.shape[2],
                                                    bool(self.coupling.periodic[2]))
        self._bead_layers = now

    def sort_particles(self):
        """Relabel the beads in the lattice's memory order (``coupling.cell_order``).

        Only labels change: the per-bead state, with its contact history, moves with the bead,
        and ``particles.particle_id`` keeps each bead's index in the initial array. The per-bead
        arrays used within a step (interpolated fields, forces) are rewritten before they are
        read, and the coupling weights are recomputed after this call, so nothing else moves.
        Random bead order made the coupling gathers and the contact loop up to 3 and 1.4 times
        slower than this order (docs/performance.md)."""
        order = coupling.cell_order(self.particles.position, self.geometry.solid_mask.shape)
        self.particles.reorder(order)
        self.volume = np.ascontiguousarray(self.volume[order])

    def _mass_source(self):
        # (2) f_phi = rho/(1-phi) D phi/Dt (§3.1, corrected sign)
        fl, cp = self.fluid, self.coupling
        coupling.volume_mass_source(cp.phi, cp.phi_previous, fl.velocity, fl.density, cp.solid,
                                    cp.periodic, cp.inlet_plane, fl.mass_source,
                                    *self.active_layers)

    def _fields(self):
        # (3a) nodal curl u and Du/Dt.
        # Du/Dt from one-step differences is dominated by the period-2 (Nyquist) content of the
        # coupled velocity, which it doubles; fed to the beads through the added-mass and
        # stress-gradient terms and back through their drag, that mode was measured to grow
        # ~3 % per step near the wall of a dense bed. An exponential average over
        # ``acceleration_filter_steps`` steps (default 25 = 3.75 ms, against a bead response
        # time of ~370 steps) removes it; the beads still see every physical acceleration.
        # The average is taken in the same pass (no separate raw field).
        fl, cp = self.fluid, self.coupling
        weight = 1.0 / self.acceleration_filter_steps if self.acceleration_filter_steps > 1 else 1.0
        coupling.vorticity_and_material_acceleration(fl.velocity, fl.previous_velocity, cp.phi,
                                                     cp.solid, cp.periodic,
                                                     cp.material_acceleration_filtered,
                                                     cp.node_fields, weight, *self.active_layers)

    def _interpolate(self):
        # (3b) fluid quantities at the particle centres, same weights as the deposit (§3.5)
        cp = self.coupling
        # the beads see the mean of the last two fluid velocities. At the staircase wall of the
        # paper's bed (phi ~ 0.6 at a node) the LB velocity carried a period-2 oscillation in
        # time (sign flipping every step, an LB mode that tau_eff -> 1/2 barely damps); a drag
        # evaluated from one step's velocity and applied at the next then pushed the fluid
        # along its new velocity and pumped the mode by ~2 % per step (Mach 0.175 at step
        # 4200, docs/coupling.md). The two-step mean removes that mode from the coupling and
        # lags the physical velocity by half a step (75 us, against a bead response time of
        # ~55 ms).
        coupling.interpolate_coupling_fields(
            cp.node_fields, cp.nodes, cp.weights, self.volume, self.params.exclude_self_volume,
            self.u_p, self.vorticity_p, self.material_acceleration_p, self.phi_p,
            self.self_phi_p, self.mixture_phi_p)  # §3.2 switch: a bead does not hinder itself

    def _forces(self):
        # (3c) the fluid forces and torques on the particles (§4, §5)
        forces.fluid_particle_forces(self.particles, self.particle_parameters, self.u_p,
                                     self.vorticity_p, self.material_acceleration_p, self.phi_p,
                                     out=self.forces_out, mixture_solids_fraction=self.mixture_phi_p)

    def _back_coupling(self):
        # (4) back-coupling force field on the fluid (inlet plane overridden in the kernel).
        # The exchange force leaves out, by default, the terms proportional to the fluid and
        # bead accelerations (see coupling.exchange_force for why).
        fl, cp, st = self.fluid, self.coupling, self.particles
        pp = self.particle_parameters
        out = self.forces_out
        coupling.exchange_force(out.fluid_force_on_particle, self.material_acceleration_p,
                                st.previous_acceleration, pp.fluid_density * pp.volume,
                                self.stress_gradient_removed, self.added_mass_removed,
                                self.reaction_buffer)
        # the reaction as momentum G = (1 - phi) F, smoothed (share 0: none), then divided by
        # (1 - phi) once into the fluid's force density
        k_first, k_end = self.active_layers
        cp.force_scratch[..., k_first:k_end] = 0.0  # zero outside: see coupling.active_layers
        coupling.spread_reaction_momentum(cp.nodes, cp.weights, self.reaction_buffer,
                                          cp.force_scratch)
        coupling.momentum_to_force(cp.force_scratch, cp.phi, cp.excluded, cp.periodic,
                                   self.coupling_smoothing, fl.force, k_first, k_end)

    def _dem(self):
        # (6) DEM sub-steps with the fluid forces frozen
        out = self.forces_out
        diag = particles.advance_particles(self.particles, self.particle_parameters, self.walls,
                                           out.particle_force, out.fluid_torque,
                                           warn=False)  # the run's Watchdog reports overlaps
        self.last = StepRecord(diag.max_overlap_ratio, out.n_clipped, diag.slot_overflow)

    # ------------------------------------------------------------------ measures
    def bed_height(self):
        return diagnostics.bed_height(self.particles.position[:, 2], self.walls.z_floor)

    def bed_solids_fraction(self, height=None):
        h = self.bed_height() if height is None else height
        return diagnostics.bed_solids_fraction(self.particles.n, self.particle_parameters.volume,
                                               self.walls.radius, h)

    def central_plane_solids_fraction(self):
        """phi on the plane y = axis through the pipe axis (between two node rows: averaged)."""
        j = int(math.floor(self.geometry.axis[1]))
        phi = self.coupling.phi
        if self.geometry.axis[1] == j:
            return phi[:, j, :].copy()
        return 0.5 * (phi[:, j, :] + phi[:, j + 1, :])

    # ------------------------------------------------------------------ checkpoint state
    def state_arrays(self):
        fl, st, cp = self.fluid, self.particles, self.coupling
        return {
            "step_index": np.array(self.step_index),
            "fluid_time_step": np.array(fl.time_step),
            # the stored f - w rho_0 itself
            "fluid_f_deviation": fl.population_deviation, "fluid_u": fl._u[fl._current],
            "fluid_u_other": fl.previous_velocity, "fluid_density": fl.density,
            "fluid_eddy_viscosity": fl.eddy_viscosity,
            # the last mass source: the next one reads it (the node's mass before the step)
            "fluid_mass_source": fl.mass_source,
            # every attribute of the particle state, scratch and neighbour list included: the
            # summation order of contact forces follows the list, so bit-identical restarts
            # need it as it was
            **{f"particle_{k}": np.asarray(v) for k, v in vars(st).items()
               if isinstance(v, (np.ndarray, bool, int, float)) and k not in st.SCRATCH},
            "phi": cp.phi, "phi_previous": cp.phi_previous,
            "material_acceleration_filtered": cp.material_acceleration_filtered,
            "bead_layers": np.array(self._bead_layers),
        }

    def load_state_arrays(self, s):
        """Restore the state of :meth:`state_arrays` (a checkpoint of the current format:
        solver.checkpoint refuses any other before this is reached)."""
        fl, st, cp = self.fluid, self.particles, self.coupling
        self.step_index = int(s["step_index"])
        fl.time_step = int(s["fluid_time_step"])
        fl.population_deviation[...] = s["fluid_f_deviation"]
        fl._u[fl._current][...] = s["fluid_u"]
        fl.previous_velocity[...] = s["fluid_u_other"]
        fl.density[...] = s["fluid_density"]
        fl.eddy_viscosity[...] = s["fluid_eddy_viscosity"]
        fl.mass_source[...] = s["fluid_mass_source"]
        for key, value in s.items():
            if key.startswith("particle_"):
                name = key[len("particle_"):]
                current = getattr(st, name)
                if isinstance(current, np.ndarray):
                    setattr(st, name, np.array(value, dtype=current.dtype))
                else:
                    setattr(st, name, type(current)(value))
        cp.phi[...] = s["phi"]
        cp.phi_previous[...] = s["phi_previous"]
        cp.material_acceleration_filtered[...] = s["material_acceleration_filtered"]
        self._bead_layers = tuple(int(k) for k in s["bead_layers"])
        cp.update_weights(st.position)


# layers the coupling's grid passes cover beyond the beads' own (coupling.active_layers): the
# filtered Du/Dt keeps its 25-step average running there, and a bead needs thousands of steps
# to cross them
COUPLING_LAYER_MARGIN = 8

# ---------------------------------------------------------------------- watchdog
#: the watchdog's warning kinds: what happened, and what its worst value measures
WARNING_KINDS = {
    "overlap_above_5_percent": ("particle overlap above 5 % of the radius", "overlap / r_p"),
    "solids_fraction_clipped": ("solids fraction clipped at 0.62 for the closures", "beads clipped"),
    "contact_slot_overflow": ("contact history overflow", "contacts dropped"),
    "fluid_mass_drift_above_1_percent": ("fluid mass drift above 1 %", "|drift|"),
}
@dataclass
class Watchdog:
    """Checks the state every ``interval`` steps (docs/model.md §2 guards, issue 7).

    Fatal: NaN/inf, density outside rho_0 (1 +- 2 %), Mach above 0.1, a particle outside the
    walls. Counted warnings: overlap above 5 % of r_p, phi clipped, contact-slot overflow, fluid
    mass drift above 1 %. Each kind is logged once, when it first happens; ``warnings`` counts the
    steps (checks, for the drift) it happened in, ``worst`` keeps its worst value and
    ``first_step`` the step it first happened at; :meth:`summary_lines` gives one line per kind
    for the end of the run, and the result file's attributes hold all three."""

    interval: int = 50
    warnings: dict = field(default_factory=lambda: {kind: 0 for kind in WARNING_KINDS})
    worst: dict = field(default_factory=dict)
    first_step: dict = field(default_factory=dict)
    reference_mass: float = float("nan")
    # relative change of the fluid mass sum (1 - phi) rho since the first check
    fluid_mass_drift: float = 0.0

    def _count(self, kind: str, value: float, step: int):
        self.warnings[kind] += 1
        if kind not in self.first_step:
            self.first_step[kind] = step
            logger.warning("%s at step %d: %s %.3g; further occurrences are counted, not logged "
                           "(summary at the end of the run)", WARNING_KINDS[kind][0], step,
                           WARNING_KINDS[kind][1], value)
        self.worst[kind] = max(self.worst.get(kind, value), value)

    def note_step(self, bed: FluidizedBed):
        last = bed.last
        if last.max_overlap_ratio > particles.OVERLAP_WARNING_RATIO:
            self._count("overlap_above_5_percent", last.max_overlap_ratio, bed.step_index)
        if last.clipped_particles:
            self._count("solids_fraction_clipped", last.clipped_particles, bed.step_index)
        if last.slot_overflow:
            self._count("contact_slot_overflow", last.slot_overflow, bed.step_index)

    def summary_lines(self) -> list[str]:
        """One line per kind that happened: its count, its worst value and its first step."""
        return [f"{WARNING_KINDS[kind][0]}: {count} times, worst {WARNING_KINDS[kind][1]} "
                f"{self.worst[kind]:.3g}, first at step {self.first_step[kind]}"
                for kind, count in self.warnings.items() if count]

    def check(self, bed: FluidizedBed):
        p = bed.params
        fl = bed.fluid
        when = f"step {bed.step_index} (t = {bed.step_index * p.dt:.4f} s)"
        fluid = ~bed.geometry.solid_mask
        rho = fl.density
        u = fl.velocity

        def where(index):
            i, j, k = (int(v) for v in index)
            return (f"node ({i}, {j}, {k}) = x {(i - bed.walls.axis_x) * p.dx * 100:.2f} cm, "
                    f"y {(j - bed.walls.axis_y) * p.dx * 100:.2f} cm, "
                    f"z {(k - bed.walls.z_floor) * p.dx * 100:.2f} cm above the inlet screen")

        finite = np.isfinite(rho) & np.isfinite(u).all(axis=0)
        if not finite[fluid].all():
            bad = np.argwhere(fluid & ~finite)[0]
            raise SimulationUnstable(f"NaN or infinity in the fluid at {when}, {where(bad)}")
        low, high = p.rho_f * (1 - DENSITY_BAND), p.rho_f * (1 + DENSITY_BAND)
        out_of_band = fluid & ((rho < low) | (rho > high))
        if out_of_band.any():
            bad = np.argwhere(out_of_band)[0]
            raise SimulationUnstable(
                f"fluid density {float(rho[tuple(bad)]):.5g} outside {p.rho_f:g} (1 +- "
                f"{DENSITY_BAND:.0%}) at {when}, {where(bad)}")
        speed2 = (u.astype(np.float64) ** 2).sum(axis=0)
        k = int(np.argmax(speed2))
        mach = math.sqrt(speed2.flat[k] / p.cs2)
        if mach > MACH_LIMIT:
            bad = np.unravel_index(k, speed2.shape)
            raise SimulationUnstable(f"Mach number {mach:.3g} above {MACH_LIMIT} at {when}, "
                                     f"{where(bad)}")
        # fluid mass in the pipe, sum (1 - phi) rho: open ends let it move, but a steady bed
        # keeps it; a drift means the boundaries or f_phi leak (counted, not fatal)
        mass = float(((1.0 - bed.coupling.phi) * rho)[fluid].sum())
        if not self.reference_mass == self.reference_mass:
            self.reference_mass = mass
        self.fluid_mass_drift = mass / self.reference_mass - 1.0
        if abs(self.fluid_mass_drift) > 0.01:
            self._count("fluid_mass_drift_above_1_percent", abs(self.fluid_mass_drift), bed.step_index)
        x = bed.particles.position
        if not np.isfinite(x).all() or not np.isfinite(bed.particles.velocity).all():
            bad = int(np.argwhere(~np.isfinite(x).all(axis=1) |
                                  ~np.isfinite(bed.particles.velocity).all(axis=1))[0, 0])
            raise SimulationUnstable(f"particle {bad} has a non-finite state at {when}")
        w = bed.walls
        r = np.hypot(x[:, 0] - w.axis_x, x[:, 1] - w.axis_y)
        escaped = (r > w.radius) | (x[:, 2] < w.z_floor) | (x[:, 2] > w.z_ceiling)
        if escaped.any():
            bad = int(np.argmax(escaped))
            raise SimulationUnstable(
                f"particle {bad} escaped the walls at {when}: r = {r[bad]:.3f}, "
                f"z = {x[bad, 2]:.3f} cells (wall radius {w.radius:.3f}, floor {w.z_floor}, "
                f"ceiling {w.z_ceiling})")
        return mach


# ---------------------------------------------------------------------- progress
class Progress:
    """Progress lines: steps, simulated seconds, bed height, ETA. Every ``tty_every`` seconds
    on a terminal, every ``log_every`` seconds otherwise (a redirected log is not flooded)."""

    def __init__(self, total_steps, dt, start_step=0, tty_every=5.0, log_every=60.0):
        self.total = total_steps
        self.dt = dt
        self.every = tty_every if sys.stderr.isatty() else log_every
        self.t0 = time.perf_counter()
        self.start_step = start_step
        self.last = -1e30

    def __call__(self, step, bed: FluidizedBed, force=False):
        now = time.perf_counter()
        if not force and now - self.last < self.every:
            return
        self.last = now
        done = step - self.start_step
        elapsed = now - self.t0
        rate = done / elapsed if elapsed > 0 and done > 0 else float("nan")
        eta = (self.total - step) / rate if rate == rate and rate > 0 else float("nan")
        h = bed.bed_height()
        logger.info("step %d/%d  t = %.3f s  bed height %.2f cm  phi_bed %.3f  %.1f steps/s  "
                    "ETA %s", step, self.total, step * self.dt, h * bed.params.dx * 100,
                    bed.bed_solids_fraction(h), rate, _format_seconds(eta))


def _format_seconds(s):
    if not s == s or s == float("inf"):
        return "?"
    s = int(round(s))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


# ---------------------------------------------------------------------- run recorder
class Recorder:
    """Time series, time averages and snapshots collected during a run (lattice units)."""

    def __init__(self, bed: FluidizedBed, n_radial=8):
        g = bed.geometry
        self.binning = diagnostics.RadialBinning.for_section(
            g.solid_mask[:, :, 0], g.axis[0], g.axis[1], g.wall_radius, n_radial)
        self.averager = diagnostics.TimeAverager(g.solid_mask.shape, self.binning)
        self.eddy_ratio_sum = np.zeros(g.solid_mask.shape[2])
        self.series = {"time_step": [], "bed_height": [], "bed_solids_fraction": [],
                       "max_mach_number": [], "max_overlap_ratio": [], "fluid_mass_drift": []}
        self.snapshots = {}

    def sample_series(self, bed: FluidizedBed, mach, fluid_mass_drift):
        h = bed.bed_height()
        s = self.series
        s["time_step"].append(bed.step_index)
        s["bed_height"].append(h)
        s["bed_solids_fraction"].append(bed.bed_solids_fraction(h))
        s["max_mach_number"].append(mach)
        s["max_overlap_ratio"].append(bed.last.max_overlap_ratio)
        s["fluid_mass_drift"].append(fluid_mass_drift)
        return h

    def sample_average(self, bed: FluidizedBed, height):
        fl = bed.fluid
        self.averager.add(bed.coupling.phi, fl.velocity, fl.density, bed.params.rho_f,
                          bed.params.cs2, bed.particles.position, bed.particles.velocity, height)
        self.eddy_ratio_sum += self.binning.section_average(fl.eddy_viscosity) / bed.params.nu

    def snapshot(self, bed: FluidizedBed):
        self.snapshots[bed.step_index] = bed.central_plane_solids_fraction()

    def state(self):
        s = {f"avg_{k}": v for k, v in self.averager.state().items()}
        s["eddy_ratio_sum"] = self.eddy_ratio_sum
        for k, v in self.series.items():
            s[f"series_{k}"] = np.asarray(v, dtype=np.int64 if k == "time_step" else np.float64)
        steps = sorted(self.snapshots)
        s["snapshot_steps"] = np.asarray(steps, dtype=np.int64)
        if steps:
            s["snapshot_fields"] = np.stack([self.snapshots[k] for k in steps])
        return s

    def load_state(self, s):
        self.averager.load_state({k[4:]: s[k] for k in s if k.startswith("avg_")})
        self.eddy_ratio_sum[...] = s["eddy_ratio_sum"]
        for k in self.series:
            self.series[k] = list(s[f"series_{k}"].tolist())
        self.snapshots = {int(k): s["snapshot_fields"][n]
                          for n, k in enumerate(s["snapshot_steps"])}


# ---------------------------------------------------------------------- checkpoints
def checkpoint_arrays(bed: FluidizedBed, recorder: Recorder, watchdog: Watchdog,
                      config_dict: dict) -> dict:
    """Everything a resumed run needs, as named arrays (solver.checkpoint writes them)."""
    arrays = {f"bed_{k}": v for k, v in bed.state_arrays().items()}
    arrays.update({f"rec_{k}": v for k, v in recorder.state().items()})
    arrays["config_json"] = np.array(json.dumps(config_dict, sort_keys=True))
    arrays["warnings_json"] = np.array(json.dumps(watchdog.warnings))
    arrays["warnings_worst_json"] = np.array(json.dumps(watchdog.worst))
    arrays["warnings_first_step_json"] = np.array(json.dumps(watchdog.first_step))
    arrays["watchdog_reference_mass"] = np.array(watchdog.reference_mass)
    return arrays


def restore_checkpoint(members: dict, bed: FluidizedBed, recorder: Recorder, watchdog: Watchdog):
    """Load the arrays of :func:`checkpoint_arrays` back into a freshly built run."""
    bed.load_state_arrays({k[4:]: v for k, v in members.items() if k.startswith("bed_")})
    recorder.load_state({k[4:]: v for k, v in members.items() if k.startswith("rec_")})
    watchdog.warnings.update(json.loads(str(members["warnings_json"])))
    watchdog.worst.update(json.loads(str(members["warnings_worst_json"])))
    watchdog.first_step.update(json.loads(str(members["warnings_first_step_json"])))
    watchdog.reference_mass = float(members["watchdog_reference_mass"])


def _save_checkpoint(path: Path, bed, recorder, watchdog, config_dict):
    checkpoint.save(path, checkpoint_arrays(bed, recorder, watchdog, config_dict))
    logger.info("checkpoint written at step %d: %s", bed.step_index, path)


# ---------------------------------------------------------------------- the runner
class Interrupted(RuntimeError):
    """SIGTERM or SIGINT arrived; a checkpoint of the last completed step was written."""

    def __init__(self, signum, step):
        super().__init__(f"stopped by signal {signum} after step {step}; rerun the same "
                         "command to resume from the checkpoint")
        self.signum = signum


class _StopRequests:
    """SIGTERM (a scheduler's or Snakemake's kill) and SIGINT only set a flag: the loop finishes
    the step in progress, so the checkpoint written on the way out is a consistent state."""

    def __init__(self):
        self.signum = None
        self._previous = {}

    def __enter__(self):
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                self._previous[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not in the main thread: signals stay as they are
                pass
        return self

    def _handler(self, signum, frame):
        self.signum = signum

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        return False


@dataclass(frozen=True)
class RunFiles:
    """Where a run writes: its result, its checkpoint, and what to do with an existing one."""

    out: Path
    checkpoint: Path
    restart: bool = False  # ignore an existing checkpoint
    keep_checkpoint: bool = False  # keep the finished state's checkpoint beside the result


def run(config, out=None, threads=None, checkpoint_dir=None, restart=False, command_line=None,
        position=None, keep_checkpoint=False):
    """Run one configured bed to its end; return the result Dataset (SI) and write it to ``out``.

    ``config`` is a path, a dict (SI, any subset of keys) or a :class:`solver.config.Config`.
    If ``out`` is given, the run holds its lock (solver.runlock: a second writer is refused),
    and a checkpoint next to it (or in ``checkpoint_dir``) is resumed when its config matches;
    a different config or a damaged checkpoint is refused, naming the keys or the cause,
    unless ``restart`` is true. The checkpoint is removed once the result is written, unless
    ``keep_checkpoint``: then it holds the finished state, written before the result, and a
    rerun after the result was deleted writes it again without stepping. SIGTERM and SIGINT
    from the start of the call on end it at the next step with a checkpoint
    (:class:`Interrupted`); once the last step is done, the result is written first. Raises
    :class:`SimulationUnstable` when the watchdog stops the run, and OutputWriteError when a
    checkpoint or the result cannot be written (the last good checkpoint stays, and a rerun
    resumes from it).
    """
    from .config import load_config

    cfg = load_config(config)
    params = cfg.lattice()
    with _StopRequests() as stop:
        if out is None:
            return _run_loaded(cfg, params, None, threads, command_line, position, stop)
        files = RunFiles(Path(out), checkpoint.checkpoint_path(Path(out), checkpoint_dir),
                         restart=restart, keep_checkpoint=keep_checkpoint)
        with OutputLock(files.out):
            return _run_loaded(cfg, params, files, threads, command_line, position, stop)


def _run_loaded(cfg, params, files: RunFiles | None, threads, command_line, position,
                stop: _StopRequests):
    import numba

    from . import io as result_io
    from .config import ConfigError

    config_dict = cfg.to_dict()
    n_threads = params.threads if threads is None else threads
    if n_threads:
        numba.set_num_threads(min(int(n_threads), numba.config.NUMBA_NUM_THREADS))
    logger.info("fluidbed: %d x %d x %d lattice (%d fluid nodes per section, R_w = %.3f), "
                "%d beads, U = %.4f m/s (lattice %.4e), %d steps = %.2f s, %d numba threads",
                params.nx, params.ny, params.nz, params.fluid_node_count, params.wall_radius,
                params.particle_count, cfg.inlet.superficial_velocity,
                params.superficial_velocity, params.total_steps,
                params.total_steps * params.dt, numba.get_num_threads())

    ckpt = files.checkpoint if files is not None else None
    members = None
    if ckpt is not None and ckpt.exists():
        if files.restart:
            logger.info("--restart: ignoring the checkpoint %s", ckpt)
        else:
            members = checkpoint.load(ckpt)  # verified before any compute
            diff = checkpoint.config_differences(checkpoint.saved_config(members), config_dict)
            if diff:
                raise ConfigError(
                    f"checkpoint {ckpt} was made with a different config (differing keys: "
                    f"{', '.join(diff)}); rerun with --restart to start over")
    bed = FluidizedBed(params, position=position)
    recorder = Recorder(bed)
    watchdog = Watchdog()
    if members is not None:
        restore_checkpoint(members, bed, recorder, watchdog)
        logger.info("resumed from %s at step %d", ckpt, bed.step_index)
    resumed_finished = members is not None and bed.step_index >= params.total_steps

    snapshot_steps = set(params.snapshot_steps)
    progress = Progress(params.total_steps, params.dt, start_step=bed.step_index)
    last_checkpoint = time.monotonic()
    while bed.step_index < params.total_steps and stop.signum is None:
        bed.step()
        step = bed.step_index
        watchdog.note_step(bed)
        sample = step % params.sample_interval_steps == 0
        if step % watchdog.interval == 0 or sample or step == params.total_steps:
            mach = watchdog.check(bed)
            if sample:
                h = recorder.sample_series(bed, mach, watchdog.fluid_mass_drift)
                if step >= params.averaging_start_step:
                    recorder.sample_average(bed, h)
        if step in snapshot_steps:
            recorder.snapshot(bed)
        progress(step, bed)
        if ckpt is not None and time.monotonic() - last_checkpoint > params.checkpoint_interval:
            _save_checkpoint(ckpt, bed, recorder, watchdog, config_dict)
            last_checkpoint = time.monotonic()
    if bed.step_index < params.total_steps:  # a stop request ended the loop
        if ckpt is not None:
            _save_checkpoint(ckpt, bed, recorder, watchdog, config_dict)
        raise Interrupted(stop.signum, bed.step_index)
    progress(bed.step_index, bed, force=True)
    for line in watchdog.summary_lines():  # each warning kind once, with its count and worst value
        logger.warning("%s", line)

    kept = resumed_finished
    if files is not None and files.keep_checkpoint and not kept:
        kept = _keep_finished_state(ckpt, bed, recorder, watchdog, config_dict)
    try:
        ds = result_io.build_result_dataset(bed, recorder, watchdog, cfg, command_line)
        if files is not None:
            result_io.write_dataset_atomic(ds, files.out)
    except Exception:
        if files is not None and not kept:
            _keep_finished_state(ckpt, bed, recorder, watchdog, config_dict)
        raise
    if files is not None:
        logger.info("result written: %s", files.out)
        if not files.keep_checkpoint and ckpt.exists():
            ckpt.unlink()
    return ds


def _keep_finished_state(ckpt, bed, recorder, watchdog, config_dict) -> bool:
    """Checkpoint the finished state, so that a rerun writes the result without stepping
    again; whether that worked. If it does not, the last good checkpoint stays."""
    try:
        _save_checkpoint(ckpt, bed, recorder, watchdog, config_dict)
        return True
    except OutputWriteError as exc:
        logger.error("the finished state could not be checkpointed (%s); a rerun resumes "
                     "from the last good checkpoint", exc)
        return False
