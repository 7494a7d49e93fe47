"""The fluid kernel works through each column in z blocks of ``fluid.BLOCK`` nodes, and the
outlet closure reads layer nz-2 from the last block's scratch (or, for a last block of one
node, gathers it from the block before). Where the blocks fall must not change any value:
from a state that depends only on the distance to the outlet, one step gives bitwise the
same top layers in pipes whose last block holds 1, 2, 3 or all nodes of the column."""

import numpy as np
import pytest

from solver.boundaries import pipe_fluid
from solver.fluid import BLOCK

NU = 9.985e-6
U = 5.902e-3
TOP = 4  # layers compared, counted from the outlet; one step reaches at most 1 from the inlet


def top_layers_after_one_step(nz, dtype):
    fluid, _ = pipe_fluid(NU, U, nz=nz, ramp_steps=0, dtype=dtype)
    q, nx, ny, _ = fluid.populations.shape
    rng = np.random.default_rng(1)
    # a pattern over (q, x, y, distance to the outlet), the same for every nz
    pattern = rng.normal(0.0, 1e-4, (q, nx, ny, 2 * BLOCK + 8))
    distance = nz - 1 - np.arange(nz)
    fluid.set_populations(fluid.populations.astype(np.float64) + pattern[..., distance])
    fluid.step(1)
    return (fluid.population_deviation[..., -TOP:].copy(), fluid.velocity[..., -TOP:].copy(),
            fluid.density[..., -TOP:].copy())


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_top_layers_do_not_depend_on_where_the_blocks_fall(dtype):
    reference = top_layers_after_one_step(64, dtype)  # one block
    for nz in (BLOCK + 1, BLOCK + 2, BLOCK + 3):  # last blocks of 1, 2 and 3 nodes
        result = top_layers_after_one_step(nz, dtype)
        for name, a, b in zip(("populations", "velocity", "density"), reference, result):
            assert np.array_equal(a, b), (nz, name, float(np.abs(a - b).max()))
