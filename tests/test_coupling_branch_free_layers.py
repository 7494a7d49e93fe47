"""The branch-free interior layers of the coupling's grid kernels give the node-by-node result.

``coupling.volume_mass_source`` and ``coupling.momentum_to_force`` compute the layers with both
z neighbours inside the lattice (and, for the source, above the inlet's face) in a form that
selects away closed and solid faces instead of skipping them (docs/performance.md). With
``general_only=True`` they run the face-by-face form on every node. The two must agree bit for
bit (np.array_equal, which takes -0.0 for +0.0) on a mask with solid nodes inside the columns,
on closed and periodic axes, with and without an inlet plane, over the whole lattice and over
slabs that start or end at the lattice's ends, in float32 and float64 fields.
"""

import numpy as np
import pytest

from solver import coupling

SHAPE = (9, 8, 14)


def _fields(dtype, seed):
    rng = np.random.default_rng(seed)
    # a random mask: solid nodes inside the columns next to fluid ones, and fluid nodes on the
    # lattice's faces (a closed edge's missing neighbour, a periodic seam)
    solid = rng.random(SHAPE) < 0.15
    phi = rng.uniform(0.0, 0.7, SHAPE)  # some above the 0.62 clip
    phi_previous = phi + rng.normal(0.0, 0.01, SHAPE)
    velocity = rng.normal(0.0, 0.02, (3,) + SHAPE).astype(dtype)
    density = rng.uniform(0.98, 1.02, SHAPE).astype(dtype)
    return solid, phi, phi_previous, velocity, density, rng


PERIODIC = [(False, False, False), (True, True, True), (False, True, False)]
SLABS = [(0, -1), (0, 5), (3, 9), (6, 14), (13, 14), (2, 3)]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("periodic", PERIODIC)
@pytest.mark.parametrize("inlet_plane", [-1, 1, 4])
def test_mass_source_interior_matches_face_by_face(dtype, periodic, inlet_plane):
    solid, phi, phi_previous, velocity, density, rng = _fields(dtype, 3)
    periodic = np.array(periodic)
    previous_source = rng.normal(0.0, 1e-4, SHAPE).astype(dtype)
    for k_first, k_end in SLABS:
        fast = previous_source.copy()
        general = previous_source.copy()
        coupling.volume_mass_source(phi, phi_previous, velocity, density, solid, periodic,
                                    inlet_plane, fast, k_first, k_end)
        coupling.volume_mass_source(phi, phi_previous, velocity, density, solid, periodic,
                                    inlet_plane, general, k_first, k_end, general_only=True)
        assert np.array_equal(fast, general), (k_first, k_end)
        # outside the slab nothing is touched; inside, solid nodes and k <= k_in carry 0
        end = SHAPE[2] if k_end < 0 else k_end
        outside = np.ones(SHAPE[2], bool)
        outside[k_first:end] = False
        assert np.array_equal(fast[..., outside], previous_source[..., outside])
        inside = fast[..., k_first:end]
        assert np.all(inside[solid[..., k_first:end]] == 0.0)
        above_inlet = np.arange(k_first, end) > inlet_plane
        assert np.all(inside[..., ~above_inlet] == 0.0)
        assert np.all(inside[..., above_inlet][~solid[..., k_first:end][..., above_inlet]] != 0.0)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("periodic", PERIODIC)
@pytest.mark.parametrize("share", [0.0, 1.0 / 12.0])
def test_momentum_to_force_interior_matches_node_by_node(dtype, periodic, share):
    solid, phi, _, _, _, rng = _fields(dtype, 5)
    periodic = np.array(periodic)
    momentum = np.where(solid, 0.0, rng.normal(0.0, 1e-5, (3,) + SHAPE))
    for k_first, k_end in SLABS:
        fast = np.full((3,) + SHAPE, 7.0, dtype=dtype)
        general = fast.copy()
        coupling.momentum_to_force(momentum, phi, solid, periodic, share, fast, k_first, k_end)
        coupling.momentum_to_force(momentum, phi, solid, periodic, share, general, k_first,
                                   k_end, general_only=True)
        assert np.array_equal(fast, general), (k_first, k_end)
        end = SHAPE[2] if k_end < 0 else k_end
        assert np.all(fast[..., :k_first] == 7.0) and np.all(fast[..., end:] == 7.0)
        inside = fast[..., k_first:end]
        assert np.all(inside[:, solid[..., k_first:end]] == 0.0)
