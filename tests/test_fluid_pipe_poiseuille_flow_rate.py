"""Pipe Poiseuille flow in the 540-node staircase section (docs/model.md §10, test 3): z-periodic,
nu = 0.1, G = 1.862e-4, rho = 8. With the area-equivalent radius R_w = 13.11:
Q = pi G R^4 / (8 rho nu) = 2.70 (within 3 %) and u_max = G R^2/(4 rho nu) (within 5 %)."""

import numpy as np

from solver.boundaries import stepped_pipe
from solver.fluid import FluidSolver

NU = 0.1
G = 1.862e-4
RHO = 8.0


def test_pipe_poiseuille_flow_rate_and_centre_velocity():
    geometry = stepped_pipe(26.2, nz=4)
    fluid = FluidSolver(geometry.solid_mask, NU, collision="hybrid", smagorinsky_constant=0.0,
                        periodic=(False, False, True))
    fluid.force[2] = G * (~geometry.solid_mask)
    fluid.step(6000)  # e-folding time of the slowest mode R^2/(5.78 nu) = 300 steps
    R = geometry.wall_radius
    uz = fluid.velocity[2, :, :, 0]
    flow_rate = uz[geometry.section_fluid].sum()
    expected_q = np.pi * G * R ** 4 / (8 * RHO * NU)
    assert abs(expected_q - 2.70) < 0.01
    assert abs(flow_rate / expected_q - 1) < 0.03, f"Q = {flow_rate:.4f}, expected {expected_q:.4f}"
    expected_umax = G * R ** 2 / (4 * RHO * NU)
    assert abs(uz.max() / expected_umax - 1) < 0.05, f"u_max = {uz.max():.5f}, expected {expected_umax:.5f}"
