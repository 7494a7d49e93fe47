"""The DEM step gives bitwise the same result with 1 and 2 threads, and the contact kernel with
any number of chunks: every bead's contact force is summed in one fixed order (a partner in
another thread's chunk is recorded and re-summed), so there are no races and no
order-dependent sums."""

import numba
import numpy as np
import pytest

from solver.contacts import paper_pipe_walls
from solver.packing import pack_beads
from solver.particles import ParticleParameters, ParticleState, _evaluate_contacts, advance_particles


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


def test_any_number_of_chunks_gives_the_one_chunk_forces_bitwise():
    """The kernel splits the beads into as many chunks as chunk_diagnostics has rows (one per
    thread); a partner in another chunk is recorded and re-summed. With 2 to 7 chunks on
    however many threads, forces, torques and the contact history must be those of one chunk,
    bit for bit, over sub-steps in which contacts open and close."""
    params = ParticleParameters()
    walls = paper_pipe_walls(nz=24)
    x = pack_beads(3000, params.radius, walls, seed=5, solids_fraction=0.38)
    rng = np.random.default_rng(1)
    v = rng.normal(0, 2e-2, x.shape)
    w = rng.normal(0, 2e-2, x.shape)
    runs = []
    for chunks in (1, 2, 3, 7):
        state = ParticleState(x, v, w)
        history = []
        for _ in range(8):
            _evaluate_contacts(state, params, walls, 0.1, np.zeros((chunks, 3)))
            history.append((state.contact_force.copy(), state.contact_torque.copy(),
                            {(i, p): tuple(s) for i in range(state.n)
                             for p, s in zip(*state.contact_history(i))}))
            state.position += 0.1 * state.velocity
        runs.append(history)
    one = runs[0]
    assert sum(len(h[2]) for h in one) > 1000  # many contacts, opening and closing
    for other in runs[1:]:
        for (f1, t1, h1), (f2, t2, h2) in zip(one, other):
            assert np.array_equal(f1, f2) and np.array_equal(t1, t2) and h1 == h2
