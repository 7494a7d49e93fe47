"""Initial packing: the paper's 45 000 beads fit the 26.2-node pipe without overlap, inside the
walls, reproducibly from a seed; impossible requests are refused."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from solver.contacts import PipeWalls, paper_pipe_walls
from solver.packing import RANDOM_CLOSE_PACKING, pack_beads, pipe_capacity

R_P = 0.258


def test_paper_bed_is_placeable():
    walls = paper_pipe_walls(nz=128)
    x = pack_beads(45000, R_P, walls, seed=1, solids_fraction=0.3)
    assert x.shape == (45000, 3)
    d, _ = cKDTree(x).query(x, k=2)
    assert d[:, 1].min() >= 2 * R_P  # no two beads overlap
    radial = np.hypot(x[:, 0] - walls.axis_x, x[:, 1] - walls.axis_y)
    assert radial.max() <= walls.radius - R_P
    assert x[:, 2].min() >= walls.z_floor + R_P
    # solid volume = 6.0 lattice units of pipe height (docs/model.md §9); at phi = 0.3 ~ 20 cells
    solid_height = 45000 * 4 / 3 * math.pi * R_P**3 / (math.pi * walls.radius**2)
    assert solid_height == pytest.approx(6.0, abs=0.05)
    top = x[:, 2].max() - walls.z_floor
    assert solid_height / 0.3 - 1 < top < solid_height / 0.3 + 2
    # layers are filled close to the target fraction, in the bulk of the column
    inside = (x[:, 2] > 4) & (x[:, 2] < 18)
    phi = inside.sum() * 4 / 3 * math.pi * R_P**3 / (math.pi * walls.radius**2 * 14)
    assert phi == pytest.approx(0.3, abs=0.02)


def test_same_seed_same_beads_other_seed_other_beads():
    walls = paper_pipe_walls(nz=64)
    a = pack_beads(3000, R_P, walls, seed=7)
    b = pack_beads(3000, R_P, walls, seed=7)
    c = pack_beads(3000, R_P, walls, seed=8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_more_beads_than_random_close_packing_are_refused():
    walls = paper_pipe_walls(nz=16)
    capacity = pipe_capacity(R_P, walls)
    volume = math.pi * walls.radius**2 * (walls.z_ceiling - walls.z_floor)
    assert capacity == int(RANDOM_CLOSE_PACKING * volume / (4 / 3 * math.pi * R_P**3))
    with pytest.raises(ValueError) as err:
        pack_beads(capacity + 1, R_P, walls)
    assert f"n = {capacity + 1}" in str(err.value) and str(capacity) in str(err.value)
    # below random close packing but above what layered RSA at phi = 0.3 can stack: refused too
    with pytest.raises(ValueError, match="do not fit below the ceiling"):
        pack_beads(capacity // 2, R_P, walls, solids_fraction=0.3)


def test_bad_arguments_are_refused():
    walls = PipeWalls(0.0, 0.0, 3.0, 0.0, 10.0)
    with pytest.raises(ValueError, match="solids_fraction"):
        pack_beads(10, R_P, walls, solids_fraction=0.5)
    with pytest.raises(ValueError, match="radius"):
        pack_beads(10, 0.0, walls)
    with pytest.raises(ValueError, match="n must be"):
        pack_beads(-1, R_P, walls)
