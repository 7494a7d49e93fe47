"""A disk that fills during a run (issue 24): the write that fails leaves the previous
checkpoint intact and no partial file under any result's name; the run exits with status 5
and one line naming the path and the cause; once space is freed, rerunning the same command
resumes from the last good checkpoint to the uninterrupted run's result, bit for bit.

The full disk is a real one: a tmpfs of a few hundred kB mounted by the test (root only; the
test is skipped, saying so, where mounting is not permitted)."""

import os
import shutil
import subprocess
import sys
import uuid

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import tiny_bed_config
from solver import checkpoint

PAGE = 4096


def _can_mount_tmpfs() -> bool:
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    probe = f"/tmp/fluidbed-mount-probe-{uuid.uuid4().hex}"
    os.mkdir(probe)
    try:
        ok = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", probe],
                            capture_output=True).returncode == 0
        if ok:
            subprocess.run(["umount", probe], check=True)
        return ok
    finally:
        os.rmdir(probe)


pytestmark = pytest.mark.skipif(not _can_mount_tmpfs(),
                                reason="needs root to mount a small tmpfs as a full disk")


@pytest.fixture
def small_disk(tmp_path):
    """A tmpfs at tmp_path/disk; yields a function that sets its size in bytes."""
    mount_point = tmp_path / "disk"
    mount_point.mkdir()
    mounted = []

    def size(nbytes):
        pages = max(1, -(-int(nbytes) // PAGE))
        if not mounted:
            subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={pages * PAGE}", "tmpfs",
                            str(mount_point)], check=True)
            mounted.append(True)
        else:  # space freed: the same file system, larger
            subprocess.run(["mount", "-o", f"remount,size={pages * PAGE}", str(mount_point)],
                           check=True)
        return mount_point

    yield size
    if mounted:
        subprocess.run(["umount", "-l", str(mount_point)], check=False)


def fluidbed(config, out, *extra):
    return subprocess.run([sys.executable, "-m", "solver", "run", str(config), "--out", str(out),
                           "-q", *extra], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run's result, and the size of the bed's checkpoint."""
    from solver.config import load_config
    from solver.reporters import Recorder, Watchdog, checkpoint_arrays
    from solver.simulation import FluidizedBed

    tmp = tmp_path_factory.mktemp("reference")
    config = tmp / "bed.yaml"
    config.write_text(yaml.safe_dump(tiny_bed_config()))
    out = tmp / "bed.nc"
    proc = fluidbed(config, out)
    assert proc.returncode == 0, proc.stderr
    cfg = load_config(config)
    bed = FluidizedBed(cfg.lattice())
    probe = tmp / "probe.npz"
    checkpoint.save(probe, checkpoint_arrays(bed, Recorder(bed), Watchdog(), cfg.to_dict()))
    with xr.open_dataset(out) as ds:
        return config, ds.load(), probe.stat().st_size


def assert_same_result(path, expected):
    with xr.open_dataset(path) as got:
        for name in expected.data_vars:
            np.testing.assert_array_equal(got[name].values, expected[name].values, err_msg=name)


def error_line(proc):
    lines = proc.stderr.strip().splitlines()
    assert lines, "no message"
    assert "Traceback" not in proc.stderr, proc.stderr
    return lines[-1]


def test_a_checkpoint_that_does_not_fit_keeps_the_previous_one_and_resumes_bit_identically(
        small_disk, reference):
    config, expected, checkpoint_bytes = reference
    # room for one checkpoint, not for a second beside it (the write goes to a temporary file)
    disk = small_disk(1.5 * checkpoint_bytes)
    out = disk / "bed.nc"
    ckpt = disk / "bed.nc.checkpoint.npz"
    every_step = ["--set", "run.checkpoint_interval=1e-9"]
    failed = fluidbed(config, out, *every_step)
    assert failed.returncode == 5, failed.stderr
    line = error_line(failed)
    assert str(ckpt) in line and "No space left on device" in line, line
    assert sorted(p.name for p in disk.iterdir()) == [ckpt.name], "a partial file was left"
    kept = checkpoint.load(ckpt)  # intact: it passes its checksum
    assert int(kept["bed_step_index"]) >= 1

    small_disk(64 * checkpoint_bytes)  # space freed
    resumed = fluidbed(config, out, "--set", "run.checkpoint_interval=600")
    assert resumed.returncode == 0, resumed.stderr
    assert_same_result(out, expected)
    assert not ckpt.exists()


def test_a_result_that_does_not_fit_is_kept_as_a_finished_checkpoint(
        small_disk, reference, tmp_path):
    config, expected, _ = reference
    size = 4 << 20  # room for the result once the filler is gone
    disk = small_disk(size)
    (disk / "filler").write_bytes(b"\0" * (size - PAGE))  # leaves one page free
    out = disk / "bed.nc"
    checkpoints = tmp_path / "checkpoints"
    failed = fluidbed(config, out, "--checkpoint-dir", str(checkpoints))
    assert failed.returncode == 5, failed.stderr
    line = error_line(failed)
    # the netCDF library names a full disk 'HDF error' or 'Permission denied': the free space
    # is named beside it
    assert str(out) in line and ("No space left on device" in line or "bytes free" in line), line
    assert sorted(p.name for p in disk.iterdir()) == ["filler"], "a partial file was left"
    finished = checkpoint.load(checkpoints / "bed.nc.checkpoint.npz")
    total = int(round(0.06 / 150e-6))
    assert int(finished["bed_step_index"]) == total  # the whole run, kept

    (disk / "filler").unlink()  # space freed
    resumed = subprocess.run([sys.executable, "-m", "solver", "run", str(config), "--out",
                              str(out), "--checkpoint-dir", str(checkpoints)],
                             capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    assert f"at step {total}" in resumed.stderr  # nothing was stepped again
    assert_same_result(out, expected)
