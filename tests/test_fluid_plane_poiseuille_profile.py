"""Plane Poiseuille flow (docs/model.md §10, test 2): a body force G between two half-way
bounce-back walls gives u(x) = G/(2 rho nu) (x - x0)(x0 + H - x) with the walls on the
half-links (x0 = 1/2 below the first fluid node). Relative L2 error < 1 %.

The walls are normal to x and the flow runs along z (the pipe axis), so the test goes through
the kernel's contiguous z path; the physics is the same as with the walls normal to z."""

import numpy as np
import pytest

from solver.fluid import FluidSolver

H = 16  # fluid nodes between the walls
TAU = 0.8
NU = (TAU - 0.5) / 3.0
RHO = 8.0
G = 1.0e-5  # u_max = G H^2 / (8 rho nu) = 4e-4


def channel(collision, lattice="D3Q19", mixed_columns=False):
    nx = H + 2
    mask = np.zeros((nx, 1, 4), dtype=bool)
    mask[0] = mask[-1] = True
    if mixed_columns:
        # same channel rotated: walls normal to z, flow along x; exercises the mixed-column path
        mask = np.zeros((4, 1, nx), dtype=bool)
        mask[:, :, 0] = mask[:, :, -1] = True
    fluid = FluidSolver(mask, NU, lattice=lattice, collision=collision, smagorinsky_constant=0.0,
                        periodic=(mixed_columns, True, not mixed_columns))
    fluid.force[2 if not mixed_columns else 0] = G * (~mask)
    fluid.step(3000)  # ~ 11 diffusion times H^2/(pi^2 nu)
    if mixed_columns:
        u = fluid.velocity[0, 0, 0, 1:-1]
    else:
        u = fluid.velocity[2, 1:-1, 0, 0]
    x = np.arange(1, H + 1) - 0.5
    exact = G / (2 * RHO * NU) * x * (H - x)
    return np.linalg.norm(u - exact) / np.linalg.norm(exact)


@pytest.mark.parametrize("collision", ["bgk", "regularized", "hybrid"])
@pytest.mark.parametrize("lattice", ["D3Q19", "FCHC18"])
def test_plane_poiseuille_profile_matches_parabola(collision, lattice):
    error = channel(collision, lattice)
    assert error < 0.01, f"{lattice}/{collision}: L2 error {error:.3e}"


def test_plane_poiseuille_walls_normal_to_z_mixed_columns():
    error = channel("regularized", mixed_columns=True)
    assert error < 0.01, f"L2 error {error:.3e}"
