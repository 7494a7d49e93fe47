"""The per-bead force closures of another commit against this one's, alternated on one input.

    python benchmarks/forces_ab.py [--old REV] [--laws superficial richardson_zaki]
        [--beads 45000] [--rounds 15] [--json FILE]

Loads ``solver/forces.py`` of commit OLD (default HEAD~1) from a temporary folder as the module
``solver._forces_ab_old`` (its relative imports resolve to this checkout's package), and calls
its ``fluid_particle_forces`` and this checkout's in turn, 1 thread, on the random beds of
benchmarks/dem.py's ``time_fluid_forces`` (slips of a few mm/s to cm/s in lattice units, phi
uniform in [0, 0.5]): first once each, whose forces and torques must agree to 1e-12 of their
largest value (else exit status 1), then ``--rounds`` rounds of 10 calls each, the order swapped every round. Prints, per
drag law, each version's median ns per bead and the median of the per-round ratios old/new,
with the triad bandwidth.
"""

from __future__ import annotations

import argparse
import json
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
from bandwidth import measure_triad_bandwidth  # noqa: E402
from dem import random_force_inputs  # noqa: E402
from old_module import load_old_module  # noqa: E402

import solver.forces as new_forces  # noqa: E402
from solver.particles import ParticleParameters  # noqa: E402

OLD_NAME = "_forces_ab_old"


def compare(old, n, law, rounds):
    params = ParticleParameters(drag_law=law)
    state, u, w, a, phi = random_force_inputs(n)
    outs = [module.fluid_particle_forces(state, params, u, w, a, phi) for module in (old, new_forces)]
    for name in ("particle_force", "fluid_force_on_particle", "fluid_torque"):
        scale = max(float(np.abs(getattr(outs[0], name)).max()), 1e-300)
        gap = float(np.abs(getattr(outs[0], name) - getattr(outs[1], name)).max())
        if gap > 1e-12 * scale:
            print(f"forces_ab: {law}: {name} differs by {gap:.3g} (largest value {scale:.3g})")
            raise SystemExit(1)
    samples = {"old": [], "new": []}
    for r in range(rounds):
        order = (("old", old, 0), ("new", new_forces, 1))
        for name, module, k in (order if r % 2 == 0 else order[::-1]):
            t0 = time.perf_counter()
            for _ in range(10):
                module.fluid_particle_forces(state, params, u, w, a, phi, out=outs[k])
            samples[name].append((time.perf_counter() - t0) / (10 * n))
    ratios = [o / x for o, x in zip(samples["old"], samples["new"])]
    return {"old_ns_per_bead": 1e9 * float(np.median(samples["old"])),
            "new_ns_per_bead": 1e9 * float(np.median(samples["new"])),
            "old_over_new": float(np.median(ratios))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", default="HEAD~1")
    ap.add_argument("--laws", nargs="+", default=["superficial", "richardson_zaki"])
    ap.add_argument("--beads", type=int, default=45000)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    unknown = [law for law in args.laws if law not in new_forces.DRAG_LAW_CODES]
    if unknown:
        ap.error(f"--laws {unknown[0]}: must be one of {sorted(new_forces.DRAG_LAW_CODES)}")
    numba.set_num_threads(1)
    result = {"old": args.old, "beads": args.beads, "threads": 1, "laws": {}}
    with tempfile.TemporaryDirectory() as folder:
        old = load_old_module(args.old, "forces", OLD_NAME, folder)
        for law in args.laws:
            r = compare(old, args.beads, law, args.rounds)
            result["laws"][law] = r
            print(f"{law}: {args.old} {r['old_ns_per_bead']:.1f} ns/bead, this checkout "
                  f"{r['new_ns_per_bead']:.1f}; old/new {r['old_over_new']:.2f}", flush=True)
    result["triad_gbs_1_thread"] = measure_triad_bandwidth(threads=1) / 1e9
    print(f"triad {result['triad_gbs_1_thread']:.1f} GB/s (1 thread)")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
