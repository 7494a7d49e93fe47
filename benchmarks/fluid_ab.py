"""The fluid kernel of another commit against this one, alternated on the same state.

Loads ``solver/fluid.py`` of commit OLD from a temporary folder as the module
``solver._fluid_ab_old`` (its relative imports resolve to this checkout's package, and its numba
cache stays in the temporary folder), builds one solver per case from this checkout, and steps
it with the two kernels in turn: first one step of each from the same state, into output
buffers filled with NaN beforehand (so a value one kernel does not write cannot pass for the
other's), which must give bitwise the same populations, velocity, density and eddy viscosity
(else exit status 1); then ``--rounds`` rounds of ``--steps`` steps with each kernel,
alternated, so that the machine's drifting speed hits both alike. Prints the triad bandwidth,
the minimum and median time per step of each kernel and the ratio new/old of the minima and of
the medians.

Usage: python benchmarks/fluid_ab.py [--old REV] [--rounds R] [--steps S] [--threads T] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import tempfile
import time

import numba
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))
from bandwidth import measure_triad_bandwidth
from lbm import make_case
from old_module import load_old_module

import solver.fluid as new_fluid

OLD_NAME = "_fluid_ab_old"
CASES = (("pipe_28x28x128", np.float32), ("pipe_28x28x128", np.float64), ("box_32x32x256", np.float64))


def state(fluid):
    return [np.array(a) for a in (fluid.population_deviation, fluid.velocity, fluid.density,
                                  fluid.eddy_viscosity)]


def one_step_each(fluid, kernels):
    """One step from the same state with each kernel; the states they leave. A step reads
    only the current population and velocity buffers, so going back to them is enough; the
    buffers it writes are filled with NaN before each kernel (fully solid columns are never
    written: equal there means NaN in both) and put back afterwards."""
    current = fluid._current
    step0 = fluid.time_step
    outputs = (fluid._f[1 - current], fluid._u[1 - current], fluid.density, fluid.eddy_viscosity)
    kept = [np.array(a) for a in outputs]
    results = []
    for kernel in kernels:
        fluid._current = current
        fluid.time_step = step0
        for output in outputs:
            output[...] = np.nan
        new_fluid.fused_step = kernel
        fluid.step(1)
        results.append(state(fluid))
    for output, value in zip(outputs, kept):
        output[...] = value
    fluid._current = current
    fluid.time_step = step0
    return results


def compare(args, old, new_kernel):
    """The report of every case and whether all were bitwise equal."""
    report = {"old": args.old, "threads": args.threads, "load_average_start": os.getloadavg(),
              "triad_GBps": measure_triad_bandwidth(threads=args.threads, repeats=9) / 1e9, "cases": []}
    print(f"triad bandwidth ({args.threads} thread(s)): {report['triad_GBps']:.2f} GB/s; old = {args.old}")
    equal_everywhere = True
    kernels = (old.fused_step, new_kernel)
    for name, dtype in CASES:
        fluid = make_case(name, dtype)
        fluid.threads = args.threads
        for kernel in kernels:  # compile (or load) both, and leave the start-up transient
            new_fluid.fused_step = kernel
            fluid.step(20)
        old_state, new_state = one_step_each(fluid, kernels)
        equal = all(np.array_equal(a, b, equal_nan=True) for a, b in zip(old_state, new_state))
        equal_everywhere &= equal
        times = {"old": [], "new": []}
        for _ in range(args.rounds):
            times["old"].append(time_steps(fluid, old.fused_step, args.steps))
            times["new"].append(time_steps(fluid, new_kernel, args.steps))
        if not np.isfinite(fluid.population_deviation).all():
            raise RuntimeError(f"{name}: the benchmark state went non-finite")
        row = {"case": name, "dtype": np.dtype(dtype).name, "bitwise_equal": equal,
               "fluid_nodes": fluid.fluid_node_count}
        for key in ("old", "new"):
            row[f"{key}_min_ms"] = 1e3 * min(times[key])
            row[f"{key}_median_ms"] = 1e3 * float(np.median(times[key]))
        row["ratio_min"] = row["new_min_ms"] / row["old_min_ms"]
        row["ratio_median"] = row["new_median_ms"] / row["old_median_ms"]
        report["cases"].append(row)
        print(f"{name:16s} {row['dtype']:8s} bitwise {'equal' if equal else 'DIFFERENT'}  "
              f"old {row['old_min_ms']:.2f}/{row['old_median_ms']:.2f} ms  "
              f"new {row['new_min_ms']:.2f}/{row['new_median_ms']:.2f} ms (min/median)  "
              f"new/old {row['ratio_min']:.3f}/{row['ratio_median']:.3f}")
    return report, equal_everywhere


def time_steps(fluid, kernel, steps):
    new_fluid.fused_step = kernel
    t0 = time.perf_counter()
    fluid.step(steps)
    return (time.perf_counter() - t0) / steps


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", default="HEAD", help="the commit to compare with (default HEAD)")
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--steps", type=int, default=10, help="steps per timed call")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", help="write the figures to this JSON file")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.steps < 1:
        parser.error("--rounds and --steps must be at least 1")
    numba.set_num_threads(args.threads)
    new_kernel = new_fluid.fused_step
    with tempfile.TemporaryDirectory() as folder:
        try:
            report, equal_everywhere = compare(args, load_old_module(args.old, "fluid", OLD_NAME, folder), new_kernel)
        finally:
            new_fluid.fused_step = new_kernel
            sys.modules.pop(f"solver.{OLD_NAME}", None)
    report["load_average_end"] = os.getloadavg()
    print(f"load average {report['load_average_start'][0]:.2f} at the start, "
          f"{report['load_average_end'][0]:.2f} at the end")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1)
    return 0 if equal_everywhere else 1


if __name__ == "__main__":
    sys.exit(main())
