"""Result files: xarray/netCDF with SI values, CF-style attributes and provenance.

Every variable carries ``units`` and ``long_name``; lattice-unit arrays are converted here (and
only here, on the way out). Files are written atomically: a temporary name in the same folder,
fsync, then rename, so a killed run never leaves a file under the output's name.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__


def git_commit(start: Path | None = None) -> str:
    """The commit of the solver's source tree ("+dirty" if modified), or "unknown" outside git."""
    where = Path(start or Path(__file__).resolve().parent)
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", str(where)], cwd=where,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config_dict: dict, command_line: list[str] | None = None) -> dict:
    """Global attributes that record how a file was made (and everything needed to rerun it)."""
    import numba

    return {
        "title": "fluidbed: LES lattice-Boltzmann + soft-sphere DEM fluidized bed",
        "Conventions": "CF-1.10",
        "references": ("Kroll-Rabotin et al., LES of a solid-liquid fluidized bed using the "
                       "lattice-Boltzmann method and a soft-sphere collision model"),
        "solver_version": __version__,
        "git_commit": git_commit(),
        "config_json": json.dumps(config_dict, sort_keys=True),
        "numba_version": numba.__version__,
        "numpy_version": np.__version__,
        "xarray_version": xr.__version__,
        "python_version": sys.version.split()[0],
        "date_created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "command_line": " ".join(command_line if command_line is not None else sys.argv),
    }


def attach(ds: xr.Dataset, name: str, dims, values, units: str, long_name: str, **extra):
    """Add one variable with its CF attributes (keeps the writer code one line a variable)."""
    ds[name] = xr.DataArray(np.asarray(values), dims=dims,
                            attrs={"units": units, "long_name": long_name, **extra})


def _attribute_safe(value):
    # netCDF attributes must be str / number / array: booleans become ints, others JSON
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (str, int, float, np.number, np.ndarray)):
        return value
    return json.dumps(value)


def write_dataset_atomic(ds: xr.Dataset, path: str | os.PathLike, complevel: int = 4) -> Path:
    """Write ``ds`` to ``path`` via a temporary file in the same folder, fsync and rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    ds = ds.copy()
    ds.attrs = {k: _attribute_safe(v) for k, v in ds.attrs.items()}
    encoding = {}
    for name, var in ds.data_vars.items():
        var.attrs = {k: _attribute_safe(v) for k, v in var.attrs.items()}
        if var.dtype.kind in "fiu" and var.ndim > 0:
            encoding[name] = {"zlib": True, "complevel": complevel}
    try:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=encoding)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
