"""One-way coupling: a single bead in quiescent fluid reaches the Schiller-Naumann terminal
velocity u_t = 0.010515 lattice (docs/model.md §10, test 9, 0.1 %), through the production loop
fluid_particle_forces -> advance_particles."""

import numpy as np
import pytest

from solver.contacts import paper_pipe_walls
from solver.forces import fluid_particle_forces
from solver.particles import ParticleParameters, ParticleState, advance_particles


def test_single_bead_reaches_terminal_velocity():
    params = ParticleParameters()
    walls = paper_pipe_walls(nz=128)
    state = ParticleState([[13.5, 13.5, 100.0]])
    zero = np.zeros((1, 3))
    phi = np.zeros(1)
    # relaxation time with virtual mass ~ 366 steps (docs/model.md §8): 3000 steps = 8 e-foldings
    for _ in range(3000):
        f = fluid_particle_forces(state, params, zero, zero, zero, phi)
        advance_particles(state, params, walls, f.particle_force, f.fluid_torque)
    v = state.velocity[0]
    assert abs(-v[2] / 0.010515 - 1) < 1e-3
    assert v[0] == 0 and v[1] == 0
    # at terminal velocity the fluid carries the buoyant weight: F_h = (rho_p - rho_f) V g = 5.047e-5
    assert f.fluid_force_on_particle[0, 2] == pytest.approx(5.047e-5, rel=1e-3)


def test_added_mass_reaction_uses_the_last_step_acceleration():
    # while the bead accelerates, F_h = drag - rho_f C_M V_p dv/dt (previous step), and
    # advance_particles stores dv/dt = v_end - v_start
    params = ParticleParameters()
    walls = paper_pipe_walls(nz=128)
    state = ParticleState([[13.5, 13.5, 100.0]])
    zero = np.zeros((1, 3))
    phi = np.zeros(1)
    for _ in range(50):
        v_before = state.velocity.copy()
        f = fluid_particle_forces(state, params, zero, zero, zero, phi)
        advance_particles(state, params, walls, f.particle_force, f.fluid_torque)
        assert np.array_equal(state.previous_acceleration, state.velocity - v_before)
    f = fluid_particle_forces(state, params, zero, zero, zero, phi)
    only_drag = fluid_particle_forces(state, ParticleParameters(gravity=False, added_mass=False), zero, zero, zero, phi)
    reaction = params.fluid_density * params.added_mass_coefficient * params.volume * state.previous_acceleration
    assert state.previous_acceleration[0, 2] < 0
    assert np.allclose(f.fluid_force_on_particle, only_drag.particle_force - reaction, rtol=1e-12, atol=0)
