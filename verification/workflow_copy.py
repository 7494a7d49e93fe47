"""A fresh copy of the campaign's workflow, for tests and verification runs beside the checkout.

The workflow's own files and a snapshot of the solver package go into a new folder; no
results/ and no .snakemake/ state come along. With the folder first on PYTHONPATH, a run
imports (and declares as its inputs) the snapshot of solver/: an edit of the checkout meanwhile
neither changes the run nor makes its outputs stale. The numba cache (solver/__pycache__) is
copied with the sources' modification times, so compiled kernels are reused.
"""

from __future__ import annotations

import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def copy_workflow(dest: Path) -> Path:
    """Copy the workflow and the solver snapshot into ``dest`` (created; it may exist empty)."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("Snakefile", "workflow", "config", "profiles", "solver"):
        source = REPO / name
        if name == "solver":
            shutil.copytree(source, dest / name)
        elif source.is_dir():
            shutil.copytree(source, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, dest / name)
    return dest
