"""The smoke campaign runs end to end with the real solver, in a fresh folder, on 2 cores.

`snakemake -j2 --configfile config/smoke.yaml` in a copy of the workflow (its own
.snakemake/ state and results/), then: every output Snakemake declares for the campaign
exists and is up to date (`--summary`), each run has its log and benchmark, the verdict holds
a finite exponent, and a second invocation has nothing to do. This is the CI's end-to-end
check; it takes a few minutes (docs/workflow.md gives the measured time).
"""

from __future__ import annotations

import json
import math
import time

import pytest
import yaml

from test_workflow_synthetic import REPO, copy_workflow, snakemake

SMOKE = ["--configfile", "config/smoke.yaml"]


@pytest.fixture(scope="module")
def smoke_campaign(tmp_path_factory):
    workdir = copy_workflow(tmp_path_factory.mktemp("smoke") / "campaign")
    start = time.perf_counter()
    result = snakemake(workdir, "-j2", *SMOKE)
    elapsed = time.perf_counter() - start
    print(f"smoke campaign: {elapsed:.0f} s wall on -j2")
    return workdir, result, elapsed


def smoke_labels():
    campaign = yaml.safe_load((REPO / "config/smoke.yaml").read_text())
    return [f"{v:.2f}" for v in campaign["velocities"]]


def test_every_declared_output_exists_and_is_up_to_date(smoke_campaign):
    workdir, _, _ = smoke_campaign
    table = snakemake(workdir, "--summary", *SMOKE).stdout.strip().splitlines()
    header = table[0].split("\t")
    rows = [dict(zip(header, line.split("\t"))) for line in table[1:]]
    outputs = {row["output_file"]: row for row in rows}
    expected = {f"results/runs/U{label}.nc" for label in smoke_labels()} | {
        "results/summary.nc", "results/richardson_zaki.json",
        *(f"results/plots/{name}.{ext}" for name in
          ("fluidization", "axial_profiles", "radial_profiles", "snapshots")
          for ext in ("png", "pdf")),
    }
    assert expected <= set(outputs), sorted(expected - set(outputs))
    for name, row in outputs.items():
        assert (workdir / name).stat().st_size > 0, name
        assert row["status"] == "ok", row
    for label in smoke_labels():
        assert (workdir / f"results/logs/simulate/U{label}.log").exists()
        assert (workdir / f"results/benchmarks/simulate/U{label}.tsv").exists()


def test_verdict_holds_a_finite_exponent(smoke_campaign):
    workdir, _, _ = smoke_campaign
    verdict = json.loads((workdir / "results/richardson_zaki.json").read_text())
    n = verdict["fit"]["n"]
    assert n is not None and math.isfinite(n), verdict["fit"]
    assert len(verdict["fit"]["points_used"]) == len(smoke_labels())
    # config/smoke.yaml's fit is a smoke test, and the JSON says so in words
    assert verdict["purpose"] == "smoke test"
    assert "not a measurement" in verdict["not_a_measurement"]
    print(f"smoke campaign: n = {n:.3f} +- {verdict['fit']['n_stderr']}, "
          f"u_t = {verdict['fit']['u_t']:.4f} m/s")


def test_second_invocation_has_nothing_to_do(smoke_campaign):
    workdir, _, _ = smoke_campaign
    result = snakemake(workdir, "-n", *SMOKE)
    assert "Nothing to be done" in result.stdout + result.stderr, result.stdout


def test_report_builds(smoke_campaign):
    workdir, _, _ = smoke_campaign
    snakemake(workdir, *SMOKE, "--report", "report.html")
    assert (workdir / "report.html").stat().st_size > 10_000


# long enough (20 000 steps, ~25 s at the 850 steps/s this 52-node pipe runs at) that the
# interrupt lands mid-run: 0.45 s (3000 steps) finished 3.5 s after its first progress line
RESUME_CAMPAIGN = """\
velocities: [9.45, 15.25, 18.14]
set:
  run.duration: 3.0
  run.averaging_start: 2.0
  run.snapshot_times: [3.0]
"""


def test_killed_run_resumes_from_its_checkpoint(tmp_path):
    """Ctrl-C (SIGINT to the process group) mid-run: no run file, a checkpoint outside the
    outputs; the next invocation resumes from it and finishes."""
    import os
    import signal
    import subprocess
    import sys

    workdir = copy_workflow(tmp_path / "campaign")
    (workdir / "resume.yaml").write_text(RESUME_CAMPAIGN)
    target = "results/runs/U15.25.nc"
    args = [target, "-j1", "--configfile", "config/smoke.yaml", "resume.yaml"]
    log = workdir / "results/logs/simulate/U15.25.log"
    env = {**os.environ, "PYTHONPATH": str(workdir)}  # its solver/ snapshot, as snakemake()
    proc = subprocess.Popen([sys.executable, "-m", "snakemake", *args], cwd=workdir, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and " step " in log.read_text():
            break
        time.sleep(1)
    assert proc.poll() is None, "the run ended before it could be interrupted:\n" + proc.stdout.read()
    time.sleep(2)  # a few seconds of stepping past the first progress line
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=120)
    assert not (workdir / target).exists()
    checkpoints = list((workdir / "results/checkpoints/U15.25").glob("*/*.checkpoint.npz"))
    assert len(checkpoints) == 1, log.read_text()

    snakemake(workdir, *args)
    assert (workdir / target).stat().st_size > 0
    assert "resumed from" in log.read_text()
    # the workflow keeps the finished state (--keep-checkpoint): a run file Snakemake deletes
    # after a kill is rewritten from it without stepping again
    from solver import checkpoint
    from solver.io import open_result

    cfg = json.loads(open_result(workdir / target).attrs["config_json"])
    total = round(cfg["run"]["duration"] / cfg["numerics"]["time_step"])
    assert int(checkpoint.load(checkpoints[0])["bed_step_index"]) == total
