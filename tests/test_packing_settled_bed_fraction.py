"""A bed settled under gravity without fluid stays inside the walls and reaches a random packing
fraction between 0.55 and 0.64 (issue 3), measured in its bulk (away from walls, floor and top)."""

import numpy as np
from scipy.spatial import cKDTree

from solver.contacts import PipeWalls
from solver.packing import pack_beads, settle_beads
from solver.particles import ParticleParameters


def bulk_solids_fraction(x, r, walls, margin_wall, z_low, z_high, samples=200_000, seed=0):
    """Monte Carlo volume fraction of the union of the beads inside a coaxial cylinder."""
    rng = np.random.default_rng(seed)
    rho = (walls.radius - margin_wall) * np.sqrt(rng.random(samples))
    theta = 2 * np.pi * rng.random(samples)
    pts = np.c_[walls.axis_x + rho * np.cos(theta), walls.axis_y + rho * np.sin(theta),
                z_low + (z_high - z_low) * rng.random(samples)]
    d, _ = cKDTree(x).query(pts)
    return float(np.mean(d < r))


def test_settled_dry_bed_fraction_and_containment():
    params = ParticleParameters()
    r = params.radius
    walls = PipeWalls(0.0, 0.0, 3.0, 0.0, 20.0)
    x0 = pack_beads(1000, r, walls, seed=3, solids_fraction=0.35)
    state = settle_beads(x0, params, walls, n_steps=2500, quiescent_fluid_drag=False)
    x = state.position
    # no bead centre outside the walls, and no wall overlap beyond 20 % of r under the static load
    radial = np.hypot(x[:, 0] - walls.axis_x, x[:, 1] - walls.axis_y)
    assert radial.max() + r < walls.radius + 0.2 * r
    assert x[:, 2].min() - r > walls.z_floor - 0.2 * r
    top = np.percentile(x[:, 2], 95)
    assert top < 0.6 * x0[:, 2].max()  # it has actually settled down
    phi = bulk_solids_fraction(x, r, walls, margin_wall=2 * r, z_low=walls.z_floor + 2 * r, z_high=top - 2 * r)
    assert 0.55 <= phi <= 0.64


def test_bed_settled_in_quiescent_liquid_rests_on_the_floor():
    # default settling: buoyant weight + drag of liquid at rest (forces.py closures, u = 0)
    params = ParticleParameters()
    r = params.radius
    walls = PipeWalls(0.0, 0.0, 2.5, 0.0, 20.0)
    x0 = pack_beads(600, r, walls, seed=9, solids_fraction=0.3)
    state = settle_beads(x0, params, walls, n_steps=1500)
    x = state.position
    radial = np.hypot(x[:, 0] - walls.axis_x, x[:, 1] - walls.axis_y)
    assert radial.max() + r < walls.radius + 0.2 * r
    assert x[:, 2].min() - r > walls.z_floor - 0.2 * r
    top = np.percentile(x[:, 2], 95)
    assert top < 0.6 * x0[:, 2].max()
    phi = bulk_solids_fraction(x, r, walls, margin_wall=2 * r, z_low=walls.z_floor + 2 * r, z_high=top - 2 * r)
    assert 0.55 <= phi <= 0.64
    assert not np.any(state.velocity) and state.contact_forces_current is False
