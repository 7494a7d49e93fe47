"""Every SI <-> lattice conversion is reversible and dimensionally consistent."""

import numpy as np
import pytest

from solver import units
from solver.config import load_config

PAIRS = [
    (units.to_si_length, units.to_lattice_length),
    (units.to_si_time, units.to_lattice_time),
    (units.to_si_velocity, units.to_lattice_velocity),
    (units.to_si_acceleration, units.to_lattice_acceleration),
    (units.to_si_mass, units.to_lattice_mass),
    (units.to_si_force, units.to_lattice_force),
    (units.to_si_pressure, units.to_lattice_pressure),
    (units.to_si_density, units.to_lattice_density),
    (units.to_si_viscosity, units.to_lattice_viscosity),
    (units.to_si_stiffness, units.to_lattice_stiffness),
]


@pytest.fixture(scope="module", params=[{}, {"particles": {"radius": 0.5e-3}, "numerics": {"time_step": 1e-4}}])
def lp(request):
    return load_config(request.param).lattice()


@pytest.mark.parametrize("to_si, to_lattice", PAIRS)
def test_round_trip_scalar_and_array(lp, to_si, to_lattice):
    values = np.array([-3.5e-3, 0.0, 1e-6, 2.0, 7.0e4])
    assert np.allclose(to_lattice(to_si(values, lp), lp), values, rtol=1e-14, atol=0)
    assert to_si(to_lattice(1.234, lp), lp) == pytest.approx(1.234, rel=1e-14)


def test_si_inputs_come_back_exactly(lp):
    cfg_default = load_config()
    lp0 = cfg_default.lattice()
    assert units.to_si_velocity(lp0.superficial_velocity, lp0) == pytest.approx(0.1525, rel=1e-14)
    assert units.to_si_viscosity(lp0.nu, lp0) == pytest.approx(1e-6, rel=1e-14)
    assert units.to_si_acceleration(lp0.g, lp0) == pytest.approx(9.81, rel=1e-14)
    assert units.to_si_density(lp0.rho_f, lp0) == pytest.approx(1000.0, rel=1e-14)
    assert units.to_si_density(lp0.rho_p, lp0) == pytest.approx(2540.0, rel=1e-14)
    assert units.to_si_length(lp0.r_p, lp0) == pytest.approx(1e-3, rel=1e-14)
    assert units.to_si_length(lp0.nz, lp0) == pytest.approx(0.4961, abs=lp0.dx / 2)


def test_derived_units_are_consistent(lp):
    # force = pressure * area, pressure = density * velocity^2
    assert lp.force_unit == pytest.approx(lp.pressure_unit * lp.dx**2, rel=1e-14)
    assert lp.pressure_unit == pytest.approx(lp.density_unit * lp.velocity_unit**2, rel=1e-14)
    assert lp.mass_unit == pytest.approx(lp.density_unit * lp.dx**3, rel=1e-14)


def test_density_to_pressure_uses_sound_speed(lp):
    # docs/model.md §9: 351 Pa = 4.21e-3 lattice = c_s^2 * 0.0126 on D3Q19
    lp0 = load_config().lattice()
    p = units.density_to_si_pressure(lp0.rho_f + 0.0126, lp0)
    assert p == pytest.approx(351.0, rel=3e-3)
    assert units.to_lattice_pressure(351.0, lp0) == pytest.approx(4.21e-3, rel=2e-3)
