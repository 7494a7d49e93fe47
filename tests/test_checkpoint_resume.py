"""Long runs survive (issue 7): a run killed with SIGKILL between checkpoints and rerun with the
same command ends with exactly the arrays of an uninterrupted run; a changed config is refused
with the differing keys named; a kill never leaves a file under the output's name."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import tiny_bed_config


def config_file(tmp_path, **run):
    # ~1.5 s of stepping after start-up at ~2000 steps/s: the kill lands between
    # the first and the second checkpoint with time to spare
    cfg = tiny_bed_config(duration=0.45, averaging_start=0.15, sample_interval=0.0075,
                          snapshot_times=[0.15, 0.45], checkpoint_interval=0.5, **run)
    path = tmp_path / "bed.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def fluidbed(*args, **kwargs):
    return [sys.executable, "-m", "solver", *args]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("whole")
    out = tmp / "bed.nc"
    proc = subprocess.run(fluidbed("run", str(config_file(tmp)), "--out", str(out), "-q"),
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    return out


def test_sigkill_then_rerun_gives_the_uninterrupted_result(tmp_path, uninterrupted):
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    proc = subprocess.Popen(fluidbed("run", str(config), "--out", str(out), "-q"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 600
    while not checkpoint.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert checkpoint.exists(), "no checkpoint appeared before the run ended"
    time.sleep(0.25)  # past the first checkpoint, between two of them
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "a killed run left a file under the output's name"
    resumed = subprocess.run(fluidbed("run", str(config), "--out", str(out)),
                             capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed from" in resumed.stderr
    assert not checkpoint.exists(), "the checkpoint of a finished run is removed"
    a, b = xr.open_dataset(uninterrupted), xr.open_dataset(out)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    a.close()
    b.close()


def test_a_kept_final_checkpoint_rewrites_a_deleted_result_without_stepping(tmp_path,
                                                                            uninterrupted):
    """--keep-checkpoint (the workflow's): Snakemake deletes a finished run file it did not see
    finish; the rerun rewrites it from the finished state, identical to the first."""
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    first = subprocess.run(fluidbed("run", str(config), "--out", str(out), "--keep-checkpoint"),
                           capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stderr
    assert checkpoint.exists()
    out.unlink()
    again = subprocess.run(fluidbed("run", str(config), "--out", str(out), "--keep-checkpoint"),
                           capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr
    total = int(round(0.45 / 150e-6))
    assert f"at step {total}" in again.stderr and "checkpoint written" not in again.stderr
    a, b = xr.open_dataset(uninterrupted), xr.open_dataset(out)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    a.close()
    b.close()


def test_sigterm_writes_a_checkpoint_and_a_changed_config_is_refused(tmp_path):
    config = config_file(tmp_path)
    out = tmp_path / "bed.nc"
    checkpoint = tmp_path / "bed.nc.checkpoint.npz"
    proc = subprocess.Popen(fluidbed("run", str(config), "--out", str(out), "-q"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 600
    while not checkpoint.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "resume" in err
    assert checkpoint.exists() and not out.exists()
    changed = subprocess.run(
        fluidbed("run", str(config), "--out", str(out), "--set", "particles.friction=0.2",
                 "--set", "inlet.superficial_velocity=0.12"),
        capture_output=True, text=True, timeout=300)
    assert changed.returncode == 2, changed.stderr
    line = changed.stderr.strip().splitlines()[-1]
    assert "particles.friction" in line and "inlet.superficial_velocity" in line
    assert "--restart" in line


def test_a_result_write_that_fails_for_any_reason_keeps_the_finished_state(tmp_path,
                                                                          monkeypatch):
    """Not only a full disk: whatever breaks the result's writing, the finished state is
    checkpointed, and the rerun writes the result from it without stepping."""
    from solver import checkpoint, io, simulation

    cfg = tiny_bed_config()
    out = tmp_path / "bed.nc"

    def broken(ds, path, complevel=4):
        raise ValueError("a library refused the dataset")

    monkeypatch.setattr(io, "write_dataset_atomic", broken)
    with pytest.raises(ValueError, match="refused"):
        simulation.run(cfg, out=out, threads=1)
    assert not out.exists()
    kept = checkpoint.load(checkpoint.checkpoint_path(out))
    total = int(kept["bed_step_index"])
    assert total == round(0.06 / 150e-6)
    monkeypatch.undo()
    expected = simulation.run(cfg, threads=1)
    again = simulation.run(cfg, out=out, threads=1)
    for name in expected.data_vars:
        np.testing.assert_array_equal(again[name].values, expected[name].values, err_msg=name)
    assert not checkpoint.checkpoint_path(out).exists()
