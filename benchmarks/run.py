"""The benchmark suite: one command, one table (issue 6).

    python benchmarks/run.py [--json FILE] [--quick]

Measures in the same run: the memory bandwidth (triad), the real fluid step (regularized hybrid,
Smagorinsky, forcing, boundaries) in MLUPS and as a fraction of the bandwidth roofline in float64
and float32 (benchmarks/lbm.py), lbmpy's generated D3Q19 kernel in float64 and float32 on the
same box when the optional ``bench`` extra is installed, the DEM contact step at 45 000 beads
(benchmarks/dem.py), one full coupled step of the paper case by phase with the coupling cost per
particle (benchmarks/coupled.py), the wall-clock seconds per simulated second of the paper case,
and the projected wall time of the default campaign with `snakemake -j2` (one thread per job,
two jobs at a time). Every figure is a median of repeats after warm-up. The machines are noisy:
compare ratios, and rerun the baseline on the same machine.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import coupled  # noqa: E402
import dem  # noqa: E402
import lbm  # noqa: E402


def lbmpy_mlups(shape=(28, 28, 128), repeats=5, dtype=np.float64):
    """MLUPS of lbmpy's generated D3Q19 SRT stream-collide kernel in ``dtype``, the best variant
    that runs here: AVX-vectorized if the machine and lbmpy allow it, else lbmpy's scalar
    kernel; with a note naming the variant, or (None, the reason) if lbmpy is absent or fails.

    The populations are stored the way lbmpy's kernels expect them, one array per population
    with x fastest ("fzyx"); the vectorized kernel is checked against the scalar one on the
    same input before it is timed. (An earlier version of this benchmark handed lbmpy an
    (x, y, z, q) array, with the populations fastest: the scalar kernel then ran at 10.9
    MLUPS instead of 34, and the vectorized one gave wrong results.)"""
    try:
        from lbmpy import LBMConfig, LBStencil, Method, Stencil, create_lb_function
    except ImportError:
        return None, "lbmpy not installed (pip install -e '.[bench]')"
    try:
        from pystencils import CreateKernelConfig, Target

        dtype_name = np.dtype(dtype).name
        config = LBMConfig(stencil=LBStencil(Stencil.D3Q19), method=Method.SRT,
                           relaxation_rate=1.9)
        scalar = create_lb_function(lbm_config=config,
                                    config=CreateKernelConfig(default_dtype=dtype_name))
        ghost = tuple(s + 2 for s in shape)

        def populations():
            return np.zeros((19,) + ghost[::-1], dtype=dtype).transpose(3, 2, 1, 0)

        kernel, variant = scalar, "scalar"
        try:
            options = CreateKernelConfig(target=Target.X86_AVX, default_dtype=dtype_name)
            options.cpu.vectorize.enable = True
            options.cpu.vectorize.assume_inner_stride_one = True
            vectorized = create_lb_function(lbm_config=config, config=options)
            src = populations()
            src[...] = np.random.default_rng(0).random(src.shape)
            expected, got = populations(), populations()
            scalar(src=src, dst=expected)
            vectorized(src=src, dst=got)
            inner = (slice(1, -1),) * 3
            # round-off of the ~200 operations on O(1) random values: 3e-6 seen in float32
            rtol, atol = (1e-12, 1e-14) if np.dtype(dtype) == np.float64 else (2e-5, 2e-5)
            if np.allclose(expected[inner], got[inner], rtol=rtol, atol=atol):
                kernel, variant = vectorized, "AVX-vectorized"
            else:
                variant = "scalar (the AVX kernel disagreed with it)"
        except Exception as exc:  # no AVX, or another lbmpy API: time the scalar kernel
            variant = f"scalar (no AVX kernel: {type(exc).__name__})"
        src, dst = populations(), populations()
        src[...] = np.random.default_rng(0).random(src.shape)
        kernel(src=src, dst=dst)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            for _ in range(20):
                kernel(src=src, dst=dst)
                src, dst = dst, src
            times.append((time.perf_counter() - t) / 20)
        return float(np.prod(shape) / np.median(times) / 1e6), f"lbmpy {variant} kernel"
    except Exception as exc:  # report, never hide: the figure is then null with the reason
        return None, f"lbmpy kernel failed: {type(exc).__name__}: {exc}"


def campaign_hours(wall_s_per_simulated_s, config_path=HERE.parent / "config" / "config.yaml",
                   parallel_jobs=2):
    campaign = yaml.safe_load(Path(config_path).read_text())
    duration = float(campaign["set"]["run.duration"])
    runs = len(campaign["velocities"])
    return runs * duration * wall_s_per_simulated_s / parallel_jobs / 3600.0, runs, duration


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json")
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp())

    print("== fluid (benchmarks/lbm.py)")
    lbm.main(["--json", str(tmp / "lbm.json")] + (["--quick"] if args.quick else []))
    fluid = json.loads((tmp / "lbm.json").read_text())
    print("== DEM (benchmarks/dem.py)")
    dem_figures = dem.main(["--json", str(tmp / "dem.json"), "--repeats",
                            "3" if args.quick else "7"])
    print("== coupled step of the paper case (benchmarks/coupled.py), 1 thread (one per job)")
    one = coupled.main(["--threads", "1", "--steps", "8" if args.quick else "20"])
    two = None
    if numba.config.NUMBA_NUM_THREADS >= 2:
        print("== the same, 2 threads")
        two = coupled.main(["--threads", "2", "--steps", "8" if args.quick else "20"])
    print("== lbmpy")
    # float64 is the comparison; float32 is what config/paper.yaml runs
    lbmpy_rows = {}
    for dtype in ("float64", "float32"):
        ours = next(r["mlups"] for r in fluid["cases"] if r["case"] == "pipe_28x28x128"
                    and r["dtype"] == dtype and r["threads"] == 1)
        theirs, why = lbmpy_mlups(dtype=np.dtype(dtype))
        lbmpy_rows[dtype] = (theirs, why, ours / theirs if theirs else None)
        print(f"lbmpy D3Q19 SRT {dtype}, 28x28x128 (1 thread): "
              f"{'%.1f MLUPS (%s), ours/lbmpy = %.2f' % (theirs, why, ours / theirs) if theirs else why}")
    ratio, why = lbmpy_rows["float64"][2], lbmpy_rows["float64"][1]
    hours, runs, duration = campaign_hours(one["wall_s_per_simulated_s"])
    print(f"== projection: {runs} runs x {duration:g} s at {one['wall_s_per_simulated_s']:.0f} "
          f"s wall per simulated s (1 thread each), 2 at a time: {hours:.1f} h\n"
          f"   (from the freshly packed bed at rest: a fluidized one costs more per step, 1.28 "
          f"times on 2026-12-17; `benchmarks/coupled.py --checkpoint` times a real run's bed)")
    figures = {
        "fluid_roofline_fraction_f64": fluid["fluid_roofline_fraction_f64"],
        "fluid_vs_lbmpy_ratio": ratio,
        "lbmpy_note": why,
        "fluid_vs_lbmpy_ratio_f32": lbmpy_rows["float32"][2],
        "lbmpy_mlups": {k: v[0] for k, v in lbmpy_rows.items()},
        "dem_ns_per_particle_substep": dem_figures["dem_ns_per_particle_substep"],
        "paper_wall_s_per_simulated_s": one["wall_s_per_simulated_s"],
        "paper_wall_s_per_simulated_s_2_threads": two["wall_s_per_simulated_s"] if two else None,
        "coupling_ns_per_particle": one["coupling_ns_per_particle"],
        "coupled_step_phase_ms": one["phase_ms"],
        "campaign_projected_hours": hours,
        "bandwidth_GBps": fluid["bandwidth_GBps"],
        "fluid": fluid,
        "dem": dem_figures,
        "load_average_end": os.getloadavg(),
        "note": "medians after warm-up on a shared 2-core machine: noisy, compare ratios",
    }
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return figures


if __name__ == "__main__":
    main()
