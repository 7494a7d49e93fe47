"""Closure coefficients reproduce docs/model.md §10, test 13 and their analytic low-Reynolds limits."""

import math

import numpy as np
import pytest

from solver import forces
from solver.particles import ParticleParameters, ParticleState

# docs/model.md §10.13 values are given to 5 significant digits.
REL = 5e-5


@pytest.mark.parametrize(
    "re_p, re_s, expected",
    [(10.0, 2.0, 1.2625), (100.0, 20.0, 0.15238)],
)
def test_saffman_mei_lift_coefficient_matches_table(re_p, re_s, expected):
    assert forces.saffman_mei_lift_coefficient(re_p, re_s) == pytest.approx(expected, rel=REL)


def test_mei_correction_value():
    assert forces.mei_lift_correction(10.0, 2.0) == pytest.approx(0.43412, rel=REL)


def test_mei_correction_capped_at_one_beyond_fit():
    # Re_p > 40 branch 0.0524 sqrt(Re_S/2) exceeds 1 for Re_S > 728: capped (docs/model.md §4.2)
    assert forces.mei_lift_correction(200.0, 2000.0) == 1.0
    assert forces.mei_lift_correction(200.0, 100.0) == pytest.approx(0.0524 * math.sqrt(50.0), rel=1e-12)


@pytest.mark.parametrize("re_p, re_r, expected", [(10.0, 5.0, 0.49029), (100.0, 20.0, 0.33191)])
def test_oesterle_bui_dinh_lift_coefficient_matches_table(re_p, re_r, expected):
    assert forces.oesterle_bui_dinh_lift_coefficient(re_p, re_r) == pytest.approx(expected, rel=REL)


@pytest.mark.parametrize("re_r, expected", [(10.0, 20.106), (100.0, 2.5740)])
def test_rotational_drag_coefficient_matches_table(re_r, expected):
    assert forces.rotational_drag_coefficient(re_r) == pytest.approx(expected, rel=REL)


def test_rotational_drag_branches_meet_at_32():
    # docs/model.md §5: the two branches agree at Re_R = 32 to within 0.2 %
    low = 64.0 * math.pi / 32.0
    high = 12.9 / math.sqrt(32.0) + 128.4 / 32.0
    assert forces.rotational_drag_coefficient(32.0) == pytest.approx(low, rel=1e-14)
    assert abs(high / low - 1.0) < 2e-3


def test_drag_coefficient_and_hindrance_exponent_match_table():
    assert forces.drag_coefficient(540.0) == pytest.approx(0.54686, rel=REL)
    assert forces.hindrance_exponent(540.0) == pytest.approx(3.3958, rel=REL)
    assert forces.hindrance_exponent(10**1.5) == pytest.approx(3.0500, rel=REL)
    assert forces.hindrance_exponent(0.0) == 3.7


def test_drag_regimes_and_product_form():
    nu, r = 9.985e-6, 0.258
    for re in (0.1, 0.49, 0.5, 10.0, 540.0, 999.0, 1000.0, 5000.0):
        slip = re * nu / (2 * r)
        assert forces.drag_coefficient_times_slip(slip, r, nu) == pytest.approx(
            forces.drag_coefficient(re) * slip, rel=1e-12
        )
    # Schiller-Naumann switch at Re = 0.5 jumps by 0.15 * 0.5^0.687 = 9 % (docs/model.md §4.1)
    jump = forces.drag_coefficient(0.5) / forces.drag_coefficient(0.5 - 1e-12) - 1
    assert jump == pytest.approx(0.15 * 0.5**0.687, rel=1e-6)
    assert forces.drag_coefficient(1000.0) == 0.44
    # Re = 0 (no slip) needs no division
    assert forces.drag_coefficient_times_slip(0.0, r, nu) == pytest.approx(12 * nu / r, rel=1e-15)


def _one_particle(params, u=(0, 0, 0), w=(0, 0, 0), omega_p=(0, 0, 0), v=(0, 0, 0)):
    state = ParticleState([[5.0, 5.0, 5.0]], velocity=[v], angular_velocity=[omega_p])
    zero = np.zeros((1, 3))
    return forces.fluid_particle_forces(
        state, params, np.array([u], float), np.array([w], float), zero, np.zeros(1)
    )


ONLY = dict(
    drag=False, shear_lift=False, rotation_lift=False, added_mass=False,
    stress_gradient=False, gravity=False, rotational_drag=False,
)


def test_stokes_drag_limit():
    p = ParticleParameters(**{**ONLY, "drag": True})
    du = 1e-7
    f = _one_particle(p, u=(0, 0, du)).particle_force[0]
    stokes = 6 * math.pi * p.fluid_density * p.viscosity * p.radius * du
    assert f[2] == pytest.approx(stokes, rel=1e-12)
    assert f[0] == 0 and f[1] == 0


def test_saffman_force_low_reynolds_limit():
    # Mei's f -> 1 as Re_p -> 0: F = (pi/8) 4.1126 rho_f nu d^2 |du| sqrt(|w|/nu) (du x w)/(|du||w|)
    p = ParticleParameters(**{**ONLY, "shear_lift": True})
    du, w = 1e-10, 1e-10
    f = _one_particle(p, u=(du, 0, 0), w=(0, 0, w)).particle_force[0]
    d = 2 * p.radius
    magnitude = math.pi / 8 * forces.SAFFMAN_MEI_CONSTANT * p.fluid_density * p.viscosity * d**2 * du * math.sqrt(w / p.viscosity)
    # du x w = x x z = -y
    assert f[1] == pytest.approx(-magnitude, rel=1e-6)
    assert abs(f[0]) + abs(f[2]) == 0.0
    # Saffman's printed constant 1.615 (= 6.46/4): agrees to the rounding of 4.1126 (2.4e-5)
    saffman = 1.615 * p.fluid_density * p.viscosity * d**2 * du * math.sqrt(w / p.viscosity)
    assert -f[1] == pytest.approx(saffman, rel=3e-5)


def test_rubinow_keller_lift_low_reynolds_limit():
    # C_LR -> Re_R/Re_p: F = (pi/8) rho_f d^3 Omega x du, Omega = (1/2) curl u - omega_p
    p = ParticleParameters(**{**ONLY, "rotation_lift": True})
    du, omega_p = 1e-10, 2e-10
    f = _one_particle(p, u=(du, 0, 0), omega_p=(0, 0, omega_p), w=(0, 0, 0)).particle_force[0]
    d = 2 * p.radius
    omega_rel = np.array([0, 0, -omega_p])
    expected = math.pi / 8 * p.fluid_density * d**3 * np.cross(omega_rel, [du, 0, 0])
    assert f[1] == pytest.approx(expected[1], rel=1e-6)
    assert abs(f[0]) + abs(f[2]) == 0.0


def test_rubinow_keller_torque_low_reynolds_limit():
    # T = 8 pi mu r^3 Omega, with Omega = (1/2) curl u - omega_p
    p = ParticleParameters(**{**ONLY, "rotational_drag": True})
    curl, omega_p = 3e-6, 1e-6
    t = _one_particle(p, w=(0, curl, 0), omega_p=(0, omega_p, 0)).fluid_torque[0]
    expected = 8 * math.pi * p.fluid_density * p.viscosity * p.radius**3 * (0.5 * curl - omega_p)
    assert t[1] == pytest.approx(expected, rel=1e-6)
    assert t[0] == 0 and t[2] == 0
