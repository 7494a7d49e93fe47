"""Atomic file writes: a temporary name in the target's folder, fsync, rename, fsync the folder.

A writer killed at any moment leaves either the previous file or the new one under the target's
name, never a partial file; a write that fails (a full disk) removes its temporary file and
raises :class:`solver.errors.OutputWriteError` naming the target and the cause. Temporary files
left by a killed writer carry its process id and are removed by the next writer of the same
target once that process is gone.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import re
import shutil
from pathlib import Path

from .errors import OutputWriteError

logger = logging.getLogger(__name__)


def temporary_path(path: Path, pid: int | None = None) -> Path:
    """The temporary name a writer of ``path`` uses: hidden, in the same folder, with its pid."""
    return path.with_name(f".{path.name}.tmp-{os.getpid() if pid is None else pid}")


def process_alive(pid: int) -> bool:
    """Whether a process with this id exists on this machine (signal 0 probes it)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporary files of ``path`` whose writer process no longer runs."""
    pattern = re.compile(rf"^\.{re.escape(path.name)}\.tmp-(\d+)$")
    removed = []
    if not path.parent.is_dir():
        return removed
    for entry in path.parent.iterdir():
        match = pattern.match(entry.name)
        if match and int(match.group(1)) != os.getpid() and not process_alive(int(match.group(1))):
            with contextlib.suppress(FileNotFoundError):
                entry.unlink()
                removed.append(entry)
    return removed


def describe_failure(exc: BaseException, folder: Path) -> str:
    """The cause of a failed write in words, and the free space of the folder's file system
    when it is nearly full: the netCDF library reports a full disk as a bare 'HDF error' or,
    when it cannot create the file, as 'Permission denied'."""
    if isinstance(exc, OSError) and exc.errno:
        cause = os.strerror(exc.errno)
        if exc.errno == errno.ENOSPC:
            return cause
    else:
        cause = f"{type(exc).__name__}: {exc}"
    with contextlib.suppress(OSError):
        free = shutil.disk_usage(folder).free
        if free < 1 << 20:
            cause += f" (its file system has {free} bytes free)"
    return cause


def _fsync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, what: str = "file"):
    """Yield a temporary path to write ``path``'s content to; on success it replaces ``path``.

    Any exception inside the block or while committing removes the temporary file; an
    OSError or a library's write error becomes OutputWriteError("cannot write <what> <path>:
    <cause>"). ``what`` names the kind of file in that message."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputWriteError(f"cannot write {what} {path}: {describe_failure(exc, path.parent)}")
    remove_stale_temporaries(path)
    tmp = temporary_path(path)
    try:
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:  # netCDF4 raises RuntimeError for HDF write errors
        if isinstance(exc, OutputWriteError):
            raise
        raise OutputWriteError(
            f"cannot write {what} {path}: {describe_failure(exc, path.parent)}") from exc
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    try:  # the new file is in place: a folder that cannot be synced is worth a warning only
        _fsync_folder(path.parent)
    except OSError as exc:
        logger.warning("%s is written, but its folder could not be synced (%s)", path,
                       os.strerror(exc.errno))
