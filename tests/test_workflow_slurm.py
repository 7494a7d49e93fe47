"""The campaign runs through profiles/slurm on a real, single-node SLURM on this machine.

verification/slurm_localhost.sh starts munged, slurmctld and slurmd (this host is the
controller and the only node, partition `local`, no accounting database). The workflow is
copied into a fresh folder with a site profile made from profiles/slurm/config.yaml: the
same file with the account and partition replaced by the local ones, one CPU and minutes
instead of 8 CPUs and hours per run, and the plugin told to read job states from `squeue`
(there is no `sacct` without slurmdbd). Then, with the real solver:

- the smoke campaign on three velocities ends with every output, each run a SLURM batch job
  with the profile's partition, account, CPUs, memory and time limit (the summary, fit and
  plots are local rules: no job);
- a run whose first attempt fails (a stand-in `fluidbed` that fails once, then execs the real
  one) is resubmitted by the profile's `retries: 1`, and the campaign completes;
- a run scancelled mid-run (after its first checkpoint) leaves no run file; the next
  `snakemake` resubmits it and it resumes from its checkpoint in results/checkpoints/.

Without slurm-wlm and munge (or root, or the plugin) the test skips, except under CI
(CI set), where it fails: .ci/run installs them. docs/workflow.md gives the measured time.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from test_workflow_synthetic import FINAL_OUTPUTS, REPO, copy_workflow, snakemake

SCRIPT = REPO / "verification" / "slurm_localhost.sh"
NEEDED = ("munged", "munge", "slurmctld", "slurmd", "sinfo", "sbatch", "squeue", "scancel",
          "scontrol")
PARTITION = "local"          # verification/slurm_localhost.sh
ACCOUNT = "fluidbed_local"   # any name: without a database Slurm does not check accounts
PROFILE = "profiles/slurm-localhost"
SMOKE = ["--configfile", "config/smoke.yaml"]
VELOCITIES = [6.0, 15.25, 22.0]
LABELS = [f"{v:.2f}" for v in VELOCITIES]
FLAKY_LABEL = "15.25"


def under_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def unavailable(reason: str):
    if under_ci():
        pytest.fail(f"{reason}: under CI this test must run (.ci/run installs slurm-wlm and "
                    "munge, pyproject's test extra the plugin)", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def slurm():
    """A running single-node SLURM; stopped afterwards if this fixture started it."""
    missing = [name for name in NEEDED if shutil.which(name) is None]
    if missing:
        unavailable(f"SLURM is not installed (missing {', '.join(missing)}; "
                    "apt-get install slurm-wlm munge)")
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        unavailable("snakemake-executor-plugin-slurm is not installed (pip install -e '.[test]')")
    if os.geteuid() != 0:
        unavailable("starting slurmd needs root")
    was_running = subprocess.run(["bash", str(SCRIPT), "status"], capture_output=True,
                                 text=True, check=False).returncode == 0
    started = subprocess.run(["bash", str(SCRIPT), "start"], capture_output=True, text=True,
                             timeout=180, check=False)
    if started.returncode != 0:  # installed but not starting: a failure, never a skip
        pytest.fail(f"verification/slurm_localhost.sh start failed:\n{started.stderr}")
    version = subprocess.run(["sinfo", "--version"], capture_output=True, text=True,
                             check=False).stdout
    print(f"SLURM: {version.strip()}, plugin "
          f"snakemake-executor-plugin-slurm {plugin_version()}")
    yield
    if not was_running:
        subprocess.run(["bash", str(SCRIPT), "stop"], capture_output=True, timeout=60,
                       check=False)


def plugin_version() -> str:
    from importlib.metadata import version

    return version("snakemake-executor-plugin-slurm")


def write_site_profile(workdir: Path) -> dict:
    """profiles/slurm/config.yaml with this machine's account, partition and sizes."""
    profile = yaml.safe_load((workdir / "profiles/slurm/config.yaml").read_text())
    assert profile["executor"] == "slurm"
    defaults = profile["default-resources"]
    simulate = profile["set-resources"]["simulate"]
    assert {"slurm_account", "slurm_partition", "runtime", "mem_mb"} <= set(defaults)
    assert {"cpus_per_task", "runtime", "mem_mb"} <= set(simulate)
    defaults.update(slurm_account=ACCOUNT, slurm_partition=PARTITION, runtime=10, mem_mb=1000)
    profile["set-threads"]["simulate"] = 1
    simulate.update(cpus_per_task=1, runtime=15, mem_mb=2000)
    profile["latency-wait"] = 10
    # no slurmdbd here, so no sacct: job states from squeue, which keeps a finished job for
    # MinJobAge = 3600 s (the plugin wants >= 3 x the first status-check delay)
    profile["slurm-status-command"] = "squeue"
    profile["slurm-init-seconds-before-status-checks"] = 2
    # keep the SLURM log of every job, not only the failed ones, to show where each one ran
    profile["slurm-keep-successful-logs"] = True
    (workdir / PROFILE).mkdir(parents=True)
    (workdir / PROFILE / "config.yaml").write_text(yaml.safe_dump(profile, sort_keys=False))
    return profile


def snakemake_command(*args) -> list[str]:
    return [sys.executable, "-m", "snakemake", "--workflow-profile", PROFILE, *args]


def environment(workdir: Path) -> dict:
    pythonpath = os.pathsep.join(p for p in (str(workdir), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": pythonpath}


def snakemake_slurm(workdir: Path, *args, check=True) -> subprocess.CompletedProcess:
    result = subprocess.run(snakemake_command(*args), cwd=workdir, env=environment(workdir),
                            capture_output=True, text=True, timeout=600, check=False)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stdout}\n"
                             f"{result.stderr}")
    return result


def slurm_jobs(workdir: Path) -> list[dict]:
    """The SLURM jobs started in ``workdir`` (running and finished), oldest first."""
    fields = ["id", "state", "comment", "workdir", "partition", "account", "cpus", "memory",
              "time_limit"]
    listing = subprocess.run(
        ["squeue", "-h", "-t", "all", "-o", "%i|%T|%k|%Z|%P|%a|%C|%m|%l"],
        capture_output=True, text=True, check=True).stdout
    jobs = [dict(zip(fields, line.split("|"))) for line in listing.splitlines() if line]
    mine = [j for j in jobs if Path(j["workdir"]).resolve() == workdir.resolve()]
    return sorted(mine, key=lambda j: int(j["id"]))


def simulate_jobs(workdir: Path, label: str) -> list[dict]:
    return [j for j in slurm_jobs(workdir)
            if j["comment"] == f"rule_simulate_wildcards_{label}"]


FLAKY_FLUIDBED = """\
#!/usr/bin/env bash
# Stand-in for `fluidbed`, written by tests/test_workflow_slurm.py: the first attempt of the
# run at {velocity} m/s fails (exit 1, before any step); every other call is the real solver.
case " $* " in
    *" inlet.superficial_velocity={velocity} "*)
        if [ ! -e {marker} ]; then
            : > {marker}
            echo "flaky fluidbed: failing the first attempt on purpose" >&2
            exit 1
        fi ;;
esac
exec {real} "$@"
"""


def real_fluidbed() -> list[str]:
    beside = Path(sys.executable).parent / "fluidbed"
    return [str(beside)] if beside.exists() else [sys.executable, "-m", "solver"]


@pytest.fixture(scope="module")
def campaign(slurm, tmp_path_factory):
    import shlex

    root = tmp_path_factory.mktemp("slurm")
    workdir = copy_workflow(root / "campaign")
    write_site_profile(workdir)
    marker = root / f"U{FLAKY_LABEL}.failed-once"
    flaky = root / "flaky-fluidbed"
    flaky.write_text(FLAKY_FLUIDBED.format(
        velocity=round(float(FLAKY_LABEL) / 100, 10), marker=shlex.quote(str(marker)),
        real=shlex.join(real_fluidbed())))
    flaky.chmod(0o755)
    (workdir / "slurm.yaml").write_text(yaml.safe_dump(
        {"velocities": VELOCITIES, "fluidbed": [str(flaky)]}))
    start = time.perf_counter()
    result = snakemake_slurm(workdir, *SMOKE, "slurm.yaml")
    elapsed = time.perf_counter() - start
    print(f"SLURM smoke campaign ({len(VELOCITIES)} velocities, one resubmission): "
          f"{elapsed:.0f} s wall")
    return workdir, result, marker


def test_campaign_completes_with_every_run_a_slurm_job(campaign):
    workdir, result, _ = campaign
    for name in [*(f"results/runs/U{label}.nc" for label in LABELS), *FINAL_OUTPUTS]:
        assert (workdir / name).stat().st_size > 0, name
    verdict = json.loads((workdir / "results/richardson_zaki.json").read_text())
    assert len(verdict["fit"]["points_used"]) == len(LABELS)
    dry = snakemake(workdir, "-n", *SMOKE, "slurm.yaml")  # the plain profile: all up to date
    assert "Nothing to be done" in dry.stdout + dry.stderr, dry.stdout

    jobs = slurm_jobs(workdir)
    # only the simulations are batch jobs; the summary, fit and plots are localrules
    assert {j["comment"] for j in jobs} == {f"rule_simulate_wildcards_{l}" for l in LABELS}, jobs
    for label in LABELS:
        done = [j for j in simulate_jobs(workdir, label) if j["state"] == "COMPLETED"]
        assert len(done) == 1, simulate_jobs(workdir, label)
        job = done[0]
        # the site profile's resources reached sbatch
        assert (job["partition"], job["account"], job["cpus"], job["memory"],
                job["time_limit"]) == (PARTITION, ACCOUNT, "1", "2000M", "15:00"), job
        # the plugin's log of that job, and the run's own log
        assert (workdir / f".snakemake/slurm_logs/rule_simulate/{label}/{job['id']}.log").exists()
        assert f"SLURM jobid {job['id']}" in result.stdout + result.stderr
        assert "result written" in (workdir / f"results/logs/simulate/U{label}.log").read_text()


def test_failed_job_is_resubmitted(campaign):
    workdir, result, marker = campaign
    assert marker.exists()  # the stand-in failed the first attempt
    jobs = simulate_jobs(workdir, FLAKY_LABEL)
    assert [j["state"] for j in jobs] == ["FAILED", "COMPLETED"], jobs
    failed_log = workdir / f".snakemake/slurm_logs/rule_simulate/{FLAKY_LABEL}/{jobs[0]['id']}.log"
    assert "fluidbed run failed with exit status 1" in failed_log.read_text()
    assert "Trying to restart job" in result.stdout + result.stderr
    for label in LABELS:
        if label != FLAKY_LABEL:
            assert [j["state"] for j in simulate_jobs(workdir, label)] == ["COMPLETED"]


# 2 s of bed time = 13 333 steps (~16 s at the ~850 steps/s of this pipe), a checkpoint every
# second of wall clock: the cancel lands mid-run, after a checkpoint
RESUME_CAMPAIGN = {
    "set": {"run.duration": 2.0, "run.averaging_start": 1.0, "run.snapshot_times": [2.0],
            "run.checkpoint_interval": 1.0},
}
RESUME_LABEL = "15.25"


def test_cancelled_job_resumes_from_its_checkpoint(campaign, tmp_path):
    from solver import checkpoint
    from solver.io import open_result

    workdir = copy_workflow(tmp_path / "campaign")
    # the numba kernels the campaign's jobs compiled (when the checkout's cache was stale):
    # the cancel then lands in stepping, not in compiling
    shutil.copytree(campaign[0] / "solver/__pycache__", workdir / "solver/__pycache__",
                    dirs_exist_ok=True)
    write_site_profile(workdir)
    (workdir / "resume.yaml").write_text(yaml.safe_dump(RESUME_CAMPAIGN))
    target = f"results/runs/U{RESUME_LABEL}.nc"
    args = [target, *SMOKE, "resume.yaml"]
    log = workdir / f"results/logs/simulate/U{RESUME_LABEL}.log"
    checkpoints = workdir / f"results/checkpoints/U{RESUME_LABEL}"

    # no retries here: the cancelled job ends this invocation, the next one resumes it
    proc = subprocess.Popen(snakemake_command(*args, "--retries", "0"), cwd=workdir,
                            env=environment(workdir), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 300
        running = []
        while time.monotonic() < deadline and proc.poll() is None:
            running = [j for j in simulate_jobs(workdir, RESUME_LABEL) if j["state"] == "RUNNING"]
            if (running and list(checkpoints.glob("*/*.checkpoint.npz"))
                    and " step " in log.read_text()):
                break
            time.sleep(0.5)
        assert proc.poll() is None and running, (
            "the run ended before it could be cancelled:\n" + (proc.stdout.read() or ""))
        subprocess.run(["scancel", running[0]["id"]], check=True)
        output, _ = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0, output
    assert [j["state"] for j in simulate_jobs(workdir, RESUME_LABEL)] == ["CANCELLED"], output
    assert not (workdir / target).exists()
    saved = list(checkpoints.glob("*/*.checkpoint.npz"))
    assert len(saved) == 1, log.read_text()
    cancelled_at = int(checkpoint.load(saved[0])["bed_step_index"])
    assert cancelled_at > 0

    snakemake_slurm(workdir, *args)
    assert [j["state"] for j in simulate_jobs(workdir, RESUME_LABEL)] == [
        "CANCELLED", "COMPLETED"]
    text = log.read_text()
    assert "resumed from" in text and f"at step {cancelled_at}" in text, text
    cfg = json.loads(open_result(workdir / target).attrs["config_json"])  # checksum verified
    total = round(cfg["run"]["duration"] / cfg["numerics"]["time_step"])
    assert 0 < cancelled_at < total
    assert int(checkpoint.load(saved[0])["bed_step_index"]) == total  # the finished state
    dry = snakemake(workdir, "-n", *args)
    assert "Nothing to be done" in dry.stdout + dry.stderr, dry.stdout
