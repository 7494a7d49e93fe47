"""Chaos campaign: the smoke campaign SIGKILLed at random moments must end as if never killed.

Runs the campaign twice in fresh copies of the workflow: once uninterrupted (the reference),
and once killed with SIGKILL, Snakemake and every job it started at the same instant, at
``--kills`` random moments, each followed by `snakemake --unlock` and a rerun with
`--rerun-incomplete`. Each kill moment is drawn at random within the campaign's expected
remaining time (from the reference's wall time and the run files already there), so the kills
land in the simulations (between and during checkpoints, while a result or a checkpoint is
being written) and, once the run files are there, in the summary, fit and plots. The chaos copy checkpoints
every ``--checkpoint-interval`` seconds of wall clock so that a killed run resumes; the
reference uses the same config. Then results/summary.nc and results/richardson_zaki.json must
equal the reference's: every variable bit for bit, and every attribute and JSON entry except
provenance (dates, the checksum over them).

    python verification/chaos_campaign.py [--kills 10] [--seed 1] [--json FILE]
        [--configfile config/smoke.yaml] [--velocities 6 15.25 22] [--workdir DIR]

Exit status 0 when the results agree, 1 when they differ. docs/robustness.md gives the
figures and the command that made them.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from solver.io import open_result  # noqa: E402
from workflow_copy import copy_workflow  # noqa: E402 - beside this script

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
#: provenance that differs between two otherwise equal campaigns
PROVENANCE_ATTRIBUTES = {"date_created", "content_sha256"}
PROVENANCE_VARIABLES = {"run_date_created"}
PROVENANCE_JSON = ("provenance", "date_created")


def campaign_arguments(workdir: Path, configfile: str, velocities, checkpoint_interval):
    """The --configfile arguments: the campaign's, then the chaos settings layered on it."""
    extra = {"set": {"run.checkpoint_interval": checkpoint_interval}}
    if velocities:
        extra["velocities"] = [float(v) for v in velocities]
    (workdir / "chaos.yaml").write_text(yaml.safe_dump(extra))
    return ["--configfile", configfile, "chaos.yaml"]


def environment(workdir: Path) -> dict:
    pythonpath = os.pathsep.join(p for p in (str(workdir), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": pythonpath}


def descendants(pid: int) -> list[int]:
    """Every live process below ``pid`` (from /proc), children first found first."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat[stat.rindex(")") + 2:].split()[1])
        children.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def _signal_all(pids, sig) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:  # ended meanwhile
            pass


def kill_tree(proc: subprocess.Popen) -> int:
    """SIGKILL Snakemake and everything it started, frozen first so that nothing respawns."""
    _signal_all([proc.pid] + descendants(proc.pid), signal.SIGSTOP)
    victims = [proc.pid] + descendants(proc.pid)
    _signal_all(victims, signal.SIGKILL)
    proc.wait()
    return len(victims)


def run_reference(workdir: Path, args) -> float:
    start = time.monotonic()
    result = subprocess.run(SNAKEMAKE + ["-j2", *args], cwd=workdir, env=environment(workdir),
                            capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"the reference campaign failed:\n{result.stderr[-3000:]}")
    return time.monotonic() - start


def run_files_present(workdir: Path) -> list[str]:
    runs = workdir / "results/runs"
    return sorted(p.name for p in runs.glob("U*.nc")) if runs.is_dir() else []


def kill_delay(rng: random.Random, span: float, done: int, total: int) -> float:
    """A random moment within the campaign's expected remaining time: its share of the
    reference's wall time still to run, plus the few seconds a restart takes. Once every run
    file is there only the summary, fit and plots are left, a few seconds."""
    if done >= total:
        return rng.uniform(0.5, 6.0)
    remaining = span * (1.0 - done / total) + RESTART_SECONDS
    return rng.uniform(0.05, 0.6) * remaining


#: wall seconds for Snakemake to start again and a job to load its checkpoint
RESTART_SECONDS = 8.0


def run_with_kills(workdir: Path, args, kills: int, span: float, total_runs: int,
                   rng: random.Random, log=print) -> dict:
    """Kill the campaign ``kills`` times at random moments (:func:`kill_delay`), then let it
    finish. Returns what happened."""
    env = environment(workdir)
    events = []
    while True:
        pending = len(events) < kills
        delay = (kill_delay(rng, span, len(run_files_present(workdir)), total_runs)
                 if pending else None)
        proc = subprocess.Popen(SNAKEMAKE + ["-j2", "--rerun-incomplete", *args], cwd=workdir,
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
        try:
            _, err = proc.communicate(timeout=delay)
        except subprocess.TimeoutExpired:
            killed = kill_tree(proc)
            done = run_files_present(workdir)
            events.append({"after_s": round(delay, 2), "processes_killed": killed,
                           "run_files_present": done})
            log(f"kill {len(events)}/{kills} after {delay:.1f} s: {killed} processes, "
                f"{len(done)} run files present")
            unlock = subprocess.run(SNAKEMAKE + ["--unlock", *args], cwd=workdir, env=env,
                                    capture_output=True, text=True)
            if unlock.returncode != 0:
                raise SystemExit(f"snakemake --unlock failed after a kill:\n{unlock.stderr}")
            continue
        if proc.returncode != 0:
            raise SystemExit(f"the campaign failed after {len(events)} kills:\n{err[-3000:]}")
        if pending:  # finished before the kill was due
            log(f"the campaign finished before kill {len(events) + 1} was due "
                f"({delay:.1f} s); {len(events)} kills in all")
        return {"kills": len(events), "events": events}


def _differing_attributes(a: dict, b: dict, ignore=()) -> list[str]:
    keys = (a.keys() | b.keys()) - set(ignore)
    return sorted(k for k in keys if k not in a or k not in b
                  or not np.array_equal(np.asarray(a[k]), np.asarray(b[k])))


def _strip_json(value):
    section, key = PROVENANCE_JSON
    value = json.loads(json.dumps(value))
    value.get(section, {}).pop(key, None)
    return value


def compare(reference: Path, chaos: Path) -> list[str]:
    """The differences between the two campaigns' summary and verdict, less provenance."""
    problems = []
    a, b = (open_result(d / "results/summary.nc") for d in (reference, chaos))
    if set(a.variables) != set(b.variables):
        problems.append(f"summary variables differ: {set(a.variables) ^ set(b.variables)}")
    for name in sorted(set(a.variables) & set(b.variables) - PROVENANCE_VARIABLES):
        x, y = a[name].values, b[name].values
        same = (np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f"
                else np.array_equal(x, y))
        if not same:
            problems.append(f"summary variable {name} differs")
        differing = _differing_attributes(a[name].attrs, b[name].attrs)
        if differing:
            problems.append(f"summary variable {name}: attributes {differing} differ")
    differing = _differing_attributes(a.attrs, b.attrs, ignore=PROVENANCE_ATTRIBUTES)
    if differing:
        problems.append(f"summary attributes {differing} differ")
    verdicts = [json.loads((d / "results/richardson_zaki.json").read_text())
                for d in (reference, chaos)]
    if _strip_json(verdicts[0]) != _strip_json(verdicts[1]):
        problems.append("richardson_zaki.json differs")
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--configfile", default="config/smoke.yaml")
    parser.add_argument("--velocities", type=float, nargs="*", default=None,
                        help="cm/s (default: the campaign's)")
    parser.add_argument("--checkpoint-interval", type=float, default=2.0,
                        help="s of wall clock between a run's checkpoints")
    parser.add_argument("--workdir", type=Path, default=None,
                        help="where the two copies go (default: a temporary folder, removed)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.kills < 1:
        parser.error(f"--kills = {args.kills}: must be >= 1")

    top = args.workdir or Path(tempfile.mkdtemp(prefix="fluidbed-chaos-"))
    try:
        reference = copy_workflow(top / "reference")
        chaos = copy_workflow(top / "chaos")
        ref_args = campaign_arguments(reference, args.configfile, args.velocities,
                                      args.checkpoint_interval)
        chaos_args = campaign_arguments(chaos, args.configfile, args.velocities,
                                        args.checkpoint_interval)
        span = run_reference(reference, ref_args)
        print(f"reference campaign: {span:.0f} s wall with -j2", flush=True)
        start = time.monotonic()
        total_runs = len(run_files_present(reference))
        history = run_with_kills(chaos, chaos_args, args.kills, span, total_runs,
                                 random.Random(args.seed), log=lambda line: print(line, flush=True))
        problems = compare(reference, chaos)
        report = {"configfile": args.configfile, "velocities": args.velocities,
                  "seed": args.seed, "reference_wall_s": round(span, 1),
                  "chaos_wall_s": round(time.monotonic() - start, 1), **history,
                  "results_equal": not problems, "differences": problems}
        text = json.dumps(report, indent=2)
        print(text)
        if args.json:
            args.json.write_text(text + "\n")
        return 0 if not problems else 1
    finally:
        if args.workdir is None:
            shutil.rmtree(top, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
