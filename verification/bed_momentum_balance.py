"""Momentum and volume balance of a small fluidized bed (issues 4, 18; docs/model.md §9, 10).

Runs a 1500-bead bed in a 4 cm pipe at 15.25 cm/s through the product path (``solver.run``)
and prints, from its result file: the pressure drop across the bed against the beads'
buoyant weight per area (docs/model.md §9: equal within 3 % once steady), the wall friction that
was subtracted, and the superficial velocity the inlet delivers above the bed and inside it.

    python verification/bed_momentum_balance.py [--steps-scale 1.0]

``tests/test_coupling_bed_momentum_balance.py`` asserts the same figures on the same case.
"""

import argparse
import logging
import sys

import numpy as np

from solver.simulation import run


def momentum_balance_config(scale=1.0, exclude_self_volume=False, velocity=0.1525, count=1500,
                            ramp_time=0.1, precision="float64"):
    """1500 beads, 4 cm pipe (10.3 cells), 12 cm tall, 15.25 cm/s; averages over the last 4/7
    of ``1.05 * scale`` s. ``exclude_self_volume``: the docs/model.md §3.2 switch. ``velocity`` (m/s),
    ``count`` and ``ramp_time`` (s) change the bed (the dense case: 4000 beads at 6 cm/s);
    ``precision`` is the fluid's (numerics.precision)."""
    duration = 1.05 * scale
    return {"particles": {"count": int(count)}, "pipe": {"diameter": 0.04, "height": 0.12},
            "numerics": {"exclude_self_volume": bool(exclude_self_volume), "precision": precision},
            "inlet": {"superficial_velocity": float(velocity), "ramp_time": float(ramp_time)},
            "run": {"duration": duration, "averaging_start": round(duration * 3 / 7, 6),
                    "sample_interval": 0.0075, "snapshot_times": [], "seed": 7, "threads": 1}}


def balance_figures(ds):
    """The figures the balance is judged by, from a result Dataset."""
    u = float(ds.superficial_velocity)
    z = ds.z.values
    top = float(ds.mean_bed_height)
    above = (z > 1.5 * top + 0.01) & (z < z[-3])
    axial = ds.superficial_velocity_axial.values
    return {
        "pressure_drop_over_weight": float(ds.bed_pressure_drop / ds.bed_buoyant_weight_per_area),
        "pipe_drop_over_weight": float(ds.pipe_pressure_drop / ds.bed_buoyant_weight_per_area),
        "friction_over_weight": float(ds.wall_friction_pressure_drop
                                      / ds.bed_buoyant_weight_per_area),
        "flux_above_bed_over_U": float(axial[above].mean() / u),
        "flux_in_bed_over_U": float(ds.superficial_velocity_measured / u),
        "mean_bed_height_m": top,
        "bed_mean_solids_fraction": float(ds.bed_mean_solids_fraction),
        "max_mach_number": float(ds.max_mach_number.max()),
        "max_overlap_ratio": float(ds.max_overlap_ratio.max()),
        "eddy_ratio_max": float(np.nanmax(ds.eddy_viscosity_ratio_axial.values)),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps-scale", type=float, default=1.0)
    parser.add_argument("--exclude-self-volume", action="store_true",
                        help="a bead's own volume left out of the phi that hinders its drag")
    parser.add_argument("--velocity", type=float, default=0.1525, help="inlet velocity, m/s")
    parser.add_argument("--count", type=int, default=1500, help="beads")
    parser.add_argument("--ramp-time", type=float, default=0.1, help="inlet ramp, s")
    parser.add_argument("--precision", choices=("float64", "float32"), default="float64",
                        help="the fluid's floating-point type")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    ds = run(momentum_balance_config(args.steps_scale, args.exclude_self_volume, args.velocity,
                                     args.count, args.ramp_time, args.precision))
    figures = balance_figures(ds)
    for name, value in figures.items():
        print(f"{name:28s} {value:.4f}")
    ok = abs(figures["pressure_drop_over_weight"] - 1) < 0.03
    print("pressure drop within 3 % of the buoyant weight per area:", "yes" if ok else "NO")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
