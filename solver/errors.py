"""The errors a run reports to its user, each one line: a leaf module that imports nothing.

The command line maps each to an exit status (solver/cli.py): ConfigError and DamagedFileError
are refused input (2), OutputLocked is another run's output (4), OutputWriteError is a write
that failed (5). None is raised after a result was lost: see docs/robustness.md.
"""


class ConfigError(ValueError):
    """An invalid configuration. The message is one line: ``key = value: limit``."""


class DamagedFileError(ValueError):
    """A checkpoint or result file that is truncated, corrupted or of another format.

    The message names the file, the cause and what to do (``--restart``, or rerun the job)."""


class OutputLocked(RuntimeError):
    """Another live process is writing the same ``--out``; the message names its process id."""


class OutputWriteError(OSError):
    """A result or checkpoint could not be written (a full disk, a read-only folder, ...).

    Raised only after the temporary file was removed: the previous file under the same name,
    if any, is intact."""
