"""Relabelling the beads (kept in the lattice's memory order for speed) changes no physics:
the per-bead state and its contact history move with the bead, and ``particle_id`` keeps
each bead's identity. Checked against the same run left in its original order."""

import copy

import numpy as np
import pytest

from conftest import tiny_bed_config
from solver.contacts import paper_pipe_walls
from solver.config import load_config
from solver.coupling import cell_order
from solver.packing import pack_beads
from solver.particles import ParticleParameters, ParticleState, advance_particles
from solver.simulation import FluidizedBed


def _agitated_bed():
    params = ParticleParameters()
    walls = paper_pipe_walls(nz=24)
    x = pack_beads(2000, params.radius, walls, seed=4, solids_fraction=0.35)
    v = np.random.default_rng(0).normal(0, 3e-3, x.shape)
    force = np.tile([0.0, 0.0, -5e-5], (len(x), 1))
    state = ParticleState(x, v)
    for _ in range(10):  # contacts with tangential springs in their history
        advance_particles(state, params, walls, force, None)
    return state, params, walls, force


def test_relabelled_dem_bed_follows_the_same_trajectories():
    state, params, walls, force = _agitated_bed()
    assert len(state.contacts()) > 100
    relabelled = copy.deepcopy(state)
    order = np.random.default_rng(1).permutation(state.n)
    relabelled.reorder(order)
    ids = relabelled.particle_id
    assert np.array_equal(ids, order)
    # the history moved with the beads: the same springs between the same pairs, each pair
    # in the row of its new lower index (the spring seen from that side: negated if the
    # relabelling swapped the pair's order)
    original = _springs_by_original_ids(state, np.arange(state.n))
    moved = _springs_by_original_ids(relabelled, ids)
    assert all(q < 0 or q > i for i, q in relabelled.contacts())
    assert moved.keys() == original.keys()
    assert all(np.array_equal(moved[k], original[k]) for k in original)
    for _ in range(20):
        advance_particles(state, params, walls, force, None)
        advance_particles(relabelled, params, walls, force[order], None)
    # only the summation order of a bead's contacts differs (the Verlet list is rebuilt):
    # round-off, 1e-10 of a radius after 20 steps x 10 sub-steps
    assert np.abs(relabelled.position - state.position[ids]).max() < 1e-10 * params.radius
    assert np.abs(relabelled.velocity - state.velocity[ids]).max() < 1e-12
    assert np.abs(relabelled.angular_velocity - state.angular_velocity[ids]).max() < 1e-12
    assert set(_springs_by_original_ids(relabelled, ids)) == state.contacts()


def _springs_by_original_ids(state, ids):
    """{(id, partner id or wall): spring seen from the lower id} of a state's history."""
    springs = {}
    for i in range(state.n):
        for q, xi in zip(*state.contact_history(i)):
            a, b = int(ids[i]), int(q)
            if b >= 0:
                b = int(ids[b])
                if b < a:
                    a, b, xi = b, a, -xi
            springs[(a, b)] = xi
    return springs


def test_reorder_rejects_an_order_that_is_not_a_permutation():
    state = ParticleState(np.zeros((4, 3)) + np.arange(4)[:, None])
    with pytest.raises(ValueError, match="permutation"):
        state.reorder([0, 1, 1, 2])
    with pytest.raises(ValueError, match="permutation"):
        state.reorder([0, 1, 2])


def test_cell_order_sorts_by_the_flat_node_index():
    rng = np.random.default_rng(2)
    shape = (6, 5, 9)
    x = rng.uniform(0, 1, (500, 3)) * (np.array(shape) - 1)
    order = cell_order(x, shape)
    c = np.floor(x[order]).astype(int)
    flat = (c[:, 0] * shape[1] + c[:, 1]) * shape[2] + c[:, 2]
    assert np.all(np.diff(flat) >= 0)
    assert np.array_equal(np.sort(order), np.arange(500))


def test_coupled_bed_is_the_same_sorted_every_step_or_never():
    beds = []
    for interval in (0, 1):
        cfg = tiny_bed_config()
        cfg["numerics"] = {"particle_sort_interval": interval}
        beds.append(FluidizedBed(load_config(cfg).lattice()))
    never, always = beds
    assert np.array_equal(never.particles.particle_id, np.arange(never.particles.n))
    assert not np.array_equal(always.particles.particle_id, np.arange(never.particles.n))
    for _ in range(60):
        never.step()
        always.step()
    ids = always.particles.particle_id
    # the deposit sums the beads in another order: round-off only
    assert np.abs(always.particles.position - never.particles.position[ids]).max() < 1e-11
    assert np.abs(always.particles.velocity - never.particles.velocity[ids]).max() < 1e-13
    assert np.abs(always.coupling.phi - never.coupling.phi).max() < 1e-12
    assert np.abs(always.fluid.velocity - never.fluid.velocity).max() < 1e-13
    assert always.bed_height() == pytest.approx(never.bed_height(), abs=1e-9)
