"""Four-way coupling between the lattice fluid and the Lagrangian particles (physics.md section 3).

Everything here is in lattice units on the grid convention of ``docs/architecture.md``: node
(i, j, k) sits at position (i, j, k); scalar fields are (nx, ny, nz), vector fields (3, nx, ny, nz).

The "distributed particle" of the paper: a particle's volume, and the reaction of the force the
fluid exerts on it, are shared among the 8 nodes around its centre with trilinear weights that are
renormalised over the fluid nodes among them (P3.2). The same weights interpolate fluid quantities
to the particle (P3.5), so deposit and interpolation are adjoint and the bookkeeping identities of
physics.md test 7 hold to round-off:

    sum_n W_np = 1,   sum_n phi_n = sum_p V_p,   sum_n (1 - phi_n) F_n = -sum_p F_h,p.

The weights are computed once per fluid step (``trilinear_weights``) and reused by every kernel.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# physics.md 3.2 [D]: (1 - phi) is a divisor and the base of the hindrance power; clip phi so a
# transiently over-packed node cannot make it vanish. Random close packing is ~0.64.
MAX_SOLIDS_FRACTION = 0.62


@njit(cache=True)
def _wrap(index, size, periodic):
    if periodic:
        return index % size
    return min(max(index, 0), size - 1)


@njit(cache=True, parallel=True)
def trilinear_weights(position, solid, periodic, base, weights):
    """Trilinear weights of each particle on its 8 surrounding nodes, renormalised over fluid nodes.

    position (N, 3); solid (nx, ny, nz) bool; periodic (3,) bool.
    Fills base (N, 3) int64 with i0 = floor(x_p) (wrapped on periodic axes) and weights (N, 8) with
    W = prod_d [a_d s_d + (1 - a_d)(1 - s_d)], corner index a = 4 a_x + 2 a_y + a_z (P3.2).
    A particle whose 8 nodes are all solid (it sits in a staircase notch, or overlaps the
    cylindrical particle wall, which does not coincide with the fluid's staircase, P7.1) is
    given to its nearest fluid node within the 4 x 4 x 4 neighbourhood, stored as a single
    corner of weight 1 with the base moved there, so deposit and back-coupling stay exact.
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
        base[p, 0] = _wrap(i0, nx, periodic[0])
        base[p, 1] = _wrap(j0, ny, periodic[1])
        base[p, 2] = _wrap(k0, nz, periodic[2])
        total = 0.0
        for a in range(8):
            ax = (a >> 2) & 1
            ay = (a >> 1) & 1
            az = a & 1
            i = _wrap(i0 + ax, nx, periodic[0])
            j = _wrap(j0 + ay, ny, periodic[1])
            k = _wrap(k0 + az, nz, periodic[2])
            w = ((sx if ax else 1.0 - sx) * (sy if ay else 1.0 - sy) * (sz if az else 1.0 - sz))
            if solid[i, j, k]:
                w = 0.0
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
            # corner a = 0 of a base placed on the nearest fluid node
            base[p, 0] = bi
            base[p, 1] = bj
            base[p, 2] = bk
            weights[p, 0] = 1.0
    return orphans


@njit(cache=True)
def _corner(base, p, a, shape, periodic):
    i = _wrap(base[p, 0] + ((a >> 2) & 1), shape[0], periodic[0])
    j = _wrap(base[p, 1] + ((a >> 1) & 1), shape[1], periodic[1])
    k = _wrap(base[p, 2] + (a & 1), shape[2], periodic[2])
    return i, j, k


@njit(cache=True)
def deposit_volume(base, weights, volume, periodic, phi):
    """phi_n = sum_p W_np V_p (V_cell = 1, P3.2). Overwrites phi. Serial scatter: 8 N adds, no races."""
    phi[...] = 0.0
    shape = phi.shape
    for p in range(base.shape[0]):
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                i, j, k = _corner(base, p, a, shape, periodic)
                phi[i, j, k] += w * volume[p]


@njit(cache=True, parallel=True)
def self_volume_fraction(weights, volume, out):
    """The share of phi_p that is the particle's own volume: V_p sum_a W_a^2 (P3.2 self-volume)."""
    for p in prange(weights.shape[0]):
        s = 0.0
        for a in range(8):
            s += weights[p, a] * weights[p, a]
        out[p] = volume[p] * s


@njit(cache=True, parallel=True)
def interpolate_scalar(field, base, weights, periodic, out):
    """out_p = sum_a W_a field[node_a] (P3.5)."""
    shape = field.shape
    for p in prange(base.shape[0]):
        s = 0.0
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                i, j, k = _corner(base, p, a, shape, periodic)
                s += w * field[i, j, k]
        out[p] = s


@njit(cache=True, parallel=True)
def interpolate_vector(field, base, weights, periodic, out):
    """out_p,d = sum_a W_a field[d, node_a] for a (3, nx, ny, nz) field (P3.5)."""
    shape = field.shape[1:]
    for p in prange(base.shape[0]):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                i, j, k = _corner(base, p, a, shape, periodic)
                s0 += w * field[0, i, j, k]
                s1 += w * field[1, i, j, k]
                s2 += w * field[2, i, j, k]
        out[p, 0] = s0
        out[p, 1] = s1
        out[p, 2] = s2


@njit(cache=True)
def spread_reaction_force(base, weights, fluid_on_particle, phi, periodic, force):
    """Back-coupling (P3.1, P3.4): F_n = -sum_p W_np F_h,p / (1 - phi_n), added to ``force``.

    F_h is the force of the fluid on the particle; its reaction acts on the interstitial fluid, a
    fraction (1 - phi_n) of the node's volume, hence the division. The (clipped) phi used here is
    the same one the caller uses in any momentum check, so sum_n (1 - phi_n) F_n = -sum_p F_h
    exactly. Serial scatter (no write races)."""
    shape = phi.shape
    for p in range(base.shape[0]):
        for a in range(8):
            w = weights[p, a]
            if w != 0.0:
                i, j, k = _corner(base, p, a, shape, periodic)
                inv = 1.0 / (1.0 - min(phi[i, j, k], MAX_SOLIDS_FRACTION))
                force[0, i, j, k] -= w * fluid_on_particle[p, 0] * inv
                force[1, i, j, k] -= w * fluid_on_particle[p, 1] * inv
                force[2, i, j, k] -= w * fluid_on_particle[p, 2] * inv


@njit(cache=True)
def _neighbour_value(field, solid, i, j, k, di, dj, dk, periodic, own):
    """field at (i+di, j+dj, k+dk); ``own`` where that node is solid or outside a closed axis.

    Substituting the node's own value gives the zero-normal-gradient wall condition of P3.3."""
    nx, ny, nz = solid.shape
    ii = i + di
    jj = j + dj
    kk = k + dk
    if periodic[0]:
        ii %= nx
    elif ii < 0 or ii >= nx:
        return own
    if periodic[1]:
        jj %= ny
    elif jj < 0 or jj >= ny:
        return own
    if periodic[2]:
        kk %= nz
    elif kk < 0 or kk >= nz:
        return own
    if solid[ii, jj, kk]:
        return own
    return field[ii, jj, kk]


@njit(cache=True, parallel=True)
def volume_mass_source(phi, phi_previous, velocity, density, solid, periodic, out):
    """f_phi = rho/(1 - phi) (dphi/dt + u . grad phi), P3.1 with the corrected sign (section 11.1).

    dphi/dt = phi^n - phi^(n-1); grad phi by central differences with zero normal gradient at
    walls (P3.3). Added as the mass source of the LB step, it makes the fluid diverge away from
    where solids accumulate, which keeps the mixture volume flux uniform (physics.md test 8)."""
    nx, ny, nz = phi.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                if solid[i, j, k]:
                    out[i, j, k] = 0.0
                    continue
                c = phi[i, j, k]
                gx = 0.5 * (_neighbour_value(phi, solid, i, j, k, 1, 0, 0, periodic, c)
                            - _neighbour_value(phi, solid, i, j, k, -1, 0, 0, periodic, c))
                gy = 0.5 * (_neighbour_value(phi, solid, i, j, k, 0, 1, 0, periodic, c)
                            - _neighbour_value(phi, solid, i, j, k, 0, -1, 0, periodic, c))
                gz = 0.5 * (_neighbour_value(phi, solid, i, j, k, 0, 0, 1, periodic, c)
                            - _neighbour_value(phi, solid, i, j, k, 0, 0, -1, periodic, c))
                material = (c - phi_previous[i, j, k] + velocity[0, i, j, k] * gx
                            + velocity[1, i, j, k] * gy + velocity[2, i, j, k] * gz)
                out[i, j, k] = density[i, j, k] / (1.0 - min(c, MAX_SOLIDS_FRACTION)) * material


@njit(cache=True)
def _neighbours(idx, size, periodic):
    """Indices and 1/spacing of the central difference at idx along one axis.

    Periodic axes wrap; at the ends of a closed axis the difference becomes one-sided."""
    up = idx + 1
    down = idx - 1
    scale = 0.5
    if periodic:
        up = up % size
        down = down % size
    else:
        if up >= size:
            up = idx
            scale = 1.0
        if down < 0:
            down = idx
            scale = 1.0
    return np.int64(up), np.int64(down), np.float64(scale)


@njit(cache=True)
def _gradient(field, d, i, j, k, periodic):
    """(d/dx, d/dy, d/dz) of component d of a (3, nx, ny, nz) field at node (i, j, k).

    Solid nodes carry u = 0 (no-slip walls, P3.5), so they enter the differences as they are."""
    _, nx, ny, nz = field.shape
    iu, idn, sx = _neighbours(i, nx, periodic[0])
    ju, jdn, sy = _neighbours(j, ny, periodic[1])
    ku, kdn, sz = _neighbours(k, nz, periodic[2])
    return (sx * (field[d, iu, j, k] - field[d, idn, j, k]),
            sy * (field[d, i, ju, k] - field[d, i, jdn, k]),
            sz * (field[d, i, j, ku] - field[d, i, j, kdn]))


@njit(cache=True, parallel=True)
def vorticity_and_material_acceleration(velocity, velocity_previous, solid, periodic,
                                        vorticity, material_acceleration):
    """Nodal w = curl u and Du/Dt = (u^n - u^(n-1)) + (u^n . grad) u^n by central differences (P3.5)."""
    nx, ny, nz = solid.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                if solid[i, j, k]:
                    for d in range(3):
                        vorticity[d, i, j, k] = 0.0
                        material_acceleration[d, i, j, k] = 0.0
                    continue
                dudx, dudy, dudz = _gradient(velocity, 0, i, j, k, periodic)
                dvdx, dvdy, dvdz = _gradient(velocity, 1, i, j, k, periodic)
                dwdx, dwdy, dwdz = _gradient(velocity, 2, i, j, k, periodic)
                vorticity[0, i, j, k] = dwdy - dvdz
                vorticity[1, i, j, k] = dudz - dwdx
                vorticity[2, i, j, k] = dvdx - dudy
                ux = velocity[0, i, j, k]
                uy = velocity[1, i, j, k]
                uz = velocity[2, i, j, k]
                material_acceleration[0, i, j, k] = (ux - velocity_previous[0, i, j, k]
                                                     + ux * dudx + uy * dudy + uz * dudz)
                material_acceleration[1, i, j, k] = (uy - velocity_previous[1, i, j, k]
                                                     + ux * dvdx + uy * dvdy + uz * dvdz)
                material_acceleration[2, i, j, k] = (uz - velocity_previous[2, i, j, k]
                                                     + ux * dwdx + uy * dwdy + uz * dwdz)


@njit(cache=True, parallel=True)
def exchange_force(fluid_on_particle, fluid_acceleration, particle_acceleration, fluid_mass,
                   stress_gradient_removed, added_mass_removed, out):
    """The part of F_h whose reaction the fluid receives (P3.4, with two measured amendments).

    F_h = V_p [f_D + f_LS + f_LR + rho_f ((1 + C_M) Du/Dt - C_M dv_p/dt)] (P4). With
    ``fluid_mass`` = rho_f V_p, s = ``stress_gradient_removed`` (1 or 0) and
    c = ``added_mass_removed`` (C_M or 0):

        out = F_h - fluid_mass [s Du/Dt + c (Du/Dt - dv_p/dt)]

    - Stress gradient (removed whenever the bead feels it): rho_f V_p Du/Dt is the force of the
      undisturbed fluid's pressure and viscous stresses on the bead. The interstitial momentum
      equation (P3.1) already carries -grad p + div(tau) over the fluid volume, so in the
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


@njit(cache=True)
def _face_neighbour(i, j, k, d, shape, periodic):
    """Index of face neighbour d (0-5: +x, -x, +y, -y, +z, -z); -1 components when outside.

    Indices are cast to int64: a prange index may be unsigned, and unsigned + signed is a
    float in numba."""
    i = np.int64(i)
    j = np.int64(j)
    k = np.int64(k)
    step = np.int64(1) if d % 2 == 0 else np.int64(-1)
    axis = d // 2
    ii = i + step if axis == 0 else i
    jj = j + step if axis == 1 else j
    kk = k + step if axis == 2 else k
    if periodic[0]:
        ii %= shape[0]
    if periodic[1]:
        jj %= shape[1]
    if periodic[2]:
        kk %= shape[2]
    if ii < 0 or ii >= shape[0] or jj < 0 or jj >= shape[1] or kk < 0 or kk >= shape[2]:
        return -1, -1, -1
    return ii, jj, kk


@njit(cache=True, parallel=True)
def smooth_momentum_exchange(force, phi, solid, periodic, share, scratch):
    """Diffuse the back-coupling momentum over face neighbours, conserving it exactly.

    The momentum a node receives is G_n = (1 - phi_n) F_n. Each fluid node exchanges a
    ``share`` of the difference of G with each fluid face neighbour (one explicit diffusion
    step, pairwise antisymmetric, so sum_n G_n and hence sum_n (1 - phi_n) F_n = -sum_p F_h
    are unchanged), then F_n = G_n / (1 - phi_n). Without it, the renormalised weights next
    to the staircase wall pile several beads' reaction onto single nodes (phi_n up to 0.7), and
    that grid-scale force drove a growing local flow in dense beds (docs/coupling.md); the
    diffusion-based smoothing of coupling fields is standard in CFD-DEM (Capecelatro &
    Desjardins 2013, J. Comput. Phys. 238:1; Sun & Xiao 2015, J. Comput. Phys. 301:289)."""
    nc, nx, ny, nz = force.shape
    shape = (nx, ny, nz)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                for c in range(nc):
                    scratch[c, i, j, k] = force[c, i, j, k] * (
                        1.0 - min(phi[i, j, k], MAX_SOLIDS_FRACTION))
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                if solid[i, j, k]:
                    continue
                fluid_fraction = 1.0 - min(phi[i, j, k], MAX_SOLIDS_FRACTION)
                for c in range(nc):
                    own = scratch[c, i, j, k]
                    total = own
                    for d in range(6):
                        ii, jj, kk = _face_neighbour(i, j, k, d, shape, periodic)
                        if ii < 0 or solid[ii, jj, kk]:
                            continue
                        total += share * (scratch[c, ii, jj, kk] - own)
                    force[c, i, j, k] = total / fluid_fraction


@njit(cache=True, parallel=True)
def relax_in_time(filtered, raw, weight):
    """filtered <- filtered + weight (raw - filtered): an exponential moving average over about
    1/weight steps, in place, on fields of any shape."""
    flat_f = filtered.reshape(-1)
    flat_r = raw.reshape(-1)
    for n in prange(flat_f.size):
        flat_f[n] += weight * (flat_r[n] - flat_f[n])


class CouplingWorkspace:
    """Per-step scratch arrays of the coupling, allocated once (structure of arrays).

    ``update_weights`` must be called after the particles move; the other methods reuse the
    weights. ``periodic`` is a (3,) bool array: z-periodic columns for verification, closed pipe
    otherwise."""

    def __init__(self, solid: np.ndarray, n_particles: int, periodic=(False, False, False),
                 dtype=np.float64):
        self.solid = np.ascontiguousarray(solid, dtype=np.bool_)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        shape = self.solid.shape
        self.base = np.zeros((n_particles, 3), dtype=np.int64)
        self.weights = np.zeros((n_particles, 8), dtype=np.float64)
        self.phi = np.zeros(shape, dtype=np.float64)
        self.phi_previous = np.zeros(shape, dtype=np.float64)
        self.vorticity = np.zeros((3,) + shape, dtype=dtype)
        self.material_acceleration = np.zeros((3,) + shape, dtype=dtype)
        self.material_acceleration_filtered = np.zeros((3,) + shape, dtype=dtype)
        self.force_scratch = np.zeros((3,) + shape, dtype=dtype)
        self.velocity_previous = np.zeros((3,) + shape, dtype=dtype)

    def update_weights(self, position: np.ndarray) -> None:
        orphans = trilinear_weights(position, self.solid, self.periodic, self.base, self.weights)
        if orphans:
            raise RuntimeError(f"{orphans} particle(s) have no fluid node among their 8 "
                               "neighbours: a particle left the fluid domain")

    def deposit(self, volume: np.ndarray) -> None:
        """Shift phi^n to phi^(n-1) and deposit the new phi^n (P3.6 step 1)."""
        self.phi_previous, self.phi = self.phi, self.phi_previous
        deposit_volume(self.base, self.weights, volume, self.periodic, self.phi)
