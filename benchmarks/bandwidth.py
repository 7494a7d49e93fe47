"""STREAM-style triad a = b + s c in Numba, the memory-bandwidth yardstick of the rooflines.

Bytes are counted as STREAM does: 3 x 8 bytes per element (two reads, one write; the
write-allocate read of ``a`` is not counted), so a kernel's roofline must count its traffic the
same way (benchmarks/lbm.py does). Arrays are 4 x 2^23 doubles (3 x 64 MiB), far beyond the
8 MiB L3 of this machine.

Usage: python benchmarks/bandwidth.py [--threads N] [--repeats R]
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True, fastmath=True)
def triad(a, b, c, scalar):
    for i in prange(a.shape[0]):
        a[i] = b[i] + scalar * c[i]


def measure_triad_bandwidth(n=1 << 25, repeats=15, threads=None):
    """Median sustained triad bandwidth in bytes/s (after a warm-up), with ``threads`` threads."""
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(int(threads))
    try:
        a = np.zeros(n)
        b = np.ones(n)
        c = np.full(n, 2.0)
        triad(a, b, c, 3.0)  # compile + first touch
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            triad(a, b, c, 3.0)
            times.append(time.perf_counter() - t0)
        if not np.all(a == 7.0):
            raise RuntimeError("triad produced a wrong result")
        return 3 * 8 * n / float(np.median(times))
    finally:
        numba.set_num_threads(previous)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args(argv)
    for t in sorted({1, args.threads}):
        bw = measure_triad_bandwidth(repeats=args.repeats, threads=t)
        print(f"triad bandwidth, {t} thread(s): {bw / 1e9:.2f} GB/s")


if __name__ == "__main__":
    main()
