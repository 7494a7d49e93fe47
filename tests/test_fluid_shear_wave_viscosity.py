"""Shear-wave decay (docs/model.md §10, test 1): u_x = U sin(2 pi z / N) in a periodic column decays
as exp(-nu k^2 t) with nu = (tau - 1/2)/3 on both D3Q19 and FCHC18 (lambda-form equilibrium).
N = 32, tau = 0.8. Measured nu within 1 %."""

import numpy as np
import pytest

from solver.fluid import FluidSolver
from solver.lattice import get_lattice

N = 32
TAU = 0.8


def measured_viscosity(lattice, collision):
    lat = get_lattice(lattice)
    nu = lat.viscosity_from_tau(TAU)
    z = np.arange(N)
    u0 = np.zeros((3, 1, 1, N))
    u0[0, 0, 0] = 1e-3 * np.sin(2 * np.pi * z / N)
    fluid = FluidSolver(np.zeros((1, 1, N), bool), nu, lattice=lattice, collision=collision,
                        smagorinsky_constant=0.0, periodic=True, initial_velocity=u0)
    mode = np.sin(2 * np.pi * z / N)
    times, amplitudes = [], []
    for t in range(1, 801):
        fluid.step(1)
        if t >= 100 and t % 20 == 0:
            times.append(t)
            amplitudes.append(2 / N * (fluid.velocity[0, 0, 0] * mode).sum())
    rate = -np.polyfit(times, np.log(amplitudes), 1)[0]
    return rate / (2 * np.pi / N) ** 2, nu


@pytest.mark.parametrize("lattice", ["D3Q19", "FCHC18"])
@pytest.mark.parametrize("collision", ["bgk", "regularized"])
def test_shear_wave_gives_viscosity_tau_minus_half_over_three(lattice, collision):
    measured, expected = measured_viscosity(lattice, collision)
    assert abs(expected - 0.1) < 1e-15
    assert abs(measured / expected - 1) < 0.01, f"nu = {measured:.5f}, expected {expected:.5f}"
