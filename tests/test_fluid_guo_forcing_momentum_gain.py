"""Guo forcing with the first-order non-equilibrium term kept (docs/model.md §1.3 step 3, 10 test 6):
in a uniformly forced periodic box the total momentum grows by exactly F per node per step and
the mass stays constant (1e-12); with a mass source f_phi the step adds exactly f_phi of mass
and f_phi u of momentum (S^m = f_phi f^eq(1, u), docs/model.md §3.1)."""

import numpy as np
import pytest

from solver.fluid import FluidSolver

SHAPE = (4, 4, 8)


@pytest.mark.parametrize("lattice", ["D3Q19", "FCHC18"])
@pytest.mark.parametrize("collision", ["hybrid", "regularized"])
def test_momentum_gain_is_exactly_the_force(lattice, collision):
    rng = np.random.default_rng(11)
    fluid = FluidSolver(np.zeros(SHAPE, bool), 1e-3, lattice=lattice, collision=collision,
                        periodic=True, initial_velocity=rng.normal(0, 0.01, (3,) + SHAPE))
    f_node = np.array([2e-4, -1e-4, 3e-4])
    fluid.force[...] = f_node[:, None, None, None]
    nodes = np.prod(SHAPE)
    mass0 = fluid.mass()
    p_prev = fluid.momentum()
    for _ in range(50):
        fluid.step(1)
        p = fluid.momentum()
        gain = (p - p_prev) / nodes
        assert np.abs(gain - f_node).max() < 1e-12 * np.abs(f_node).max() * nodes, gain
        p_prev = p
    assert abs(fluid.mass() / mass0 - 1) < 1e-12


def test_uniform_force_from_rest_keeps_density_uniform():
    fluid = FluidSolver(np.zeros(SHAPE, bool), 1e-3, periodic=True)
    f_node = np.array([2e-4, -1e-4, 3e-4])
    fluid.force[...] = f_node[:, None, None, None]
    fluid.step(100)
    assert np.ptp(fluid.density) < 1e-12 and abs(fluid.density.mean() - 8) < 1e-12
    # Guo velocity after n steps of uniform forcing from rest: u = (n - 1/2) F / rho
    assert np.abs(fluid.velocity - (99.5 * f_node / 8)[:, None, None, None]).max() < 1e-13


def test_mass_source_adds_mass_and_momentum_f_phi_u():
    rng = np.random.default_rng(5)
    fluid = FluidSolver(np.zeros(SHAPE, bool), 1e-2, periodic=True,
                        initial_velocity=rng.normal(0, 0.01, (3,) + SHAPE))
    fluid.step(3)
    phi = rng.normal(0, 1e-3, SHAPE)
    fluid.mass_source[...] = phi
    mass0 = fluid.mass()
    p0 = fluid.momentum()
    fluid.step(1)
    u = fluid.velocity
    assert abs(fluid.mass() - mass0 - phi.sum()) < 1e-12 * mass0
    expected = p0 + (phi * u).reshape(3, -1).sum(1)
    assert np.abs(fluid.momentum() - expected).max() < 1e-13 * mass0
