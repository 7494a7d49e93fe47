"""Pipe geometry and the open-end boundary conditions of the fluid (docs/model.md §7).

* ``stepped_pipe``: the staircase circular pipe, axis on a node corner; the paper's D = 26.2
  gives a 28 x 28 section with 540 fluid nodes and the area-equivalent particle wall radius
  R_w = sqrt(540/pi) = 13.11 (docs/model.md §7.1). Walls are half-way bounce-back on the solid mask
  (done inside ``solver.fluid.fused_step``).
* ``inlet_profile``: the 8-neighbour smoothed flat profile, mean 0.9417 u_0 on the 540 nodes.
* ``InletForcing``: the forcing plane k_in = 1, F = 2 rho (u_in - u*), with layer 0 closed by
  non-equilibrium extrapolation from layer 1's *bare* momentum (default) or the paper's literal
  zero-gradient copy (no pressure anchor: the density drifts, docs/model.md §7.3, §11.11).
* ``Outlet``: top layer closed by non-equilibrium extrapolation anchored at rho_0 = 8 (default)
  or the literal zero-gradient copy (no pressure anchor: the density creeps, docs/model.md §7.3).

The numerics of these closures run inside the fused kernel of ``solver.fluid`` (one pass over
memory); this module holds the geometry and the validated parameter objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .lattice import REFERENCE_DENSITY, get_lattice

__all__ = ["PipeGeometry", "section_size", "section_fluid_mask", "stepped_pipe", "inlet_profile", "InletForcing", "Outlet", "pipe_fluid",
           "pipe_flow_diagnostics",
           "CLOSURES", "MAX_INLET_MACH", "PAPER_PIPE_DIAMETER"]

CLOSURES = ("extrapolation", "zero_gradient")
#: Largest lattice Mach number u_0 / c_s of the inlet's peak velocity (docs/model.md §2).
MAX_INLET_MACH = 0.1
PAPER_PIPE_DIAMETER = 26.2  # lattice units (101.6 mm / 3.876 mm, docs/model.md §8)


class PipeGeometry(NamedTuple):
    """Staircase pipe along z. Lattice units and lattice coordinates (node (i, j, k) at (i, j, k))."""

    solid_mask: np.ndarray  # (n, n, nz) bool, True on wall nodes
    section_fluid: np.ndarray  # (n, n) bool, fluid nodes of one cross-section
    fluid_nodes_per_section: int  # 540 for the paper's pipe
    wall_radius: float  # area-equivalent radius R_w = sqrt(N/pi), the particles' cylinder
    axis: tuple  # (x_c, y_c) = ((n-1)/2, (n-1)/2), a node corner
    nz: int
    inlet_plane: int  # k_in = 1, the forcing plane
    particle_floor: float  # z_in = k_in + 0.5 (the "ideal screen", docs/model.md §7.4)
    particle_ceiling: float  # z_out = nz - 1.5


def section_size(diameter):
    """Nodes n a side of the smallest even n x n section whose border ring is all solid.

    A node (i, j) is fluid where its distance from the axis ((n-1)/2, (n-1)/2) is below D/2
    (:func:`section_fluid_mask`). The border node nearest the axis lies at sqrt(c^2 + 1/4) with
    c = (n-1)/2, so n is the smallest even number with c^2 + 1/4 >= (D/2)^2: 28 for the paper's
    D = 26.2 cells (docs/model.md §7.1)."""
    radius_sq = (0.5 * float(diameter)) ** 2
    n = max(2, 2 * int(np.floor(float(diameter) / 2.0)))
    while ((n - 1) / 2.0) ** 2 + 0.25 < radius_sq:
        n += 2
    return n


def section_fluid_mask(n, diameter):
    """Boolean (n, n) mask of the staircase section's fluid nodes: distance from the axis
    ((n-1)/2, (n-1)/2), a node corner, below D/2."""
    idx = np.arange(n, dtype=np.float64) - (n - 1) / 2.0
    return idx[:, None] ** 2 + idx[None, :] ** 2 < (0.5 * float(diameter)) ** 2


def stepped_pipe(diameter=PAPER_PIPE_DIAMETER, nz=128, inlet_plane=1):
    """Staircase pipe of :func:`section_size` x :func:`section_size` nodes and ``nz`` layers,
    fluid on :func:`section_fluid_mask` (28 x 28 with 540 fluid nodes for D = 26.2)."""
    diameter = float(diameter)
    if not np.isfinite(diameter) or diameter < 2.0:
        raise ValueError(f"diameter: got {diameter!r}; need a finite diameter >= 2 lattice units")
    nz = int(nz)
    if nz < 4:
        raise ValueError(f"nz: got {nz}; need nz >= 4 (inlet layer, forcing plane, outlet layer)")
    if not 1 <= inlet_plane <= nz - 3:
        raise ValueError(f"inlet_plane: got {inlet_plane}; need 1 <= k_in <= nz - 3 = {nz - 3}")
    n = section_size(diameter)
    centre = (n - 1) / 2.0
    section = section_fluid_mask(n, diameter)
    count = int(section.sum())
    solid = np.repeat((~section)[:, :, None], nz, axis=2)
    return PipeGeometry(
        solid_mask=solid,
        section_fluid=section,
        fluid_nodes_per_section=count,
        wall_radius=float(np.sqrt(count / np.pi)),
        axis=(centre, centre),
        nz=nz,
        inlet_plane=int(inlet_plane),
        particle_floor=inlet_plane + 0.5,
        particle_ceiling=nz - 1.5,
    )


def inlet_profile(section_fluid):
    """8-neighbour smoothed flat profile (docs/model.md §7.2).

    Returns (shape, mean_factor): shape[i, j] = (1/8) * (number of fluid nodes among the 4 face
    and 4 corner in-plane neighbours) on fluid nodes, 0 on solids; mean_factor is its mean over
    the fluid nodes (0.9417 for the 540-node section), so a superficial velocity U needs
    u_0 = U / mean_factor."""
    fluid = np.asarray(section_fluid, dtype=bool)
    padded = np.pad(fluid, 1, constant_values=False).astype(np.float64)
    n0, n1 = fluid.shape
    total = np.zeros(fluid.shape)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            total += padded[1 + di:1 + di + n0, 1 + dj:1 + dj + n1]
    shape = np.where(fluid, total / 8.0, 0.0)
    if not fluid.any():
        raise ValueError("section_fluid: has no fluid node; need at least one")
    return shape, float(shape[fluid].mean())


def _check_closure(name, value):
    if value not in CLOSURES:
        raise ValueError(f"{name}: unknown closure {value!r}; expected one of {', '.join(CLOSURES)}")


@dataclass(frozen=True)
class InletForcing:
    """Inlet forcing plane (docs/model.md §7.2).

    velocity_profile : (nx, ny) target z velocity u_in at full ramp (0 on solids).
    plane : forcing plane index k_in (1).
    closure : "extrapolation" (layer 0 = f^eq(rho_1, u_in) + f(1) - f^eq(rho_1, j_1/rho_1), bare
        momentum; default) or "zero_gradient" (paper literal, drifts).
    ramp_steps : u_in rises linearly from 0 to the full profile over this many steps (0 =
        impulsive start; ~5000 damps the quarter-wave acoustic mode, docs/model.md §7.2).
    """

    velocity_profile: np.ndarray
    plane: int = 1
    closure: str = "extrapolation"
    ramp_steps: int = 0
    mean_velocity: float = field(default=float("nan"))

    def __post_init__(self):
        _check_closure("inlet closure", self.closure)
        if int(self.ramp_steps) < 0:
            raise ValueError(f"ramp_steps: got {self.ramp_steps}; need >= 0")
        profile = np.asarray(self.velocity_profile, dtype=np.float64)
        if profile.ndim != 2 or not np.all(np.isfinite(profile)):
            raise ValueError("velocity_profile: expected a finite 2-D (nx, ny) array")

    @classmethod
    def for_pipe(cls, geometry: PipeGeometry, superficial_velocity, closure="extrapolation", ramp_steps=0,
                 max_mach=MAX_INLET_MACH, lattice="D3Q19"):
        """Inlet of ``geometry`` delivering the superficial velocity U = mean(u_in) (lattice units)."""
        shape, factor = inlet_profile(geometry.section_fluid)
        u0 = float(superficial_velocity) / factor
        mach = abs(u0) / np.sqrt(get_lattice(lattice).cs2)
        if mach > max_mach:
            raise ValueError(f"superficial_velocity: {superficial_velocity!r} gives inlet Mach "
                             f"u_0/c_s = {mach:.4g}, above the limit {max_mach}")
        return cls(velocity_profile=u0 * shape, plane=geometry.inlet_plane, closure=closure,
                   ramp_steps=int(ramp_steps), mean_velocity=float(superficial_velocity))


@dataclass(frozen=True)
class Outlet:
    """Top layer k = nz - 1 (docs/model.md §7.3): "extrapolation" anchors it at ``density`` (default
    rho_0 = 8); "zero_gradient" copies the unknown populations from k = nz - 2 (paper literal)."""

    closure: str = "extrapolation"
    density: float = REFERENCE_DENSITY

    def __post_init__(self):
        _check_closure("outlet closure", self.closure)
        if not self.density > 0:
            raise ValueError(f"outlet density: got {self.density!r}; need > 0")


def pipe_fluid(viscosity, superficial_velocity, diameter=PAPER_PIPE_DIAMETER, nz=128, ramp_steps=5000,
               inlet_closure="extrapolation", outlet_closure="extrapolation", **solver_kwargs):
    """The paper's empty pipe: geometry plus a ``FluidSolver`` with inlet forcing and outlet.

    Returns (fluid, geometry). Extra keyword arguments go to ``FluidSolver``."""
    from .fluid import FluidSolver

    geometry = stepped_pipe(diameter, nz)
    inlet = InletForcing.for_pipe(geometry, superficial_velocity, closure=inlet_closure,
                                  ramp_steps=ramp_steps, lattice=solver_kwargs.get("lattice", "D3Q19"))
    outlet = Outlet(closure=outlet_closure, density=solver_kwargs.get("density", REFERENCE_DENSITY))
    fluid = FluidSolver(geometry.solid_mask, viscosity, inlet=inlet, outlet=outlet,
                        periodic=(False, False, False), **solver_kwargs)
    return fluid, geometry


def pipe_flow_diagnostics(fluid, geometry, superficial_velocity, interior=(8, 8)):
    """Health figures of a pipe run (docs/model.md §7.2, 7.3, 10 test 17), from the last collision.

    Returns a dict: ``flux_ratio[k]`` = sum over the section of u_z at plane k divided by
    N U (N = fluid nodes per section); ``rho_min``/``rho_max`` over fluid nodes; ``mach_max``;
    ``transverse_rms`` = rms(u_x, u_y) / U over the interior planes (``interior`` planes cut off
    at the inlet and outlet ends); ``roughness`` = rms(u_x - mean of its 4 in-plane
    neighbours) / rms(u_x) over interior nodes whose 4 neighbours are fluid (white noise gives
    about 1.1, a smooth field much less); ``nut_over_nu_mean`` over fluid nodes."""
    section = geometry.section_fluid
    u = np.asarray(fluid.velocity, dtype=np.float64)
    rho = np.asarray(fluid.density, dtype=np.float64)
    nz = geometry.nz
    n_section = geometry.fluid_nodes_per_section
    flux = u[2][section].sum(axis=0) / (n_section * superficial_velocity)
    fluid_nodes = ~geometry.solid_mask
    k_lo, k_hi = interior[0], nz - interior[1]
    ux = u[0][:, :, k_lo:k_hi]
    uy = u[1][:, :, k_lo:k_hi]
    transverse = np.sqrt(np.mean(ux[section] ** 2 + uy[section] ** 2) / 2) / superficial_velocity
    inner = section.copy()
    inner[1:-1, 1:-1] &= section[2:, 1:-1] & section[:-2, 1:-1] & section[1:-1, 2:] & section[1:-1, :-2]
    inner[0, :] = inner[-1, :] = inner[:, 0] = inner[:, -1] = False
    neighbour_mean = 0.25 * (np.roll(ux, 1, 0) + np.roll(ux, -1, 0) + np.roll(ux, 1, 1) + np.roll(ux, -1, 1))
    rough_num = np.sqrt(np.mean((ux - neighbour_mean)[inner] ** 2))
    rough_den = np.sqrt(np.mean(ux[inner] ** 2))
    speed = np.sqrt((u ** 2).sum(axis=0))
    return {
        "flux_ratio": flux,
        "rho_min": float(rho[fluid_nodes].min()),
        "rho_max": float(rho[fluid_nodes].max()),
        "mach_max": float(speed[fluid_nodes].max() / np.sqrt(fluid.lattice.cs2)),
        "transverse_rms": float(transverse),
        "roughness": float(rough_num / rough_den) if rough_den > 0 else 0.0,
        "nut_over_nu_mean": float(np.asarray(fluid.eddy_viscosity)[fluid_nodes].mean() / fluid.viscosity),
        "finite": bool(np.isfinite(fluid.population_deviation).all()),  # the stored state, no copy
    }
