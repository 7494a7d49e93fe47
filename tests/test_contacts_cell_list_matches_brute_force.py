"""The cell-list neighbour search finds exactly the pairs a brute-force O(N^2) search finds
(reference lives only here), both in ``neighbour_pairs`` and in the contacts the force kernel
records in the history slots; walls are detected where the geometry says."""

import numpy as np
import pytest

from solver.contacts import (WALL_CEILING, WALL_CYLINDER, WALL_FLOOR, PipeWalls,
                               build_neighbour_list, neighbour_pairs, reverse_neighbour_list)
from solver.particles import ParticleParameters, ParticleState, advance_particles


def brute_force_pairs(position, cutoff):
    d = np.linalg.norm(position[:, None, :] - position[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(d < cutoff, k=1))
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("cutoff", [0.516, 1.0, 1.7])
def test_neighbour_pairs_equal_brute_force(seed, cutoff):
    rng = np.random.default_rng(seed)
    n = 800
    # anisotropic box, some points on cell boundaries, some duplicated coordinates
    position = rng.uniform([0, 0, 0], [5.0, 3.0, 9.0], (n, 3))
    position[:20] = np.round(position[:20] / cutoff) * cutoff
    pairs = neighbour_pairs(position, cutoff)
    found = set(map(tuple, pairs.tolist()))
    assert len(found) == len(pairs)  # no duplicates
    reference = brute_force_pairs(position, cutoff)
    assert len(reference) > 100
    assert found == reference


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("cutoff", [0.516, 1.0, 1.7])
def test_verlet_list_equals_brute_force_with_and_without_slot_overflow(seed, cutoff):
    # at cutoff 1.7 a bead has ~120 partners: more than the one-sweep capacity, so the exact
    # second sweep runs; capacity 1 forces it at every cutoff. Same list either way.
    rng = np.random.default_rng(seed)
    position = rng.uniform([0, 0, 0], [5.0, 3.0, 9.0], (800, 3))
    reference = brute_force_pairs(position, cutoff)
    lists = [build_neighbour_list(position, cutoff, capacity) for capacity in (32, 1)]
    for offsets, neighbours in lists:
        found = [(i, int(j)) for i in range(len(position))
                 for j in neighbours[offsets[i]:offsets[i + 1]]]
        # a half list: each pair once, in the row of its lower index
        assert len(found) == len(set(found)) == len(reference)
        assert set(found) == reference
    assert np.array_equal(lists[0][0], lists[1][0]) and np.array_equal(lists[0][1], lists[1][1])


@pytest.mark.parametrize("seed", [0, 1])
def test_reverse_list_gives_every_bead_the_entries_where_it_is_the_partner(seed):
    rng = np.random.default_rng(seed)
    n = 600
    offsets, neighbours = build_neighbour_list(rng.uniform(0, 4.0, (n, 3)), 1.0)
    reverse_offsets, reverse_entries = reverse_neighbour_list(offsets, neighbours)
    assert len(neighbours) > 1000
    expected = [[] for _ in range(n)]
    for s, j in enumerate(neighbours):
        expected[j].append(s)  # in increasing s: the fixed summation order
    for j in range(n):
        assert reverse_entries[reverse_offsets[j]:reverse_offsets[j + 1]].tolist() == expected[j]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_force_kernel_contacts_equal_brute_force(seed):
    rng = np.random.default_rng(seed)
    params = ParticleParameters(mass_model="dry", gravity=False)
    r = params.radius
    walls = PipeWalls(2.0, 2.0, 1.8, 0.0, 3.0)
    n = 300
    # beads in and slightly across the cylinder, floor and ceiling
    rho = np.sqrt(rng.uniform(0, 1, n)) * (walls.radius + 0.1)
    theta = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(-0.1, 3.1, n)
    position = np.c_[2.0 + rho * np.cos(theta), 2.0 + rho * np.sin(theta), z]
    state = ParticleState(position)
    advance_particles(state, params, walls, None, n_sub=params.dem_substeps)
    # compare with the positions at which the last contact evaluation happened (zero velocity,
    # so positions moved only by the contact forces of this step; re-evaluate brute force there)
    found = state.contacts()
    x = state.position
    reference = set()
    reference = brute_force_pairs(x, 2 * r)  # each pair once, (lower, higher)
    radial = np.hypot(x[:, 0] - walls.axis_x, x[:, 1] - walls.axis_y)
    for i in np.nonzero(r - (walls.radius - radial) > 0)[0]:
        reference.add((int(i), WALL_CYLINDER))
    for i in np.nonzero(r - (x[:, 2] - walls.z_floor) > 0)[0]:
        reference.add((int(i), WALL_FLOOR))
    for i in np.nonzero(r - (walls.z_ceiling - x[:, 2]) > 0)[0]:
        reference.add((int(i), WALL_CEILING))
    assert len(reference) > 100
    assert found == reference


def test_contact_forces_obey_newtons_third_law():
    # dense overlapping cloud, walls out of reach: the contact forces sum to zero to round-off
    rng = np.random.default_rng(11)
    params = ParticleParameters(gravity=False)
    n = 500
    state = ParticleState(rng.uniform(0, 4.0, (n, 3)), velocity=rng.normal(0, 1e-3, (n, 3)),
                          angular_velocity=rng.normal(0, 1e-3, (n, 3)))
    walls = PipeWalls(0.0, 0.0, 1e9, -1e9, 1e9)
    p0 = state.velocity.sum(0).copy()
    advance_particles(state, params, walls, None)
    f = state.contact_force
    assert np.abs(f).max() > 1e-4
    assert np.all(np.abs(f.sum(0)) < 1e-14 * np.abs(f).sum(0))
    # and total linear momentum is unchanged by the step
    assert np.allclose(state.velocity.sum(0), p0, rtol=0, atol=1e-15)


def test_contacts_stay_exact_while_beads_move_and_the_list_is_reused():
    # the Verlet list is rebuilt only after a bead has moved skin/2; in between, every contact
    # must still be found: compare with brute force after every fluid step of a moving cloud
    rng = np.random.default_rng(5)
    params = ParticleParameters(mass_model="dry", gravity=False, neighbour_skin=0.1)
    r = params.radius
    walls = PipeWalls(0.0, 0.0, 1e9, -1e9, 1e9)
    n = 400
    state = ParticleState(rng.uniform(0, 4.5, (n, 3)), velocity=rng.normal(0, 8e-3, (n, 3)))
    checked = 0
    for _ in range(30):
        advance_particles(state, params, walls, None)
        reference = brute_force_pairs(state.position, 2 * r)
        assert state.contacts() == reference
        checked += len(reference)
    # the list was reused between builds (fewer builds than steps) and rebuilt several times
    assert 3 <= state.neighbour_builds < 30 * params.dem_substeps
    assert checked > 1000
