"""The benchmark suite: one command, one table (issue 6).

    python benchmarks/run.py [--json FILE] [--quick]

Measures in the same run: the memory bandwidth (triad), the real fluid step (regularized hybrid,
Smagorinsky, forcing, boundaries) in MLUPS and as a fraction of the bandwidth roofline in float64
and float32 (benchmarks/lbm.py), lbmpy's generated D3Q19 kernels in float64 and float32 on the
paper's box when the optional ``bench`` extra is installed, timed in turn with ours (plain SRT,
the issue's comparison, and SRT + Smagorinsky + Guo forcing, the nearest model lbmpy
generates), the DEM contact step at 45 000 beads
(benchmarks/dem.py) and, with the same extra, timed in turn with LAMMPS's granular pair style
on the same bed (benchmarks/dem_lammps.py; null, with the reason, without lammps), one full coupled step of the paper case by phase with the coupling cost per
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
import dem_lammps  # noqa: E402
import lbm  # noqa: E402


def lbmpy_kernel(shape=(28, 28, 128), dtype=np.float64, model="srt"):
    """lbmpy's generated D3Q19 stream-collide kernel in ``dtype`` as a function that advances
    its own populations by one step, and a note naming the variant: the best that runs here,
    AVX-vectorized if the machine and lbmpy allow it, else lbmpy's scalar kernel; or (None,
    the reason) if lbmpy is absent or fails.

    ``model`` "srt" is the issue's comparison: plain SRT (BGK), relaxation rate 1.9, nothing
    else. "les" is the like-for-like one: SRT at the paper's tau_0 = 1/2 + 3 nu, Smagorinsky
    (C_S = 0.1, config/paper.yaml), Guo forcing from a force field, compressible, populations
    stored as their deviation from rest (lbmpy's "zero-centred", as ours), and the velocity,
    density and eddy viscosity written every step, as ours are. Ours does more still: the
    regularization, the hybrid finite-difference stress, the mass source, the bounce-back.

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
        import pystencils as ps
        from lbmpy import ForceModel, SubgridScaleModel
        from pystencils import CreateKernelConfig, Target

        dtype_name = np.dtype(dtype).name
        ghost = tuple(s + 2 for s in shape)
        rng = np.random.default_rng(0)

        def field_array(components):
            """A zeroed fzyx array with one ghost layer: x fastest, one block per component."""
            if components == 1:
                return np.zeros(ghost[::-1], dtype=dtype).transpose(2, 1, 0)
            return np.zeros((components,) + ghost[::-1], dtype=dtype).transpose(3, 2, 1, 0)

        if model == "srt":
            config = LBMConfig(stencil=LBStencil(Stencil.D3Q19), method=Method.SRT,
                               relaxation_rate=1.9)
            fields = {}
        elif model == "les":
            force, velocity = ps.fields(f"force(3), velocity(3): {dtype_name}[3D]", layout="fzyx")
            density, eddy_viscosity = ps.fields(f"density, eddy_viscosity: {dtype_name}[3D]",
                                                layout="fzyx")
            config = LBMConfig(stencil=LBStencil(Stencil.D3Q19), method=Method.SRT,
                               relaxation_rate=1.0 / (0.5 + 3.0 * lbm.NU_PAPER), compressible=True,
                               subgrid_scale_model=(SubgridScaleModel.SMAGORINSKY, 0.1),
                               force_model=ForceModel.GUO, force=force.center_vector,
                               output={"velocity": velocity, "density": density},
                               eddy_viscosity_field=eddy_viscosity)
            fields = {"force": field_array(3), "velocity": field_array(3),
                      "density": field_array(1), "eddy_viscosity": field_array(1)}
            # the size of the bed's drag density in lattice units
            fields["force"][...] = rng.normal(0.0, 1e-6, fields["force"].shape)
        else:
            raise ValueError(f"model: {model!r} is neither 'srt' nor 'les'")

        def populations():
            src = field_array(19)
            # deviations from rest of a flow near equilibrium (the LES kernel takes them as
            # such; the SRT kernel's result does not depend on the offset)
            src[...] = 1e-3 * rng.random(src.shape)
            return src

        scalar = create_lb_function(lbm_config=config,
                                    config=CreateKernelConfig(default_dtype=dtype_name))
        kernel, variant = scalar, "scalar"
        try:
            options = CreateKernelConfig(target=Target.X86_AVX, default_dtype=dtype_name)
            options.cpu.vectorize.enable = True
            options.cpu.vectorize.assume_inner_stride_one = True
            vectorized = create_lb_function(lbm_config=config, config=options)
            src = populations()
            expected, got = field_array(19), field_array(19)
            scalar(src=src, dst=expected, **fields)
            vectorized(src=src, dst=got, **fields)
            inner = (slice(1, -1),) * 3
            # round-off only, relative to the largest value: 4e-16 (float64) and 2.5e-7
            # (float32) measured; a wrong layout is off by the values themselves
            scale = float(np.abs(expected[inner]).max())
            tol = (1e-12 if np.dtype(dtype) == np.float64 else 2e-5) * scale
            if np.allclose(expected[inner], got[inner], rtol=0.0, atol=tol):
                kernel, variant = vectorized, "AVX-vectorized"
            else:
                variant = "scalar (the AVX kernel disagreed with it)"
        except Exception as exc:  # no AVX, or another lbmpy API: time the scalar kernel
            variant = f"scalar (no AVX kernel: {type(exc).__name__})"
        state = {"src": populations(), "dst": field_array(19)}

        def step():
            kernel(src=state["src"], dst=state["dst"], **fields)
            state["src"], state["dst"] = state["dst"], state["src"]
            return state["src"]

        return step, f"lbmpy {variant} kernel"
    except Exception as exc:  # report, never hide: the figure is then null with the reason
        return None, f"lbmpy kernel failed: {type(exc).__name__}: {exc}"


def seconds_per_step(step, steps=20):
    """Wall seconds of one call of ``step()``, timed over ``steps`` calls in a row."""
    t = time.perf_counter()
    for _ in range(steps):
        step()
    return (time.perf_counter() - t) / steps


def side_by_side(dtype, rounds=5, shape=(28, 28, 128)):
    """Our fluid step on the paper pipe against lbmpy's SRT and LES kernels on the paper's box,
    1 thread, timed in turn within each of ``rounds`` rounds after a warm-up (the machine's
    speed wanders by up to 2 times within minutes, so only turns taken together compare).
    Returns {name: (MLUPS, note)} with the median MLUPS, and {model: (median of the
    per-round ratios ours/lbmpy, note)}; None where lbmpy is absent or failed."""
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        fluid = lbm.make_case("pipe_28x28x128", dtype)
        fluid.step(3)  # compile (cached) and warm the caches
        contenders = {"ours": (lambda: fluid.step(1), "ours, paper pipe")}
        reasons = {}
        for model in ("srt", "les"):
            step, note = lbmpy_kernel(shape=shape, dtype=dtype, model=model)
            if step is None:
                reasons[model] = note
            else:
                step()
                contenders[model] = (step, note)
        nodes = {"ours": fluid.fluid_node_count, "srt": int(np.prod(shape)), "les": int(np.prod(shape))}
        rates = {name: [] for name in contenders}
        for _ in range(rounds):
            for name, (step, _) in contenders.items():
                rates[name].append(nodes[name] / seconds_per_step(step) / 1e6)
        if not np.isfinite(fluid.populations).all():
            raise RuntimeError("benchmark state went non-finite")
        for model in ("srt", "les"):
            if model in contenders and not np.isfinite(contenders[model][0]()).all():
                reasons[model] = f"lbmpy {model} kernel went non-finite on the benchmark's input"
                del contenders[model]
        mlups = {name: (float(np.median(rates[name])), note) for name, (_, note) in contenders.items()}
        ratios = {}
        for model in ("srt", "les"):
            if model in contenders:
                per_round = np.array(rates["ours"]) / np.array(rates[model])
                ratios[model] = (float(np.median(per_round)), contenders[model][1])
            else:
                mlups[model] = (None, reasons[model])
                ratios[model] = (None, reasons[model])
        return mlups, ratios
    finally:
        numba.set_num_threads(previous)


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
    print("== DEM against LAMMPS (benchmarks/dem_lammps.py), 1 thread, in turn")
    peer = dem_lammps.side_by_side(rounds=3 if args.quick else 5)
    print(dem_lammps.report(peer))
    print("== coupled step of the paper case (benchmarks/coupled.py), 1 thread (one per job)")
    one = coupled.main(["--threads", "1", "--steps", "8" if args.quick else "20"])
    two = None
    if numba.config.NUMBA_NUM_THREADS >= 2:
        print("== the same, 2 threads")
        two = coupled.main(["--threads", "2", "--steps", "8" if args.quick else "20"])
    rounds = 3 if args.quick else 5
    print(f"== lbmpy, side by side with ours, 1 thread, in turn over {rounds} rounds")
    # float64 is the comparison; float32 is what config/paper.yaml runs. "srt" is the
    # issue's kernel (plain SRT); "les" is lbmpy's kernel for the nearest model it generates
    # (SRT + Smagorinsky + Guo force, velocity, density and eddy viscosity written)
    side = {}
    for dtype in ("float64", "float32"):
        mlups, ratios = side_by_side(np.dtype(dtype), rounds=rounds)
        side[dtype] = {"mlups": mlups, "ratios": ratios}
        print(f"{dtype}: ours {mlups['ours'][0]:.1f} MLUPS (paper pipe, fluid nodes)")
        for model, label in (("srt", "SRT"), ("les", "SRT + Smagorinsky + Guo force")):
            theirs, why = mlups[model]
            print(f"  lbmpy D3Q19 {label}, 28x28x128: "
                  + (f"{theirs:.1f} MLUPS ({why}), ours/lbmpy = {ratios[model][0]:.2f}"
                     if theirs else why))
    ratio, why = side["float64"]["ratios"]["srt"]
    hours, runs, duration = campaign_hours(one["wall_s_per_simulated_s"])
    print(f"== projection: {runs} runs x {duration:g} s at {one['wall_s_per_simulated_s']:.0f} "
          f"s wall per simulated s (1 thread each), 2 at a time: {hours:.1f} h\n"
          f"   (from the freshly packed bed at rest, a lower bound: a fluidized one costs more "
          f"per step; `benchmarks/coupled.py --checkpoint` times a real run's bed)")
    figures = {
        "fluid_roofline_fraction_f64": fluid["fluid_roofline_fraction_f64"],
        "fluid_vs_lbmpy_ratio": ratio,
        "lbmpy_note": why,
        "fluid_vs_lbmpy_ratio_f32": side["float32"]["ratios"]["srt"][0],
        "fluid_vs_lbmpy_les_ratio": side["float64"]["ratios"]["les"][0],
        "fluid_vs_lbmpy_les_ratio_f32": side["float32"]["ratios"]["les"][0],
        "lbmpy_les_note": side["float64"]["ratios"]["les"][1],
        "lbmpy_mlups": {k: v["mlups"]["srt"][0] for k, v in side.items()},
        "lbmpy_les_mlups": {k: v["mlups"]["les"][0] for k, v in side.items()},
        "ours_mlups_side_by_side": {k: v["mlups"]["ours"][0] for k, v in side.items()},
        "dem_ns_per_particle_substep": dem_figures["dem_ns_per_particle_substep"],
        "dem_lammps_over_ours": peer["lammps_over_ours"],
        "dem_lammps_note": peer["lammps_note"],
        "dem_vs_lammps": peer,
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
