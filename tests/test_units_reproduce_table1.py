"""The SI -> lattice conversion reproduces the paper's Table 1 and docs/model.md §8.

Table 1 (Kroll-Rabotin et al.) prints lattice values to 1-3 significant figures, so each
row is checked to half a unit of its last printed digit; docs/model.md §8 gives 4 significant
figures, checked to 0.05 % (relative 5e-4) unless stated.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from solver import boundaries, contacts, units
from solver.config import load_config

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def lp():
    return load_config(REPO / "config" / "paper.yaml").lattice()


# (attribute, Table 1 printed value, half a unit of its last digit)
TABLE1_ROWS = [
    ("r_p", 0.258, 0.0005),
    ("rho_p", 20.3, 0.05),
    ("pipe_diameter_cells", 26.2, 0.05),
    ("rho_f", 8.0, 0.0),
    ("nu", 1e-5, 0.05e-5),  # printed 10^-5: one significant figure
    ("g", 5.69e-5, 0.005e-5),
    ("k_n", 0.0516, 0.00005),  # sigma, from 16.7 N/m
    ("restitution", 0.97, 0.0),  # k
    ("friction", 0.3, 0.0),  # f_c
]


@pytest.mark.parametrize("name, printed, half_digit", TABLE1_ROWS)
def test_table1_row_reproduced_to_printed_precision(lp, name, printed, half_digit):
    assert abs(getattr(lp, name) - printed) <= half_digit + 1e-15


def test_table1_time_step_is_one_lattice_unit(lp):
    assert units.to_lattice_time(150e-6, lp) == pytest.approx(1.0, abs=1e-15)


def test_viscosity_is_the_exact_value_not_the_rounded_one(lp):
    # docs/model.md §8: nu dt/dx^2 = 9.985e-6 (tau_0 - 1/2 = 3.0e-5); use the exact value.
    assert lp.nu == pytest.approx(9.9846e-6, rel=1e-12)
    assert lp.tau0 - 0.5 == pytest.approx(2.99538e-5, rel=1e-9)


@pytest.mark.parametrize(
    "name, expected, rel",
    [
        ("dx", 3.876e-3, 5e-4),
        ("mass_unit", 7.279e-6, 5e-4),
        ("velocity_unit", 25.84, 5e-4),
        ("force_unit", 1.254, 5e-4),
        ("pressure_unit", 8.35e4, 5e-4),
        ("density_unit", 125.0, 1e-12),
        ("rho_p", 20.32, 1e-12),
        ("V_p", 0.07194, 5e-4),
        ("m_p", 1.4617, 5e-4),
        ("m_virtual", 1.7495, 5e-4),
        ("g", 5.695e-5, 5e-4),
        ("buoyant_weight", 5.047e-5, 5e-4),
        ("pipe_diameter_cells", 26.21, 5e-4),
        ("wall_radius", 13.11, 5e-4),
    ],
)
def test_physics_section8_derived_value(lp, name, expected, rel):
    assert getattr(lp, name) == pytest.approx(expected, rel=rel)


def test_buoyant_weight_in_newton(lp):
    assert units.to_si_force(lp.buoyant_weight, lp) == pytest.approx(6.33e-5, rel=1e-3)


def test_grid_is_28_by_28_by_128_with_540_fluid_nodes(lp):
    assert (lp.nx, lp.ny, lp.nz) == (28, 28, 128)
    assert lp.pipe_axis == (13.5, 13.5)
    assert lp.fluid_node_count == 540
    assert 2 * math.sqrt(lp.fluid_node_count / math.pi) == pytest.approx(26.22, abs=0.005)


def test_cross_section_is_smallest_even_size_with_a_solid_ring():
    # 19.02 cells: R = 9.51 lies in (9.5, 9.513], where n = 2 ceil(R - 1/2) + 2 would add a ring
    for diameter in (4.0, 7.3, 10.0, 19.02, 26.2128, 40.5, 101.0):
        n = boundaries.section_size(diameter)
        assert n % 2 == 0
        mask = boundaries.section_fluid_mask(n, diameter)
        ring = np.concatenate([mask[0], mask[-1], mask[:, 0], mask[:, -1]])
        assert not ring.any()
        smaller = boundaries.section_fluid_mask(n - 2, diameter)
        ring_smaller = np.concatenate([smaller[0], smaller[-1], smaller[:, 0], smaller[:, -1]])
        assert ring_smaller.any()


def test_lattice_parameters_and_the_pipe_geometry_share_one_section():
    lp = load_config({"pipe": {"diameter": 19.02 * 3.876e-3}}).lattice()
    geometry = boundaries.stepped_pipe(lp.pipe_diameter_cells, lp.nz)
    assert geometry.solid_mask.shape == (lp.nx, lp.ny, lp.nz)
    assert geometry.fluid_nodes_per_section == lp.fluid_node_count


def test_inlet_profile_mean_and_factor_counts(lp):
    # docs/model.md §7.2: 440 nodes factor 1, 24/32/16/28 at 0.5/0.625/0.75/0.875; mean 0.9417
    mask = boundaries.section_fluid_mask(28, lp.pipe_diameter_cells)
    factors = boundaries.inlet_profile(mask)[0][mask]
    counts = {f: int(np.sum(np.isclose(factors, f))) for f in (1.0, 0.5, 0.625, 0.75, 0.875)}
    assert counts == {1.0: 440, 0.5: 24, 0.625: 32, 0.75: 16, 0.875: 28}
    assert lp.inlet_profile_mean == pytest.approx(0.9417, abs=5e-5)


@pytest.mark.parametrize(
    "U_si, U_lattice, u0_lattice",
    [(0.0945, 3.657e-3, 3.884e-3), (0.1525, 5.902e-3, 6.267e-3), (0.1814, 7.020e-3, 7.455e-3)],
)
def test_superficial_velocity_rows(U_si, U_lattice, u0_lattice):
    lp = load_config({"inlet": {"superficial_velocity": U_si}}).lattice()
    assert lp.superficial_velocity == pytest.approx(U_lattice, rel=5e-4)
    assert lp.inlet_peak_velocity == pytest.approx(u0_lattice, rel=5e-4)
    assert lp.inlet_mach == pytest.approx(u0_lattice * math.sqrt(3.0), rel=5e-4)


def test_terminal_and_stokes_rows(lp):
    assert units.to_lattice_velocity(0.270, lp) == pytest.approx(0.01045, rel=5e-4)
    assert units.to_lattice_velocity(0.2717, lp) == pytest.approx(0.010515, rel=5e-4)
    tau_p = 2540 * (2e-3) ** 2 / (18 * 1e-3)
    assert tau_p == pytest.approx(0.564, rel=1e-3)
    assert units.to_lattice_time(tau_p, lp) == pytest.approx(3763, rel=5e-4)


def test_contact_table_of_physics_section6(lp):
    # virtual-mass columns: pair m_eff 0.875, eta 4.12e-3, t_c 12.9; wall 1.750, 5.83e-3, 18.3
    assert lp.eta_n_pair == pytest.approx(4.12e-3, rel=2e-3)
    assert lp.eta_n_wall == pytest.approx(5.83e-3, rel=2e-3)
    assert lp.contact_time_pair == pytest.approx(12.9, abs=0.05)
    assert lp.contact_time_wall == pytest.approx(18.3, abs=0.05)
    assert units.to_si_time(lp.contact_time_pair, lp) == pytest.approx(1.94e-3, abs=5e-6)
    # dry-mass columns: pair 0.731 -> 11.8 steps, wall 1.462 -> 16.7 steps, eta 3.77e-3 / 5.33e-3
    for m_eff, steps, damping in ((lp.m_p / 2, 11.8, 3.77e-3), (lp.m_p, 16.7, 5.33e-3)):
        eta = contacts.normal_damping(0.97, m_eff, lp.k_n)
        assert eta == pytest.approx(damping, rel=2e-3)
        assert contacts.contact_time(m_eff, lp.k_n, eta) == pytest.approx(steps, abs=0.05)


def test_stiffness_in_newton_per_metre(lp):
    assert units.to_si_stiffness(lp.k_n, lp) == pytest.approx(16.7, rel=1e-12)


def test_schedule_in_steps(lp):
    assert lp.ramp_steps == 5000
    assert lp.total_steps == round(10.0 / 150e-6)
    assert lp.averaging_start_step == round(5.0 / 150e-6)
    assert lp.sample_interval_steps >= 1


def test_energy_ratio_switch_gives_sqrt_restitution():
    lp = load_config({"particles": {"restitution_is_energy_ratio": True}}).lattice()
    assert lp.restitution == pytest.approx(math.sqrt(0.97), rel=1e-15)


def test_fchc18_sound_speed_and_mach():
    lp = load_config({"numerics": {"lattice": "FCHC18"}}).lattice()
    assert lp.cs2 == 0.5
    assert lp.inlet_mach == pytest.approx(lp.inlet_peak_velocity / math.sqrt(0.5), rel=1e-14)


def test_float32_precision_is_a_numpy_dtype():
    assert load_config({"numerics": {"precision": "float32"}}).lattice().dtype == np.float32
