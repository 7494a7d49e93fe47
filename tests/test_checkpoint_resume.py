"""Long runs survive (issue 7): a run killed with SIGKILL between checkpoints and rerun with the
same command ends with exactly the arrays of an uninterrupted run; a changed config is refused
with the differing keys named; a kill never leaves a file under the output's name."""

import os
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
    cfg = tiny_bed_config(duration=0.3, averaging_start=0.15, sample_interval=0.0075,
                          snapshot_times=[0.15, 0.3], checkpoint_interval=0.5, **run)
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
    time.sleep(0.7)  # past the first checkpoint, between two of them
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


def test_checkpoint_of_the_terminated_history_format_loads_with_its_contacts():
    """Checkpoints written before 2026-12-17 end each history row at the first -1 and hold three
    per-bead contact diagnostics the kernel no longer keeps: they load with the same contacts."""
    from solver.config import load_config
    from solver.simulation import FluidizedBed

    params = load_config(tiny_bed_config()).lattice()
    bed = FluidizedBed(params)
    for _ in range(300):  # the beads have settled into contacts with springs
        bed.step()
    st = bed.particles
    assert len(st.contacts()) > 30
    old = {k: np.array(v, copy=True) for k, v in bed.state_arrays().items()}
    rows, used = old["particle_contact_partner"], old.pop("particle_contact_history_count")
    rows[np.arange(rows.shape[1]) >= used[:, None]] = -1
    # the second history buffer and the per-bead diagnostics of that format
    old["particle__partner_scratch"] = rows.copy()
    old["particle__spring_scratch"] = old["particle_contact_spring"].copy()
    for name in ("_max_overlap", "_slot_overflow", "_contact_count"):
        old[f"particle_{name}"] = np.zeros(st.n)
    resumed = FluidizedBed(params)
    resumed.load_state_arrays(old)
    assert np.array_equal(resumed.particles.contact_history_count, st.contact_history_count)
    assert resumed.particles.contacts() == st.contacts()
    bed.step()
    resumed.step()
    assert np.array_equal(resumed.particles.position, bed.particles.position)
