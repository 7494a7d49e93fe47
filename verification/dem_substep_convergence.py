"""Convergence of the bed with the number of DEM sub-steps per fluid step, and float32
against float64 (issue 6: choose N_sub and the precision from evidence).

Runs the small bed of verification/bed_momentum_balance.py (1500 beads, 4 cm pipe,
15.25 cm/s, 1.05 s) once per setting and seed, and prints the bed's time-averaged solids
fraction with its time-averaging standard error, its height, the pressure drop over the buoyant
weight, the largest overlap and the wall time. With several seeds (other initial packings) it
also prints each setting's mean over the seeds with the standard error of that mean. A setting
is converged when its bed differs from the reference (the first setting, float64) by less than
about two standard errors: the bed is chaotic, so single runs differ by that much anyway.

    python verification/dem_substep_convergence.py [--substeps 10 5 3 2] [--float32] [--seeds 7 8 9]

``--float32`` adds a float32 run of every listed sub-step count (after the float64 ones).
"""

import argparse
import copy
import logging
import sys
import time

import numpy as np

from bed_momentum_balance import balance_figures, momentum_balance_config

from solver.simulation import run


def one(substeps, precision, scale, seed=7):
    cfg = copy.deepcopy(momentum_balance_config(scale))
    cfg["numerics"] = {"dem_substeps": substeps, "precision": precision}
    cfg["run"]["seed"] = seed
    start = time.perf_counter()
    ds = run(cfg)
    wall = time.perf_counter() - start
    f = balance_figures(ds)
    return {"substeps": substeps, "precision": precision, "seed": seed,
            "phi": f["bed_mean_solids_fraction"], "phi_se": float(ds.bed_mean_solids_fraction_std),
            "height_cm": 100 * f["mean_bed_height_m"], "dp_over_w": f["pressure_drop_over_weight"],
            "max_overlap": f["max_overlap_ratio"], "wall_s": wall}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--substeps", type=int, nargs="+", default=[10, 5, 3, 2])
    parser.add_argument("--float32", action="store_true",
                        help="also run every listed N_sub in float32")
    parser.add_argument("--steps-scale", type=float, default=1.0)
    parser.add_argument("--seeds", type=int, nargs="+", default=[7],
                        help="initial-packing seeds: every setting runs once per seed")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    logging.getLogger("solver").setLevel(logging.ERROR)
    settings = [(n, "float64") for n in args.substeps]
    if args.float32:
        settings += [(n, "float32") for n in args.substeps]
    rows = []
    print(f"{'N_sub':>5} {'prec':>8} {'seed':>5} {'phi_bed':>8} {'+-se':>7} {'H cm':>6} "
          f"{'dp/W':>6} {'overlap':>7} {'wall s':>7}", flush=True)
    for seed in args.seeds:
        for n, precision in settings:
            r = one(n, precision, args.steps_scale, seed)
            rows.append(r)
            print(f"{r['substeps']:5d} {r['precision']:>8} {seed:5d} {r['phi']:8.4f} "
                  f"{r['phi_se']:7.4f} {r['height_cm']:6.2f} {r['dp_over_w']:6.3f} "
                  f"{r['max_overlap']:7.3f} {r['wall_s']:7.1f}", flush=True)
    print()
    print(f"{'N_sub':>5} {'prec':>8} {'runs':>4} {'phi_bed':>8} {'+-se':>7} {'vs first':>8} {'dp/W':>6}")
    reference = None
    for n, precision in settings:
        mine = [r for r in rows if (r["substeps"], r["precision"]) == (n, precision)]
        phi = np.array([r["phi"] for r in mine])
        # standard error of the mean: over the seeds, or the run's own one for a single seed
        se = phi.std(ddof=1) / np.sqrt(len(phi)) if len(phi) > 1 else mine[0]["phi_se"]
        reference = phi.mean() if reference is None else reference
        dp = np.mean([r["dp_over_w"] for r in mine])
        print(f"{n:5d} {precision:>8} {len(phi):4d} {phi.mean():8.4f} {se:7.4f} "
              f"{100 * (phi.mean() / reference - 1):+7.1f}% {dp:6.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
