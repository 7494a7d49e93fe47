"""One writer per result: an advisory lock file beside ``--out``, held for the whole run.

The lock is ``flock`` on ``.<out>.lock`` in the output's folder, so the kernel releases it on
any exit, SIGKILL and a machine crash included; the file holds the holder's process id and host
for the refusal message. A lock file whose lock nobody holds is stale (its writer died) and is
taken over. ``flock`` is local to one machine: on a cluster's shared file system two jobs on two
nodes are kept apart by Snakemake's own lock, not this one (docs/robustness.md).
"""

from __future__ import annotations

import contextlib
import fcntl
import logging
import os
import socket
from pathlib import Path

from .errors import OutputLocked, OutputWriteError

logger = logging.getLogger(__name__)


def lock_path(out: Path) -> Path:
    """The lock file of a result path."""
    return out.with_name(f".{out.name}.lock")


class OutputLock:
    """Context manager: hold the lock of ``out`` or raise :class:`OutputLocked` at once."""

    def __init__(self, out: str | os.PathLike):
        self.out = Path(out)
        self.path = lock_path(self.out)
        self._fd = None

    def __enter__(self):
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = self._lock_the_current_file()
        except OSError as exc:
            raise OutputWriteError(f"cannot write the lock file {self.path} of --out "
                                   f"{self.out}: {os.strerror(exc.errno)}") from None
        if fd is None:
            return self
        try:
            previous = _read_holder(fd)
            if previous != "no process":
                logger.warning("took over the stale lock %s of %s, which no longer holds it",
                               self.path, previous)
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()} {socket.gethostname()}\n".encode(), 0)  # at offset 0
        except OSError as exc:  # the holder's id is for messages only: keep the lock
            logger.warning("could not record this process in the lock file %s (%s)", self.path,
                           os.strerror(exc.errno))
        self._fd = fd
        return self

    def _lock_the_current_file(self):
        """The descriptor of the lock file at the path, flocked; None where the file system
        has no locks. Raises OutputLocked if a live process holds it."""
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise OutputLocked(
                    f"--out {self.out} is being written by another fluidbed run ({holder}, lock "
                    f"file {self.path}); wait for it to end or stop it") from None
            except OSError as exc:  # a file system without locks (some cluster mounts)
                os.close(fd)
                logger.warning("cannot lock %s (%s): running without protection against a "
                               "second writer of %s", self.path, os.strerror(exc.errno), self.out)
                return None
            # the holder we waited on may have removed the file before we locked it: lock the
            # file that is at the path now
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                return fd
            os.close(fd)

    def __exit__(self, *exc):
        if self._fd is None:  # ran unlocked
            return False
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()  # while still holding it: a waiting writer re-checks the inode
        os.close(self._fd)
        self._fd = None
        return False


def _read_holder(fd: int) -> str:
    os.lseek(fd, 0, os.SEEK_SET)
    text = os.read(fd, 256).replace(b"\0", b"").decode(errors="replace").split()
    if not text:
        return "no process"
    host = f" on {text[1]}" if len(text) > 1 else ""
    return f"process {text[0]}{host}"
