"""A bead launched without spin along the floor slides, friction spins it up, and it ends up
rolling at v = (5/7) v_0 (I = 2/5 m r^2, dry mass). This exercises the Coulomb limit, the contact
torque and the tangential spring kept over many fluid steps of one lasting contact.

The tangential force acts at the contact point, so the angular momentum about that point,
m v r + I omega_y, is conserved throughout. When sliding stops, the spring holds mu F_n and starts
a tangential oscillation of period ~2 t_c(wall) that e_t = 0.97 damps only slowly, so v is
compared as a time average."""

import numpy as np

from solver.contacts import WALL_FLOOR, PipeWalls
from solver.particles import ParticleParameters, ParticleState, advance_particles


def test_sliding_bead_ends_rolling_at_five_sevenths():
    params = ParticleParameters(mass_model="dry")
    r = params.radius
    m = params.dem_mass
    inertia = params.moment_of_inertia
    walls = PipeWalls(0.0, 0.0, 1e9, 0.0, 1e9)
    weight = m * (1 - params.fluid_density / params.particle_density) * params.gravity_acceleration[2]
    # start at the static overlap so that the bead does not bounce
    static_overlap = -weight / params.normal_stiffness
    v0 = 1e-3
    state = ParticleState([[0.0, 0.0, r - static_overlap]], velocity=[[v0, 0, 0]])
    force = np.array([[0.0, 0.0, weight]])
    v, spin = [], []
    for _ in range(600):
        advance_particles(state, params, walls, force, None)
        assert (0, WALL_FLOOR) in state.contacts()  # the contact never opens
        v.append(state.velocity[0, 0])
        spin.append(state.angular_velocity[0, 1])
    v, spin = np.array(v), np.array(spin)
    # angular momentum about the contact point: conserved up to the O(dt_sub) offset between the
    # velocity-Verlet v and the explicit omega update (measured +-5e-4)
    momentum = m * v * r + inertia * spin
    assert np.allclose(momentum, m * v0 * r, rtol=2e-3, atol=0)
    # sliding phase: constant deceleration mu g' until v = (5/7) v0 after (2/7) v0/(mu g')
    mu_g = params.friction * abs(weight) / m
    t_slide = (2 / 7) * v0 / mu_g
    # (from step 3 on: the fresh spring needs ~1 step of slip to reach the Coulomb limit)
    early = int(0.5 * t_slide)
    assert abs((v[2] - v[early]) / ((early - 2) * mu_g) - 1) < 0.01
    # then rolling: averaged over the last 300 steps (~9 oscillation periods)
    assert abs(v[-300:].mean() / (5 / 7 * v0) - 1) < 0.01
    assert abs(np.mean(v[-300:] - spin[-300:] * r)) < 0.01 * v0
