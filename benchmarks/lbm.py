"""Fluid step throughput against the memory-bandwidth roofline.

Prints the sustained triad bandwidth (benchmarks/bandwidth.py), then the MLUPS of the full fused
step (hybrid regularized collision + Smagorinsky + Guo forcing + mass source, D3Q19) in float64
and float32 on a 32x32x256 periodic box and on the paper pipe (28x28x128, 540-node section,
inlet forcing plane, extrapolated inlet layer and anchored outlet), each with 1 and 2 threads,
and each as a fraction of the roofline MLUPS = bandwidth / bytes per fluid-node update.

Bytes per fluid-node update are counted like STREAM counts the triad (every array element read
or written once, no write-allocate traffic), s = bytes per value:
  populations      2 Q s   (read f*, write the new f*)                    304 B f64 / 152 B f32
  u_prev read      3 s     (hybrid finite-difference strain; the 4 neighbour columns are
                            assumed cache hits)
  u, rho, nu_t     5 s     (written every step: velocity, density, eddy viscosity)
  force, f_phi     4 s     (read every step: the coupling's hooks)
  fluidity         1 s     (fluid flag of the node)
  total            (2 Q + 13) s = 408 B (float64), 204 B (float32)
MLUPS count fluid nodes only (the pipe's solid columns are skipped, not updated).
Timings are medians of repeats after a warm-up. The machine (2 cores) is shared with other
processes, so figures are noisy; the load average is printed with them.

Usage: python benchmarks/lbm.py [--json FILE] [--repeats R] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numba
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bandwidth import measure_triad_bandwidth  # noqa: E402

from solver.boundaries import pipe_fluid  # noqa: E402
from solver.fluid import FluidSolver  # noqa: E402

NU_PAPER = 9.985e-6
U_PAPER = 5.902e-3


def bytes_per_update(dtype, q=19):
    s = np.dtype(dtype).itemsize
    return {"populations": 2 * q * s, "velocity_prev": 3 * s, "outputs": 5 * s, "force_mass_source": 4 * s,
            "fluidity": s, "total": 2 * q * s + 13 * s}


def make_case(name, dtype):
    if name == "box_32x32x256":
        fluid = FluidSolver(np.zeros((32, 32, 256), bool), NU_PAPER, periodic=True, dtype=dtype,
                            initial_velocity=np.random.default_rng(0).normal(0, 1e-3, (3, 32, 32, 256)))
    elif name == "pipe_28x28x128":
        fluid, _ = pipe_fluid(NU_PAPER, U_PAPER, nz=128, ramp_steps=0, dtype=dtype)
    else:
        raise ValueError(f"case: unknown name {name!r}")
    return fluid


def time_case(fluid, repeats, target_seconds=0.6):
    fluid.step(3)  # compile (cached) and warm the caches
    t0 = time.perf_counter()
    fluid.step(5)
    per_step = (time.perf_counter() - t0) / 5
    steps = max(5, int(target_seconds / per_step))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fluid.step(steps)
        times.append((time.perf_counter() - t0) / steps)
    if not np.isfinite(fluid.populations).all():
        raise RuntimeError("benchmark state went non-finite")
    return float(np.median(times))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the figures to this JSON file")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="fewer, shorter repeats")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else args.repeats
    max_threads = numba.config.NUMBA_NUM_THREADS
    thread_counts = sorted({1, min(2, max_threads)})
    load = os.getloadavg()
    results = {"machine": platform.processor() or platform.machine(), "numba": numba.__version__,
               "threading_layer": None, "load_average_start": load, "bandwidth_GBps": {}, "cases": []}
    for t in thread_counts:
        results["bandwidth_GBps"][str(t)] = measure_triad_bandwidth(threads=t, repeats=repeats * 3) / 1e9
        print(f"triad bandwidth ({t} thread{'s' if t > 1 else ''}): {results['bandwidth_GBps'][str(t)]:.2f} GB/s")
    header = f"{'case':16s} {'dtype':8s} {'threads':>7s} {'MLUPS':>7s} {'B/update':>8s} {'roofline':>9s} {'fraction':>8s}"
    print(header)
    for case in ("box_32x32x256", "pipe_28x28x128"):
        for dtype in (np.float64, np.float32):
            fluid = make_case(case, dtype)
            for t in thread_counts:
                numba.set_num_threads(t)
                seconds = time_case(fluid, repeats, target_seconds=0.3 if args.quick else 0.6)
                mlups = fluid.fluid_node_count / seconds / 1e6
                bpu = bytes_per_update(dtype)["total"]
                roof = results["bandwidth_GBps"][str(t)] * 1e9 / bpu / 1e6
                row = {"case": case, "dtype": np.dtype(dtype).name, "threads": t, "mlups": mlups,
                       "bytes_per_update": bpu, "roofline_mlups": roof, "roofline_fraction": mlups / roof,
                       "fluid_nodes": fluid.fluid_node_count}
                results["cases"].append(row)
                print(f"{case:16s} {row['dtype']:8s} {t:7d} {mlups:7.2f} {bpu:8d} {roof:9.2f} {mlups / roof:8.3f}")
            numba.set_num_threads(max_threads)
    results["threading_layer"] = numba.threading_layer()
    results["load_average_end"] = os.getloadavg()
    results["bytes_per_update_breakdown"] = {"float64": bytes_per_update(np.float64),
                                             "float32": bytes_per_update(np.float32)}
    pipe64 = [r for r in results["cases"] if r["case"] == "pipe_28x28x128" and r["dtype"] == "float64"]
    best = max(pipe64, key=lambda r: r["threads"])
    results["fluid_roofline_fraction_f64"] = best["roofline_fraction"]
    results["fluid_roofline_fraction_f64_threads"] = best["threads"]
    print(f"fluid_roofline_fraction_f64 (paper pipe, {best['threads']} threads): {best['roofline_fraction']:.3f}"
          f"   load average start {load[0]:.2f}, end {results['load_average_end'][0]:.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
