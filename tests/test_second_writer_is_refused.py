"""Two writers of one result (issue 24): a second `fluidbed run` with the same --out while the
first runs is refused at once, exit status 4, naming the first's process id; the lock goes
with its holder on any exit, and a lock left by a killed run is taken over."""

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import pytest
import yaml

from conftest import tiny_bed_config
from solver.errors import OutputLocked
from solver.runlock import OutputLock, lock_path


def test_a_held_lock_refuses_a_second_holder_and_is_released_on_exit(tmp_path):
    out = tmp_path / "bed.nc"
    with OutputLock(out):
        assert lock_path(out).exists()
        with pytest.raises(OutputLocked, match=f"process {os.getpid()}"):
            with OutputLock(out):
                pass
    assert not lock_path(out).exists()
    with OutputLock(out):  # free again
        pass


def test_a_lock_left_by_a_killed_holder_is_taken_over(tmp_path, caplog):
    out = tmp_path / "bed.nc"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(os.getcwd())!r})
        from solver.runlock import OutputLock
        with OutputLock({str(out)!r}):
            print("held", flush=True)
            time.sleep(600)
        """)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(OutputLocked, match=f"process {holder.pid}"):
        with OutputLock(out):
            pass
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    assert lock_path(out).exists()  # the file stays; its lock went with the process
    with caplog.at_level("WARNING", logger="solver.runlock"):
        with OutputLock(out) as lock:  # the taker's id replaces the dead holder's, whole
            assert lock.path.read_bytes() == f"{os.getpid()} {socket.gethostname()}\n".encode()
    assert f"process {holder.pid}" in caplog.text and "stale" in caplog.text


def test_a_second_run_with_the_same_out_is_refused_at_once_naming_the_first(tmp_path):
    config = tmp_path / "bed.yaml"
    config.write_text(yaml.safe_dump(tiny_bed_config(duration=1.5, averaging_start=0.03)))
    out = tmp_path / "bed.nc"
    command = [sys.executable, "-m", "solver", "run", str(config), "--out", str(out), "-q"]
    first = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not lock_path(out).exists() and time.monotonic() < deadline:
            assert first.poll() is None, first.stderr.read()
            time.sleep(0.02)
        start = time.monotonic()
        second = subprocess.run(command, capture_output=True, text=True, timeout=300)
        took = time.monotonic() - start
        assert first.poll() is None, "the first run ended before the second was tried"
        assert second.returncode == 4, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and f"process {first.pid}" in lines[0], second.stderr
        assert str(out) in lines[0]
        assert took < 30, f"refused only after {took:.0f} s"
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=300)
    assert first.returncode == 128 + signal.SIGTERM
    assert not lock_path(out).exists() and not out.exists()
