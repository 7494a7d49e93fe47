"""Four-way coupling between the lattice fluid and the Lagrangian particles (docs/model.md §3).

Everything here is in lattice units on the grid convention of ``docs/architecture.md``: node
(i, j, k) sits at position (i, j, k); scalar fields are (nx, ny, nz), vector fields (3, nx, ny, nz).

The "distributed particle" of the paper: a particle's volume, and the reaction of the force the
fluid exerts on it, are shared among the 8 nodes around its centre with trilinear weights that are
renormalised over the fluid nodes among them (§3.2). The same weights interpolate fluid quantities
to the particle (§3.5), so deposit and interpolation are adjoint and the bookkeeping identities of
docs/model.md §10, test 7 hold to round-off:

    sum_n W_np = 1,   sum_n phi_n = sum_p V_p,   sum_n (1 - phi_n) F_n = -sum_p F_h,p.

The weights are computed once per fluid step (``trilinear_weights``) and reused by every kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# The fluid fraction 1 - phi uses the closures' clip. numba freezes it into this module's cached
# kernels, which an edit of forces.py alone does not recompile: tests/test_coupling_bookkeeping.py
# checks compiled kernels that use it against forces.SOLIDS_FRACTION_CLIP, so a stale cache fails.
from .forces import SOLIDS_FRACTION_CLIP


@njit(cache=True)
def _wrap(index, size, periodic):
    if periodic:
        return index % size
    return min(max(index, 0), size - 1)


@njit(cache=True, parallel=True)
def trilinear_weights(position, solid, periodic, nodes, weights):
    """Trilinear weights of each particle on its 8 surrounding nodes, renormalised over fluid nodes.

    position (N, 3); solid (nx, ny, nz) bool; periodic (3,) bool.
    Fills nodes (N, 8) int64 with the flat (C-order) index of each corner node of the cell
    around x_p (wrapped on periodic axes), and weights (N, 8) with
    W = prod_d [a_d s_d + (1 - a_d)(1 - s_d)], corner index a = 4 a_x + 2 a_y + a_z (§3.2).
    Every later kernel is then a plain gather or scatter through these indices.
    A particle whose 8 nodes are all solid (it sits in a staircase notch, or overlaps the
    cylindrical particle wall, which does not coincide with the fluid's staircase, §7.1) is
    given to its nearest fluid node within the 4 x 4 x 4 neighbourhood, stored as a single
    corner of weight 1, so deposit and back-coupling stay exact.
    Returns the number of particles with no fluid node even there (the caller treats a
    non-zero count as an error: the particle has left the fluid domain).
    """
    nx, ny, nz = solid.shape
    n = position.shape[0]
    orphans = 0
    for p in prange(n):
        i0 = int(np.floor(position[p, 0]))
        j0 = int(np.floor(position[p, 1]))
        k0 = int(np.floor(position[p, 2]))
        sx = position[p, 0] - i0
        sy = position[p, 1] - j0
        sz = position[p, 2] - k0
        # the two indices and 1-D weights per axis, then their 8 products (corner a = 4 ax +
        # 2 ay + az); the indices are wrapped once per axis, not once per corner
        i_lo = _wrap(i0, nx, periodic[0])
        i_hi = _wrap(i0 + 1, nx, periodic[0])
        j_lo = _wrap(j0, ny, periodic[1])
        j_hi = _wrap(j0 + 1, ny, periodic[1])
        k_lo = _wrap(k0, nz, periodic[2])
        k_hi = _wrap(k0 + 1, nz, periodic[2])
        total = 0.0
        for a in range(8):
            i = i_hi if a & 4 else i_lo
            j = j_hi if a & 2 else j_lo
            k = k_hi if a & 1 else k_lo
            w = 0.0
            # unsigned: in range by construction, and numba then adds no negative-index select
            if not solid[np.uint64(i), np.uint64(j), np.uint64(k)]:
                w = ((sx if a & 4 else 1.0 - sx) * (sy if a & 2 else 1.0 - sy)
                     * (sz if a & 1 else 1.0 - sz))
            nodes[p, a] = (i * ny + j) * nz + k
            weights[p, a] = w
            total += w
        if total > 0.0:
            for a in range(8):
                weights[p, a] /= total
            continue
        best = 1e300
        bi = -1
        bj = -1
        bk = -1
        for di in range(-1, 3):
            for dj in range(-1, 3):
                for dk in range(-1, 3):
                    i = i0 + di
                    j = j0 + dj
                    k = k0 + dk
                    if not periodic[0] and (i < 0 or i >= nx):
                        continue
                    if not periodic[1] and (j < 0 or j >= ny):
                        continue
                    if not periodic[2] and (k < 0 or k >= nz):
                        continue
                    if solid[i % nx, j % ny, k % nz]:
                        continue
                    d2 = ((i - position[p, 0]) ** 2 + (j - position[p, 1]) ** 2
                          + (k - position[p, 2]) ** 2)
                    if d2 < best:
                        best = d2
                        bi = i % nx
                        bj = j % ny
                        bk = k % nz
        if bi < 0:
            orphans += 1
        else:
            # all of it on the nearest fluid node, as corner 0
            nodes[p, 0] = (bi * ny + bj) * nz + bk
            weights[p, 0] = 1.0
    return orphans


def cell_order(position, shape):
    """A permutation that sorts particles by the flat (C-order) index of the node below their
    centre, the memory order of every field here (ties keep their order: deterministic).

    With the beads in this order, the 8-corner gathers and scatters of consecutive beads hit the
    same or adjacent cache lines. Measured on the paper bed (45 000 beads, 1 thread, docs/
    performance.md): the interpolation took 3 times less time sorted than in a random order."""
    nx, ny, nz = shape
    cell = np.floor(position).astype(np.int64)
    i = np.clip(cell[:, 0], 0, nx - 1)
    j = np.clip(cell[:, 1], 0, ny - 1)
    k = np.clip(cell[:, 2], 0, nz - 1)
    return np.argsort((i * ny + j) * nz + k, kind="stable")


@njit(cache=True)
def deposit_volume(nodes, weights, volume, phi):
    """phi_n = sum_p W_np V_p (V_cell = 1, §3.2). Overwrites phi. Serial scatter: 8 N adds, no races."""
    flat = phi.reshape(-1)
    flat[:] = 0.0
    for p in range(nodes.shape[0]):
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                flat[np.uint64(nodes[p, a])] += w * volume[p]


@njit(cache=True, parallel=True)
def self_volume_fraction(weights, volume, out):
    """The share of phi_p that is the particle's own volume: V_p sum_a W_a^2 (§3.2 self-volume)."""
    for p in prange(weights.shape[0]):
        s = 0.0
        for a in range(8):
            s += weights[p, a] * weights[p, a]
        out[p] = volume[p] * s


@njit(cache=True, parallel=True)
def interpolate_scalar(field, nodes, weights, out):
    """out_p = sum_a W_a field[node_a] (§3.5)."""
    flat = field.reshape(-1)
    for p in prange(nodes.shape[0]):
        s = 0.0
        for a in range(8):
            s += weights[p, a] * flat[nodes[p, a]]
        out[p] = s


@njit(cache=True, inline="always")
def _vector_at(flat, size, nodes, weights, p):
    """sum_a W_a field[d, node_a] for d = 0, 1, 2 at particle p; ``flat`` is the (3, nx, ny, nz)
    field flattened, ``size`` the nodes per component."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for a in range(8):
        w = weights[p, a]
        n = nodes[p, a]
        s0 += w * flat[n]
        s1 += w * flat[size + n]
        s2 += w * flat[2 * size + n]
    return s0, s1, s2


@njit(cache=True, parallel=True)
def interpolate_vector(field, nodes, weights, out):
    """out_p,d = sum_a W_a field[d, node_a] for a (3, nx, ny, nz) field (§3.5)."""
    size = field.shape[1] * field.shape[2] * field.shape[3]
    flat = field.reshape(-1)
    for p in prange(nodes.shape[0]):
        out[p, 0], out[p, 1], out[p, 2] = _vector_at(flat, size, nodes, weights, p)


@njit(cache=True, parallel=True)
def interpolate_coupling_fields(node_fields, nodes, weights, volume, exclude_self, u_out,
                                vorticity_out, acceleration_out, phi_out, self_phi_out,
                                mixture_phi_out):
    """Everything a bead feels, gathered in one kernel from the per-node records that
    ``vorticity_and_material_acceleration`` writes (§3.5).

    u_out = the mean of the last two fluid velocities (see FluidizedBed._interpolate for why),
    vorticity_out, acceleration_out: the vector fields, phi_out: the solids fraction; each is
    sum_a W_a field[node_a], what ``interpolate_vector``/``interpolate_scalar`` give field by
    field. self_phi_out = V_p sum_a W_a^2, the bead's own share of phi_p
    (``self_volume_fraction``); with ``exclude_self`` it is taken off phi_out (floored at 0).
    mixture_phi_out is the whole phi_p either way (the mixture density includes the bead)."""
    for p in prange(nodes.shape[0]):
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        f = 0.0
        own = 0.0
        for c in range(8):
            wt = weights[p, c]
            n = np.uint64(nodes[p, c])  # unsigned: no negative-index wraparound per load
            u0 += wt * node_fields[n, NODE_MEAN_VELOCITY]
            u1 += wt * node_fields[n, NODE_MEAN_VELOCITY + 1]
            u2 += wt * node_fields[n, NODE_MEAN_VELOCITY + 2]
            w0 += wt * node_fields[n, NODE_VORTICITY]
            w1 += wt * node_fields[n, NODE_VORTICITY + 1]
            w2 += wt * node_fields[n, NODE_VORTICITY + 2]
            a0 += wt * node_fields[n, NODE_MATERIAL_ACCELERATION]
            a1 += wt * node_fields[n, NODE_MATERIAL_ACCELERATION + 1]
            a2 += wt * node_fields[n, NODE_MATERIAL_ACCELERATION + 2]
            f += wt * node_fields[n, NODE_SOLIDS_FRACTION]
            own += wt * wt
        u_out[p, 0] = u0
        u_out[p, 1] = u1
        u_out[p, 2] = u2
        vorticity_out[p, 0] = w0
        vorticity_out[p, 1] = w1
        vorticity_out[p, 2] = w2
        acceleration_out[p, 0] = a0
        acceleration_out[p, 1] = a1
        acceleration_out[p, 2] = a2
        own *= volume[p]
        self_phi_out[p] = own
        mixture_phi_out[p] = f
        if exclude_self:
            f = max(f - own, 0.0)
        phi_out[p] = f


@njit(cache=True)
def spread_reaction_momentum(nodes, weights, fluid_on_particle, momentum):
    """Back-coupling as momentum (§3.1, §3.4): G_n = -sum_p W_np F_h,p, added to ``momentum``.

    F_h is the force of the fluid on the particle; its reaction acts on the interstitial fluid,
    a fraction (1 - phi_n) of the node's volume, so the force density is F_n = G_n / (1 - phi_n)
    (``momentum_to_force`` divides once, after the smoothing), and with the same clipped phi
    sum_n (1 - phi_n) F_n = -sum_p F_h exactly. Serial scatter (no write races)."""
    size = momentum[0].size
    flat = momentum.reshape(-1)
    for p in range(nodes.shape[0]):
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                n = np.uint64(nodes[p, a])  # unsigned: no negative-index wraparound
                flat[n] -= w * fluid_on_particle[p, 0]
                flat[size + n] -= w * fluid_on_particle[p, 1]
                flat[2 * size + n] -= w * fluid_on_particle[p, 2]


@njit(cache=True)
def _step_index(idx, step, size, periodic):
    """idx + step on one axis: wrapped if periodic, -1 past the end of a closed axis."""
    n = np.int64(idx) + np.int64(step)
    if periodic:
        return n % size
    if n < 0 or n >= size:
        return np.int64(-1)
    return n


@njit(cache=True)
def _face_mass_flux(density, velocity, axis, ni, nj, nk, rho_u_own):
    """rho u along ``axis`` on the face between a node and its neighbour (ni, nj, nk)."""
    return _mean_mass_flux(rho_u_own, density[ni, nj, nk], velocity[axis, ni, nj, nk])


@njit(cache=True, inline="always")
def _mean_mass_flux(rho_u_own, rho_neighbour, u_neighbour):
    """The mass flux across a face: the mean of the two nodes' rho u (to leading order the mass
    the LB streams across the face)."""
    return 0.5 * (rho_u_own + rho_neighbour * u_neighbour)


@njit(cache=True, parallel=True)
def volume_mass_source(phi, phi_previous, velocity, density, solid, periodic, inlet_plane, out,
                       k_first=0, k_end=-1, general_only=False):
    """f_phi = rho/(1 - phi) (dphi/dt + u . grad phi), §3.1 with the corrected sign (§11.1),
    discretised so that the fluid's volume sum_n (1 - phi_n) rho_n is conserved by the discrete
    fluxes, not only in the continuum limit.

    * time part m (phi^n - phi^(n-1)) / (1 - phi^n), m the node's mass before this step (the
      reported mid-step density less half the previous source): exactly what keeps
      (1 - phi) m of a node constant when its phi changes in place;
    * advective part: every face between two fluid nodes carries the mass flux J = mean of the
      two nodes' rho u; moving it from phi_a into phi_b needs fluid volume J (phi_b - phi_a),
      made half at each node and divided by that node's (1 - phi). Summed over the fluid this
      cancels the (1 - phi)-weighted divergence of J exactly, and in a steady 1-D bed it makes
      J (1 - phi)_face the same on every face, so the flux above a bed equals the flux below.

    Measured (issue 4): the central difference of phi at the node with its own velocity (the
    first implementation) lost 3.7 % of the superficial velocity across the bed's one-cell-sharp
    bottom front (verification/bed_momentum_balance.py); this form gives +1.7 %, and keeps
    the slab of docs/model.md §10, test 8 to a fluid-volume drift of 8e-5 in 1e4 steps. Two forms
    with smaller bed errors were rejected: the exact one, from the streamed populations
    themselves (volume conserved to 1e-13), blew up in the paper's settling bed at step 650,
    its source feeding on the populations' grid-scale noise; a log-difference form
    (rho u . grad ln chi, -0.7 %) drifts 1.8e-4 in test 8.

    Walls carry no face flux. ``inlet_plane`` k_in >= 0 (the inlet forcing plane, docs/model.md
    §7.2; -1 for none): no source on k <= k_in, where the forcing pins the velocity and mass
    injected there leaked out through the inlet layer (measured: inlet flux 0.947 U); the face
    k_in + 1/2 gives its whole exchange to the node above, so the sum is kept. That face's
    flux is the forcing plane's own rho u_in, the superficial inflow through the screen (the
    plane holds no beads), not the mean with the node above: the mean counted that node's
    interstitial velocity, so a bed resting on the screen got a source that grew with the
    fluid's velocity in its bottom layer and drove an oscillation across the forcing plane;
    giving the face only its half lost a quarter of the flux (docs/model.md §11.19).

    Only the layers k_first <= k < k_end are computed (k_end -1: to the top), the others keep
    their values: ``active_layers`` gives a slab outside which the source is zero.

    The layers with both z neighbours inside the lattice and above the inlet's face run a
    branch-free, vectorized form of the same arithmetic (``_mass_source_interior``: a closed or
    solid face adds a selected 0.0 instead of being skipped, a solid node stores a selected
    0.0), the end layers and the inlet layers the face-by-face form (``_mass_source_at``). Same
    result bit for bit (-0.0 may read +0.0); measured on the 22 cm/s paper bed, 1 thread, old
    and new alternated: 0.19-0.25 of the face-by-face kernel's time over its 86 layers
    (docs/performance.md). ``general_only`` runs the face-by-face form everywhere (tests
    compare the two).
    """
    nx, ny, nz = phi.shape
    if k_end < 0:
        k_end = nz
    k_inner_first = max(k_first, 1, inlet_plane + 2)
    k_inner_end = max(min(k_end, nz - 1), k_inner_first)
    if general_only:
        k_inner_first = k_inner_end = k_end
    for pi in prange(nx):
        i = np.int64(pi)  # prange indices are unsigned: mixed with signed ints they turn float
        ip, im, has_ip, has_im = _column_neighbours(i, nx, periodic[0])
        for j in range(ny):
            jp, jm, has_jp, has_jm = _column_neighbours(np.int64(j), ny, periodic[1])
            for k in range(k_first, min(k_inner_first, k_end)):
                out[i, j, k] = _mass_source_at(phi, phi_previous, velocity, density, solid,
                                               periodic, inlet_plane, out, i, j, k)
            if k_inner_end > k_inner_first:
                _mass_source_interior(phi, phi_previous, velocity, density, solid, out, i, j,
                                      ip, im, jp, jm, has_ip, has_im, has_jp, has_jm,
                                      k_inner_first, k_inner_end)
            for k in range(max(k_inner_end, k_first), k_end):
                out[i, j, k] = _mass_source_at(phi, phi_previous, velocity, density, solid,
                                               periodic, inlet_plane, out, i, j, k)


@njit(cache=True, inline="always")
def _mass_source_interior(phi, phi_previous, velocity, density, solid, out, i, j, ip, im, jp, jm,
                          has_ip, has_im, has_jp, has_jm, k_first, k_end):
    """``volume_mass_source`` on the layers k_first <= k < k_end of column (i, j), all with both
    z neighbours, none on or next to the inlet plane: the faces of _mass_source_at in its order
    (x-, x+, y-, y+, z-, z+), each exchange share * flux * jump with share 1/2 and flux the
    mean of the two rho u, a closed or solid face selected away. Each array is read through a
    1-D view of the column (with a halo of one layer for the z faces), so that every index is
    provably non-negative: numba's negative-index wraparound select would otherwise keep the
    loop scalar (so would a call: _inverse_fluid_fraction is inlined). The loop vectorizes
    (<4 x double> in its LLVM IR); measured on the 22 cm/s paper bed, 1 thread, alternated:
    0.19-0.25 of the face-by-face form's time, against 0.31-0.34 when indexed as 3-D arrays."""
    z = slice(k_first, k_end)
    halo = slice(k_first - 1, k_end + 1)
    phi_c = phi[i, j, halo]
    rho_c = density[i, j, halo]
    uz_c = velocity[2, i, j, halo]
    solid_c = solid[i, j, halo]
    ux_c = velocity[0, i, j, z]
    uy_c = velocity[1, i, j, z]
    previous_c = phi_previous[i, j, z]
    out_c = out[i, j, z]
    # the four side neighbours' columns: phi, rho, the velocity across the face, the mask
    phi_xm, rho_xm, u_xm = phi[im, j, z], density[im, j, z], velocity[0, im, j, z]
    phi_xp, rho_xp, u_xp = phi[ip, j, z], density[ip, j, z], velocity[0, ip, j, z]
    phi_ym, rho_ym, u_ym = phi[i, jm, z], density[i, jm, z], velocity[1, i, jm, z]
    phi_yp, rho_yp, u_yp = phi[i, jp, z], density[i, jp, z], velocity[1, i, jp, z]
    solid_xm, solid_xp = solid[im, j, z], solid[ip, j, z]
    solid_ym, solid_yp = solid[i, jm, z], solid[i, jp, z]
    for t in range(k_end - k_first):
        own = phi_c[t + 1]
        rho = rho_c[t + 1]
        rho_u = rho * ux_c[t]
        exchange = _face_exchange(rho_u, rho_xm[t], u_xm[t], own - phi_xm[t],
                                  has_im & (not solid_xm[t]), 0.0)
        exchange = _face_exchange(rho_u, rho_xp[t], u_xp[t], phi_xp[t] - own,
                                  has_ip & (not solid_xp[t]), exchange)
        rho_u = rho * uy_c[t]
        exchange = _face_exchange(rho_u, rho_ym[t], u_ym[t], own - phi_ym[t],
                                  has_jm & (not solid_ym[t]), exchange)
        exchange = _face_exchange(rho_u, rho_yp[t], u_yp[t], phi_yp[t] - own,
                                  has_jp & (not solid_yp[t]), exchange)
        rho_u = rho * uz_c[t + 1]
        exchange = _face_exchange(rho_u, rho_c[t], uz_c[t], own - phi_c[t], not solid_c[t],
                                  exchange)
        exchange = _face_exchange(rho_u, rho_c[t + 2], uz_c[t + 2], phi_c[t + 2] - own,
                                  not solid_c[t + 2], exchange)
        mass = rho - 0.5 * out_c[t]
        source = _inverse_fluid_fraction(own) * (mass * (own - previous_c[t]) + exchange)
        out_c[t] = 0.0 if solid_c[t + 1] else source


@njit(cache=True, inline="always")
def _face_exchange(rho_u_own, rho_neighbour, u_neighbour, jump, is_open, exchange):
    """exchange + (1/2) J jump across an open face, J the mean of the two nodes' rho u (the
    arithmetic of _mass_source_at); a closed face adds a selected 0."""
    face = 0.5 * _mean_mass_flux(rho_u_own, rho_neighbour, u_neighbour)
    return exchange + (face * jump if is_open else 0.0)


@njit(cache=True, inline="always")
def _column_neighbours(idx, size, periodic):
    """A column's two neighbours on one axis and whether each exists; a missing one (past a
    closed edge) is given as ``idx`` itself, so that a branch-free loop can load it and then
    discard what it read."""
    up = _step_index(idx, 1, size, periodic)
    down = _step_index(idx, -1, size, periodic)
    has_up = up >= 0
    has_down = down >= 0
    return (up if has_up else idx), (down if has_down else idx), has_up, has_down


@njit(cache=True, inline="always")
def _mass_source_at(phi, phi_previous, velocity, density, solid, periodic, inlet_plane, out,
                    i, j, k):
    """``volume_mass_source`` at one node, face by face (any node: walls, ends, inlet)."""
    nx, ny, nz = phi.shape
    if solid[i, j, k] or k <= inlet_plane:
        return 0.0
    own = phi[i, j, k]
    exchange = 0.0
    for axis in range(3):
        rho_u = density[i, j, k] * velocity[axis, i, j, k]
        for step in (-1, 1):
            ni = i
            nj = np.int64(j)
            nk = np.int64(k)
            if axis == 0:
                ni = _step_index(i, step, nx, periodic[0])
                if ni < 0:
                    continue
            elif axis == 1:
                nj = _step_index(j, step, ny, periodic[1])
                if nj < 0:
                    continue
            else:
                nk = _step_index(k, step, nz, periodic[2])
                if nk < 0:
                    continue
            if solid[ni, nj, nk]:
                continue
            share = 0.5
            if inlet_plane >= 0 and axis == 2 and step == -1 and k == inlet_plane + 1:
                # the face above the forcing plane: its whole exchange comes here, carried by
                # the plane's own rho u_in (see volume_mass_source)
                share = 1.0
                flux = density[ni, nj, nk] * velocity[axis, ni, nj, nk]
            else:
                flux = _face_mass_flux(density, velocity, axis, ni, nj, nk, rho_u)
            # (phi downstream - phi upstream) along +axis across this face
            jump = (phi[ni, nj, nk] - own) if step == 1 else (own - phi[ni, nj, nk])
            exchange += share * flux * jump
    # out still holds the previous step's source
    mass = density[i, j, k] - 0.5 * out[i, j, k]
    return _inverse_fluid_fraction(own) * (mass * (own - phi_previous[i, j, k]) + exchange)


@njit(cache=True, inline="always")  # inlined: a call keeps the interior loops scalar
def _inverse_fluid_fraction(phi):
    return 1.0 / (1.0 - min(phi, SOLIDS_FRACTION_CLIP))


@njit(cache=True)
def _difference_indices(idx, size, periodic):
    """Up and down neighbours of a central difference and its 1/spacing: one-sided (1) at the
    ends of a closed axis, central (1/2) elsewhere."""
    up, down, has_up, has_down = _column_neighbours(np.int64(idx), size, periodic)
    return up, down, 0.5 if has_up and has_down else 1.0


# the per-node record a bead gathers (``CouplingWorkspace.node_fields``): the mean of the last
# two velocities, the vorticity, the filtered Du/Dt and phi, contiguous per node
NODE_FIELDS = 10
NODE_MEAN_VELOCITY = 0
NODE_VORTICITY = 3
NODE_MATERIAL_ACCELERATION = 6
NODE_SOLIDS_FRACTION = 9


@njit(cache=True, parallel=True)
def vorticity_and_material_acceleration(velocity, velocity_previous, phi, solid, periodic,
                                        material_acceleration, node_fields, filter_weight=1.0,
                                        k_first=0, k_end=-1):
    """Nodal w = curl u and Du/Dt = (u^n - u^(n-1)) + (u^n . grad) u^n by central differences
    (§3.5), written with what the beads gather into one record per node.

    Solid nodes carry u = 0 (no-slip walls), so they enter the differences as they are.
    ``filter_weight`` w < 1 makes ``material_acceleration`` an exponential average in time
    instead: a <- a + w (Du/Dt - a), in this pass (no separate raw field).

    ``node_fields`` (n_nodes, NODE_FIELDS), row (i ny + j) nz + k: (u^n + u^(n-1))/2, w, the
    (filtered) Du/Dt and phi of the node. The beads' gather reads one 80-byte record per corner
    instead of one value from each of 13 arrays: measured on the paper bed, 1 thread, 2.4 ms
    against 6.0 for the gather from the separate fields (docs/performance.md).

    Only the layers k_first <= k < k_end are computed (k_end -1: to the top): the beads read
    the records of their own corners only, and ``active_layers`` keeps a margin around them in
    which the average keeps running."""
    relax = filter_weight != 1.0
    nx, ny, nz = solid.shape
    if k_end < 0:
        k_end = nz
    for i in prange(nx):
        iu, idn, sx = _difference_indices(i, nx, periodic[0])
        for j in range(ny):
            ju, jdn, sy = _difference_indices(j, ny, periodic[1])
            for k in range(k_first, k_end):
                if 0 < k < nz - 1:
                    # inside the column: the central difference, known to the compiler
                    _fields_at(velocity, velocity_previous, phi, solid, material_acceleration,
                               node_fields, filter_weight, relax, i, j, k, iu, idn, sx, ju, jdn,
                               sy, np.int64(k + 1), np.int64(k - 1), 0.5)
                else:
                    ku, kdn, sz = _difference_indices(k, nz, periodic[2])
                    _fields_at(velocity, velocity_previous, phi, solid, material_acceleration,
                               node_fields, filter_weight, relax, i, j, k, iu, idn, sx, ju, jdn,
                               sy, ku, kdn, sz)


@njit(cache=True, inline="always")
def _fields_at(velocity, velocity_previous, phi, solid, material_acceleration, node_fields,
               filter_weight, relax, i, j, k, iu, idn, sx, ju, jdn, sy, ku, kdn, sz):
    """``vorticity_and_material_acceleration`` at one node, given its difference stencil."""
    ny, nz = solid.shape[1], solid.shape[2]
    row = np.uint64((np.int64(i) * ny + j) * nz + k)
    # unsigned indices: in range by construction, and numba then adds no negative-index select
    i, j, k = np.uint64(i), np.uint64(j), np.uint64(k)
    iu, idn, ju, jdn = np.uint64(iu), np.uint64(idn), np.uint64(ju), np.uint64(jdn)
    ku, kdn = np.uint64(ku), np.uint64(kdn)
    if solid[i, j, k]:
        for d in range(3):
            material_acceleration[d, i, j, k] = 0.0
        for c in range(NODE_FIELDS):
            node_fields[row, c] = 0.0
        return
    ux = velocity[0, i, j, k]
    uy = velocity[1, i, j, k]
    uz = velocity[2, i, j, k]
    # d u_d / d x_a by central differences; scalars, no per-node temporary array
    dux_dy = sy * (velocity[0, i, ju, k] - velocity[0, i, jdn, k])
    dux_dz = sz * (velocity[0, i, j, ku] - velocity[0, i, j, kdn])
    duy_dx = sx * (velocity[1, iu, j, k] - velocity[1, idn, j, k])
    duy_dz = sz * (velocity[1, i, j, ku] - velocity[1, i, j, kdn])
    duz_dx = sx * (velocity[2, iu, j, k] - velocity[2, idn, j, k])
    duz_dy = sy * (velocity[2, i, ju, k] - velocity[2, i, jdn, k])
    dux_dx = sx * (velocity[0, iu, j, k] - velocity[0, idn, j, k])
    duy_dy = sy * (velocity[1, i, ju, k] - velocity[1, i, jdn, k])
    duz_dz = sz * (velocity[2, i, j, ku] - velocity[2, i, j, kdn])
    ox = velocity_previous[0, i, j, k]
    oy = velocity_previous[1, i, j, k]
    oz = velocity_previous[2, i, j, k]
    ax = ux - ox + ux * dux_dx + uy * dux_dy + uz * dux_dz
    ay = uy - oy + ux * duy_dx + uy * duy_dy + uz * duy_dz
    az = uz - oz + ux * duz_dx + uy * duz_dy + uz * duz_dz
    if relax:
        ax = material_acceleration[0, i, j, k] + filter_weight * (
            ax - material_acceleration[0, i, j, k])
        ay = material_acceleration[1, i, j, k] + filter_weight * (
            ay - material_acceleration[1, i, j, k])
        az = material_acceleration[2, i, j, k] + filter_weight * (
            az - material_acceleration[2, i, j, k])
    material_acceleration[0, i, j, k] = ax
    material_acceleration[1, i, j, k] = ay
    material_acceleration[2, i, j, k] = az
    node_fields[row, NODE_MEAN_VELOCITY] = 0.5 * (ux + ox)
    node_fields[row, NODE_MEAN_VELOCITY + 1] = 0.5 * (uy + oy)
    node_fields[row, NODE_MEAN_VELOCITY + 2] = 0.5 * (uz + oz)
    node_fields[row, NODE_VORTICITY] = duz_dy - duy_dz
    node_fields[row, NODE_VORTICITY + 1] = dux_dz - duz_dx
    node_fields[row, NODE_VORTICITY + 2] = duy_dx - dux_dy
    node_fields[row, NODE_MATERIAL_ACCELERATION] = ax
    node_fields[row, NODE_MATERIAL_ACCELERATION + 1] = ay
    node_fields[row, NODE_MATERIAL_ACCELERATION + 2] = az
    node_fields[row, NODE_SOLIDS_FRACTION] = phi[i, j, k]


@njit(cache=True, parallel=True)
def exchange_force(fluid_on_particle, fluid_acceleration, particle_acceleration, fluid_mass,
                   stress_gradient_removed, added_mass_removed, out):
    """The part of F_h whose reaction the fluid receives (§3.4, with two measured amendments).

    F_h = V_p [f_D + f_LS + f_LR + rho_f ((1 + C_M) Du/Dt - C_M dv_p/dt)] (§4). With
    ``fluid_mass`` = rho_f V_p, s = ``stress_gradient_removed`` (1 or 0) and
    c = ``added_mass_removed`` (C_M or 0):

        out = F_h - fluid_mass [s Du/Dt + c (Du/Dt - dv_p/dt)]

    - Stress gradient (removed whenever the bead feels it): rho_f V_p Du/Dt is the force of the
      undisturbed fluid's pressure and viscous stresses on the bead. The interstitial momentum
      equation (§3.1) already carries -grad p + div(tau) over the fluid volume, so in the
      Anderson-Jackson "model A" form it is not an exchange term (Zhou et al. 2010, JFM
      661:482); feeding its reaction back counts it twice.
    - Added mass (removed by default): its reaction is physical, but explicit in time it closes
      a loop fluid Du/Dt -> bead -> fluid that was measured to diverge in packed and fluidized
      beds (a 1500-bead bed blew up within 100-1200 steps, with or without an exponential
      filter of Du/Dt over 10-25 steps, while the same bed without it ran stably). In a
      statistically steady bed it averages to zero, so leaving it out changes no mean momentum
      balance; ``numerics.added_mass_reaction: true`` keeps it.
    """
    for p in prange(out.shape[0]):
        for d in range(3):
            a_f = fluid_acceleration[p, d]
            out[p, d] = fluid_on_particle[p, d] - fluid_mass * (
                stress_gradient_removed * a_f
                + added_mass_removed * (a_f - particle_acceleration[p, d]))


@njit(cache=True, parallel=True)
def momentum_to_force(momentum, phi, solid, periodic, share, force, k_first=0, k_end=-1,
                      general_only=False):
    """Diffuse the back-coupling momentum over face neighbours, conserving it exactly, and
    return it as a force density: F_n = G'_n / (1 - phi_n), 0 on solid nodes.

    ``momentum`` G must be zero on solid nodes (``spread_reaction_momentum`` with the weights
    of the same mask gives that). Each fluid node exchanges a ``share`` of the difference of G
    with each fluid face neighbour (one explicit diffusion step, pairwise antisymmetric, so
    sum_n G_n and hence sum_n (1 - phi_n) F_n = -sum_p F_h are unchanged); ``share`` = 0 is the
    plain division. Without the diffusion, the renormalised weights next to the staircase wall
    pile several beads' reaction onto single nodes (phi_n up to 0.7), and that grid-scale force
    drove a growing local flow in dense beds (docs/coupling.md); the diffusion-based smoothing
    of coupling fields is standard in CFD-DEM (Capecelatro & Desjardins 2013, J. Comput. Phys.
    238:1; Sun & Xiao 2015, J. Comput. Phys. 301:289).

    Written as G' = G (1 - share n_open) + share sum_open G_nb: as G is 0 on solid nodes, a
    solid neighbour adds nothing to the sum and only the count of open faces needs the mask,
    so there is no branch per face and component (paper grid, 1 thread: 2.8 ms against 4.4
    for the face-by-face differences, the min of 30 interleaved calls; the results differ by
    1e-15). Spreading G and dividing once here, instead of spreading F and converting it to G
    and back, saves a pass over the grid and a division per bead corner.

    Only the layers k_first <= k < k_end are computed (k_end -1: to the top), the others keep
    their values: ``active_layers`` gives a slab outside which G, and so the force, is zero.

    The layers with both z neighbours inside the lattice run without a branch per node (a
    missing neighbour's G and a solid node's force are selected away), the two end layers node
    by node (``_momentum_force_at``); the same result bit for bit (-0.0 may read +0.0).
    Measured (``_momentum_force_interior``) on the 22 cm/s paper bed, 1 thread, old and new
    alternated: 0.42-0.48 of the node-by-node kernel's time over its 86 layers
    (docs/performance.md). ``general_only`` runs the node-by-node form everywhere (tests
    compare the two)."""
    nc, nx, ny, nz = momentum.shape
    if k_end < 0:
        k_end = nz
    k_inner_first = max(k_first, 1)
    k_inner_end = max(min(k_end, nz - 1), k_inner_first)
    if general_only:
        k_inner_first = k_inner_end = k_end
    for pi in prange(nx):
        i = np.int64(pi)
        ip, im, has_ip, has_im = _column_neighbours(i, nx, periodic[0])
        for j in range(ny):
            jp, jm, has_jp, has_jm = _column_neighbours(np.int64(j), ny, periodic[1])
            for k in range(k_first, min(k_inner_first, k_end)):
                _momentum_force_at(momentum, phi, solid, periodic, share, force, i, j, k)
            if k_inner_end > k_inner_first:
                _momentum_force_interior(momentum, phi, solid, share, force, i, j, ip, im, jp, jm,
                                         has_ip, has_im, has_jp, has_jm, k_inner_first,
                                         k_inner_end)
            for k in range(max(k_inner_end, k_first), k_end):
                _momentum_force_at(momentum, phi, solid, periodic, share, force, i, j, k)


@njit(cache=True, inline="always")
def _momentum_force_interior(momentum, phi, solid, share, force, i, j, ip, im, jp, jm, has_ip,
                             has_im, has_jp, has_jm, k_first, k_end):
    """``momentum_to_force`` on the layers k_first <= k < k_end of column (i, j), all with both
    z neighbours: the arithmetic of _momentum_force_at, a missing neighbour's G and a solid
    node's force selected away, the three components written out. Every array is read through
    a 1-D view of a column (with a halo of one layer for the z neighbours), so that every index
    is provably non-negative (as in _mass_source_interior). This loop does not vectorize (with
    three stores LLVM would need too many run-time alias checks); a loop per component does,
    but was measured no faster (0.47 against 0.48 of the node-by-node form), so it stays one."""
    z = slice(k_first, k_end)
    halo = slice(k_first - 1, k_end + 1)
    solid_c = solid[i, j, halo]
    solid_xp, solid_xm = solid[ip, j, z], solid[im, j, z]
    solid_yp, solid_ym = solid[i, jp, z], solid[i, jm, z]
    phi_c = phi[i, j, z]
    g0, g1, g2 = momentum[0, i, j, halo], momentum[1, i, j, halo], momentum[2, i, j, halo]
    g0_xp, g1_xp, g2_xp = momentum[0, ip, j, z], momentum[1, ip, j, z], momentum[2, ip, j, z]
    g0_xm, g1_xm, g2_xm = momentum[0, im, j, z], momentum[1, im, j, z], momentum[2, im, j, z]
    g0_yp, g1_yp, g2_yp = momentum[0, i, jp, z], momentum[1, i, jp, z], momentum[2, i, jp, z]
    g0_ym, g1_ym, g2_ym = momentum[0, i, jm, z], momentum[1, i, jm, z], momentum[2, i, jm, z]
    f0, f1, f2 = force[0, i, j, z], force[1, i, j, z], force[2, i, j, z]
    for t in range(k_end - k_first):
        # a missing (closed edge) or solid neighbour exchanges nothing; counted in floats
        # (the same integer values): AVX2 has no vector conversion from 64-bit integers, and
        # a scalar one keeps the loop scalar
        open_faces = (_one_if(has_ip & (not solid_xp[t])) + _one_if(has_im & (not solid_xm[t]))
                      + _one_if(has_jp & (not solid_yp[t])) + _one_if(has_jm & (not solid_ym[t]))
                      + _one_if(not solid_c[t + 2]) + _one_if(not solid_c[t]))
        keep = 1.0 - share * open_faces
        inv_fraction = _inverse_fluid_fraction(phi_c[t])
        wall = solid_c[t + 1]
        f0[t] = 0.0 if wall else _smoothed(g0, g0_xp, g0_xm, g0_yp, g0_ym, t, has_ip, has_im,
                                           has_jp, has_jm, keep, share) * inv_fraction
        f1[t] = 0.0 if wall else _smoothed(g1, g1_xp, g1_xm, g1_yp, g1_ym, t, has_ip, has_im,
                                           has_jp, has_jm, keep, share) * inv_fraction
        f2[t] = 0.0 if wall else _smoothed(g2, g2_xp, g2_xm, g2_yp, g2_ym, t, has_ip, has_im,
                                           has_jp, has_jm, keep, share) * inv_fraction


@njit(cache=True, inline="always")
def _one_if(flag):
    return 1.0 if flag else 0.0


@njit(cache=True, inline="always")
def _smoothed(g, g_xp, g_xm, g_yp, g_ym, t, has_ip, has_im, has_jp, has_jm, keep, share):
    """keep G + share (the sum of the face neighbours' G, in _momentum_force_at's order) of one
    component at layer t of a column; g has a halo of one layer, the others none."""
    neighbours = 0.0
    neighbours += g_xp[t] if has_ip else 0.0
    neighbours += g_xm[t] if has_im else 0.0
    neighbours += g_yp[t] if has_jp else 0.0
    neighbours += g_ym[t] if has_jm else 0.0
    neighbours += g[t + 2]
    neighbours += g[t]
    return keep * g[t + 1] + share * neighbours


@njit(cache=True, inline="always")
def _momentum_force_at(momentum, phi, solid, periodic, share, force, i, j, k):
    """``momentum_to_force`` at one node, with every neighbour tested (any node)."""
    nc, nx, ny, nz = momentum.shape
    if solid[i, j, k]:
        for c in range(nc):
            force[c, i, j, k] = 0.0
        return
    ip = _step_index(i, 1, nx, periodic[0])
    im = _step_index(i, -1, nx, periodic[0])
    jp = _step_index(j, 1, ny, periodic[1])
    jm = _step_index(j, -1, ny, periodic[1])
    kp = _step_index(k, 1, nz, periodic[2])
    km = _step_index(k, -1, nz, periodic[2])
    # a missing (closed edge) or solid neighbour exchanges nothing
    open_faces = 0
    if ip >= 0 and not solid[ip, j, k]:
        open_faces += 1
    if im >= 0 and not solid[im, j, k]:
        open_faces += 1
    if jp >= 0 and not solid[i, jp, k]:
        open_faces += 1
    if jm >= 0 and not solid[i, jm, k]:
        open_faces += 1
    if kp >= 0 and not solid[i, j, kp]:
        open_faces += 1
    if km >= 0 and not solid[i, j, km]:
        open_faces += 1
    keep = 1.0 - share * open_faces
    inv_fraction = _inverse_fluid_fraction(phi[i, j, k])
    for c in range(nc):
        neighbours = 0.0
        if ip >= 0:
            neighbours += momentum[c, ip, j, k]
        if im >= 0:
            neighbours += momentum[c, im, j, k]
        if jp >= 0:
            neighbours += momentum[c, i, jp, k]
        if jm >= 0:
            neighbours += momentum[c, i, jm, k]
        if kp >= 0:
            neighbours += momentum[c, i, j, kp]
        if km >= 0:
            neighbours += momentum[c, i, j, km]
        force[c, i, j, k] = (keep * momentum[c, i, j, k] + share * neighbours) * inv_fraction


def bead_layers(z):
    """The lattice layers (first, end) the trilinear weights of beads at heights z can touch
    (floor(z) and the layer above, one more each way for the renormalisation next to the
    excluded inlet layers)."""
    if z.size == 0:
        return 0, 0
    low, high = _value_range(z)
    return int(math.floor(low)) - 1, int(math.floor(high)) + 3


@njit(cache=True)
def _value_range(values):
    """(min, max) of a 1-D array in one pass. numpy's z.min() and z.max() on the strided
    column position[:, 2] took 0.13 ms a step between them on the paper bed."""
    low = values[0]
    high = values[0]
    for v in values:
        low = min(low, v)
        high = max(high, v)
    return float(low), float(high)


def active_layers(layers_now, layers_before, margin, nz, periodic_z):
    """The slab of layers (k_first, k_end) the coupling's grid passes cover in a step: the
    layers the beads touch now and touched in the step before (phi^n and phi^(n-1)), widened by
    ``margin``. Outside it, phi, phi^(n-1), the reaction momentum and so the mass source and
    the force are zero and stay as the last pass left them (zero: a layer leaves the slab only
    ``margin`` layers away from every bead), and the beads read no node there. The whole
    column when ``margin`` < 0, z is periodic, or the beads' layers moved by more than
    margin / 2 in one step (a bead never does: that is a blow-up).

    Measured on the 8 cm/s paper bed (beads below layer 20 of 128, slab 0-28), 1 thread: the
    mass-source, fields and back-coupling phases took 7.2 ms a step over the whole pipe and
    3.2 ms on the slab (docs/performance.md)."""
    if margin < 0 or periodic_z:
        return 0, nz
    (lo_now, hi_now), (lo_before, hi_before) = layers_now, layers_before
    if max(abs(lo_now - lo_before), abs(hi_now - hi_before)) > margin // 2:
        return 0, nz
    return max(0, min(lo_now, lo_before) - margin), min(nz, max(hi_now, hi_before) + margin)


class CouplingWorkspace:
    """Per-step scratch arrays of the coupling, allocated once (structure of arrays).

    ``update_weights`` must be called after the particles move; the other methods reuse the
    weights. ``periodic`` is a (3,) bool array: z-periodic columns for verification, closed pipe
    otherwise. ``inlet_plane`` k_in (-1 for none): layers k <= k_in take no particle volume or
    force (``excluded``, the weights renormalise onto the layers above, like a wall): the inlet
    forcing overrides any force there and pins the interstitial velocity, so a bead's share
    there would be lost from the momentum balance and would cut the superficial inflow by
    (1 - phi) (docs/model.md §7.2; measured 3 % with phi(k_in) = 0.03 at the screen)."""

    def __init__(self, solid: np.ndarray, n_particles: int, periodic=(False, False, False),
                 dtype=np.float64, inlet_plane=-1):
        self.solid = np.ascontiguousarray(solid, dtype=np.bool_)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        self.inlet_plane = int(inlet_plane)
        self.excluded = self.solid.copy()
        if self.inlet_plane >= 0:
            self.excluded[:, :, :self.inlet_plane + 1] = True
        shape = self.solid.shape
        self.nodes = np.zeros((n_particles, 8), dtype=np.int64)
        self.weights = np.zeros((n_particles, 8), dtype=np.float64)
        self.phi = np.zeros(shape, dtype=np.float64)
        self.phi_previous = np.zeros(shape, dtype=np.float64)
        self.material_acceleration_filtered = np.zeros((3,) + shape, dtype=dtype)
        # rebuilt every step from the fields above (not state): float64 whatever the fluid's
        # precision, as the beads' interpolated fields are
        self.node_fields = np.zeros((self.phi.size, NODE_FIELDS), dtype=np.float64)
        self.force_scratch = np.zeros((3,) + shape, dtype=dtype)

    def update_weights(self, position: np.ndarray) -> None:
        orphans = trilinear_weights(position, self.excluded, self.periodic, self.nodes,
                                     self.weights)
        if orphans:
            raise RuntimeError(f"{orphans} particle(s) have no fluid node among their 8 "
                               "neighbours: a particle left the fluid domain")

    def deposit(self, volume: np.ndarray) -> None:
        """Shift phi^n to phi^(n-1) and deposit the new phi^n (§3.6 step 1)."""
        self.phi_previous, self.phi = self.phi, self.phi_previous
        deposit_volume(self.nodes, self.weights, volume, self.phi)
