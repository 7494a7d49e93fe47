"""The software prefetch (solver.prefetch) is a hint only: a numba loop that prefetches reads
the same values, and the fluid step with and without it gives the same populations, velocity,
density and eddy viscosity bit for bit (a forced, inlet-driven stepped pipe in float32 and
float64, with a periodic variant whose wrapped sources the prefetch does not follow)."""

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from solver.boundaries import InletForcing, Outlet, stepped_pipe
from solver.fluid import FluidSolver
from solver.prefetch import prefetch_read


@njit(cache=True)
def _sum_with_prefetch(a):
    s = 0.0
    for i in range(a.shape[0]):
        if i + 1 < a.shape[0]:
            for k in range(0, a.shape[1], 8):
                prefetch_read(a, (i + 1, k))
        for k in range(a.shape[1]):
            s += a[i, k]
    return s


@njit
def _prefetch_scalar(a):
    prefetch_read(a, 0)


def test_prefetching_loop_reads_the_same_values():
    for a in (np.random.default_rng(1).random((37, 29)),
              np.random.default_rng(2).random((5, 130)).astype(np.float32)):
        expected = 0.0
        for row in a:
            for v in row:
                expected += float(v)
        assert _sum_with_prefetch(a) == expected


def test_prefetch_rejects_an_index_that_is_not_a_tuple():
    with pytest.raises(TypingError):
        _prefetch_scalar(np.zeros(4))


def _fluid(dtype, periodic):
    geometry = stepped_pipe(12.0, nz=24)
    rng = np.random.default_rng(7)
    if periodic:
        fluid = FluidSolver(geometry.solid_mask, 0.01, periodic=(True, True, True), dtype=dtype,
                            threads=1)
    else:
        profile = 0.01 * (~geometry.solid_mask[:, :, 0])
        fluid = FluidSolver(geometry.solid_mask, 0.01, inlet=InletForcing(profile), outlet=Outlet(),
                            dtype=dtype, threads=1)
    fluid.force[...] = rng.normal(0.0, 1e-5, fluid.force.shape) * (~geometry.solid_mask)
    fluid.mass_source[...] = rng.normal(0.0, 1e-6, fluid.mass_source.shape) * (~geometry.solid_mask)
    return fluid


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("periodic", [False, True])
def test_fluid_step_is_bitwise_the_same_with_and_without_prefetch(dtype, periodic):
    results = []
    for prefetch in (False, True):
        fluid = _fluid(dtype, periodic)
        fluid.prefetch = prefetch
        fluid.step(12)
        results.append((fluid.populations.copy(), fluid.velocity.copy(), fluid.density.copy(),
                        fluid.eddy_viscosity.copy()))
    for without, with_prefetch in zip(*results):
        assert np.array_equal(without, with_prefetch)
    # the run is not trivial: the forcing moved the fluid
    assert np.abs(results[1][1]).max() > 1e-6
