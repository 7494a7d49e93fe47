"""One full coupled step of the paper case (45 000 beads, 28 x 28 x 128), broken down by phase.

Prints the median milliseconds of each phase of docs/model.md §3.6 over repeated steps after a
warm-up, the coupling cost per particle, and the wall-clock seconds per simulated second.

Usage: python benchmarks/coupled.py [--json FILE] [--steps 20] [--threads N] [--checkpoint FILE]

By default it times the freshly packed paper bed, at rest: few contacts, and no Verlet-list
build in the timed steps. ``--checkpoint`` times the bed of a real run instead, from the
checkpoint file a run writes next to its result (``U*.nc.checkpoint.npz``, deleted when the
run finishes unless it ran with --keep-checkpoint; the run's own config is read from the
file). A fluidized bed costs more per step than the resting one, mainly in the DEM phase
(docs/performance.md gives the measured ratio).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numba
import numpy as np

from solver.checkpoint import load as load_checkpoint
from solver.contacts import build_neighbour_list
from solver.config import load_config
from solver.simulation import FluidizedBed


def measure(steps=20, warmup=5, threads=None, config="config/paper.yaml", checkpoint=None,
            precision=None):
    if threads:
        numba.set_num_threads(threads)
    if checkpoint:
        state = load_checkpoint(Path(checkpoint))  # verified: version and checksum
        cfg = json.loads(str(state["config_json"]))
        if precision:
            cfg.setdefault("numerics", {})["precision"] = precision
        params = load_config(cfg, warn=False).lattice()
        bed = FluidizedBed(params)
        bed.load_state_arrays({k[4:]: v for k, v in state.items() if k.startswith("bed_")})
        # a checkpoint keeps the beads in the order they had when it was written; a running
        # bed is re-sorted every numerics.particle_sort_interval steps, so time it sorted
        if bed.particle_sort_interval:
            bed.sort_particles()
            bed.coupling.update_weights(bed.particles.position)
    else:
        overrides = [f"numerics.precision={precision}"] if precision else []
        params = load_config(config, overrides=overrides).lattice()
        bed = FluidizedBed(params)
    for _ in range(warmup):
        bed.step()
    samples = {name: [] for name, _ in bed.phases()}
    builds_before = bed.particles.neighbour_builds
    for _ in range(steps):
        # the body of FluidizedBed.step, each phase on the clock
        for name, phase in bed.phases():
            t = time.perf_counter()
            phase()
            samples[name].append(time.perf_counter() - t)
        bed.step_index += 1
    builds = bed.particles.neighbour_builds - builds_before
    # the Verlet list is rebuilt inside the dem phase whenever a bead has moved skin/2; the
    # freshly packed bed here rarely does, a collapsing or fluidized one every ~10 steps
    pp = bed.particle_parameters
    build_samples = []
    for _ in range(5):
        t = time.perf_counter()
        build_neighbour_list(bed.particles.position, 2.0 * pp.radius + pp.neighbour_skin)
        build_samples.append(time.perf_counter() - t)
    phase_ms = {k: 1e3 * float(np.median(v)) for k, v in samples.items()}
    total_ms = sum(phase_ms.values())
    # the mean carries the list builds, which the median of a moving bed leaves out
    mean_step_ms = 1e3 * float(np.sum([np.mean(v) for v in samples.values()]))
    n = bed.particles.n
    coupling_ms = sum(ms for k, ms in phase_ms.items() if k not in ("fluid", "dem"))
    return {
        "threads": numba.get_num_threads(),
        "phase_ms": phase_ms,
        "step_ms": total_ms,
        "mean_step_ms": mean_step_ms,
        "bed": str(checkpoint) if checkpoint else "fresh packing",
        "bed_time_s": bed.step_index * params.dt,
        "coupling_ns_per_particle": 1e6 * coupling_ms / n,
        "fluid_mlups": bed.fluid.fluid_node_count / (phase_ms["fluid"] * 1e3),
        "dem_ns_per_particle_substep": 1e6 * phase_ms["dem"] / (n * params.dem_substeps),
        "wall_s_per_simulated_s": total_ms * 1e-3 / params.dt,
        "particles": n,
        "fluid_nodes": bed.fluid.fluid_node_count,
        "fluid_precision": bed.fluid.dtype.name,
        "dem_substeps": params.dem_substeps,
        "neighbour_list_build_ms": 1e3 * float(np.median(build_samples)),
        "neighbour_list_builds_per_step": builds / steps,
        "load_average": os.getloadavg(),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--checkpoint", help="time the bed of a run's checkpoint file instead")
    parser.add_argument("--precision", choices=("float64", "float32"),
                        help="the fluid's precision (default: the config's or the checkpoint's)")
    args = parser.parse_args(argv)
    r = measure(args.steps, threads=args.threads, checkpoint=args.checkpoint,
                precision=args.precision)
    print(f"coupled step of the paper case ({r['bed']}, t = {r['bed_time_s']:.3f} s), "
          f"fluid in {r['fluid_precision']}, {r['threads']} thread(s), median of {args.steps}:")
    for name, ms in r["phase_ms"].items():
        print(f"  {name:14s} {ms:8.2f} ms  {100 * ms / r['step_ms']:5.1f} %")
    print(f"  {'total':14s} {r['step_ms']:8.2f} ms -> {r['wall_s_per_simulated_s']:.0f} s wall "
          f"per simulated s; coupling {r['coupling_ns_per_particle']:.0f} ns/particle")
    print(f"  mean step {r['mean_step_ms']:.2f} ms (with the list builds)")
    print(f"  one Verlet-list build {r['neighbour_list_build_ms']:.2f} ms (inside dem; "
          f"{r['neighbour_list_builds_per_step']:.2f} per step here, ~0.13 in a moving bed)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(r, fh, indent=1)
    return r


if __name__ == "__main__":
    main()
