"""DEM contact-step throughput: 45 000 beads in the paper pipe at solids fraction 0.2 and 0.4.

Times ``advance_particles`` (cell list + contact forces + velocity-Verlet kicks, 10 sub-steps
per fluid step; the fluid forces are given, here zero) and reports particle-substeps per second
and nanoseconds per particle-substep with 1 and 2 threads. Medians of repeated timings after a
warm-up (compilation and first touch excluded).

The beads fill the 540-node pipe (R_w = 13.11) uniformly up to the height H = N V_p/(pi R_w^2 phi),
on a jittered simple-cubic lattice of spacing (V_p/phi)^(1/3) (0.565 at phi = 0.4: random close
packing is not needed and random sequential placement jams at 0.38), with random velocities of
1e-3 (a few cm/s, typical bed collision speeds, docs/model.md §6), relaxed for 40 fluid steps so
that contacts form and open before the timing starts.

    python benchmarks/dem.py [--json FILE] [--beads 45000] [--repeats 7] [--steps 3]
"""

import argparse
import json
import math
import os
import platform
import time

# Before the OpenMP runtime starts: passive waiting. Measured on this shared 2-core machine
# (load ~4): with the default active spin-wait, 2 threads took 790 ns per particle-substep
# against 76 ns passive, because a spinning thread starves its descheduled partner at each of
# the ~4 parallel regions per sub-step. Override by setting OMP_WAIT_POLICY yourself.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np

from solver.contacts import paper_pipe_walls  # noqa: E402
from solver.forces import fluid_particle_forces  # noqa: E402
from solver.particles import ParticleParameters, ParticleState, advance_particles


def bed(n, solids_fraction, params, seed=0):
    """Positions and walls for n beads spread uniformly over the pipe at the given fraction."""
    walls0 = paper_pipe_walls(128)
    area = math.pi * walls0.radius**2
    height = n * params.volume / (area * solids_fraction)
    spacing = (params.volume / solids_fraction) ** (1.0 / 3.0)
    rng = np.random.default_rng(seed)
    r = params.radius
    # lattice sites inside the cylinder (centres >= r from the wall), filled bottom-up
    g = np.arange(walls0.axis_x - walls0.radius + r, walls0.axis_x + walls0.radius - r, spacing)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    inside = np.hypot(xx - walls0.axis_x, yy - walls0.axis_y) < walls0.radius - r - 0.05
    layer = np.c_[xx[inside], yy[inside]]
    n_layers = math.ceil(n / len(layer))
    z = walls0.z_floor + r + 0.05 + spacing * np.arange(n_layers)
    sites = np.concatenate([np.c_[layer, np.full(len(layer), zk)] for zk in z])[:n]
    sites += rng.uniform(-0.02, 0.02, sites.shape)
    nz = int(math.ceil(max(sites[:, 2].max() + r + 1.5, walls0.z_floor + height + 1.5))) + 1
    velocity = rng.normal(0.0, 1e-3, sites.shape)
    return sites, velocity, paper_pipe_walls(nz), height


def time_case(n, solids_fraction, threads, repeats, steps, params):
    numba.set_num_threads(threads)
    position, velocity, walls, height = bed(n, solids_fraction, params)
    zero = np.zeros((n, 3))
    # compile, then let the lattice relax for 40 fluid steps so that contacts have formed
    # (~0.4 per bead at phi = 0.4); every timing starts from this snapshot
    relaxed = ParticleState(position, velocity)
    for _ in range(40):
        advance_particles(relaxed, params, walls, zero, zero, warn=False)
    position, velocity = relaxed.position.copy(), relaxed.velocity.copy()
    samples = []
    cpu_samples = []
    builds = 0
    for _ in range(repeats):
        # every repeat times the same steps from the same start (the bed evolves otherwise)
        state = ParticleState(position, velocity)
        advance_particles(state, params, walls, zero, zero, warn=False)  # first touch, first list build
        builds -= state.neighbour_builds
        t0 = time.perf_counter()
        c0 = time.process_time()
        for _ in range(steps):
            diag = advance_particles(state, params, walls, zero, zero, warn=False)
        samples.append((time.perf_counter() - t0) / (steps * params.dem_substeps))
        cpu_samples.append((time.process_time() - c0) / (steps * params.dem_substeps))
        builds += state.neighbour_builds
    per_substep = float(np.median(samples))
    substeps = repeats * steps * params.dem_substeps
    return {
        "beads": n,
        "solids_fraction": solids_fraction,
        "threads": threads,
        "bed_height": height,
        "nz": int(walls.z_ceiling + 1.5),
        "seconds_per_substep": per_substep,
        "particle_substeps_per_second": n / per_substep,
        "ns_per_particle_substep": per_substep / n * 1e9,
        # CPU time of all threads together: robust to other jobs on a shared machine
        "cpu_ns_per_particle_substep": float(np.median(cpu_samples)) / n * 1e9,
        "contacts_per_bead": diag.n_contacts / n,
        "neighbour_list_entries_per_bead": len(state.neighbours) / n,
        "neighbour_list_builds_per_substep": builds / substeps,
        "spread_ns": [float(np.min(samples) / n * 1e9), float(np.max(samples) / n * 1e9)],
    }


def random_force_inputs(n, seed=1):
    """Beads and interpolated fields for timing the force closures: slips of a few mm/s to cm/s
    in lattice units, phi uniform in [0, 0.5] (state, u, curl u, Du/Dt, phi)."""
    rng = np.random.default_rng(seed)
    state = ParticleState(rng.uniform(2, 20, (n, 3)), rng.normal(0, 5e-3, (n, 3)), rng.normal(0, 1e-3, (n, 3)))
    u, w, a = (rng.normal(0, s, (n, 3)) for s in (5e-3, 5e-3, 1e-5))
    return state, u, w, a, rng.uniform(0, 0.5, n)


def time_fluid_forces(n, threads, repeats, params):
    """ns per particle of forces.fluid_particle_forces (all closures on) for random inputs."""
    numba.set_num_threads(threads)
    state, u, w, a, phi = random_force_inputs(n)
    out = fluid_particle_forces(state, params, u, w, a, phi)
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(10):
            out = fluid_particle_forces(state, params, u, w, a, phi, out=out)
        samples.append((time.perf_counter() - t0) / 10)
    return float(np.median(samples)) / n * 1e9


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the figures to this JSON file")
    ap.add_argument("--beads", type=int, default=45000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--steps", type=int, default=5, help="fluid steps (x10 sub-steps) per timing")
    args = ap.parse_args(argv)
    params = ParticleParameters()
    max_threads = numba.config.NUMBA_NUM_THREADS
    results = []
    for phi in (0.2, 0.4):
        for threads in (1, 2):
            if threads > max_threads:
                continue
            r = time_case(args.beads, phi, threads, args.repeats, args.steps, params)
            results.append(r)
            print(
                f"N = {r['beads']}  phi = {phi:.1f}  threads = {threads}:  "
                f"{r['particle_substeps_per_second']:.3e} particle-substeps/s  "
                f"{r['ns_per_particle_substep']:.1f} ns/particle-substep "
                f"[CPU {r['cpu_ns_per_particle_substep']:.1f}]  "
                f"(min-max {r['spread_ns'][0]:.1f}-{r['spread_ns'][1]:.1f}; "
                f"{r['contacts_per_bead']:.2f} contacts/bead, H = {r['bed_height']:.1f})",
                flush=True,
            )
    forces_ns = {}
    for threads in (1, 2):
        if threads <= max_threads:
            forces_ns[str(threads)] = time_fluid_forces(args.beads, threads, args.repeats, params)
            print(f"fluid_particle_forces, N = {args.beads}, threads = {threads}: "
                  f"{forces_ns[str(threads)]:.1f} ns/particle (once per fluid step)", flush=True)
    key = [r for r in results if r["solids_fraction"] == 0.4 and r["threads"] == 2]
    figures = {
        "dem_ns_per_particle_substep": key[0]["ns_per_particle_substep"] if key else None,
        "cases": results,
        "fluid_forces_ns_per_particle": forces_ns,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cpu_count": os.cpu_count(),
            "numba": numba.__version__,
            "threading_layer": numba.threading_layer(),
            "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
            "load_average": os.getloadavg(),
        },
        "note": "shared machine: timings are noisy",
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=2)
    return figures


if __name__ == "__main__":
    main()
