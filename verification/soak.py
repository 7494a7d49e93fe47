"""Soak: the paper bed at the campaign's slowest and fastest velocity for 30 simulated seconds.

A run much longer than any test must stay stable (no watchdog stop), keep its fluid mass, and
reach a bed whose statistics do not drift: the bed solids fraction and height averaged over
10-20 s and over 20-30 s must agree within their combined time-averaging errors (block
standard errors, diagnostics.standard_error_of_mean).

    python verification/soak.py run [--out-dir results/soak] [--velocities 6 22] [--duration 30]
    python verification/soak.py analyse results/soak/U6.00.nc results/soak/U22.00.nc [--json F]

`run` starts one single-threaded `fluidbed run` per velocity side by side (config/paper.yaml,
float32 as configured), logs each to OUT_DIR/U*.log, resumes from checkpoints when rerun, and
then analyses the result files. The runs take hours on this machine; docs/robustness.md
gives the figures and the command that made them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from solver.diagnostics import standard_error_of_mean  # noqa: E402
from solver.io import CHECKSUM_ATTRIBUTE, open_result  # noqa: E402

#: the two windows whose bed statistics must agree (s); the run is averaged from the first
WINDOWS = ((10.0, 20.0), (20.0, 30.0))


def run_command(velocity_cm_s: float, out: Path, duration: float) -> list[str]:
    """The `fluidbed run` command of one soak run."""
    return [sys.executable, "-m", "solver", "run", str(REPO / "config/paper.yaml"),
            "--out", str(out), "--threads", "1",
            "--set", f"inlet.superficial_velocity={velocity_cm_s / 100.0!r}",
            "--set", f"run.duration={duration!r}",
            "--set", f"run.averaging_start={WINDOWS[0][0]!r}",
            "--set", f"run.snapshot_times=[{duration!r}]"]


def window_statistics(time_s, values, start, end, closed=False):
    """Mean, block standard error and sample count of a series over start <= t < end
    (t <= end if ``closed``)."""
    t = np.asarray(time_s, float)
    v = np.asarray(values, float)
    inside = (t >= start) & ((t <= end) if closed else (t < end))
    return float(v[inside].mean()), standard_error_of_mean(v[inside]), int(inside.sum())


def read_result(path: Path) -> xr.Dataset:
    """A result file, checked against its checksum; one written by a solver that stored no
    checksum is read with a warning saying so."""
    with xr.open_dataset(path) as ds:
        has_checksum = CHECKSUM_ATTRIBUTE in ds.attrs
        if not has_checksum:
            print(f"soak: {path} carries no {CHECKSUM_ATTRIBUTE}: read unverified",
                  file=sys.stderr)
            return ds.load()
    return open_result(path)


def analyse_file(path: Path) -> dict:
    """Watchdog counts, fluid-mass drift and the two windows' bed statistics of one run."""
    ds = read_result(path)
    t = ds.time.values
    report = {
        "file": str(path),
        "superficial_velocity_m_s": float(ds.superficial_velocity),
        "simulated_time_s": float(t.max()),
        "watchdog_warnings": {k[len("warnings_"):]: (float(v) if k.endswith("_worst") else int(v))
                              for k, v in ds.attrs.items() if k.startswith("warnings_")},
        "fluid_mass_drift_max_abs": float(np.max(np.abs(ds.fluid_mass_drift.values))),
        "fluid_mass_drift_final": float(ds.fluid_mass_drift.values[-1]),
        "max_mach_number": float(ds.max_mach_number.max()),
        "max_overlap_ratio": float(ds.max_overlap_ratio.max()),
        "pressure_drop_over_buoyant_weight": float(ds.bed_pressure_drop
                                                   / ds.bed_buoyant_weight_per_area),
        "windows": {},
    }
    if "bed_mean_solids_fraction" in ds:  # the paper's definition, averaged from WINDOWS[0][0]
        report["bed_mean_solids_fraction"] = float(ds.bed_mean_solids_fraction)
        report["bed_mean_solids_fraction_std"] = float(ds.bed_mean_solids_fraction_std)
    agree = True
    for name in ("bed_solids_fraction", "bed_height"):
        rows = [window_statistics(t, ds[name].values, a, b, closed=(a, b) == WINDOWS[-1])
                for a, b in WINDOWS]
        (m1, s1, n1), (m2, s2, n2) = rows
        sigma = float(np.hypot(s1, s2))
        z = abs(m2 - m1) / sigma if sigma > 0 else float("inf")
        report["windows"][name] = {
            "units": ds[name].attrs.get("units", ""),
            "windows_s": [list(w) for w in WINDOWS],
            "mean": [m1, m2], "standard_error": [s1, s2], "samples": [n1, n2],
            "difference_in_combined_errors": z,
            # two standard errors: a 95 % band for the difference of two independent means
            "agree": bool(z <= 2.0),
        }
        agree &= z <= 2.0
    report["statistics_agree"] = bool(agree)
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the soak beds side by side, then analyse them")
    run.add_argument("--out-dir", type=Path, default=REPO / "results/soak")
    run.add_argument("--velocities", type=float, nargs="+", default=[6.0, 22.0],
                     help="cm/s (default: the campaign's slowest and fastest)")
    run.add_argument("--duration", type=float, default=WINDOWS[-1][1], help="s simulated")
    run.add_argument("--json", type=Path, default=None)
    analyse = sub.add_parser("analyse", help="report on finished soak result files")
    analyse.add_argument("files", type=Path, nargs="+")
    analyse.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)

    if args.command == "run":
        if args.duration < WINDOWS[-1][1]:
            parser.error(f"--duration = {args.duration}: must be >= {WINDOWS[-1][1]} s "
                         "(the second window ends there)")
        args.out_dir.mkdir(parents=True, exist_ok=True)
        files, procs = [], []
        for v in args.velocities:
            out = args.out_dir / f"U{v:.2f}.nc"
            files.append(out)
            if out.exists():
                continue
            with open(args.out_dir / f"U{v:.2f}.log", "a") as log:  # the child keeps its copy
                procs.append((out, subprocess.Popen(
                    run_command(v, out, args.duration), stdout=log, stderr=subprocess.STDOUT,
                    env={**os.environ, "NUMBA_NUM_THREADS": "1"})))
        failed = [(out, p.wait()) for out, p in procs]
        failed = [(out, rc) for out, rc in failed if rc != 0]
        if failed:
            for out, rc in failed:
                print(f"soak: {out} failed with exit status {rc}: see {out.with_suffix('.log')}",
                      file=sys.stderr)
            return 1
        paths = files
    else:
        paths = args.files
    reports = [analyse_file(p) for p in paths]
    text = json.dumps(reports, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0 if all(r["statistics_agree"] for r in reports) else 4


if __name__ == "__main__":
    raise SystemExit(main())
