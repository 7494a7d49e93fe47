"""The per-bead force kernel evaluates each term with the scalar closures' values.

The kernel does not call the closures as they are: it takes one logarithm of Re_p and one of
(1 - phi) per bead and shares them between the drag, its hindrance exponent and the rotation
lift. Each term alone is compared here, bead by bead, with the closures (which the coefficient
tests check against published values) assembled in Python, so a term fed the wrong Reynolds
number, porosity or logarithm fails."""

import math

import numpy as np
import pytest

from solver import forces
from solver.particles import ParticleParameters, ParticleState

SWITCHES = ("drag", "shear_lift", "rotation_lift", "added_mass", "stress_gradient", "gravity",
            "rotational_drag")
# the kernel's shared logarithms differ from the closures' own by an ulp or so
REL = 1e-13


def _case(n=96, seed=11):
    rng = np.random.default_rng(seed)
    state = ParticleState(rng.uniform(2, 20, (n, 3)), velocity=rng.normal(0, 5e-3, (n, 3)),
                          angular_velocity=rng.normal(0, 2e-3, (n, 3)))
    # slips from Stokes flow (Re_p ~ 0.05) to the Newton regime (Re_p ~ 5000): all three drag regimes
    scale = np.exp(rng.uniform(np.log(1e-6), np.log(0.05), n))[:, None]
    u = state.velocity + scale * rng.normal(0, 1, (n, 3))
    w = rng.normal(0, 5e-3, (n, 3))
    phi = rng.uniform(0, 0.6, n)
    return state, u, w, phi


def _only(term, **extra):
    return ParticleParameters(**{s: (s == term) for s in SWITCHES}, **extra)


def _kernel(params, case):
    state, u, w, phi = case
    zero = np.zeros_like(u)
    return forces.fluid_particle_forces(state, params, u, w, zero, phi)


def _term_alone(term):
    """The random case, the parameters with only ``term`` on, and the kernel's result."""
    case = _case()
    params = _only(term)
    return case, params, _kernel(params, case)


@pytest.mark.parametrize("drag_law", forces.DRAG_LAWS)
def test_drag_term_is_the_drag_factor_closure(drag_law):
    # for the published laws the kernel calls library_drag_factor itself: this holds its wiring
    # (the law's code, the per-bead loop); their values are tests/test_forces_drag_laws.py's
    case = _case()
    state, u, _, phi = case
    params = _only("drag", drag_law=drag_law)
    out = _kernel(params, case)
    code = forces.DRAG_LAW_CODES[drag_law]
    for p in range(len(phi)):
        du = u[p] - state.velocity[p]
        k = forces.drag_factor_per_volume(float(np.linalg.norm(du)), float(phi[p]), params.radius,
                                          params.viscosity, params.fluid_density, code)
        np.testing.assert_allclose(out.particle_force[p], params.volume * k * du, rtol=REL, atol=0)


def test_rotation_lift_term_is_the_oesterle_bui_dinh_closure():
    case, params, out = _term_alone("rotation_lift")
    state, u, w, _ = case
    d = 2.0 * params.radius
    for p in range(len(u)):
        du = u[p] - state.velocity[p]
        omega = 0.5 * w[p] - state.angular_velocity[p]
        slip, rotation = np.linalg.norm(du), np.linalg.norm(omega)
        re_p = d * slip / params.viscosity
        re_r = d * d * rotation / params.viscosity
        c_lr = forces.oesterle_bui_dinh_lift_coefficient(re_p, re_r)
        # 3/8 rho_f C_LR |du| / |Omega| (Omega x du) per unit volume (docs/model.md §4.3)
        expected = (3.0 / (8.0 * params.radius) * params.fluid_density * c_lr * slip / rotation
                    * np.cross(omega, du))
        np.testing.assert_allclose(out.particle_force[p], params.volume * expected, rtol=REL,
                                   atol=0)


def _case_with_a_high_reynolds_chunk():
    """The random case, 160 beads, with the first chunk of the kernel (FORCE_CHUNK beads) all
    above Re_p = 40: the kernel skips exp(-Re_p/10) for such a chunk (only Mei's branch for
    Re_p <= 40 uses it), the second and third chunks mix both branches."""
    state, u, w, phi = _case(n=160, seed=12)
    params = _only("shear_lift")
    first = slice(0, forces.FORCE_CHUNK)
    du = u[first] - state.velocity[first]
    # Re_p between 50 and 5000 (the closure's own Re_p from |du|)
    target = np.exp(np.random.default_rng(3).uniform(np.log(50), np.log(5000), du.shape[0]))
    speed = target * params.viscosity / (2.0 * params.radius)
    u[first] = state.velocity[first] + du * (speed / np.linalg.norm(du, axis=1))[:, None]
    return (state, u, w, phi), params


@pytest.mark.parametrize("chunks", ["mixed", "one_high_reynolds"])
def test_shear_lift_term_is_the_saffman_mei_closure(chunks):
    if chunks == "mixed":
        case, params, out = _term_alone("shear_lift")
    else:
        case, params = _case_with_a_high_reynolds_chunk()
        out = _kernel(params, case)
        re_first = 2.0 * params.radius * np.linalg.norm(
            case[1][:forces.FORCE_CHUNK] - case[0].velocity[:forces.FORCE_CHUNK], axis=1
        ) / params.viscosity
        re_rest = 2.0 * params.radius * np.linalg.norm(
            case[1][forces.FORCE_CHUNK:] - case[0].velocity[forces.FORCE_CHUNK:], axis=1
        ) / params.viscosity
        assert re_first.min() > forces.MEI_LOW_REYNOLDS_END
        assert re_rest.min() < forces.MEI_LOW_REYNOLDS_END < re_rest.max()
    state, u, w, _ = case
    d = 2.0 * params.radius
    for p in range(len(u)):
        du = u[p] - state.velocity[p]
        re_p = d * np.linalg.norm(du) / params.viscosity
        re_s = d * d * np.linalg.norm(w[p]) / params.viscosity
        c_ls = forces.saffman_mei_lift_coefficient(re_p, re_s)
        expected = 0.75 * params.fluid_density * c_ls * np.cross(du, w[p])
        np.testing.assert_allclose(out.particle_force[p], params.volume * expected, rtol=REL,
                                   atol=0)


def test_torque_is_the_rotational_drag_closure():
    case, params, out = _term_alone("rotational_drag")
    state, _, w, _ = case
    d = 2.0 * params.radius
    for p in range(len(w)):
        omega = 0.5 * w[p] - state.angular_velocity[p]
        rotation = np.linalg.norm(omega)
        c_r = forces.rotational_drag_coefficient(d * d * rotation / params.viscosity)
        expected = 0.5 * params.fluid_density * params.radius**5 * c_r * rotation * omega
        np.testing.assert_allclose(out.fluid_torque[p], expected, rtol=REL, atol=0)
    assert not np.any(out.particle_force)


@pytest.mark.parametrize("drag_law", forces.DRAG_LAWS)
def test_bead_at_rest_in_still_fluid_takes_the_stokes_limits(drag_law):
    # Re_p = 0 (ln Re_p = -inf inside the kernel): no force, no NaN, under every law
    state = ParticleState(np.full((2, 3), 5.0))
    zero = np.zeros((2, 3))
    params = ParticleParameters(gravity=False, drag_law=drag_law)
    out = forces.fluid_particle_forces(state, params, zero, zero, zero, np.array([0.0, 0.4]))
    for a in out[:3]:
        assert np.all(np.isfinite(a)) and not np.any(a)
    assert forces.hindrance_exponent(0.0) == 3.7
    assert forces.drag_coefficient_times_slip(0.0, params.radius, params.viscosity) == (
        12.0 * params.viscosity / params.radius)
    assert math.isfinite(forces.drag_factor_per_volume(0.0, 0.4, params.radius, params.viscosity,
                                                       params.fluid_density, 0))


@pytest.mark.parametrize("drag_law", forces.DRAG_LAWS)
def test_drag_at_vanishing_slip_is_the_closures(drag_law):
    # Re_p from 1e-30 to 1e-3: the richardson_zaki rows floor ln Re_s at -60, where the law is
    # its Stokes limit; the kernel must still give the closure's K there
    n = 8
    state = ParticleState(np.full((n, 3), 5.0))
    params = _only("drag", drag_law=drag_law)
    slip = np.logspace(-30, -3, n) * params.viscosity / (2.0 * params.radius)
    u = np.zeros((n, 3))
    u[:, 2] = slip
    phi = np.linspace(0.0, 0.55, n)
    out = forces.fluid_particle_forces(state, params, u, np.zeros((n, 3)), np.zeros((n, 3)), phi)
    code = forces.DRAG_LAW_CODES[drag_law]
    for p in range(n):
        k = forces.drag_factor_per_volume(float(slip[p]), float(phi[p]), params.radius,
                                          params.viscosity, params.fluid_density, code)
        np.testing.assert_allclose(out.particle_force[p, 2], params.volume * k * slip[p],
                                   rtol=REL, atol=0)
