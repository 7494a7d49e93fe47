"""One side of benchmarks/step_against_commit.py: a paper bed of one version of the solver,
stepped on command.

Run as ``python benchmarks/step_worker.py TREE`` with TREE the root of the version to time
(this checkout, or a worktree of an older commit): it imports ``solver`` from TREE and uses
only what every version since commit 19b4014 has (``load_config(...).lattice()``,
``FluidizedBed``, ``state_arrays``/``load_state_arrays``, ``sort_particles``).

Protocol, one JSON object per line: the parent sends ``{"setup": {...}}`` once, then
``{"steps": k}`` as often as it likes, then ``{"quit": true}``; the worker answers each with
one JSON line. Log lines go to stderr.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path


def _bed(tree: Path, setup: dict):
    from solver.config import load_config
    from solver.simulation import FluidizedBed

    # the drag law under the key this version knows (numerics.drag_form before the library)
    overrides = list(setup.get("overrides", []))
    config = tree / "config" / "paper.yaml"
    cfg = None
    errors = []
    for key in ("drag_law", "drag_form"):
        try:
            cfg = load_config(config, overrides=overrides + [f"numerics.{key}={setup['drag_law']}"],
                              warn=False)
            break
        except Exception as error:  # noqa: BLE001 - each version names its own error type
            errors.append(f"numerics.{key}: {error}")
    if cfg is None:
        raise SystemExit(f"step_worker: {config}: " + "; ".join(errors))
    params = cfg.lattice()
    bed = FluidizedBed(params)
    if setup.get("state"):
        import numpy as np

        with np.load(setup["state"]) as data:
            state = dict(data)
        own = bed.state_arrays()
        # only the arrays this version keeps; the parent reports what was left out either way
        usable = {k: v for k, v in state.items() if k in own}
        bed.load_state_arrays(usable)
        if getattr(bed, "particle_sort_interval", 0):
            bed.sort_particles()
            bed.coupling.update_weights(bed.particles.position)
        return params, bed, sorted(set(state) - set(usable)), sorted(set(own) - set(usable))
    return params, bed, [], []


def main(argv=None):
    tree = Path((argv or sys.argv[1:])[0]).resolve()
    sys.path.insert(0, str(tree))
    import numba

    import solver

    if Path(solver.__file__).resolve().parent != tree / "solver":
        raise SystemExit(f"step_worker: imported solver from {solver.__file__}, not {tree}")
    bed = None
    for line in sys.stdin:
        command = json.loads(line)
        if "setup" in command:
            setup = command["setup"]
            numba.set_num_threads(int(setup.get("threads", 1)))
            params, bed, not_kept, not_in_state = _bed(tree, setup)
            loaded_step = int(bed.step_index)
            for _ in range(int(setup.get("warmup", 5))):  # compiles, and first touch
                bed.step()
            answer = {"particles": int(bed.particles.n), "dt": float(params.dt),
                      "loaded_step_index": loaded_step, "state_arrays_not_kept": not_kept,
                      "state_arrays_missing": not_in_state,
                      "superficial_velocity": float(getattr(params, "superficial_velocity",
                                                            float("nan"))),
                      "tau0": float(params.tau0),
                      "threads": numba.get_num_threads(), "step_index": int(bed.step_index),
                      "solver": str(Path(solver.__file__).resolve().parent)}
        elif "steps" in command:
            k = int(command["steps"])
            start = time.perf_counter()
            for _ in range(k):
                bed.step()
            answer = {"seconds_per_step": (time.perf_counter() - start) / k,
                      "step_index": int(bed.step_index)}
        else:
            break
        print(json.dumps(answer), flush=True)


if __name__ == "__main__":
    main()
