"""The workflow runs end to end on synthetic run files with a known Richardson-Zaki exponent.

`fluidbed run` is replaced (through the campaign's `fluidbed` key) by a stand-in, written by
this test, that obeys the run-file contract of docs/architecture.md: it validates its config
with the solver's own loader and writes a netCDF file whose bed solids fraction follows
U = u_t (1 - phi)^n exactly. So the DAG, the scripts, the report, the second invocation with
nothing to do, and the failure path are checked in seconds, without the simulation.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "verification"))

from workflow_copy import copy_workflow  # noqa: E402 - shared with verification/

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
SYNTHETIC_N = 2.4
SYNTHETIC_UT = 0.27  # m/s

# --------------------------------------------------------------------------------------
# The synthetic run file (the contract of `fluidbed run --out`)


def synthetic_run_dataset(cfg, n=SYNTHETIC_N, u_t=SYNTHETIC_UT) -> xr.Dataset:
    """A run file for a validated solver Config, with phi = 1 - (U/u_t)^(1/n) in the bed."""
    from solver.units import lattice_parameters

    lp = lattice_parameters(cfg)
    U = cfg.inlet.superficial_velocity
    phi = 1.0 - (U / u_t) ** (1.0 / n)
    dx = lp.dx
    radius = lp.wall_radius * dx
    solid_height = cfg.particles.count * 4 / 3 * np.pi * cfg.particles.radius**3 / (np.pi * radius**2)
    height = solid_height / phi
    z = (np.arange(lp.nz) + 0.5) * dx
    r = (np.arange(5) + 0.5) * radius / 5
    x = (np.arange(lp.nx) - (lp.nx - 1) / 2) * dx
    in_bed = (z < height).astype(float)
    core = 1.0 - 0.3 * np.exp(-((r / (0.4 * radius)) ** 2))
    radial = phi * core / np.average(core, weights=r)
    samples = int(round(cfg.run.duration / cfg.run.sample_interval))
    time = (np.arange(samples) + 1) * cfg.run.sample_interval
    rng = np.random.default_rng(cfg.run.seed)
    snaps = np.asarray(cfg.run.snapshot_times)

    def var(dims, values, units, long_name):
        return (dims, np.asarray(values, dtype=float), {"units": units, "long_name": long_name})

    ds = xr.Dataset(
        {
            "superficial_velocity": var((), U, "m s-1", "imposed superficial inlet velocity"),
            "bed_mean_solids_fraction": var((), phi, "1", "time-averaged bed mean solids fraction"),
            "bed_mean_solids_fraction_std": var((), 0.002, "1", "standard error of the time average"),
            "bed_pressure_drop": var((), 351.0, "Pa", "pressure drop across the bed"),
            "superficial_velocity_measured": var((), U, "m s-1", "measured superficial velocity"),
            "solids_fraction": var(("z", "r"), in_bed[:, None] * radial[None, :], "1",
                                   "time-averaged solids fraction"),
            "solids_fraction_axial": var(("z",), phi * in_bed, "1",
                                         "time- and section-averaged solids fraction"),
            "fluid_velocity_z": var(("z", "r"), np.full((lp.nz, r.size), U), "m s-1",
                                    "time-averaged axial fluid velocity"),
            "particle_velocity_z": var(("z", "r"), np.zeros((lp.nz, r.size)), "m s-1",
                                       "time-averaged axial particle velocity"),
            "pressure_axial": var(("z",), 351.0 * np.clip(1 - z / height, 0, 1), "Pa",
                                  "time- and section-averaged pressure"),
            "bed_height": var(("time",), height + 1e-3 * rng.standard_normal(samples), "m",
                              "bed height"),
            "bed_solids_fraction": var(("time",), phi + 1e-3 * rng.standard_normal(samples), "1",
                                       "bed solids fraction"),
            "snapshot_solids_fraction": var(
                ("snapshot_time", "x", "z"),
                phi * rng.random((snaps.size, lp.nx, lp.nz)) * in_bed[None, None, :] * 2,
                "1", "solids fraction in the central plane"),
        },
        coords={
            "z": ("z", z, {"units": "m", "long_name": "height above the pipe bottom"}),
            "r": ("r", r, {"units": "m", "long_name": "radial position"}),
            "x": ("x", x, {"units": "m", "long_name": "position across the pipe"}),
            "time": ("time", time, {"units": "s", "long_name": "simulated time"}),
            "snapshot_time": ("snapshot_time", snaps, {"units": "s", "long_name": "snapshot time"}),
        },
        attrs={"title": "synthetic fluidbed run (workflow test)",
               "config_json": json.dumps(cfg.to_dict(), sort_keys=True),
               "solver_version": "synthetic"},
    )
    return ds


FAKE_SOLVER = """\
#!{python}
# Stand-in for `fluidbed run`, written by tests/test_workflow_synthetic.py.
import argparse, os, sys, time
sys.path.insert(0, {tests!r})
from solver.config import ConfigError, load_config
from solver.io import write_dataset_atomic
from test_workflow_synthetic import synthetic_run_dataset

parser = argparse.ArgumentParser()
parser.add_argument("command")
parser.add_argument("config")
parser.add_argument("--out", required=True)
parser.add_argument("--set", dest="overrides", action="append", default=[])
parser.add_argument("--threads", type=int)
parser.add_argument("--checkpoint-dir")
parser.add_argument("--keep-checkpoint", action="store_true")
args = parser.parse_args()
print("fake fluidbed", sys.argv[1:], "NUMBA_NUM_THREADS=" + os.environ.get("NUMBA_NUM_THREADS", ""))
assert os.environ.get("NUMBA_NUM_THREADS") == str(args.threads), "threads not exported"
try:
    cfg = load_config(args.config, overrides=args.overrides)
except ConfigError as exc:
    print("fluidbed: error:", exc, file=sys.stderr)
    sys.exit(2)
os.makedirs(args.checkpoint_dir, exist_ok=True)
time.sleep(float(os.environ.get("FAKE_FLUIDBED_SLEEP", "0")))
fail = os.environ.get("FAKE_FLUIDBED_FAIL_AT")
if fail and abs(cfg.inlet.superficial_velocity - float(fail)) < 1e-9:
    with open(args.out, "w") as handle:   # a partial file under the output's name
        handle.write("partial")
    print("fluidbed: unstable: synthetic blow-up", file=sys.stderr)
    sys.exit(3)
write_dataset_atomic(synthetic_run_dataset(cfg), args.out)  # with its checksum
"""

SYNTHETIC_CAMPAIGN = """\
velocities: [6.0, 9.45, 15.25, 18.14, 22.0]
fluidbed: {fake}
set:
  particles.count: 500
  pipe.diameter: 0.031
  pipe.height: 0.2326
  inlet.ramp_time: 0.1
  run.duration: 0.6
  run.averaging_start: 0.3
  run.sample_interval: 0.015
  run.snapshot_times: [0.6]
"""


def snakemake(workdir: Path, *args, env=None, check=True) -> subprocess.CompletedProcess:
    """Run Snakemake in ``workdir`` with that folder's solver/ snapshot first on PYTHONPATH."""
    pythonpath = os.pathsep.join(p for p in (str(workdir), os.environ.get("PYTHONPATH")) if p)
    result = subprocess.run(
        SNAKEMAKE + list(args), cwd=workdir, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": pythonpath, **(env or {})}, timeout=900,
    )
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout}\n{result.stderr}")
    return result


#: a folder name that a shell would run as a second command if the campaign's `fluidbed` value
#: reached the rule's shell line unquoted (issue 24)
HOSTILE_FOLDER = "fake dir; touch INJECTED;"


@pytest.fixture
def synthetic_workflow(tmp_path):
    workdir = copy_workflow(tmp_path / "campaign")
    fake = tmp_path / HOSTILE_FOLDER / "fake-fluidbed"
    fake.parent.mkdir()
    fake.write_text(FAKE_SOLVER.format(python=sys.executable, tests=str(REPO / "tests")))
    fake.chmod(0o755)
    # the command as a list of words, which reach the shell only through the workflow's own
    # quoting (docs/workflow.md); unquoted, the shell would run `touch INJECTED`
    (workdir / "synthetic.yaml").write_text(
        SYNTHETIC_CAMPAIGN.format(fake=json.dumps([str(fake)])))
    return workdir


# the declared outputs of `rule all` besides the run files
FINAL_OUTPUTS = [
    "results/summary.nc",
    "results/richardson_zaki.json",
    *(f"results/plots/{name}.{ext}" for name in
      ("fluidization", "axial_profiles", "radial_profiles", "snapshots") for ext in ("png", "pdf")),
]


def test_synthetic_campaign_runs_end_to_end_and_is_then_up_to_date(synthetic_workflow):
    workdir = synthetic_workflow
    snakemake(workdir, "-j2", "--configfile", "synthetic.yaml")
    labels = ["6.00", "9.45", "15.25", "18.14", "22.00"]
    for label in labels:
        assert (workdir / f"results/runs/U{label}.nc").stat().st_size > 0
        assert (workdir / f"results/logs/simulate/U{label}.log").exists()
        assert (workdir / f"results/benchmarks/simulate/U{label}.tsv").exists()
        assert "NUMBA_NUM_THREADS=1" in (workdir / f"results/logs/simulate/U{label}.log").read_text()
    for name in FINAL_OUTPUTS:
        assert (workdir / name).stat().st_size > 0, name

    # the solver's path, with its space and `;`, reached the shell as one word
    assert not list(workdir.rglob("INJECTED")) and not list(workdir.parent.rglob("INJECTED"))
    verdict = json.loads((workdir / "results/richardson_zaki.json").read_text())
    fit = verdict["fit"]
    assert fit["n"] == pytest.approx(SYNTHETIC_N, rel=1e-6)
    assert fit["u_t"] == pytest.approx(SYNTHETIC_UT, rel=1e-6)

    summary = xr.open_dataset(workdir / "results/summary.nc")
    assert list(summary["superficial_velocity"].values) == pytest.approx(
        [float(v) / 100 for v in labels])
    summary.close()

    # every output Snakemake declares is present and up to date, and nothing is left to do
    table = snakemake(workdir, "--summary", "--configfile", "synthetic.yaml").stdout
    rows = [line.split("\t") for line in table.strip().splitlines()[1:]]
    assert {f"results/runs/U{label}.nc" for label in labels} | set(FINAL_OUTPUTS) <= {
        row[0] for row in rows}
    assert all(row[4] == "ok" for row in rows), table
    again = snakemake(workdir, "-n", "--configfile", "synthetic.yaml")
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout

    report = snakemake(workdir, "--configfile", "synthetic.yaml", "--report", "report.html")
    assert (workdir / "report.html").stat().st_size > 0, report.stderr


def test_failed_simulation_leaves_no_partial_file_and_names_its_log(synthetic_workflow):
    workdir = synthetic_workflow
    result = snakemake(workdir, "results/runs/U9.45.nc", "-j1", "--configfile", "synthetic.yaml",
                       env={"FAKE_FLUIDBED_FAIL_AT": "0.0945"}, check=False)
    assert result.returncode != 0
    assert not (workdir / "results/runs/U9.45.nc").exists()
    output = result.stdout + result.stderr
    assert "results/logs/simulate/U9.45.log" in output
    log = (workdir / "results/logs/simulate/U9.45.log").read_text()
    assert "unstable" in log and "exit status 3" in log


def test_a_second_snakemake_in_the_same_folder_gets_snakemakes_lock_message(synthetic_workflow):
    """Two campaigns in one folder: the second is refused by Snakemake's own lock while the
    first runs, and writes nothing (issue 24)."""
    workdir = synthetic_workflow
    pythonpath = os.pathsep.join(p for p in (str(workdir), os.environ.get("PYTHONPATH")) if p)
    first = subprocess.Popen(
        SNAKEMAKE + ["-j1", "--configfile", "synthetic.yaml"], cwd=workdir,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        env={**os.environ, "PYTHONPATH": pythonpath, "FAKE_FLUIDBED_SLEEP": "600"})
    try:
        started = workdir / "results/checkpoints"  # the stand-in makes it, then sleeps
        deadline = time.monotonic() + 300
        while not started.exists() and time.monotonic() < deadline:
            assert first.poll() is None, "the first campaign ended early"
            time.sleep(0.1)
        second = snakemake(workdir, "-j1", "--configfile", "synthetic.yaml", check=False)
        assert first.poll() is None, "the first campaign ended before the second was tried"
        assert second.returncode != 0
        assert "Directory cannot be locked" in second.stdout + second.stderr, second.stderr
        assert not (workdir / "results/runs/U6.00.nc").exists()
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()


def test_a_damaged_run_file_stops_the_summary_with_one_line_naming_it(synthetic_workflow):
    """summarize reads each run file through its checksum: a corrupted one stops the rule with
    exit status 2 and one line in its log naming the file, not a traceback (issue 24)."""
    workdir = synthetic_workflow
    run_file = "results/runs/U9.45.nc"
    snakemake(workdir, run_file, "results/runs/U6.00.nc", "-j2", "--configfile", "synthetic.yaml")
    with netCDF4.Dataset(workdir / run_file, "a") as nc:  # a value changed behind the checksum
        nc.variables["bed_mean_solids_fraction"][...] = 0.5
    result = snakemake(workdir, "results/summary.nc", "-j1", "--configfile", "synthetic.yaml",
                       check=False)
    assert result.returncode != 0
    log = (workdir / "results/logs/summarize.log").read_text()
    assert "Traceback" not in log, log
    assert run_file in log.strip().splitlines()[-1] and "checksum" in log, log
    assert not (workdir / "results/summary.nc").exists()
