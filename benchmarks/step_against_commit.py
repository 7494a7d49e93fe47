"""The coupled paper step of this checkout against an older commit's, timed alternately.

    python benchmarks/step_against_commit.py --checkpoint FILE [--commit 19b4014]
        [--rounds 10] [--steps 20] [--drag-law superficial] [--json FILE]

Issue 22's yardstick. The older commit is checked out in a git worktree (kept under
``--worktree-dir``, by default ~/.cache/fluidbed/worktrees, so that its numba cache survives
between runs). Two worker processes (benchmarks/step_worker.py), one per version, each build
the paper case from their own config/paper.yaml with the same drag law, load the same bed state
(the ``bed_*`` arrays of a run's checkpoint: a fluidized bed, not only a fresh packing) at the
superficial velocity that run imposed, sort it as a running bed is sorted, and take 5 warm-up steps. Then, round after round, each is asked
for ``--steps`` steps in turn, the order swapped every round, so that both see the same machine.
One thread each (the campaign's mode); only one worker runs at a time.

It prints and writes each version's median seconds per step, the median of the per-round
ratios old/new, and the STREAM triad of the machine at the time (benchmarks/bandwidth.py).
The beds advance independently, so after the first round they are two samples of the same
fluidized state, not the same state: compare medians over several rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

import bandwidth  # noqa: E402


def worktree(commit: str, parent: Path) -> Path:
    """A worktree of ``commit`` under ``parent``, made if missing (the same one is reused)."""
    sha = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", f"{commit}^{{commit}}"],
                         check=True, capture_output=True, text=True).stdout.strip()
    path = parent / sha[:12]
    if not (path / "solver").is_dir():
        parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--force", "--detach",
                        str(path), sha], check=True, capture_output=True, text=True)
    return path


def bed_state(checkpoint: Path, out: Path) -> tuple[Path, float]:
    """The checkpoint's bed arrays (verified: version and checksum) as a plain .npz, and the
    superficial velocity (m/s) its run imposed."""
    sys.path.insert(0, str(REPO))
    from solver.checkpoint import load

    state = load(checkpoint)
    np.savez(out, **{k[4:]: v for k, v in state.items() if k.startswith("bed_")})
    config = json.loads(str(state["config_json"]))
    return out, float(config["inlet"]["superficial_velocity"])


class Worker:
    def __init__(self, tree: Path, setup: dict):
        env = dict(os.environ, NUMBA_NUM_THREADS=str(setup["threads"]), PYTHONPATH=str(tree))
        self.tree = tree
        self.process = subprocess.Popen([sys.executable, str(HERE / "step_worker.py"), str(tree)],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                        env=env, cwd=tree)
        self.info = self.ask({"setup": setup})

    def ask(self, command):
        self.process.stdin.write(json.dumps(command) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit(f"step_against_commit: the worker for {self.tree} stopped "
                             f"(exit status {self.process.wait()}); its log is above")
        return json.loads(line)

    def close(self):
        self.process.stdin.write(json.dumps({"quit": True}) + "\n")
        self.process.stdin.close()
        self.process.wait()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", required=True, type=Path,
                    help="a run's checkpoint (U*.nc.checkpoint.npz): the bed both versions time")
    ap.add_argument("--commit", default="19b4014", help="the older commit (default 19b4014)")
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20, help="steps per version and round")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--drag-law", default="superficial",
                    help="the drag law both versions run (default superficial, issue 22's)")
    ap.add_argument("--worktree-dir", type=Path,
                    default=Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
                    / "fluidbed" / "worktrees")
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.steps < 1:
        ap.error("--rounds and --steps must be >= 1")
    if not args.checkpoint.is_file():
        ap.error(f"--checkpoint {args.checkpoint}: no such file")
    old_tree = worktree(args.commit, args.worktree_dir)
    with tempfile.TemporaryDirectory() as tmp:
        state, velocity = bed_state(args.checkpoint, Path(tmp) / "bed.npz")
        # the paper case of each version's own config/paper.yaml at the checkpoint's velocity
        setup = {"threads": args.threads, "drag_law": args.drag_law, "state": str(state),
                 "warmup": 5, "overrides": [f"inlet.superficial_velocity={velocity!r}"]}
        print(f"compiling and warming up {old_tree} and {REPO} (minutes on a cold numba cache)",
              file=sys.stderr)
        old, new = Worker(old_tree, setup), Worker(REPO, setup)
    for key in ("particles", "dt", "tau0", "threads", "superficial_velocity",
                "loaded_step_index"):
        if old.info[key] != new.info[key]:
            raise SystemExit(f"step_against_commit: the two beds differ in {key}: "
                             f"{old.info[key]} against {new.info[key]}")
    for name, worker in (("old", old), ("new", new)):
        if worker.info["state_arrays_not_kept"] or worker.info["state_arrays_missing"]:
            print(f"step_against_commit: the {name} version left out the checkpoint's "
                  f"{worker.info['state_arrays_not_kept']} and has no state for "
                  f"{worker.info['state_arrays_missing']}", file=sys.stderr)
    triad = bandwidth.measure_triad_bandwidth(threads=1) / 1e9
    samples = {"old": [], "new": []}
    for r in range(args.rounds):
        order = (("old", old), ("new", new)) if r % 2 == 0 else (("new", new), ("old", old))
        for name, worker in order:
            samples[name].append(worker.ask({"steps": args.steps})["seconds_per_step"])
        print(f"round {r + 1}/{args.rounds}: old {1e3 * samples['old'][-1]:.2f} ms, "
              f"new {1e3 * samples['new'][-1]:.2f} ms a step", file=sys.stderr)
    old.close()
    new.close()
    ratios = [o / n for o, n in zip(samples["old"], samples["new"])]
    result = {
        "commit": args.commit, "old_tree": str(old_tree), "checkpoint": str(args.checkpoint),
        "drag_law": args.drag_law, "threads": args.threads, "rounds": args.rounds,
        "steps_per_round": args.steps, "particles": new.info["particles"],
        "bed_step_index": new.info["loaded_step_index"],
        "state_arrays_left_out": {name: w.info["state_arrays_not_kept"]
                                  for name, w in (("old", old), ("new", new))},
        "state_arrays_missing": {name: w.info["state_arrays_missing"]
                                 for name, w in (("old", old), ("new", new))},
        "old_ms_per_step": 1e3 * float(np.median(samples["old"])),
        "new_ms_per_step": 1e3 * float(np.median(samples["new"])),
        "speedup_median_of_round_ratios": float(np.median(ratios)),
        "speedup_range": [float(min(ratios)), float(max(ratios))],
        "triad_gbs_1_thread": triad,
        "load_average": os.getloadavg(),
    }
    print(f"coupled paper step, {args.threads} thread(s), {args.drag_law}: {args.commit} "
          f"{result['old_ms_per_step']:.2f} ms, this checkout {result['new_ms_per_step']:.2f} ms; "
          f"speed-up {result['speedup_median_of_round_ratios']:.2f} "
          f"({result['speedup_range'][0]:.2f}-{result['speedup_range'][1]:.2f}) over {args.rounds} "
          f"rounds; triad {triad:.1f} GB/s")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
