"""Atomic writes (issue 24): a write that fails part-way leaves the previous file intact and no
temporary file; the temporary files of a killed writer are removed by the next writer once
that process is gone, and those of a live writer are left alone."""

import subprocess
import sys

import pytest

from solver.atomic import atomic_write, temporary_path
from solver.errors import OutputWriteError


def test_a_failed_write_keeps_the_previous_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "result.nc"
    target.write_text("previous")
    with pytest.raises(OutputWriteError, match="cannot write result file .*result.nc: "):
        with atomic_write(target, "result file") as tmp:
            tmp.write_text("half of the new")
            raise OSError(28, "No space left on device")
    assert target.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.nc"]


def test_a_successful_write_replaces_the_file(tmp_path):
    target = tmp_path / "verdict.json"
    target.write_text("old")
    with atomic_write(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["verdict.json"]


def test_temporaries_of_dead_writers_are_removed_and_of_live_ones_kept(tmp_path):
    target = tmp_path / "bed.nc"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        temporary_path(target, dead.pid).write_text("left by a killed writer")
        temporary_path(target, alive.pid).write_text("being written")
        with atomic_write(target) as tmp:
            tmp.write_text("done")
        assert not temporary_path(target, dead.pid).exists()
        assert temporary_path(target, alive.pid).exists()
    finally:
        alive.kill()
        alive.wait()
