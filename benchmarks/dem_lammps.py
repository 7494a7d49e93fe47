"""Our DEM step against LAMMPS's granular pair style on the same 45 000-bead bed, timed in turn.

    python benchmarks/dem_lammps.py [--json FILE] [--beads 45000] [--rounds 5] [--steps 3]
        [--solids-fraction 0.4]

The peer: LAMMPS (the ``lammps`` wheel of the package registry, with its ``mpich`` runtime,
`pip install -e '.[bench]'`), ``pair_style gran/hooke/history`` with ``fix wall/gran
hooke/history`` for the pipe wall (``zcylinder``) and the floor and ceiling (``zplane``),
``fix nve/sphere``, serial (one MPI rank, no OpenMP): the linear spring-dashpot with a
tangential spring and a Coulomb cap that ours is (docs/model.md §6). Both get the bed of
benchmarks/dem.py (a jittered lattice in the paper pipe, random velocities of 1e-3, relaxed by
our code for 40 fluid steps) and our contact law: k_n, k_t = 2/7 k_n, the pair's and the wall's
dashpots of restitution 0.97 as rates (LAMMPS multiplies gamma by the effective mass: m/2 for a
pair, m at a wall), the normal force clipped at 0 (``limit_damping``), friction 0.3, the virtual
mass as LAMMPS's mass, the sub-step dt = 1/10 fluid step and a Verlet skin of 0.2 (LAMMPS
rebuilds its list when a bead has moved skin/2, as ours does). No fluid forces and no gravity,
as in benchmarks/dem.py. Two differences remain: LAMMPS's moment of inertia is 0.4 m r^2 of its
(virtual) mass, 1.20 times ours (dry mass); and it projects the tangential spring onto the
contact plane without keeping its length, where ours rescales it.

Rounds alternate the two (ours first in even rounds): ours steps ``--steps`` fluid steps of 10
sub-steps from the relaxed snapshot; LAMMPS runs the same number of sub-steps, continuing its
bed. It reports each side's median ns per particle-substep, the median of the per-round ratios
(LAMMPS time / ours: above 1, ours is faster), the overlapping pairs per bead of each bed at the end, and the triad.

Without lammps (or its MPI library) the figures are null with the reason; nothing else fails.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bandwidth  # noqa: E402
import dem  # noqa: E402
from solver.particles import ParticleParameters, ParticleState, advance_particles  # noqa: E402


def open_lammps():
    """A serial LAMMPS instance with the granular styles, or (None, the reason)."""
    # the lammps wheel links libmpi.so.12, which the mpich wheel installs in the environment's
    # lib/; load it globally first so that liblammps finds it without LD_LIBRARY_PATH
    library = Path(sys.prefix) / "lib" / "libmpi.so.12"
    if library.exists():
        ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
    try:
        import lammps
    except ImportError:
        return None, "lammps not installed (pip install -e '.[bench]')"
    try:
        lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    except OSError as error:
        return None, f"lammps does not load: {error} (the mpich wheel provides libmpi.so.12)"
    if "gran/hooke/history" not in lmp.available_styles("pair"):
        lmp.close()
        return None, f"lammps {lmp.version()} has no GRANULAR package (gran/hooke/history)"
    return lmp, f"lammps {lmp.version()}, serial, pair_style gran/hooke/history"


def lammps_bed(lmp, position, velocity, walls, params):
    """Our bed and contact law in a LAMMPS instance (lattice units, LAMMPS ``units lj``)."""
    n = len(position)
    mass = params.dem_mass

    def law(normal_damping, tangential_damping, effective_mass):
        # LAMMPS's hooke: F_n = k_n delta - m_eff gamma_n v_n, so gamma = eta / m_eff (a pair:
        # m/2; a wall: m); limit_damping clips an attractive normal force to 0, as ours does
        return (f"{params.normal_stiffness!r} {params.tangential_stiffness!r} "
                f"{normal_damping / effective_mass!r} {tangential_damping / effective_mass!r} "
                f"{params.friction!r} 1 limit_damping")

    pair = law(params.normal_damping_pair, params.tangential_damping_pair, 0.5 * mass)
    wall = law(params.normal_damping_wall, params.tangential_damping_wall, mass)
    cx, cy = walls.axis_x, walls.axis_y
    margin = 1.0
    commands = f"""
        units lj
        atom_style sphere
        dimension 3
        boundary f f f
        newton off
        comm_modify vel yes
        region box block {-walls.radius - margin} {walls.radius + margin} {-walls.radius - margin} {walls.radius + margin} {walls.z_floor - margin} {walls.z_ceiling + margin}
        create_box 1 box
        neighbor {params.neighbour_skin} bin
        neigh_modify delay 0 every 1 check yes
        pair_style gran/hooke/history {pair}
        pair_coeff * *
        timestep {1.0 / params.dem_substeps!r}
        fix integrate all nve/sphere
        fix pipe all wall/gran hooke/history {wall} zcylinder {walls.radius!r}
        fix ends all wall/gran hooke/history {wall} zplane {walls.z_floor!r} {walls.z_ceiling!r}
    """
    lmp.commands_string(commands)
    shifted = position - np.array([cx, cy, 0.0])
    lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, shifted.ravel().tolist(),
                     velocity.ravel().tolist())
    density = mass / params.volume
    lmp.commands_string(f"set type 1 diameter {2.0 * params.radius!r}\n"
                        f"set type 1 density {density!r}\n"
                        "thermo 1000000\n"
                        "run 0")
    return n


def overlapping_pairs_per_bead(position, radius):
    """Pairs closer than 2 r_p, per bead: one count for both codes (wall contacts left out)."""
    from scipy.spatial import cKDTree

    return len(cKDTree(position).query_pairs(2.0 * radius)) / len(position)


def side_by_side(n=45000, solids_fraction=0.4, rounds=5, steps=3, params=None, triad=True):
    """The figures of the module docstring (a dict); the LAMMPS ones null, with the reason,
    where lammps is missing. ``triad`` False leaves the bandwidth out (null)."""
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return _side_by_side(n, solids_fraction, rounds, steps, params, triad)
    finally:
        numba.set_num_threads(threads)


def _side_by_side(n, solids_fraction, rounds, steps, params, triad):
    params = params or ParticleParameters()
    position, velocity, walls, height = dem.bed(n, solids_fraction, params)
    zero = np.zeros((n, 3))
    relaxed = ParticleState(position, velocity)
    for _ in range(40):  # compiles, and lets contacts form (as benchmarks/dem.py)
        advance_particles(relaxed, params, walls, zero, zero, warn=False)
    start_position, start_velocity = relaxed.position.copy(), relaxed.velocity.copy()
    lmp, note = open_lammps()
    figures = {"beads": n, "solids_fraction": solids_fraction, "dem_substeps": params.dem_substeps,
               "lammps_note": note, "threads": 1}
    try:
        return _rounds(lmp, figures, start_position, start_velocity, walls, params, rounds,
                       steps, triad)
    finally:
        if lmp is not None:
            lmp.close()


def _rounds(lmp, figures, start_position, start_velocity, walls, params, rounds, steps, triad):
    """The alternated rounds of ``side_by_side`` from the relaxed bed (``lmp`` None: ours only)."""
    n = len(start_position)
    zero = np.zeros((n, 3))
    substeps = steps * params.dem_substeps
    ours, theirs = [], []
    ours_contacts = None
    if lmp is not None:
        lammps_bed(lmp, start_position, start_velocity, walls, params)
        lmp.command(f"run {substeps}")  # setup, first list, first touch
    for r in range(rounds):
        def run_ours():
            nonlocal ours_contacts
            state = ParticleState(start_position, start_velocity)
            advance_particles(state, params, walls, zero, zero, warn=False)  # first list build
            t0 = time.perf_counter()
            for _ in range(steps):
                advance_particles(state, params, walls, zero, zero, warn=False)
            ours.append((time.perf_counter() - t0) / (substeps * n))
            ours_contacts = overlapping_pairs_per_bead(state.position, params.radius)

        def run_theirs():
            t0 = time.perf_counter()
            lmp.command(f"run {substeps} pre no post no")
            theirs.append((time.perf_counter() - t0) / (substeps * n))

        order = (run_ours, run_theirs) if r % 2 == 0 else (run_theirs, run_ours)
        for run in order:
            if run is run_theirs and lmp is None:
                continue
            run()
    figures["ours_ns_per_particle_substep"] = 1e9 * float(np.median(ours))
    figures["ours_contacts_per_bead"] = ours_contacts
    if lmp is not None:
        figures["lammps_ns_per_particle_substep"] = 1e9 * float(np.median(theirs))
        figures["lammps_over_ours"] = float(np.median([t / o for t, o in zip(theirs, ours)]))
        figures["lammps_contacts_per_bead"] = overlapping_pairs_per_bead(
            lmp.numpy.extract_atom("x")[:n].copy(), params.radius)
    else:
        figures.update(lammps_ns_per_particle_substep=None, lammps_over_ours=None,
                       lammps_contacts_per_bead=None)
    figures["triad_gbs_1_thread"] = (bandwidth.measure_triad_bandwidth(threads=1) / 1e9
                                     if triad else None)
    figures["load_average"] = os.getloadavg()
    return figures


def report(f):
    line = (f"DEM, {f['beads']} beads at phi {f['solids_fraction']}, 1 thread: ours "
            f"{f['ours_ns_per_particle_substep']:.1f} ns/particle-substep "
            f"({f['ours_contacts_per_bead']:.2f} pairs in contact/bead)")
    if f["lammps_over_ours"] is None:
        return line + f"; LAMMPS: n/a ({f['lammps_note']})"
    return (line + f"; LAMMPS {f['lammps_ns_per_particle_substep']:.1f} "
            f"({f['lammps_contacts_per_bead']:.2f} pairs in contact/bead); LAMMPS/ours "
            f"{f['lammps_over_ours']:.2f}; triad "
            + (f"{f['triad_gbs_1_thread']:.1f} GB/s" if f["triad_gbs_1_thread"] else "not measured")
            + f" [{f['lammps_note']}]")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json")
    ap.add_argument("--beads", type=int, default=45000)
    ap.add_argument("--solids-fraction", type=float, default=0.4)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=3, help="fluid steps (x10 sub-steps) per round")
    args = ap.parse_args(argv)
    if args.beads < 1 or args.rounds < 1 or args.steps < 1:
        ap.error("--beads, --rounds and --steps must be >= 1")
    if not 0.0 < args.solids_fraction <= 0.5:
        ap.error(f"--solids-fraction {args.solids_fraction}: must be in (0, 0.5]")
    figures = side_by_side(args.beads, args.solids_fraction, args.rounds, args.steps)
    print(report(figures), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1) + "\n")
    return figures


if __name__ == "__main__":
    main()
