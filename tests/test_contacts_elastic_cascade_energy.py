"""An elastic (e = 1), frictionless collision cascade conserves kinetic energy to 1e-6 relative
once all contacts have opened (docs/model.md §10 / issue 3).

Velocity Verlet is symplectic, but the contact force has a kink at touch (k delta switches on at
delta = 0), which costs an O((omega_c dt_sub)^2) error per contact entry/exit, depending on where
in a sub-step the touch falls. Measured here on the 5-bead cradle: 1.4e-4 at N_sub = 10, 6.5e-7 at
50, 6.4e-7 at 100, 1.8e-7 at 200. The 1e-6 criterion is therefore checked at N_sub = 100, and the
production default N_sub = 10 is checked to the 1e-3 level that matters for e (docs/model.md §6)."""

import numpy as np

from solver.contacts import PipeWalls
from solver.particles import ParticleParameters, ParticleState, advance_particles

FAR_WALLS = PipeWalls(0.0, 0.0, 1e9, -1e9, 1e9)


def elastic(n_sub):
    return ParticleParameters(mass_model="dry", gravity=False, restitution=1.0, friction=0.0, dem_substeps=n_sub)


def kinetic_energy(state, params):
    return 0.5 * params.dem_mass * np.sum(state.velocity**2) + 0.5 * params.moment_of_inertia * np.sum(
        state.angular_velocity**2
    )


def cradle(params):
    # five beads in a row with small gaps; the first one is launched into the others
    r = params.radius
    n = 5
    x = np.arange(n) * (2 * r + 0.0123)
    state = ParticleState(np.c_[x, np.zeros(n), np.zeros(n)])
    state.velocity[0, 0] = 1e-3
    e0 = kinetic_energy(state, params)
    for _ in range(200):
        diag = advance_particles(state, params, FAR_WALLS, None)
    assert diag.n_contacts == 0
    return state, kinetic_energy(state, params) / e0 - 1


def test_newtons_cradle_conserves_energy_and_passes_momentum_on():
    params = elastic(100)
    state, error = cradle(params)
    assert abs(error) < 1e-6
    # the last bead carries (almost) all the momentum, total momentum exact to round-off
    assert state.velocity[-1, 0] > 0.999e-3
    assert abs(state.velocity[:, 0].sum() - 1e-3) < 1e-15


def test_cradle_energy_error_at_default_substeps_is_small():
    _, error = cradle(elastic(10))
    assert abs(error) < 1e-3


def test_random_elastic_gas_conserves_energy():
    # 40 beads with random velocities in free space; many oblique pair collisions; energy
    # checked every time the last open contact closes
    params = elastic(100)
    rng = np.random.default_rng(7)
    grid = np.stack(np.meshgrid(*[np.arange(0.5, 4.0, 1.0)] * 3, indexing="ij"), -1).reshape(-1, 3)[:40]
    state = ParticleState(grid + rng.uniform(-0.2, 0.2, grid.shape), velocity=rng.normal(0, 2e-3, grid.shape))
    state.velocity -= state.velocity.mean(0)
    e0 = kinetic_energy(state, params)
    checks = 0
    in_contact = False
    for _ in range(400):
        diag = advance_particles(state, params, FAR_WALLS, None)
        if diag.n_contacts:
            in_contact = True
        elif in_contact:
            in_contact = False
            checks += 1
            assert abs(kinetic_energy(state, params) / e0 - 1) < 1e-6
    assert checks >= 3
    assert np.all(state.angular_velocity == 0)  # frictionless: no spin is ever generated
