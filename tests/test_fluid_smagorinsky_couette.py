"""Smagorinsky consistency on steady plane Couette flow (docs/model.md §10, test 5): walls normal to
x, the top wall (half-way bounce-back with Ladd's moving-wall term) at speed U_w along z.
With C_S = 0.1 and the strain taken from the local Pi^neq, the eddy viscosity must equal
(C_S Delta)^2 |S| = 0.01 U_w/H to 1 %, the slope must be U_w/H (1 %) and the profile linear.
nu_0 = 2e-5 so that nu_t/nu_0 = 0.63: an error in the tau_eff quadratic would show.

At tau ~ 1/2 the non-equilibrium stress approaches its steady value only at the rate
2 - omega ~ 4 (tau_eff - 1/2) per step (measured: nu_t reaches 19 % of its value after 400
steps, 66 % after 2000, 99.5 % after 10 000), hence the 20 000 steps."""

import numpy as np
import pytest

from solver.fluid import FluidSolver

H = 16
U_WALL = 0.02  # Ma = 0.035
NU0 = 2e-5


@pytest.mark.parametrize("collision", ["regularized", "hybrid"])
def test_couette_eddy_viscosity_equals_cs2_times_shear(collision):
    nx = H + 2
    mask = np.zeros((nx, 1, 1), bool)
    mask[0] = mask[-1] = True
    wall = np.zeros((3, nx, 1))
    wall[2, -1, 0] = U_WALL
    x = np.arange(nx) - 0.5  # wall planes at x = 0 and x = H
    u0 = np.zeros((3, nx, 1, 1))
    u0[2] = (U_WALL * x / H)[:, None, None]
    fluid = FluidSolver(mask, NU0, collision=collision, smagorinsky_constant=0.1,
                        periodic=(False, True, True), initial_velocity=u0, wall_velocity=wall)
    fluid.step(20000)
    shear = U_WALL / H
    uz = fluid.velocity[2, 1:-1, 0, 0]
    slope, intercept = np.polyfit(x[1:-1], uz, 1)
    assert abs(slope / shear - 1) < 0.01, slope
    assert np.abs(uz - (slope * x[1:-1] + intercept)).max() < 0.01 * U_WALL
    nut = fluid.eddy_viscosity[1:-1, 0, 0]
    assert np.abs(nut / (0.01 * shear) - 1).max() < 0.01, nut / (0.01 * shear)
