"""Bad input raises ValueError naming the parameter, the value and the limit, before any compute."""

import numpy as np
import pytest

from solver.boundaries import InletForcing, Outlet, stepped_pipe
from solver.fluid import FluidSolver

MASK = np.zeros((4, 4, 4), bool)


@pytest.mark.parametrize("viscosity", [0.0, -1e-3])
def test_viscosity_at_or_below_zero_means_tau_at_most_half(viscosity):
    with pytest.raises(ValueError, match=r"viscosity.*tau.*> 1/2"):
        FluidSolver(MASK, viscosity, periodic=True)


def test_mask_without_fluid():
    with pytest.raises(ValueError, match=r"solid_mask.*no fluid"):
        FluidSolver(np.ones((4, 4, 4), bool), 0.01, periodic=True)


def test_inlet_mach_above_limit():
    geometry = stepped_pipe(26.2, nz=8)
    with pytest.raises(ValueError, match=r"superficial_velocity.*Mach.*0\.1"):
        InletForcing.for_pipe(geometry, 0.06)
    profile = np.full((28, 28), 0.06)
    with pytest.raises(ValueError, match=r"inlet.*Mach.*0\.1"):
        FluidSolver(geometry.solid_mask, 1e-3, inlet=InletForcing(profile), outlet=Outlet())


def test_unknown_lattice_and_collision_names():
    with pytest.raises(ValueError, match=r"lattice.*'D2Q9'.*D3Q19"):
        FluidSolver(MASK, 0.01, lattice="D2Q9", periodic=True)
    with pytest.raises(ValueError, match=r"collision.*'mrt'.*hybrid"):
        FluidSolver(MASK, 0.01, collision="mrt", periodic=True)
    with pytest.raises(ValueError, match=r"closure.*'neumann'"):
        Outlet(closure="neumann")


def test_bgk_below_its_verification_limit():
    with pytest.raises(ValueError, match=r"bgk.*tau >= 0.55"):
        FluidSolver(MASK, 1e-5, collision="bgk", periodic=True)
