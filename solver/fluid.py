"""LES lattice-Boltzmann fluid: the fused pull-stream + collide kernel and ``FluidSolver``.

Model (docs/model.md §1.2-1.4, 2, 7.2, 7.3):

* populations ``f`` of shape (Q, nx, ny, nz), C-order, z contiguous, stored as their deviation
  f - w rho_0 from the fluid at rest (``FluidSolver.population_deviation``: float32 then keeps
  the paper's tiny viscous changes); post-collision values are
  stored, and one step gathers them from x - c_i (half-way bounce-back where the source node is
  solid; the shift is the same for opposite directions), applies the open-end closures,
  collides and writes the new post-collision values to a second array (A-B scheme, one read
  and one write of every population per step);
* collision: regularized BGK (Latt & Chopard 2006) written with the lattice's fourth-moment
  constant lambda, Guo forcing with the first-order non-equilibrium term kept (momentum gain is
  exactly F per step, docs/model.md §1.3 step 3), mass source S^m = f_phi f^eq(1, u) (docs/model.md §3.1);
  default "hybrid": the second-order non-equilibrium is blended with the finite-difference
  stress from the previous step's velocity (sigma = 0.99; docs/model.md §7.2), which removes the
  grid-scale transverse noise the plain regularized scheme grows at tau_0 - 1/2 = 3e-5;
* Smagorinsky LES with the local stress, tau_eff from the closed-form quadratic (docs/model.md §2);
* inlet forcing plane F = 2 rho (u_in - u*) (docs/model.md §7.2), layer 0 closed by non-equilibrium
  extrapolation with the *bare* momentum of layer 1, outlet anchored at rho_0 by
  non-equilibrium extrapolation (docs/model.md §7.3), or the paper's literal zero-gradient copies.

Performance layout: ``parallel=True`` over chunks of (i, j) columns, one chunk per thread; every
column is processed in z blocks of ``BLOCK`` nodes through one thread-local scratch array of
constant shape. Gathering each population's z-run into the scratch is a contiguous copy, and the
collision loop then reads and writes only the scratch, whose strides LLVM knows at compile time:
that is what lets it vectorize the collision (a direct pull kernel on the (Q, nx, ny, nz) arrays
is refused with "too many memory checks needed", conventions.md). Fully solid columns are skipped.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange

from .lattice import MOVING_VELOCITIES, REFERENCE_DENSITY, Lattice, get_lattice
from .prefetch import CACHE_LINE_BYTES, prefetch_read

__all__ = ["FluidSolver", "COLLISIONS", "fused_step"]

COLLISIONS = ("hybrid", "regularized", "bgk")

# z nodes per block; scratch rows (see the R_* indices). 56 rows x 128 nodes x 8 bytes = 57 KiB:
# L2-resident. Measured on the 28x28x128 pipe (1 thread, f64): 124 ns/node at BLOCK = 32,
# 115 at 64, 98 at 128 -- longer runs per population stream let the hardware prefetcher work.
BLOCK = 128
R_FIN = 0  # 19 rows: gathered (post-streaming) populations; row 0 = rest (zero on FCHC18)
R_FOUT = 19  # 19 rows: post-collision populations
R_FX, R_FY, R_FZ = 38, 39, 40  # user force density
R_PHI = 41  # mass source f_phi
R_GAIN = 42  # 1 on the inlet forcing plane, 0 elsewhere
R_UIN = 43  # inlet target velocity (z component)
R_SXX, R_SYY, R_SZZ, R_SXY, R_SXZ, R_SYZ = 44, 45, 46, 47, 48, 49  # finite-difference strain
R_RHO, R_UX, R_UY, R_UZ, R_NUT = 50, 51, 52, 53, 54
R_FLUID = 55  # 1 on fluid nodes of the block, 0 on solids
NROWS = 56
# rows the collision's three loops hand values on in, each reused once its input is spent:
# the total force overwrites the user force, the blended stress the strain; the
# post-collision rows hold the raw non-equilibrium stress and 1/rho until the third loop
R_DRHO = R_GAIN
R_OMEGA = R_UIN
R_MXX, R_MYY, R_MZZ, R_MXY, R_MXZ, R_MYZ = R_SXX, R_SYY, R_SZZ, R_SXY, R_SXZ, R_SYZ
R_NXX, R_NYY, R_NZZ, R_NXY, R_NXZ, R_NYZ, R_INV_RHO = range(R_FOUT, R_FOUT + 7)

# Scalar parameters travel in one array of the population dtype, so a float32 run does not
# promote to float64 through Python-float literals.
(P_ONE, P_HALF, P_TWO, P_ZERO, P_CS2, P_INV_CS2, P_INV_LAM, P_INV_2LAM, P_EQ_ISO, P_KAPPA,
 P_TAU0, P_SMAG, P_SIGMA, P_W0, P_WA, P_WD, P_RHO0, P_RAMP, P_RHO_OUT) = range(19)
NPARAMS = 19

#: Plain BGK (a verification operator) is refused below this relaxation time (docs/model.md §1).
MIN_BGK_TAU = 0.55

CLOSURE_EXTRAPOLATION = 0
CLOSURE_ZERO_GRADIENT = 1

# No fast-math at all. With LLVM's "reassoc" the same source gave round-off-different
# populations (1e-15 on the first step, chaotic 1e-7 in a bed after 0.3 s) when compiled fresh
# and when loaded from numba's cache, so a run's result depended on whether the cache was warm;
# with {"nsz", "arcp", "contract"} a 5e-17 difference still appeared at step 22 of the tiny bed.
# Without fast-math, coupled steps are bit-identical cold and warm; its cost: docs/performance.md.
_FASTMATH = False


@njit(cache=True, inline="always")
def _source_index(index, shift, size, periodic):
    """(index - shift, inside): wrapped on a periodic axis; outside a non-periodic one the
    unwrapped index and inside = False (the source is a wall: bounce-back)."""
    source = index - shift
    if source < 0 or source >= size:
        if periodic:
            return source % size, True
        return source, False
    return source, True


@njit(cache=True, inline="always")
def _neighbour(index, step, size, periodic, one, zero):
    """(index + step, weight) for step +-1, for the finite-difference strain: wrapped on a
    periodic axis; past a wall-less edge the node itself with weight 0 (one-sided difference)."""
    neighbour = index + step
    if neighbour >= size:
        if periodic:
            return 0, one
        return index, zero
    if neighbour < 0:
        if periodic:
            return size - 1, one
        return index, zero
    return neighbour, one


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _gather_one(f_src, solid, column_class, wall_u, has_wall_u, c, w, opp, q, i, j, k, pflags, prm):
    """Post-streaming population q at node (i, j, k): pull from (i, j, k) - c_q, half-way
    bounce-back f_q = f*_opp(q)(x) (+ 2 w rho0 c.u_w / c_s^2 for a moving wall) where the source
    is solid or outside a non-periodic axis. Scalar; used at block edges and for the closures."""
    nx, ny, nz = solid.shape
    si, inside_i = _source_index(i, c[q, 0], nx, pflags[0])
    sj, inside_j = _source_index(j, c[q, 1], ny, pflags[1])
    sk, inside_k = _source_index(k, c[q, 2], nz, pflags[2])
    inside = inside_i and inside_j and inside_k
    if inside and not solid[si, sj, sk]:
        return f_src[q, si, sj, sk]
    value = f_src[opp[q], i, j, k]
    if inside and has_wall_u and column_class[si, sj] != 0:
        cu = c[q, 0] * wall_u[0, si, sj] + c[q, 1] * wall_u[1, si, sj] + c[q, 2] * wall_u[2, si, sj]
        value += prm[P_TWO] * w[q] * prm[P_RHO0] * cu * prm[P_INV_CS2]
    return value


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _equilibrium_deviation(q, drho, ux, uy, uz, c, w, prm):
    """f_q^eq(rho, u) - w_q rho_0, with rho = rho_0 + drho: w [drho + rho (c.u/c_s^2
    + ((c.u)^2 - c_s^2 u.u)/(2 lambda))] (docs/model.md §1.2), in the stored (shifted) form."""
    cu = c[q, 0] * ux + c[q, 1] * uy + c[q, 2] * uz
    usq = ux * ux + uy * uy + uz * uz
    rho = prm[P_RHO0] + drho
    return w[q] * (drho + rho * (cu * prm[P_INV_CS2] + (cu * cu - prm[P_CS2] * usq) * prm[P_INV_2LAM]))


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _forcing_stress(ux, uy, uz, fx, fy, fz, half):
    """The symmetric (u F + F u)/2 of Guo's forcing term (docs/model.md §1.3), xx yy zz xy xz yz."""
    return (ux * fx, uy * fy, uz * fz, half * (ux * fy + uy * fx), half * (ux * fz + uz * fx),
            half * (uy * fz + uz * fy))


@njit(cache=True, inline="always")
def _symmetric_tensor_rows(s, first, kk):
    """xx yy zz xy xz yz of a symmetric tensor held in six consecutive scratch rows."""
    return (s[first, kk], s[first + 1, kk], s[first + 2, kk], s[first + 3, kk], s[first + 4, kk],
            s[first + 5, kk])


@njit(cache=True, inline="always")
def _handed_on_state(s, kk):
    """Density, Guo velocity and total force of scratch node kk, as the collision's first loop
    left them for the other two."""
    return (s[R_RHO, kk], s[R_UX, kk], s[R_UY, kk], s[R_UZ, kk], s[R_FX, kk], s[R_FY, kk],
            s[R_FZ, kk])


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _node_moments(values, c, nq):
    """(sum f, sum c f): of the stored deviations, the density deviation and the momentum."""
    rho = values[0] * 0
    jx = rho
    jy = rho
    jz = rho
    for q in range(nq):
        rho += values[q]
        jx += c[q, 0] * values[q]
        jy += c[q, 1] * values[q]
        jz += c[q, 2] * values[q]
    return rho, jx, jy, jz


@njit(cache=True, inline="always")
def _prefetch_column_sources(f_src, column_class, c, opp, i, j, line):
    """Prefetch the rows the gather of column (i, j) pulls: f_q from column (i, j) - c_q,
    or the column's own f_opp(q) where that column is solid or outside (bounce-back). The gather
    reads 19 rows from 9 columns, more streams than the hardware prefetcher follows: asked for
    one column ahead, the fluid kernel took 0.96 of its time on the paper bed (1 thread, float32,
    caches evicted before each call) and 0.92 (median) with a memory-bound process beside it."""
    nx, ny = column_class.shape
    nz = f_src.shape[3]
    for q in range(c.shape[0]):
        si = i - c[q, 0]
        sj = j - c[q, 1]
        if si < 0 or si >= nx or sj < 0 or sj >= ny or column_class[si, sj] == 1:
            # (a periodic wrap is not followed: the hint then names the own row, still in range)
            for k in range(0, nz, line):
                prefetch_read(f_src, (opp[q], i, j, k))
        else:
            for k in range(0, nz, line):
                prefetch_read(f_src, (q, si, sj, k))


# ---- the phases of one block of one column, in the order _fused_step calls them


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _gather_block(s, f_src, solid, column_class, wall_u, has_wall_u, c, cf, w, opp, row_offset,
                  pflags, prm, i, j, k0, n, skip_first, skip_last):
    """Gather phase (docs/model.md §7.1): pull the block's post-streaming populations into the
    scratch rows R_FIN, with half-way bounce-back where the source is solid. ``skip_first`` /
    ``skip_last`` leave the unknown end populations of an open end to the closures."""
    nq = c.shape[0]
    nx, ny, nz = solid.shape
    two = prm[P_TWO]
    zero = prm[P_ZERO]
    inv_cs2 = prm[P_INV_CS2]
    for q in range(nq):
        row = R_FIN + q + row_offset
        cz = c[q, 2]
        si, inside_i = _source_index(i, c[q, 0], nx, pflags[0])
        sj, inside_j = _source_index(j, c[q, 1], ny, pflags[1])
        inside = inside_i and inside_j
        src_class = 1
        if inside:
            src_class = column_class[si, sj]
        wall_term = zero
        if inside and has_wall_u and src_class != 0:
            wall_term = two * w[q] * prm[P_RHO0] * inv_cs2 * (
                cf[q, 0] * wall_u[0, si, sj] + cf[q, 1] * wall_u[1, si, sj]
                + cf[q, 2] * wall_u[2, si, sj])
        lo = max(0, cz - k0)
        hi = min(n, nz + cz - k0)
        off = k0 - cz
        # sliced views keep every loop index provably non-negative: numba's
        # negative-index wraparound select would otherwise defeat vectorization
        m = hi - lo
        srow = s[row, lo:hi]
        if src_class == 0:
            src = f_src[q, si, sj, lo + off:hi + off]
            for kk in range(m):
                srow[kk] = src[kk]
        elif src_class == 1:
            own = f_src[opp[q], i, j, k0 + lo:k0 + hi]
            for kk in range(m):
                srow[kk] = own[kk] + wall_term
        else:
            src = f_src[q, si, sj, lo + off:hi + off]
            own = f_src[opp[q], i, j, k0 + lo:k0 + hi]
            msrc = solid[si, sj, lo + off:hi + off]
            for kk in range(m):
                srow[kk] = own[kk] + wall_term if msrc[kk] else src[kk]
        # block edges whose source lies beyond the z ends (periodic wrap or closed end);
        # at an open end these are the unknown populations (c_z > 0 at the inlet,
        # c_z < 0 at the outlet) that the closures below write. Gathering them there
        # anyway cost 10 % of the paper pipe's step (scalar, one call per column for
        # each population with c_z != 0).
        if lo > 0 and not skip_first:
            s[row, 0] = _gather_one(f_src, solid, column_class, wall_u, has_wall_u,
                                    c, w, opp, q, i, j, k0, pflags, prm)
        if hi < n and not skip_last:
            s[row, n - 1] = _gather_one(f_src, solid, column_class, wall_u, has_wall_u,
                                        c, w, opp, q, i, j, k0 + n - 1, pflags, prm)


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _inlet_closure(s, neighbour, c, cf, w, row_offset, prm, uin_column, closure):
    """Inlet layer 0 (docs/model.md §7.2): its unknown populations (c_z > 0) from layer 1, held
    in scratch node 1, by non-equilibrium extrapolation or by the zero-gradient copy."""
    nq = c.shape[0]
    zero = prm[P_ZERO]
    rho_ref = prm[P_RHO0]
    for q in range(nq):
        neighbour[q] = s[R_FIN + q + row_offset, 1]
    drho1, jx1, jy1, jz1 = _node_moments(neighbour, cf, nq)
    rho1 = rho_ref + drho1
    for q in range(nq):
        if c[q, 2] > 0:
            if closure == CLOSURE_EXTRAPOLATION:
                # bare momentum of layer 1: its Guo velocity is u_in by
                # construction and would reduce this to the zero-gradient copy
                s[R_FIN + q + row_offset, 0] = (
                    _equilibrium_deviation(q, drho1, zero, zero, uin_column, cf, w, prm)
                    + neighbour[q]
                    - _equilibrium_deviation(q, drho1, jx1 / rho1, jy1 / rho1, jz1 / rho1,
                                             cf, w, prm))
            else:
                s[R_FIN + q + row_offset, 0] = neighbour[q]


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _outlet_closure(s, neighbour, f_src, solid, column_class, wall_u, has_wall_u, c, cf, w, opp,
                    row_offset, pflags, prm, i, j, n, closure):
    """Outlet layer nz-1 (docs/model.md §7.3): its unknown populations (c_z < 0) from layer
    nz-2, anchored at the outlet density by non-equilibrium extrapolation, or copied."""
    nq = c.shape[0]
    nz = solid.shape[2]
    rho_ref = prm[P_RHO0]
    drho_anchor = prm[P_RHO_OUT] - rho_ref
    if n >= 2:
        for q in range(nq):
            neighbour[q] = s[R_FIN + q + row_offset, n - 2]
    else:  # a last block of one node (nz = BLOCK m + 1): layer nz-2 is in the one before
        for q in range(nq):
            neighbour[q] = _gather_one(f_src, solid, column_class, wall_u, has_wall_u,
                                       c, w, opp, q, i, j, nz - 2, pflags, prm)
    drho2, jx2, jy2, jz2 = _node_moments(neighbour, cf, nq)
    rho2 = rho_ref + drho2
    ux2 = jx2 / rho2
    uy2 = jy2 / rho2
    uz2 = jz2 / rho2
    for q in range(nq):
        if c[q, 2] < 0:
            if closure == CLOSURE_EXTRAPOLATION:
                s[R_FIN + q + row_offset, n - 1] = (
                    _equilibrium_deviation(q, drho_anchor, ux2, uy2, uz2, cf, w, prm)
                    + neighbour[q]
                    - _equilibrium_deviation(q, drho2, ux2, uy2, uz2, cf, w, prm))
            else:
                s[R_FIN + q + row_offset, n - 1] = neighbour[q]


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _block_inputs(s, force, mass_source, fluidity, solid, i, j, k0, n, own_class, uin_column,
                  has_inlet, k_in, prm):
    """Inputs phase: the user force, the mass source, the inlet plane's gain and target and, in
    mixed columns, the fluid flags, copied into the block's scratch rows."""
    one = prm[P_ONE]
    zero = prm[P_ZERO]
    fx_col = force[0, i, j, k0:k0 + n]
    fy_col = force[1, i, j, k0:k0 + n]
    fz_col = force[2, i, j, k0:k0 + n]
    phi_col = mass_source[i, j, k0:k0 + n]
    fl_col = fluidity[i, j]
    fl_blk = fl_col[k0:k0 + n]
    for kk in range(n):
        s[R_FX, kk] = fx_col[kk]
        s[R_FY, kk] = fy_col[kk]
        s[R_FZ, kk] = fz_col[kk]
        s[R_PHI, kk] = phi_col[kk]
        s[R_GAIN, kk] = zero
        s[R_UIN, kk] = uin_column
    if own_class != 0:  # the fluid flag row is only read by the mixed-column write-back
        for kk in range(n):
            s[R_FLUID, kk] = fl_blk[kk]
    if has_inlet and k0 <= k_in < k0 + n and not solid[i, j, k_in]:
        s[R_GAIN, k_in - k0] = one


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _strain_block(s, u_prev, fluidity, column_class, i, j, k0, n, ip, im, jp, jm, wxp, wxm, wyp,
                  wym, z_periodic, prm):
    """Strain phase (hybrid, docs/model.md §7.2): the finite-difference strain rate of the
    previous step's velocity into rows R_S*: central differences, one-sided next to solids and
    open ends, 0 between two solids."""
    nz = fluidity.shape[2]
    one = prm[P_ONE]
    half = prm[P_HALF]
    zero = prm[P_ZERO]
    fl_col = fluidity[i, j]
    blk = slice(k0, k0 + n)
    ux0 = u_prev[0, i, j, blk]
    uy0 = u_prev[1, i, j, blk]
    uz0 = u_prev[2, i, j, blk]
    uxp = u_prev[0, ip, j, blk]
    uyp = u_prev[1, ip, j, blk]
    uzp = u_prev[2, ip, j, blk]
    uxm = u_prev[0, im, j, blk]
    uym = u_prev[1, im, j, blk]
    uzm = u_prev[2, im, j, blk]
    vxp = u_prev[0, i, jp, blk]
    vyp = u_prev[1, i, jp, blk]
    vzp = u_prev[2, i, jp, blk]
    vxm = u_prev[0, i, jm, blk]
    vym = u_prev[1, i, jm, blk]
    vzm = u_prev[2, i, jm, blk]
    flxp = fluidity[ip, j, blk]
    flxm = fluidity[im, j, blk]
    flyp = fluidity[i, jp, blk]
    flym = fluidity[i, jm, blk]
    interior_column = (wxp * wxm * wyp * wym == one and column_class[ip, j] == 0
                       and column_class[im, j] == 0 and column_class[i, jp] == 0
                       and column_class[i, jm] == 0)
    if interior_column:
        # all four neighbour columns fluid: plain central differences
        for kk in range(n):
            dux_dx = half * (uxp[kk] - uxm[kk])
            duy_dx = half * (uyp[kk] - uym[kk])
            duz_dx = half * (uzp[kk] - uzm[kk])
            dux_dy = half * (vxp[kk] - vxm[kk])
            duy_dy = half * (vyp[kk] - vym[kk])
            duz_dy = half * (vzp[kk] - vzm[kk])
            s[R_SXX, kk] = dux_dx
            s[R_SYY, kk] = duy_dy
            s[R_SXY, kk] = half * (dux_dy + duy_dx)
            s[R_SXZ, kk] = half * duz_dx
            s[R_SYZ, kk] = half * duz_dy
    for kk in range(n if not interior_column else 0):
        ap = wxp * flxp[kk]
        am = wxm * flxm[kk]
        gx = one - half * ap * am
        dux_dx = (ap * (uxp[kk] - ux0[kk]) + am * (ux0[kk] - uxm[kk])) * gx
        duy_dx = (ap * (uyp[kk] - uy0[kk]) + am * (uy0[kk] - uym[kk])) * gx
        duz_dx = (ap * (uzp[kk] - uz0[kk]) + am * (uz0[kk] - uzm[kk])) * gx
        bp = wyp * flyp[kk]
        bm = wym * flym[kk]
        gy = one - half * bp * bm
        dux_dy = (bp * (vxp[kk] - ux0[kk]) + bm * (ux0[kk] - vxm[kk])) * gy
        duy_dy = (bp * (vyp[kk] - uy0[kk]) + bm * (uy0[kk] - vym[kk])) * gy
        duz_dy = (bp * (vzp[kk] - uz0[kk]) + bm * (uz0[kk] - vzm[kk])) * gy
        s[R_SXX, kk] = dux_dx
        s[R_SYY, kk] = duy_dy
        s[R_SXY, kk] = half * (dux_dy + duy_dx)
        s[R_SXZ, kk] = half * duz_dx
        s[R_SYZ, kk] = half * duz_dy
    # z derivatives: interior of the column vectorizes, the two ends are scalar
    lo = 0
    hi = n
    if k0 == 0:
        lo = 1
    if k0 + n == nz:
        hi = n - 1
    m = hi - lo
    if m > 0:
        zs = slice(k0 + lo - 1, k0 + hi + 1)  # the interior plus one halo node each side
        uxz = u_prev[0, i, j, zs]
        uyz = u_prev[1, i, j, zs]
        uzz = u_prev[2, i, j, zs]
        flz = fl_col[zs]
        sxz = s[R_SXZ, lo:hi]
        syz = s[R_SYZ, lo:hi]
        szz = s[R_SZZ, lo:hi]
        for kk in range(m):
            cp = flz[kk + 2]
            cm = flz[kk]
            gz = one - half * cp * cm
            szz[kk] = (cp * (uzz[kk + 2] - uzz[kk + 1]) + cm * (uzz[kk + 1] - uzz[kk])) * gz
            sxz[kk] += half * (cp * (uxz[kk + 2] - uxz[kk + 1]) + cm * (uxz[kk + 1] - uxz[kk])) * gz
            syz[kk] += half * (cp * (uyz[kk + 2] - uyz[kk + 1]) + cm * (uyz[kk + 1] - uyz[kk])) * gz
    uxc = u_prev[0, i, j]
    uyc = u_prev[1, i, j]
    uzc = u_prev[2, i, j]
    for kk in range(n):
        if kk >= lo and kk < hi:
            continue
        k = k0 + kk
        kp, cp = _neighbour(k, 1, nz, z_periodic, one, zero)
        km, cm = _neighbour(k, -1, nz, z_periodic, one, zero)
        cp = cp * fl_col[kp]
        cm = cm * fl_col[km]
        gz = one - half * cp * cm
        s[R_SZZ, kk] = (cp * (uzc[kp] - uzc[k]) + cm * (uzc[k] - uzc[km])) * gz
        s[R_SXZ, kk] += half * (cp * (uxc[kp] - uxc[k]) + cm * (uxc[k] - uxc[km])) * gz
        s[R_SYZ, kk] += half * (cp * (uyc[kp] - uyc[k]) + cm * (uyc[k] - uyc[km])) * gz


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _moments_and_velocity(s, n, prm):
    """Moments phase (docs/model.md §1.2, 1.3, 7.2): density, momentum, the total force (the
    inlet plane's 2 rho (u_in - u*) where the gain is 1), the Guo velocity and the raw
    non-equilibrium second moment of every node of the block."""
    one = prm[P_ONE]
    half = prm[P_HALF]
    two = prm[P_TWO]
    cs2 = prm[P_CS2]
    eq_iso = prm[P_EQ_ISO]
    rho_ref = prm[P_RHO0]
    for kk in range(n):
        f0 = s[0, kk]
        f1 = s[1, kk]
        f2 = s[2, kk]
        f3 = s[3, kk]
        f4 = s[4, kk]
        f5 = s[5, kk]
        f6 = s[6, kk]
        f7 = s[7, kk]
        f8 = s[8, kk]
        f9 = s[9, kk]
        f10 = s[10, kk]
        f11 = s[11, kk]
        f12 = s[12, kk]
        f13 = s[13, kk]
        f14 = s[14, kk]
        f15 = s[15, kk]
        f16 = s[16, kk]
        f17 = s[17, kk]
        f18 = s[18, kk]
        # rows 1..18 follow MOVING_VELOCITIES
        sx = f1 + f2
        sy = f3 + f4
        sz = f5 + f6
        dxy = f7 + f8 + f9 + f10
        dxz = f11 + f12 + f13 + f14
        dyz = f15 + f16 + f17 + f18
        # the stored values are f - w rho_0 (FluidSolver): their sum is rho - rho_0,
        # their second moment Pi - rho_0 c_s^2 I; the first moment is j itself
        drho = f0 + sx + sy + sz + dxy + dxz + dyz
        rho = rho_ref + drho
        jx = (f1 - f2) + (f7 - f8) + (f9 - f10) + (f11 - f12) + (f13 - f14)
        jy = (f3 - f4) + (f7 - f8) - (f9 - f10) + (f15 - f16) + (f17 - f18)
        jz = (f5 - f6) + (f11 - f12) - (f13 - f14) + (f15 - f16) - (f17 - f18)
        pxx = sx + dxy + dxz
        pyy = sy + dxy + dyz
        pzz = sz + dxz + dyz
        pxy = (f7 + f8) - (f9 + f10)
        pxz = (f11 + f12) - (f13 + f14)
        pyz = (f15 + f16) - (f17 + f18)
        # total force: the inlet plane overrides it with 2 rho (u_in - u*) (docs/model.md §7.2)
        g = s[R_GAIN, kk]
        keep = one - g
        fx = keep * s[R_FX, kk] - g * two * jx
        fy = keep * s[R_FY, kk] - g * two * jy
        fz = keep * s[R_FZ, kk] + g * two * (rho * s[R_UIN, kk] - jz)
        inv_rho = one / rho
        ux = (jx + half * fx) * inv_rho
        uy = (jy + half * fy) * inv_rho
        uz = (jz + half * fz) * inv_rho
        usq = ux * ux + uy * uy + uz * uz
        # raw non-equilibrium second moment against f^eq(rho, u) (docs/model.md §1.2, 1.3);
        # iso is the isotropic part of Pi^eq less the stored rho_0 c_s^2
        iso = drho * cs2 + rho * eq_iso * usq
        nxx = pxx - iso - rho * ux * ux
        nyy = pyy - iso - rho * uy * uy
        nzz = pzz - iso - rho * uz * uz
        nxy = pxy - rho * ux * uy
        nxz = pxz - rho * ux * uz
        nyz = pyz - rho * uy * uz
        s[R_FX, kk] = fx
        s[R_FY, kk] = fy
        s[R_FZ, kk] = fz
        s[R_DRHO, kk] = drho
        s[R_INV_RHO, kk] = inv_rho
        s[R_NXX, kk] = nxx
        s[R_NYY, kk] = nyy
        s[R_NZZ, kk] = nzz
        s[R_NXY, kk] = nxy
        s[R_NXZ, kk] = nxz
        s[R_NYZ, kk] = nyz
        s[R_RHO, kk] = rho
        s[R_UX, kk] = ux
        s[R_UY, kk] = uy
        s[R_UZ, kk] = uz


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _eddy_viscosity(s, n, prm):
    """Eddy-viscosity phase (docs/model.md §2, 7.2): Smagorinsky relaxation time from the
    forcing-corrected stress, and the hybrid blend of the stress with the finite-difference one."""
    one = prm[P_ONE]
    half = prm[P_HALF]
    two = prm[P_TWO]
    kappa = prm[P_KAPPA]
    tau0 = prm[P_TAU0]
    tau0sq = tau0 * tau0
    smag = prm[P_SMAG]
    sigma = prm[P_SIGMA]
    one_m_sigma = one - sigma
    for kk in range(n):
        rho, ux, uy, uz, fx, fy, fz = _handed_on_state(s, kk)
        inv_rho = s[R_INV_RHO, kk]
        nxx, nyy, nzz, nxy, nxz, nyz = _symmetric_tensor_rows(s, R_NXX, kk)
        hxx, hyy, hzz, hxy, hxz, hyz = _forcing_stress(ux, uy, uz, fx, fy, fz, half)
        # Smagorinsky from the forcing-corrected stress (docs/model.md §2)
        qxx = nxx + hxx
        qyy = nyy + hyy
        qzz = nzz + hzz
        qxy = nxy + hxy
        qxz = nxz + hxz
        qyz = nyz + hyz
        qnorm = np.sqrt(two * (qxx * qxx + qyy * qyy + qzz * qzz
                               + two * (qxy * qxy + qxz * qxz + qyz * qyz)))
        tau = half * (tau0 + np.sqrt(tau0sq + smag * qnorm * inv_rho))
        om = one / tau
        # hybrid blend with the finite-difference stress (docs/model.md §7.2; kappa, not
        # c_s^2, so that FCHC18 gets -2 rho nu S as well); sigma = 1 switches it off
        cfd = -two * rho * kappa * tau * one_m_sigma
        mxx = sigma * nxx + cfd * s[R_SXX, kk] - one_m_sigma * hxx
        myy = sigma * nyy + cfd * s[R_SYY, kk] - one_m_sigma * hyy
        mzz = sigma * nzz + cfd * s[R_SZZ, kk] - one_m_sigma * hzz
        mxy = sigma * nxy + cfd * s[R_SXY, kk] - one_m_sigma * hxy
        mxz = sigma * nxz + cfd * s[R_SXZ, kk] - one_m_sigma * hxz
        myz = sigma * nyz + cfd * s[R_SYZ, kk] - one_m_sigma * hyz
        s[R_MXX, kk] = mxx
        s[R_MYY, kk] = myy
        s[R_MZZ, kk] = mzz
        s[R_MXY, kk] = mxy
        s[R_MXZ, kk] = mxz
        s[R_MYZ, kk] = myz
        s[R_OMEGA, kk] = om
        s[R_NUT, kk] = kappa * (tau - tau0)


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _post_collision(s, n, prm):
    """Post-collision phase (docs/model.md §1.3, 1.4, 3.1): f* = f^eq + (1 - omega) f^neq,reg
    + S^F + S^m of every node, into rows R_FOUT (rest first, then MOVING_VELOCITIES)."""
    one = prm[P_ONE]
    half = prm[P_HALF]
    two = prm[P_TWO]
    cs2 = prm[P_CS2]
    inv_cs2 = prm[P_INV_CS2]
    inv_lam = prm[P_INV_LAM]
    inv_2lam = prm[P_INV_2LAM]
    w0 = prm[P_W0]
    wa = prm[P_WA]
    wd = prm[P_WD]
    for kk in range(n):
        drho = s[R_DRHO, kk]
        rho, ux, uy, uz, fx, fy, fz = _handed_on_state(s, kk)
        om = s[R_OMEGA, kk]
        mxx, myy, mzz, mxy, mxz, myz = _symmetric_tensor_rows(s, R_MXX, kk)
        usq = ux * ux + uy * uy + uz * uz
        hxx, hyy, hzz, hxy, hxz, hyz = _forcing_stress(ux, uy, uz, fx, fy, fz, half)
        # f* = f^eq + (1 - om) f^neq,reg + S^F + S^m, all of the form
        # w_q [p0 + c.p1 + c c : p2]; the first-order terms combine to (rho u + F/2)
        # plus f_phi u, i.e. the momentum gain is exactly F (docs/model.md §1.3 step 3)
        a = one - om
        b = one - half * om
        rp = rho + s[R_PHI, kk]
        # p0 less rho_0: the values written are f* - w rho_0 again
        p0 = (drho + s[R_PHI, kk] - rp * cs2 * usq * inv_2lam - a * cs2 * (mxx + myy + mzz) * inv_2lam
              - b * cs2 * (ux * fx + uy * fy + uz * fz) * inv_lam)
        p1x = (rp * ux + half * fx) * inv_cs2
        p1y = (rp * uy + half * fy) * inv_cs2
        p1z = (rp * uz + half * fz) * inv_cs2
        p2xx = (rp * ux * ux + a * mxx + two * b * hxx) * inv_2lam
        p2yy = (rp * uy * uy + a * myy + two * b * hyy) * inv_2lam
        p2zz = (rp * uz * uz + a * mzz + two * b * hzz) * inv_2lam
        p2xy = (rp * ux * uy + a * mxy + two * b * hxy) * inv_2lam
        p2xz = (rp * ux * uz + a * mxz + two * b * hxz) * inv_2lam
        p2yz = (rp * uy * uz + a * myz + two * b * hyz) * inv_2lam
        s[R_FOUT + 0, kk] = w0 * p0
        ex = p0 + p2xx
        ey = p0 + p2yy
        ez = p0 + p2zz
        s[R_FOUT + 1, kk] = wa * (ex + p1x)
        s[R_FOUT + 2, kk] = wa * (ex - p1x)
        s[R_FOUT + 3, kk] = wa * (ey + p1y)
        s[R_FOUT + 4, kk] = wa * (ey - p1y)
        s[R_FOUT + 5, kk] = wa * (ez + p1z)
        s[R_FOUT + 6, kk] = wa * (ez - p1z)
        exy = p0 + p2xx + p2yy
        exz = p0 + p2xx + p2zz
        eyz = p0 + p2yy + p2zz
        txy = two * p2xy
        txz = two * p2xz
        tyz = two * p2yz
        s[R_FOUT + 7, kk] = wd * (exy + txy + p1x + p1y)
        s[R_FOUT + 8, kk] = wd * (exy + txy - p1x - p1y)
        s[R_FOUT + 9, kk] = wd * (exy - txy + p1x - p1y)
        s[R_FOUT + 10, kk] = wd * (exy - txy - p1x + p1y)
        s[R_FOUT + 11, kk] = wd * (exz + txz + p1x + p1z)
        s[R_FOUT + 12, kk] = wd * (exz + txz - p1x - p1z)
        s[R_FOUT + 13, kk] = wd * (exz - txz + p1x - p1z)
        s[R_FOUT + 14, kk] = wd * (exz - txz - p1x + p1z)
        s[R_FOUT + 15, kk] = wd * (eyz + tyz + p1y + p1z)
        s[R_FOUT + 16, kk] = wd * (eyz + tyz - p1y - p1z)
        s[R_FOUT + 17, kk] = wd * (eyz - tyz + p1y - p1z)
        s[R_FOUT + 18, kk] = wd * (eyz - tyz - p1y + p1z)


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _bgk_correction(s, n, cf_full, w_full, prm):
    """Plain BGK (verification only): add (1 - omega)(f - f^eq - f^neq,reg), the
    non-equilibrium the regularization discards. A separate scalar pass keeps this branch out
    of the vectorized collision loop (it cost 8 % there)."""
    one = prm[P_ONE]
    two = prm[P_TWO]
    zero = prm[P_ZERO]
    cs2 = prm[P_CS2]
    inv_cs2 = prm[P_INV_CS2]
    inv_2lam = prm[P_INV_2LAM]
    eq_iso = prm[P_EQ_ISO]
    rho_ref = prm[P_RHO0]
    for kk in range(n):
        rho = s[R_RHO, kk]
        ux = s[R_UX, kk]
        uy = s[R_UY, kk]
        uz = s[R_UZ, kk]
        a = one - s[R_OMEGA, kk]  # the relaxation rate _eddy_viscosity left
        pxx = zero
        pyy = zero
        pzz = zero
        pxy = zero
        pxz = zero
        pyz = zero
        jx = zero
        jy = zero
        jz = zero
        for q in range(19):
            fq = s[R_FIN + q, kk]
            cx = cf_full[q, 0]
            cy = cf_full[q, 1]
            cz = cf_full[q, 2]
            jx += cx * fq
            jy += cy * fq
            jz += cz * fq
            pxx += cx * cx * fq
            pyy += cy * cy * fq
            pzz += cz * cz * fq
            pxy += cx * cy * fq
            pxz += cx * cz * fq
            pyz += cy * cz * fq
        usq = ux * ux + uy * uy + uz * uz
        # moments of the stored f - w rho_0, as in the collision above
        iso = (rho - rho_ref) * cs2 + rho * eq_iso * usq
        # f^eq + f^neq,reg - w rho_0 with the raw Pi^neq: w [A0 + c.A1 + c c : A2]
        a0 = (rho - rho_ref) - rho * cs2 * usq * inv_2lam - cs2 * (pxx + pyy + pzz - (two + one) * iso - rho * usq) * inv_2lam
        for q in range(19):
            cx = cf_full[q, 0]
            cy = cf_full[q, 1]
            cz = cf_full[q, 2]
            proj = w_full[q] * (a0 + (cx * jx + cy * jy + cz * jz) * inv_cs2
                                + ((cx * cx * (pxx - iso) + cy * cy * (pyy - iso) + cz * cz * (pzz - iso))
                                   + two * (cx * cy * pxy + cx * cz * pxz + cy * cz * pyz)) * inv_2lam)
            s[R_FOUT + q, kk] += a * (s[R_FIN + q, kk] - proj)


@njit(cache=True, inline="always", error_model="numpy", fastmath=_FASTMATH)
def _write_back(s, f_dst, u_out, rho_out, nut_out, i, j, k0, n, nq, row_offset, own_class, prm):
    """Write-back phase: the block's post-collision populations, Guo velocity, midpoint density
    and eddy viscosity to the output arrays; solid nodes of mixed columns keep zeros."""
    half = prm[P_HALF]
    zero = prm[P_ZERO]
    if own_class == 0:
        for q in range(nq):
            srow = s[R_FOUT + q + row_offset, :n]
            dst = f_dst[q, i, j, k0:k0 + n]
            for kk in range(n):
                dst[kk] = srow[kk]
        dr = rho_out[i, j, k0:k0 + n]
        dn = nut_out[i, j, k0:k0 + n]
        dx = u_out[0, i, j, k0:k0 + n]
        dy = u_out[1, i, j, k0:k0 + n]
        dz = u_out[2, i, j, k0:k0 + n]
        for kk in range(n):
            # the density of the step's midpoint: the mass source S enters half
            # (as the Guo force does in u). Sum f alone reads S/2 c_s^2 low wherever
            # f_phi > 0, measured as a pressure dip of 1.4e-3 lattice (1.6 W/A) on
            # the layer holding the bed's bottom front.
            dr[kk] = s[R_RHO, kk] + half * s[R_PHI, kk]
            dn[kk] = s[R_NUT, kk]
            dx[kk] = s[R_UX, kk]
            dy[kk] = s[R_UY, kk]
            dz[kk] = s[R_UZ, kk]
    else:
        for q in range(nq):
            row = R_FOUT + q + row_offset
            dst = f_dst[q, i, j]
            for kk in range(n):
                dst[k0 + kk] = s[row, kk] if s[R_FLUID, kk] > half else zero
        for kk in range(n):
            fluid_node = s[R_FLUID, kk] > half
            k = k0 + kk
            rho_out[i, j, k] = s[R_RHO, kk] + half * s[R_PHI, kk] if fluid_node else zero
            nut_out[i, j, k] = s[R_NUT, kk] if fluid_node else zero
            u_out[0, i, j, k] = s[R_UX, kk] if fluid_node else zero
            u_out[1, i, j, k] = s[R_UY, kk] if fluid_node else zero
            u_out[2, i, j, k] = s[R_UZ, kk] if fluid_node else zero




def _fused_step(f_src, f_dst, u_prev, u_out, rho_out, nut_out, force, mass_source,
               solid, fluidity, columns, column_class, wall_u, has_wall_u,
               c, cf, w, opp, row_offset, cf_full, w_full, pflags, hybrid, bgk,
               has_inlet, k_in, u_in, inlet_closure, has_outlet, outlet_closure,
               prm, nthreads, prefetch):
    """One fused step: gather (stream + bounce-back + open-end closures), collide, write.

    f_src holds the post-collision populations of the previous step, f_dst receives the new
    ones; u_prev is the previous step's velocity (hybrid finite-difference strain), u_out,
    rho_out, nut_out receive this collision's Guo velocity, density and eddy viscosity.
    ``columns`` lists the (i, j) columns holding at least one fluid node; ``column_class`` is
    0 (all fluid), 1 (all solid) or 2 (mixed) for every column. ``c`` is the int velocity set,
    ``cf`` the same as floats of the population dtype; ``cf_full``/``w_full`` are the 19
    scratch-row velocities and weights (rest first; weight 0 there on FCHC18). ``prm`` holds the
    scalars (P_*). With ``prefetch`` each column asks for the next column's source rows
    before its own gather (no change to any value).

    The body is a table of contents: every z block of every column goes through the phases
    above in order, each an inline function that reads and writes the block's scratch rows.
    """
    nq = c.shape[0]
    nx, ny, nz = solid.shape
    ncols = columns.shape[0]
    nchunks = min(nthreads, ncols)
    one = prm[P_ONE]
    zero = prm[P_ZERO]
    ramp = prm[P_RAMP]
    line = max(CACHE_LINE_BYTES // f_src.itemsize, 1)
    for chunk in prange(nchunks):
        c_lo = (chunk * ncols) // nchunks
        c_hi = ((chunk + 1) * ncols) // nchunks
        s = np.zeros((NROWS, BLOCK), dtype=f_src.dtype)
        neighbour = np.empty(nq, dtype=f_src.dtype)
        for ci in range(c_lo, c_hi):
            i = columns[ci, 0]
            j = columns[ci, 1]
            own_class = column_class[i, j]
            # neighbour columns for the finite-difference strain; weight 0 outside a wall-less edge
            ip, wxp = _neighbour(i, 1, nx, pflags[0], one, zero)
            im, wxm = _neighbour(i, -1, nx, pflags[0], one, zero)
            jp, wyp = _neighbour(j, 1, ny, pflags[1], one, zero)
            jm, wym = _neighbour(j, -1, ny, pflags[1], one, zero)
            uin_column = zero
            if has_inlet:
                uin_column = u_in[i, j] * ramp
            if prefetch and ci + 1 < c_hi:
                _prefetch_column_sources(f_src, column_class, c, opp, columns[ci + 1, 0],
                                         columns[ci + 1, 1], line)
            for k0 in range(0, nz, BLOCK):
                n = min(BLOCK, nz - k0)
                # the open-end closures replace the unknown populations of these end nodes, so
                # their gather is skipped (the known ones are gathered as everywhere else)
                inlet_here = has_inlet and k0 == 0 and not solid[i, j, 0]
                outlet_here = has_outlet and k0 + n == nz and not solid[i, j, nz - 1]
                _gather_block(s, f_src, solid, column_class, wall_u, has_wall_u, c, cf, w, opp,
                              row_offset, pflags, prm, i, j, k0, n, inlet_here, outlet_here)
                # The closures read the gathered populations of layers 1 and nz-2 from the
                # scratch, where the block holds them untouched (the closures write only rows 0
                # and n-1); a scalar gather of the 19 again took 20 % of the paper pipe's step
                # (float32, warm caches). Open ends need nz >= 4 (FluidSolver), so the first
                # block holds layer 1, and a last block of n >= 2 nodes holds layer nz-2 apart
                # from the inlet's row 0.
                if inlet_here:
                    _inlet_closure(s, neighbour, c, cf, w, row_offset, prm, uin_column,
                                   inlet_closure)
                if outlet_here:
                    _outlet_closure(s, neighbour, f_src, solid, column_class, wall_u, has_wall_u,
                                    c, cf, w, opp, row_offset, pflags, prm, i, j, n,
                                    outlet_closure)
                _block_inputs(s, force, mass_source, fluidity, solid, i, j, k0, n, own_class,
                              uin_column, has_inlet, k_in, prm)
                if hybrid:
                    _strain_block(s, u_prev, fluidity, column_class, i, j, k0, n, ip, im, jp, jm,
                                  wxp, wxm, wyp, wym, pflags[2], prm)
                # The collision (docs/model.md §1.3, 1.4, 2, 7.2) reads and writes the scratch
                # only and vectorizes over the block. It is three loops, handing values on
                # through scratch rows whose inputs are spent: in one loop of 434 instructions
                # per 4 nodes (AVX2) the core could not overlap an iteration's chain of
                # divisions and roots with the next iteration; split, the kernel took 0.80 of
                # its time from the caches and 0.92-0.96 on the paper pipe (bitwise the same).
                _moments_and_velocity(s, n, prm)
                _eddy_viscosity(s, n, prm)
                _post_collision(s, n, prm)
                if bgk:
                    _bgk_correction(s, n, cf_full, w_full, prm)
                _write_back(s, f_dst, u_out, rho_out, nut_out, i, j, k0, n, nq, row_offset,
                            own_class, prm)


# The serial case runs this same parallel compilation with numba's thread count set to 1: the
# parfor-outlined kernel measured 94 CPU ns/node on the pipe against 140 for a parallel=False
# compilation of the same source, and 1 thread avoids the parallel region's wake-up cost, which
# on a loaded machine reached 12 ms per step of an 18x1x4 channel with 2 threads.
fused_step = njit(parallel=True, cache=True, error_model="numpy", fastmath=_FASTMATH)(_fused_step)

# Below this many fluid nodes the solver runs the serial kernel unless told otherwise.
PARALLEL_MIN_FLUID_NODES = 20_000


def _as_bool_tuple(periodic, name="periodic"):
    if isinstance(periodic, (bool, np.bool_)):
        return (bool(periodic),) * 3
    values = tuple(bool(p) for p in periodic)
    if len(values) != 3:
        raise ValueError(f"{name}: expected 3 flags (x, y, z), got {periodic!r}")
    return values


class FluidSolver:
    """LES lattice-Boltzmann fluid on a (nx, ny, nz) grid with a solid mask (lattice units).

    Parameters
    ----------
    solid_mask : (nx, ny, nz) bool array, True on solid (bounce-back) nodes.
    viscosity : molecular kinematic viscosity nu_0 (> 0, i.e. tau_0 > 1/2).
    lattice : "D3Q19" (default) or "FCHC18", or a ``solver.lattice.Lattice``.
    collision : "hybrid" (default, docs/model.md §7.2), "regularized" or "bgk" (verification only,
        tau_0 >= 0.55).
    smagorinsky_constant : C_S (0.1 default; 0 switches LES off). Delta = 1.
    hybrid_sigma : weight of the kinetic Pi^neq in the hybrid blend (0.99).
    periodic : (px, py, pz) or one bool. A non-periodic axis without an open end is closed by
        bounce-back just outside the grid.
    inlet, outlet : ``solver.boundaries.InletForcing`` / ``Outlet`` (z must then be non-periodic).
    density : reference density rho_0 (8, docs/model.md §1.2) for the initial state and walls.
    initial_velocity : (3, nx, ny, nz) or None (rest); the state starts at f^eq(rho_0, u).
    wall_velocity : (3, nx, ny) velocity of the solid nodes of each column (moving walls), or None.
    dtype : np.float64 (default) or np.float32.
    threads : threads for ``step``; None (default) uses numba's thread count, or the serial kernel
        below PARALLEL_MIN_FLUID_NODES fluid nodes.

    Attributes follow docs/architecture.md: ``force`` (3, nx, ny, nz) and ``mass_source``
    (nx, ny, nz) are written by the user and used at the next ``step``; ``density`` (the
    mid-step density sum f + mass_source / 2), ``velocity`` (Guo velocity, 0 on solids) and
    ``eddy_viscosity`` are those of the last collision (0 on solids). ``velocity`` alternates between two buffers: copy it to keep it
    beyond the next step.
    """

    def __init__(self, solid_mask, viscosity, lattice="D3Q19", collision="hybrid",
                 smagorinsky_constant=0.1, hybrid_sigma=0.99, periodic=(False, False, False),
                 inlet=None, outlet=None, density=REFERENCE_DENSITY, initial_velocity=None, wall_velocity=None,
                 dtype=np.float64, threads=None):
        self.lattice: Lattice = get_lattice(lattice)
        lat = self.lattice
        moving = lat.c[1:] if lat.has_rest else lat.c
        if not np.array_equal(moving, MOVING_VELOCITIES):
            raise ValueError(f"lattice: {lat.name} does not use the velocity order the fused kernel expects")
        if collision not in COLLISIONS:
            raise ValueError(f"collision: unknown name {collision!r}; expected one of {', '.join(COLLISIONS)}")
        viscosity = float(viscosity)
        if not np.isfinite(viscosity) or viscosity <= 0.0:
            raise ValueError(
                f"viscosity: got {viscosity!r}, which gives tau = {lat.tau_from_viscosity(viscosity)!r}; "
                "need viscosity > 0, i.e. tau > 1/2")
        tau0 = lat.tau_from_viscosity(viscosity)
        if collision == "bgk" and tau0 < MIN_BGK_TAU:
            raise ValueError(f"collision: 'bgk' needs tau >= {MIN_BGK_TAU} (verification only, docs/model.md §1.3); "
                             f"viscosity {viscosity!r} gives tau = {tau0!r}")
        smagorinsky_constant = float(smagorinsky_constant)
        if smagorinsky_constant < 0.0:
            raise ValueError(f"smagorinsky_constant: got {smagorinsky_constant!r}; need >= 0")
        hybrid_sigma = float(hybrid_sigma)
        if not 0.0 <= hybrid_sigma <= 1.0:
            raise ValueError(f"hybrid_sigma: got {hybrid_sigma!r}; need 0 <= sigma <= 1")
        dtype = np.dtype(dtype)
        if dtype not in (np.dtype(np.float64), np.dtype(np.float32)):
            raise ValueError(f"dtype: got {dtype}; expected float64 or float32")
        solid = np.ascontiguousarray(np.asarray(solid_mask, dtype=bool))
        if solid.ndim != 3:
            raise ValueError(f"solid_mask: expected a 3-D (nx, ny, nz) array, got shape {solid.shape}")
        if solid.all():
            raise ValueError("solid_mask: has no fluid node (all True); need at least one fluid node")
        self.periodic = _as_bool_tuple(periodic)
        nx, ny, nz = solid.shape
        if (inlet is not None or outlet is not None) and self.periodic[2]:
            raise ValueError("periodic: z must be non-periodic (periodic[2] = False) when an inlet or outlet is given")
        if inlet is not None or outlet is not None:
            if nz < 4:
                raise ValueError(f"solid_mask: nz = {nz} too short for open ends; need nz >= 4")
        self.shape = (nx, ny, nz)
        self.dtype = dtype
        self.viscosity = viscosity
        self.tau0 = tau0
        self.collision = collision
        self.smagorinsky_constant = smagorinsky_constant
        self.hybrid_sigma = hybrid_sigma if collision == "hybrid" else 1.0
        self.reference_density = float(density)
        self.solid_mask = solid
        self.inlet = inlet
        self.outlet = outlet
        self.time_step = 0

        self._u_in = np.zeros((nx, ny), dtype=dtype)
        if inlet is not None:
            profile = np.asarray(inlet.velocity_profile, dtype=np.float64)
            if profile.shape != (nx, ny):
                raise ValueError(f"inlet: velocity profile shape {profile.shape} does not match the grid section {(nx, ny)}")
            mach = float(np.max(np.abs(profile))) / np.sqrt(lat.cs2)
            if mach > 0.1:
                raise ValueError(f"inlet: Mach number max|u_in|/c_s = {mach:.4g} exceeds the limit 0.1")
            if not 1 <= inlet.plane <= nz - 3:
                raise ValueError(f"inlet: plane {inlet.plane} outside 1..{nz - 3}")
            self._u_in[...] = profile * (~solid[:, :, inlet.plane])
        if wall_velocity is not None:
            wall_velocity = np.asarray(wall_velocity, dtype=dtype)
            if wall_velocity.shape != (3, nx, ny):
                raise ValueError(f"wall_velocity: expected shape {(3, nx, ny)}, got {wall_velocity.shape}")
            self._wall_u = np.ascontiguousarray(wall_velocity)
        else:
            self._wall_u = np.zeros((3, 1, 1), dtype=dtype)
        self._has_wall_u = bool(wall_velocity is not None and np.any(self._wall_u != 0))

        # column bookkeeping
        all_solid = solid.all(axis=2)
        all_fluid = (~solid).all(axis=2)
        self._column_class = np.where(all_fluid, 0, np.where(all_solid, 1, 2)).astype(np.int8)
        self._columns = np.ascontiguousarray(np.argwhere(~all_solid).astype(np.int64))
        self._fluidity = (~solid).astype(dtype)
        self.fluid_node_count = int((~solid).sum())
        if threads is not None and int(threads) < 1:
            raise ValueError(f"threads: got {threads!r}; need >= 1 or None")
        self.threads = None if threads is None else int(threads)
        # software prefetch of the next column's source rows (solver.prefetch): no value changes
        self.prefetch = True

        q = lat.q
        self._c = np.ascontiguousarray(lat.c.astype(np.int64))
        self._cf = np.ascontiguousarray(lat.c.astype(dtype))
        self._w = np.ascontiguousarray(lat.w.astype(dtype))
        self._opp = np.ascontiguousarray(lat.opp.astype(np.int64))
        self._row_offset = 0 if lat.has_rest else 1
        self._cf_full = np.ascontiguousarray(np.vstack([np.zeros((1, 3)), MOVING_VELOCITIES]).astype(dtype))
        moving_weights = lat.w[1:] if lat.has_rest else lat.w
        self._w_full = np.ascontiguousarray(np.concatenate([[lat.weight_rest], moving_weights]).astype(dtype))
        self._pflags = np.array(self.periodic, dtype=np.bool_)

        prm = np.zeros(NPARAMS, dtype=np.float64)
        prm[P_ONE], prm[P_HALF], prm[P_TWO], prm[P_ZERO] = 1.0, 0.5, 2.0, 0.0
        prm[P_CS2] = lat.cs2
        prm[P_INV_CS2] = 1.0 / lat.cs2
        prm[P_INV_LAM] = 1.0 / lat.lam
        prm[P_INV_2LAM] = 0.5 / lat.lam
        prm[P_EQ_ISO] = 0.5 - lat.cs2 ** 2 / (2.0 * lat.lam)  # velocity-dependent pressure (1.2)
        prm[P_KAPPA] = lat.kappa
        prm[P_TAU0] = tau0
        prm[P_SMAG] = 2.0 * smagorinsky_constant ** 2 / lat.kappa ** 2  # = 18 C_S^2 (docs/model.md §2)
        prm[P_SIGMA] = self.hybrid_sigma
        prm[P_W0], prm[P_WA], prm[P_WD] = lat.weight_rest, lat.weight_axis, lat.weight_diagonal
        prm[P_RHO0] = self.reference_density
        prm[P_RAMP] = 1.0
        prm[P_RHO_OUT] = outlet.density if outlet is not None else self.reference_density
        self._prm = prm.astype(dtype)

        self.force = np.zeros((3, nx, ny, nz), dtype=dtype)
        self.mass_source = np.zeros((nx, ny, nz), dtype=dtype)
        # the kernel stores f - w rho_0 (population_deviation); this is w rho_0 per population
        self._rest_state = (lat.w * self.reference_density).astype(dtype)
        self._f = [np.zeros((q, nx, ny, nz), dtype=dtype), np.zeros((q, nx, ny, nz), dtype=dtype)]
        self._u = [np.zeros((3, nx, ny, nz), dtype=dtype), np.zeros((3, nx, ny, nz), dtype=dtype)]
        self.density = np.zeros((nx, ny, nz), dtype=dtype)
        self.eddy_viscosity = np.zeros((nx, ny, nz), dtype=dtype)
        self._current = 0
        self.set_equilibrium(self.reference_density, initial_velocity)

    # ------------------------------------------------------------------ state
    def set_equilibrium(self, density, velocity=None):
        """Reset the populations to f^eq(rho, u) on fluid nodes (zero on solids)."""
        lat = self.lattice
        nx, ny, nz = self.shape
        rho = np.broadcast_to(np.asarray(density, dtype=np.float64), self.shape)
        u = np.zeros((3, nx, ny, nz)) if velocity is None else np.asarray(velocity, dtype=np.float64)
        if u.shape != (3, nx, ny, nz):
            raise ValueError(f"initial_velocity: expected shape {(3, nx, ny, nz)}, got {u.shape}")
        fluid = ~self.solid_mask
        u = u * fluid
        cu = np.einsum("qa,axyz->qxyz", lat.c.astype(np.float64), u)
        usq = (u * u).sum(axis=0)
        # stored as f^eq - w rho_0 (see population_deviation)
        feq_deviation = lat.w[:, None, None, None] * (
            (rho - self.reference_density) + rho * (cu / lat.cs2 + (cu * cu - lat.cs2 * usq) / (2.0 * lat.lam)))
        self._f[self._current][...] = feq_deviation * fluid
        self._u[self._current][...] = u
        self.density[...] = rho * fluid
        self.eddy_viscosity[...] = 0.0

    @property
    def populations(self):
        """Post-collision populations f (Q, nx, ny, nz) of the last step, 0 on solid nodes: a
        read-only copy (``set_populations`` writes them)."""
        f = self._f[self._current] + self._rest_state[:, None, None, None] * self._fluidity
        f.flags.writeable = False
        return f

    @property
    def population_deviation(self):
        """The stored state: f - w_q rho_0 on fluid nodes (Q, nx, ny, nz), the array the kernel
        steps. Storing the deviation from the fluid at rest keeps the digits that carry the
        flow: at the paper's tau_0 - 1/2 = 3e-5 one step's viscous change of a population is
        ~1e-8 of f itself, below float32's resolution of f (6e-8) but not of f - w rho_0
        (docs/fluid.md, "Precision"; Lehmann et al. 2022 call this DDF shifting)."""
        return self._f[self._current]

    def set_populations(self, f):
        """Set the post-collision populations f (Q, nx, ny, nz); solid nodes are ignored."""
        f = np.asarray(f, dtype=np.float64)
        if f.shape != self._f[self._current].shape:
            raise ValueError(f"populations: expected shape {self._f[self._current].shape}, got {f.shape}")
        self._f[self._current][...] = (f - self._rest_state.astype(np.float64)[:, None, None, None]) * self._fluidity

    @property
    def velocity(self):
        return self._u[self._current]

    @property
    def previous_velocity(self):
        """The velocity one step before ``velocity``: the buffer the last step read for its
        finite-difference strain (the next step overwrites it with the velocity it computes)."""
        return self._u[1 - self._current]

    @property
    def inlet_velocity(self):
        """(nx, ny) z velocity the inlet plane imposes at the current step (ramp included)."""
        return self._u_in * self._ramp_factor(self.time_step)

    def _ramp_factor(self, step_index):
        if self.inlet is None:
            return 0.0
        ramp = int(getattr(self.inlet, "ramp_steps", 0))
        if ramp <= 0:
            return 1.0
        return min(1.0, step_index / ramp)

    # ------------------------------------------------------------------ stepping
    def step(self, n=1):
        """Advance n steps: collide (with ``force`` and ``mass_source``), stream, boundaries."""
        nthreads = numba.get_num_threads() if self.threads is None else min(self.threads, numba.get_num_threads())
        if self.threads is None and self.fluid_node_count < PARALLEL_MIN_FLUID_NODES:
            nthreads = 1
        inlet_closure = CLOSURE_EXTRAPOLATION
        outlet_closure = CLOSURE_EXTRAPOLATION
        if self.inlet is not None and self.inlet.closure == "zero_gradient":
            inlet_closure = CLOSURE_ZERO_GRADIENT
        if self.outlet is not None and self.outlet.closure == "zero_gradient":
            outlet_closure = CLOSURE_ZERO_GRADIENT
        k_in = self.inlet.plane if self.inlet is not None else -1
        hybrid = self.collision == "hybrid"
        previous_threads = numba.get_num_threads()
        numba.set_num_threads(nthreads)
        try:
            for _ in range(int(n)):
                self._prm[P_RAMP] = self._ramp_factor(self.time_step + 1)
                src = self._current
                dst = 1 - src
                fused_step(self._f[src], self._f[dst], self._u[src], self._u[dst], self.density,
                           self.eddy_viscosity, self.force, self.mass_source,
                           self.solid_mask, self._fluidity, self._columns, self._column_class,
                           self._wall_u, self._has_wall_u,
                           self._c, self._cf, self._w, self._opp, self._row_offset, self._cf_full, self._w_full,
                           self._pflags, hybrid, self.collision == "bgk",
                           self.inlet is not None, k_in, self._u_in, inlet_closure,
                           self.outlet is not None, outlet_closure, self._prm, nthreads,
                           self.prefetch)
                self._current = dst
                self.time_step += 1
        finally:
            numba.set_num_threads(previous_threads)

    # ------------------------------------------------------------------ diagnostics
    def mach_number_max(self):
        u = self.velocity
        return float(np.sqrt((u * u).sum(axis=0)).max() / np.sqrt(self.lattice.cs2))

    def momentum(self):
        """Total momentum sum_x (sum_i f_i c_i) of the stored post-collision populations (the
        rest state w rho_0 carries none)."""
        f = self.population_deviation
        return np.einsum("qa,qxyz->a", self.lattice.c.astype(np.float64), f.astype(np.float64))

    def mass(self):
        """Total mass sum_x sum_i f_i over the fluid nodes."""
        rest = float(self._rest_state.astype(np.float64).sum()) * self.fluid_node_count
        return float(self.population_deviation.astype(np.float64).sum()) + rest
