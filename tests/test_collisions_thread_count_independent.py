"""The DEM step gives bitwise the same result with 1 and 2 threads: every bead gathers its own
contact forces in a fixed order, so there are no races and no order-dependent sums."""

import numba
import numpy as np
import pytest

from solver.collisions import paper_pipe_walls
from solver.packing import pack_beads
from solver.particles import ParticleParameters, ParticleState, advance_particles


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_one_and_two_threads_agree_bitwise():
    params = ParticleParameters()
    walls = paper_pipe_walls(nz=24)
    x = pack_beads(3000, params.radius, walls, seed=4, solids_fraction=0.35)
    rng = np.random.default_rng(0)
    v = rng.normal(0, 3e-3, x.shape)
    force = np.tile([0.0, 0.0, -5e-5], (len(x), 1))
    results = []
    previous = numba.get_num_threads()
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            state = ParticleState(x, v)
            for _ in range(20):
                advance_particles(state, params, walls, force, None)
            results.append((state.position.copy(), state.velocity.copy(), state.angular_velocity.copy(),
                            state.contacts()))
    finally:
        numba.set_num_threads(previous)
    (x1, v1, w1, c1), (x2, v2, w2, c2) = results
    assert len(c1) > 100
    assert np.array_equal(x1, x2) and np.array_equal(v1, v2) and np.array_equal(w1, w2) and c1 == c2
