"""Oblique wall impacts without fluid (dry mass), docs/model.md §10, test 16 and the tangential spring.

Full sliding (tan theta = v_t/v_n = 3 > (7/2) mu (1 + e)): v_t' = v_t - mu (1+e) v_n and
|omega'| = (5/2) mu (1+e) v_n/r_p, to 1 %. A sticking impact (tan theta = 0.1) exercises the
tangential spring history over the ~17 fluid steps of the contact: with k_t/m_t = k_n/m the spring
rebounds the contact-point slip to -e times its value."""

import numpy as np

from solver.contacts import WALL_FLOOR, PipeWalls
from solver.particles import ParticleParameters, ParticleState, advance_particles

DRY = ParticleParameters(mass_model="dry", gravity=False)
FLOOR = PipeWalls(0.0, 0.0, 1e9, 0.0, 1e9)


def impact(tan_theta, v_n=1e-3, steps=40, record=None):
    r = DRY.radius
    gap = 0.005
    state = ParticleState([[0.0, 0.0, r + gap]], velocity=[[tan_theta * v_n, 0, -v_n]])
    for _ in range(steps):
        advance_particles(state, DRY, FLOOR, None)
        if record is not None:
            record.append(state.contact_history(0))
    return state


def test_full_sliding_impact():
    v_n, mu = 1e-3, DRY.friction
    state = impact(3.0, v_n)
    e = state.velocity[0, 2] / v_n
    assert abs(e - 0.97) < 1e-3
    expected_vt = 3.0 * v_n - mu * (1 + e) * v_n
    expected_spin = 2.5 * mu * (1 + e) * v_n / DRY.radius
    assert abs(state.velocity[0, 0] / expected_vt - 1) < 0.01
    assert abs(abs(state.angular_velocity[0, 1]) / expected_spin - 1) < 0.01
    # friction opposes the slip (+x): the bead spins with omega_y > 0 (top moves forward)
    assert state.angular_velocity[0, 1] > 0
    # the sliding analytic answer with the nominal e = 0.97, the figure of docs/model.md §10, test 16
    assert abs(state.velocity[0, 0] / (3 * v_n - mu * 1.97 * v_n) - 1) < 0.01


def test_sticking_impact_reverses_contact_slip_through_the_spring_history():
    v_n = 1e-3
    record = []
    state = impact(0.1, v_n, record=record)
    slip_before = 0.1 * v_n
    slip_after = state.velocity[0, 0] - DRY.radius * state.angular_velocity[0, 1]
    # tangential spring oscillation has the normal period: slip comes back reversed, ~ -e (5 %)
    assert abs(slip_after / (-0.97 * slip_before) - 1) < 0.05
    # during the contact the history slot is keyed by the floor and the spring is tangential
    in_contact = [(p, s) for p, s in record if len(p) and p[0] == WALL_FLOOR]
    assert len(in_contact) >= 15
    assert all(abs(s[0, 2]) < 1e-15 for _, s in in_contact)
    assert max(abs(s[0, 0]) for _, s in in_contact) > 0
    # the contact has opened: the history is dropped
    assert len(record[-1][0]) == 0


def test_sticking_impact_is_not_possible_without_history():
    # with friction 0 the tangential slip is untouched: shows the previous test measures the spring
    params = ParticleParameters(mass_model="dry", gravity=False, friction=0.0)
    r = params.radius
    state = ParticleState([[0.0, 0.0, r + 0.005]], velocity=[[1e-4, 0, -1e-3]])
    for _ in range(40):
        advance_particles(state, params, FLOOR, None)
    assert state.velocity[0, 0] == 1e-4
    assert np.all(state.angular_velocity == 0)
