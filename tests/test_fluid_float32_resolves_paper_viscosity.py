"""Precision at the paper's relaxation time (tau_0 - 1/2 = 3e-5, nu = 9.985e-6 lattice): a shear
wave u_x = U sin(2 pi z / 16) decays as exp(-nu k^2 t) in float32 as in float64.

One step's viscous change of a population is then about 1e-8 of f = w rho_0 + ..., below
float32's resolution of f (6e-8 relative). When the kernel stored f itself, float32 lost the
viscosity: the same wave decayed at 0.04 nu (regularized) and 1.73 nu instead of float64's 4.25 nu
(hybrid). The kernel stores f - w rho_0 (FluidSolver.population_deviation), whose digits carry
the flow: regularized 1.0129 nu (float64) and 1.0082 nu
(float32), the difference from 1 being the lattice's dispersion at 16 cells; hybrid 4.2455 and
4.2398 nu (the hybrid's own numerical viscosity at this tau and wavelength: docs/fluid.md).
Held to 2 % of the analytic rate (regularized) and to 1 % between the precisions (both)."""

import numpy as np
import pytest

from solver.fluid import FluidSolver
from solver.lattice import get_lattice

N = 16
NU_PAPER = 9.985e-6  # docs/model.md §8 (Table 1) scaling: tau_0 - 1/2 = 3 nu = 3.0e-5


def wave_viscosity(collision, dtype, steps=80_000, every=500):
    z = np.arange(N)
    mode = np.sin(2 * np.pi * z / N)
    u0 = np.zeros((3, 1, 1, N))
    u0[0, 0, 0] = 1e-3 * mode
    fluid = FluidSolver(np.zeros((1, 1, N), bool), NU_PAPER, collision=collision,
                        smagorinsky_constant=0.0, periodic=True, initial_velocity=u0, dtype=dtype)
    times, amplitudes = [], []
    for t in range(every, steps + 1, every):
        fluid.step(every)
        times.append(t)
        amplitudes.append(2 / N * (fluid.velocity[0, 0, 0].astype(np.float64) * mode).sum())
    rate = -np.polyfit(times, np.log(amplitudes), 1)[0]
    return rate / (2 * np.pi / N) ** 2


def test_paper_tau_is_three_times_the_viscosity():
    assert abs(get_lattice("D3Q19").tau_from_viscosity(NU_PAPER) - 0.5 - 3e-5) < 1e-7


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_regularized_wave_decays_at_the_molecular_viscosity(dtype):
    measured = wave_viscosity("regularized", dtype)
    assert measured / NU_PAPER == pytest.approx(1.0, abs=0.02), measured / NU_PAPER


@pytest.mark.parametrize("collision", ["regularized", "hybrid"])
def test_float32_wave_decays_as_float64(collision):
    single = wave_viscosity(collision, np.float32)
    double = wave_viscosity(collision, np.float64)
    assert single / double == pytest.approx(1.0, abs=0.01), (single / NU_PAPER, double / NU_PAPER)
