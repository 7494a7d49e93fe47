"""Convergence of the bed with the number of DEM sub-steps per fluid step, and float32
against float64 (issue 6: choose N_sub and the precision from evidence).

Runs the small bed of verification/bed_momentum_balance.py (1500 beads, 4 cm pipe,
15.25 cm/s, 1.05 s) once per setting and prints the bed's time-averaged solids fraction with
its time-averaging standard error, its height, the pressure drop over the buoyant weight, the
largest overlap and the wall time. A setting is converged when its bed differs from the
reference (N_sub = 10, float64) by less than about two standard errors: the bed is chaotic,
so single runs differ by that much anyway.

    python verification/dem_substep_convergence.py [--substeps 10 5 3 2] [--float32]
"""

import argparse
import copy
import logging
import sys
import time

from bed_momentum_balance import balance_figures, momentum_balance_config

from solver.simulation import run


def one(substeps, precision, scale):
    cfg = copy.deepcopy(momentum_balance_config(scale))
    cfg["numerics"] = {"dem_substeps": substeps, "precision": precision}
    start = time.perf_counter()
    ds = run(cfg)
    wall = time.perf_counter() - start
    f = balance_figures(ds)
    return {"substeps": substeps, "precision": precision,
            "phi": f["bed_mean_solids_fraction"], "phi_se": float(ds.bed_mean_solids_fraction_std),
            "height_cm": 100 * f["mean_bed_height_m"], "dp_over_w": f["pressure_drop_over_weight"],
            "max_overlap": f["max_overlap_ratio"], "wall_s": wall}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--substeps", type=int, nargs="+", default=[10, 5, 3, 2])
    parser.add_argument("--float32", action="store_true", help="also run N_sub = 10 in float32")
    parser.add_argument("--steps-scale", type=float, default=1.0)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    logging.getLogger("solver").setLevel(logging.ERROR)
    rows = [one(n, "float64", args.steps_scale) for n in args.substeps]
    if args.float32:
        rows.append(one(10, "float32", args.steps_scale))
    ref = rows[0]
    print(f"{'N_sub':>5} {'prec':>8} {'phi_bed':>8} {'+-se':>7} {'dphi/se':>7} {'H cm':>6} "
          f"{'dp/W':>6} {'overlap':>7} {'wall s':>7}")
    for r in rows:
        z = (r["phi"] - ref["phi"]) / max(ref["phi_se"], 1e-12)
        print(f"{r['substeps']:5d} {r['precision']:>8} {r['phi']:8.4f} {r['phi_se']:7.4f} {z:7.2f} "
              f"{r['height_cm']:6.2f} {r['dp_over_w']:6.3f} {r['max_overlap']:7.3f} {r['wall_s']:7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
