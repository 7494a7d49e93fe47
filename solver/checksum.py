"""Content checksums of checkpoints and result files: SHA-256 over named arrays.

The digest covers each array's name, dtype, shape and bytes in name order, so it is the same
for the same content however the container (npz, netCDF) lays it out. A flipped byte or a cut
file then shows as a mismatch (or as a container that cannot be read at all).
"""

from __future__ import annotations

import hashlib
from typing import Iterable, Tuple

import numpy as np


def sha256_of_arrays(items: Iterable[Tuple[str, object]]) -> str:
    """Hex SHA-256 of (name, value) pairs; values are arrays, strings or numbers."""
    digest = hashlib.sha256()
    for name, value in sorted(items, key=lambda item: item[0]):
        array = np.asarray(value)
        if array.dtype.kind == "O":  # netCDF string variables read back as object arrays
            array = np.asarray([str(v) for v in array.ravel()], dtype=str).reshape(array.shape)
        array = np.ascontiguousarray(array)
        digest.update(name.encode())
        digest.update(array.dtype.str.encode())
        digest.update(repr(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()
