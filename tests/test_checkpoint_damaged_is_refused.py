"""A checkpoint is never loaded silently when damaged: a cut-short file, flipped bytes, arrays
that no longer match the checksum stored in it, or another format version are each refused
with one line naming the file and offering --restart, before any compute (issue 24)."""

import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import tiny_bed_config
from solver import checkpoint
from solver.errors import DamagedFileError


@pytest.fixture
def saved(tmp_path):
    path = tmp_path / "bed.nc.checkpoint.npz"
    rng = np.random.default_rng(3)
    arrays = {"bed_f": rng.random((4, 5, 6, 19)), "bed_step_index": np.array(120),
              "config_json": np.array('{"a": 1}')}
    checkpoint.save(path, arrays)
    return path, arrays


def test_an_intact_checkpoint_loads_its_arrays_exactly(saved):
    path, arrays = saved
    back = checkpoint.load(path)
    assert set(back) == set(arrays)
    for name, value in arrays.items():
        assert np.array_equal(back[name], value), name
    assert not list(path.parent.glob(".*tmp-*")), "a temporary file was left beside it"


def _refused(path, match):
    with pytest.raises(DamagedFileError, match=match) as info:
        checkpoint.load(path)
    message = str(info.value)
    assert str(path) in message and "--restart" in message and "\n" not in message
    return message


def test_a_truncated_checkpoint_is_refused(saved):
    path, _ = saved
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _refused(path, "cannot be read")


def test_flipped_bytes_in_the_middle_are_refused(saved):
    path, _ = saved
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(b ^ 0xFF for b in data[middle:middle + 64])
    path.write_bytes(bytes(data))
    _refused(path, "cannot be read|checksum")


def test_arrays_changed_behind_the_checksum_are_refused(saved):
    """A valid archive whose content was altered after its checksum was stored (the zip's own
    CRCs are consistent): only the stored checksum can tell."""
    path, arrays = saved
    with np.load(path) as data:
        members = {k: data[k] for k in data.files}
    members["bed_f"] = members["bed_f"].copy()
    members["bed_f"][1, 2, 3, 4] += 1e-12
    with open(path, "wb") as fh:
        np.savez(fh, **members)
    _refused(path, "does not match its checksum")


def test_a_checkpoint_of_another_format_is_refused(tmp_path):
    path = tmp_path / "old.npz"
    np.savez(path, bed_step_index=np.array(5), config_json=np.array("{}"))
    message = _refused(path, "format")
    assert checkpoint.FORMAT_VERSION in message


def test_an_intact_checkpoint_of_the_previous_format_is_refused_naming_both(tmp_path, monkeypatch):
    """Written by the previous version and checksummed correctly: only the version can tell
    that its members mean something else (format 3 added the warnings' worst values)."""
    path = tmp_path / "format2.npz"
    monkeypatch.setattr(checkpoint, "FORMAT_VERSION", "fluidbed-checkpoint-2")
    checkpoint.save(path, {"bed_step_index": np.array(5), "config_json": np.array("{}")})
    monkeypatch.undo()
    message = _refused(path, "format")
    assert "'fluidbed-checkpoint-2'" in message and f"'{checkpoint.FORMAT_VERSION}'" in message


def test_the_command_line_refuses_a_damaged_checkpoint_in_one_line_and_restart_overrides_it(
        tmp_path):
    config = tmp_path / "bed.yaml"
    config.write_text(yaml.safe_dump(tiny_bed_config()))
    out = tmp_path / "bed.nc"
    damaged = tmp_path / "bed.nc.checkpoint.npz"
    damaged.write_bytes(b"PK\x03\x04" + bytes(range(256)) * 8)
    command = [sys.executable, "-m", "solver", "run", str(config), "--out", str(out), "-q"]
    refused = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2, refused.stderr
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1, refused.stderr
    assert str(damaged) in lines[0] and "--restart" in lines[0]
    assert "Traceback" not in refused.stderr and not out.exists()
    restarted = subprocess.run(command + ["--restart"], capture_output=True, text=True,
                               timeout=600)
    assert restarted.returncode == 0, restarted.stderr
    assert out.exists() and not damaged.exists()
