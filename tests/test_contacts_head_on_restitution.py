"""Binary head-on collisions without fluid (dry mass), docs/model.md §10, test 15:
e = 0.970 +- 0.001, particle-particle t_c = 11.8 +- 0.2 steps, particle-wall t_c = 16.7 +- 0.2."""

import numpy as np
import pytest

from solver.contacts import PipeWalls
from solver.particles import ParticleParameters, ParticleState, advance_particles

FAR_WALLS = PipeWalls(0.0, 0.0, 1e9, -1e9, 1e9)
DRY = ParticleParameters(mass_model="dry", gravity=False)


def collide_pair(params, v0=1e-3, gap=0.02, steps=60):
    """Two beads approach along x at +-v0; returns (restitution, contact time from the free
    flights before and after, in fluid steps)."""
    r = params.radius
    state = ParticleState([[0.0, 0.0, 0.0], [2 * r + gap, 0.0, 0.0]], velocity=[[v0, 0, 0], [-v0, 0, 0]])
    for _ in range(steps):
        diag = advance_particles(state, params, FAR_WALLS, None)
    assert diag.n_contacts == 0  # separated again
    v_rel_after = state.velocity[1, 0] - state.velocity[0, 0]
    e = v_rel_after / (2 * v0)
    t_start = gap / (2 * v0)  # free approach
    distance = state.position[1, 0] - state.position[0, 0]
    t_end = steps - (distance - 2 * r) / v_rel_after  # free flight back to touching distance
    return e, t_end - t_start, state


def test_pair_restitution_and_contact_time():
    e, t_c, state = collide_pair(DRY)
    assert abs(e - 0.970) <= 1e-3
    assert abs(t_c - 11.8) <= 0.2
    assert abs(DRY.contact_time_pair - 11.8) <= 0.05
    # head-on and frictionless in effect: no spin, momentum conserved to round-off
    assert np.all(state.angular_velocity == 0)
    assert abs(state.velocity[:, 0].sum()) < 1e-18


def test_pair_restitution_independent_of_impact_speed_and_onset_phase():
    # linear spring-dashpot: e does not depend on the impact velocity; what remains is the phase
    # of the contact onset within a sub-step (dashpot force jumps on at touch), < 1e-3 at N_sub = 10
    es = []
    for v0, gap in [(2e-4, 0.00413), (5e-4, 0.0117), (1e-3, 0.0229), (1.5e-3, 0.0371)]:
        e, t_c, _ = collide_pair(DRY, v0=v0, gap=gap, steps=60)
        es.append(e)
        assert abs(t_c - 11.8) <= 0.2
    assert max(es) - min(es) < 1e-3
    assert all(abs(e - 0.970) <= 1e-3 for e in es)


def test_virtual_mass_lengthens_contact():
    # docs/model.md §6 table: 12.9 steps with m* = (rho_p + C_M rho_f) V_p
    params = ParticleParameters(gravity=False)
    e, t_c, _ = collide_pair(params)
    assert abs(t_c - 12.9) <= 0.2
    assert abs(e - 0.970) <= 1e-3


def test_wall_restitution_and_contact_time():
    r = DRY.radius
    walls = PipeWalls(0.0, 0.0, 1e9, 0.0, 1e9)
    v0, gap, steps = 1e-3, 0.01, 60
    state = ParticleState([[0.0, 0.0, r + gap]], velocity=[[0, 0, -v0]])
    for _ in range(steps):
        advance_particles(state, DRY, walls, None)
    v_after = state.velocity[0, 2]
    e = v_after / v0
    t_end = steps - (state.position[0, 2] - r) / v_after
    t_c = t_end - gap / v0
    assert abs(e - 0.970) <= 1e-3
    assert abs(t_c - 16.7) <= 0.2


def test_substep_count_controls_accuracy():
    # too few sub-steps per contact are refused (docs/model.md §6: t_c/dt_sub >= 10)
    with pytest.raises(ValueError, match="dem_substeps"):
        ParticleParameters(mass_model="dry", dem_substeps=0)
    with pytest.warns(UserWarning, match="sub-steps"):
        p1 = ParticleParameters(mass_model="dry", gravity=False, dem_substeps=1)
    e1, _, _ = collide_pair(p1)
    # N_sub = 1 is measurably worse than N_sub = 10 for a single onset (docs/model.md §11.22)
    assert abs(e1 - 0.970) > 2e-3


def wall_restitution(params, v0, gap, steps=60):
    walls = PipeWalls(0.0, 0.0, 1e9, 0.0, 1e9)
    state = ParticleState([[0.0, 0.0, params.radius + gap]], velocity=[[0, 0, -v0]])
    for _ in range(steps):
        advance_particles(state, params, walls, None)
    return state.velocity[0, 2] / v0


@pytest.mark.parametrize("mass_model", ["dry", "virtual"])
@pytest.mark.parametrize("substeps", [2, 4])
def test_restitution_error_of_few_substeps_averages_out_over_the_onset_phase(mass_model, substeps):
    """What few sub-steps cost is a per-collision error set by where in a sub-step the contact
    starts (the dashpot force switches on at touch), not a bias: over 16 onsets spread evenly
    over one fluid step the mean e stays 0.970 +- 0.001 at N_sub = 2 (measured 0.9704, pair
    and wall, dry and virtual mass; single onsets 0.9683 to 0.9736) and 4 (0.9703; 0.9698 to
    0.9712). In a bed the onsets fall at random phases."""
    params = ParticleParameters(gravity=False, dem_substeps=substeps, mass_model=mass_model)
    v0 = 1e-3
    onsets = 10 + np.arange(16) / 16  # approach times in fluid steps
    pair = np.array([collide_pair(params, v0=v0, gap=2 * v0 * t)[0] for t in onsets])
    wall = np.array([wall_restitution(params, v0, v0 * t) for t in onsets])
    for e in (pair, wall):
        assert abs(e.mean() - 0.970) <= 1e-3
        assert np.abs(e - 0.970).max() <= (4e-3 if substeps == 2 else 1.5e-3)
        assert e.max() - e.min() > 2e-4  # the onset phase does matter: the sweep is not degenerate
