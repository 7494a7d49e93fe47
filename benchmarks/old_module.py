"""A module of another commit loaded beside this checkout's, for the A/B benchmarks."""

from __future__ import annotations

import importlib.util
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def load_old_module(rev, module, name, folder):
    """``solver/<module>.py`` of commit ``rev`` as the module ``solver.<name>``, written to
    ``folder`` (its relative imports resolve to this checkout's package; its numba cache stays
    in ``folder``)."""
    source = subprocess.run(["git", "show", f"{rev}:solver/{module}.py"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout
    path = pathlib.Path(folder) / f"{name}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(f"solver.{name}", path)
    loaded = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = loaded
    spec.loader.exec_module(loaded)
    return loaded
