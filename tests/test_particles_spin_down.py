"""Spin-down in quiescent fluid: omega decays as exp(-k_spin t) with
k_spin = 15 nu rho_f/(rho_p r_p^2) = 8.858e-4 per step (docs/model.md §10, test 14, 0.5 %)."""

import numpy as np

from solver.contacts import paper_pipe_walls
from solver.forces import fluid_particle_forces
from solver.particles import ParticleParameters, ParticleState, advance_particles


def test_spin_down_decay_rate():
    params = ParticleParameters(gravity=False)
    walls = paper_pipe_walls()
    # omega_0 = 1e-3 -> Re_R = 26.7 < 32, Rubinow-Keller regime
    state = ParticleState([[13.5, 13.5, 60.0]], angular_velocity=[[0.0, 1e-3, 0.0]])
    zero = np.zeros((1, 3))
    phi = np.zeros(1)
    steps = 1000
    omega = [state.angular_velocity[0, 1]]
    for _ in range(steps):
        f = fluid_particle_forces(state, params, zero, zero, zero, phi)
        advance_particles(state, params, walls, f.particle_force, f.fluid_torque)
        omega.append(state.angular_velocity[0, 1])
    rate = -np.polyfit(np.arange(steps + 1), np.log(omega), 1)[0]
    expected = 15 * params.viscosity * params.fluid_density / (params.particle_density * params.radius**2)
    assert abs(expected / 8.858e-4 - 1) < 1e-4
    assert abs(rate / expected - 1) < 5e-3
    # a spinning bead at rest in still fluid feels no force (no slip, so no lift)
    assert np.all(state.velocity == 0)
