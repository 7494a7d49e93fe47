"""Initial bead packing in the pipe: random sequential placement in layers, optional settling.

``pack_beads`` places N non-overlapping beads reproducibly from a seed: random sequential
addition (RSA) in horizontal layers from the floor upward, each layer filled to a target solids
fraction (or until it jams), checked against all beads already placed through a cell grid. RSA
in 3-D jams near phi = 0.38, so targets up to ~0.35 are reached; the paper's 45 000 beads at
phi = 0.3 fill the 26.2-node pipe up to z ~ 22 (their solid volume is 6.0 lattice units of pipe
height, docs/model.md §9).

``settle_beads`` then lets the beads fall onto the floor under their buoyant weight, with the
DEM of contacts.py and, by default, the drag of quiescent liquid (forces.py closures with
u = 0), which is how a bed sits before the flow starts; no lattice-Boltzmann fluid is involved.
"""

import math

import numpy as np
from numba import njit

from . import forces
from .particles import ParticleState, advance_particles

# Random close packing of monodisperse spheres (Scott & Kilgour 1969): the most a random bed holds.
RANDOM_CLOSE_PACKING = 0.64
# RSA jamming limit in 3-D (Torquato, Uche & Stillinger 2006: 0.382); targets above are refused.
RANDOM_SEQUENTIAL_JAMMING = 0.38
# cell grid capacity: centres >= 2 r apart fit at most 8 to a cube of edge 2 r (its corners)
_CELL_CAPACITY = 8


def pipe_capacity(radius, walls):
    """Most beads of this radius the pipe (floor to ceiling) holds at random close packing."""
    volume = math.pi * walls.radius**2 * (walls.z_ceiling - walls.z_floor)
    return int(RANDOM_CLOSE_PACKING * volume / (4.0 / 3.0 * math.pi * radius**3))


@njit(cache=True)
def _layered_random_sequential_placement(
    n, radius, axis_x, axis_y, wall_radius, z_floor, z_ceiling, solids_fraction, layer_thickness,
    max_failures, seed,
):
    np.random.seed(seed)
    position = np.empty((n, 3))
    cell = 2.0 * radius
    x0 = axis_x - wall_radius
    y0 = axis_y - wall_radius
    nx = int(2.0 * wall_radius / cell) + 1
    ny = nx
    nz = int((z_ceiling - z_floor) / cell) + 1
    occupancy = np.zeros(nx * ny * nz, dtype=np.int64)
    members = np.empty((nx * ny * nz, _CELL_CAPACITY), dtype=np.int64)
    centre_radius = wall_radius - radius
    area = math.pi * wall_radius * wall_radius
    bead_volume = 4.0 / 3.0 * math.pi * radius**3
    per_layer = max(1, int(solids_fraction * area * layer_thickness / bead_volume))
    min_sq = (2.0 * radius) ** 2
    placed = 0
    layer_bottom = z_floor + radius
    z_top = z_ceiling - radius
    while placed < n:
        if layer_bottom > z_top:
            return position[:placed]
        in_layer = 0
        failures = 0
        while placed < n and in_layer < per_layer and failures < max_failures:
            # uniform in the disc of allowed centres, uniform in the layer
            rr = centre_radius * math.sqrt(np.random.random())
            th = 2.0 * math.pi * np.random.random()
            x = axis_x + rr * math.cos(th)
            y = axis_y + rr * math.sin(th)
            z = min(layer_bottom + layer_thickness * np.random.random(), z_top)
            ix = int((x - x0) / cell)
            iy = int((y - y0) / cell)
            iz = int((z - z_floor) / cell)
            ok = True
            for jx in range(max(ix - 1, 0), min(ix + 2, nx)):
                for jy in range(max(iy - 1, 0), min(iy + 2, ny)):
                    for jz in range(max(iz - 1, 0), min(iz + 2, nz)):
                        c = (jx * ny + jy) * nz + jz
                        for s in range(occupancy[c]):
                            q = members[c, s]
                            dx = position[q, 0] - x
                            dy = position[q, 1] - y
                            dz = position[q, 2] - z
                            if dx * dx + dy * dy + dz * dz < min_sq:
                                ok = False
                                break
                        if not ok:
                            break
                    if not ok:
                        break
                if not ok:
                    break
            c = (ix * ny + iy) * nz + iz
            if ok and occupancy[c] < _CELL_CAPACITY:
                position[placed, 0] = x
                position[placed, 1] = y
                position[placed, 2] = z
                members[c, occupancy[c]] = placed
                occupancy[c] += 1
                placed += 1
                in_layer += 1
                failures = 0
            else:
                failures += 1
        layer_bottom += layer_thickness
    return position


def pack_beads(n, radius, walls, seed=0, solids_fraction=0.3, layer_thickness=None, max_failures=5000):
    """Place ``n`` non-overlapping beads of ``radius`` inside ``walls`` (contacts.PipeWalls).

    Layers of thickness ``layer_thickness`` (default 2 r) are filled from the floor upward to
    ``solids_fraction`` of the pipe section each, or until ``max_failures`` consecutive trial
    positions overlap (a jammed layer). Centres keep a distance r from every wall. Same seed, same
    beads. Returns positions (n, 3).

    ValueError if n exceeds the pipe's capacity at random close packing, if the target solids
    fraction is outside (0, 0.38], or if the beads do not fit below the ceiling at this fraction.
    """
    if not (isinstance(n, (int, np.integer)) and n >= 0):
        raise ValueError(f"n must be an integer >= 0, got {n!r}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius!r}")
    if walls.radius <= radius:
        raise ValueError(f"walls.radius must be > radius = {radius}, got {walls.radius!r}")
    capacity = pipe_capacity(radius, walls)
    if n > capacity:
        raise ValueError(
            f"n = {n} beads exceed what fits the pipe at random close packing "
            f"(phi = {RANDOM_CLOSE_PACKING}): the limit is {capacity}"
        )
    if not (0 < solids_fraction <= RANDOM_SEQUENTIAL_JAMMING):
        raise ValueError(
            f"solids_fraction must be in (0, {RANDOM_SEQUENTIAL_JAMMING}] (random sequential "
            f"placement jams above), got {solids_fraction!r}"
        )
    if layer_thickness is None:
        layer_thickness = 2.0 * radius
    position = _layered_random_sequential_placement(
        int(n), float(radius), float(walls.axis_x), float(walls.axis_y), float(walls.radius),
        float(walls.z_floor), float(walls.z_ceiling), float(solids_fraction), float(layer_thickness),
        int(max_failures), int(seed),
    )
    if position.shape[0] < n:
        raise ValueError(
            f"n = {n} beads do not fit below the ceiling z = {walls.z_ceiling} at solids_fraction = "
            f"{solids_fraction}: only {position.shape[0]} placed; raise nz or solids_fraction"
        )
    return position


def settle_beads(position, params, walls, n_steps=2000, quiescent_fluid_drag=True):
    """Let beads fall under their buoyant weight onto the floor (no LB fluid) for ``n_steps``
    fluid steps and return the settled ``ParticleState``.

    With ``quiescent_fluid_drag`` the beads also feel the drag of liquid at rest (forces.py
    closures, u = 0, phi = 0), which removes their kinetic energy as in a real bed settling in
    liquid; without it only the contacts dissipate (restitution and friction)."""
    state = ParticleState(position)
    n = state.n
    zero = np.zeros((n, 3))
    phi = np.zeros(n)
    if quiescent_fluid_drag:
        out = None
        for _ in range(n_steps):
            out = forces.fluid_particle_forces(state, params, zero, zero, zero, phi, out=out)
            advance_particles(state, params, walls, out.particle_force, out.fluid_torque)
    else:
        weight = (params.particle_density - params.fluid_density) * params.volume
        force = np.tile(weight * np.asarray(params.gravity_acceleration), (n, 1))
        for _ in range(n_steps):
            advance_particles(state, params, walls, force, None)
    state.velocity[:] = 0.0
    state.angular_velocity[:] = 0.0
    state.previous_acceleration[:] = 0.0
    state.mark_moved()
    return state
