"""docs/model.md §10, test 8: the sign of f_phi and the conservation of mixture volume.

A slab of particles (phi ~ 0.1) is carried at a prescribed velocity V through a triply periodic
column, with no coupling forces: only the mass source f_phi = rho/(1-phi) D phi/Dt (§3.1, sign
corrected from the paper's eq. 4) tells the fluid that solids move. The mixture volume flux
q(z) = <(1 - phi) u_z + phi V>_xy must then be uniform in z (to 5 % of phi V); without f_phi, or
with the paper's sign, q jumps by about phi V at the slab edges. The fluid volume
sum (1 - phi) rho must not drift (relative 1e-4 over 1e4 steps; measured 8.2e-5 with the
face-flux form of coupling.volume_mass_source; a central difference of phi drifts less but
loses 3.7 % of the flux through a fluidized bed, docs/model.md §11.19).
"""

import numpy as np
import pytest

from solver import coupling
from solver.fluid import FluidSolver

SHAPE = (8, 8, 48)
V = 0.004
RADIUS = 0.258


def slab_particles(rng):
    """phi ~ 0.1 over z = 8-24 of an 8 x 8 section, with cosine-tapered edges 4 cells wide
    (a resolved slab: the claim is about f_phi, not about a one-cell jump in phi)."""
    volume = 4 / 3 * np.pi * RADIUS ** 3
    count = int(0.1 * 64 * 12 / volume)
    z = []
    while len(z) < count:
        trial = rng.uniform(8, 24, 4 * count)
        edge = np.minimum(trial - 8, 24 - trial) / 4
        keep = rng.random(trial.size) < np.where(edge >= 1, 1.0, 0.5 - 0.5 * np.cos(np.pi * edge))
        z.extend(trial[keep].tolist())
    position = np.column_stack([rng.uniform(0, 8, count), rng.uniform(0, 8, count),
                                np.array(z[:count])])
    return position, np.full(count, volume)


def run_slab(sign, steps, record_from):
    rng = np.random.default_rng(11)
    position, volume = slab_particles(rng)
    fluid = FluidSolver(np.zeros(SHAPE, bool), 0.1, collision="regularized",
                        smagorinsky_constant=0.0, periodic=True)
    work = coupling.CouplingWorkspace(fluid.solid_mask, len(position), periodic=(True, True, True))
    work.update_weights(position)
    work.deposit(volume)
    work.phi_previous[...] = work.phi
    flux = np.zeros(SHAPE[2])
    fluid_volume = []
    samples = 0
    for n in range(steps):
        if n > 0:
            position[:, 2] = (position[:, 2] + V) % SHAPE[2]
            work.update_weights(position)
            work.deposit(volume)
        coupling.volume_mass_source(work.phi, work.phi_previous, fluid.velocity, fluid.density,
                                    work.solid, work.periodic, -1, fluid.mass_source)
        fluid.mass_source *= sign
        fluid.step()
        fluid_volume.append(float(((1 - work.phi) * fluid.density).sum()))
        if n >= record_from:
            q = (1 - work.phi) * fluid.velocity[2] + work.phi * V
            flux += q.mean(axis=(0, 1))
            samples += 1
    phi_slab = float(work.phi.mean(axis=(0, 1)).max())
    return (flux / samples if samples else None), phi_slab, np.array(fluid_volume)


@pytest.fixture(scope="module")
def corrected():
    return run_slab(+1.0, 1500, 1000)


def test_mixture_volume_flux_is_uniform_with_the_corrected_sign(corrected):
    flux, phi_slab, _ = corrected
    assert 0.08 < phi_slab < 0.2
    spread = flux.max() - flux.min()
    assert spread < 0.05 * phi_slab * V, (spread, phi_slab * V)


@pytest.mark.parametrize("sign", [0.0, -1.0])
def test_flux_jumps_without_the_source_or_with_the_papers_sign(sign):
    flux, phi_slab, _ = run_slab(sign, 1500, 1000)
    assert flux.max() - flux.min() > 0.5 * phi_slab * V


def test_fluid_volume_does_not_drift():
    _, _, fluid_volume = run_slab(+1.0, 10_000, 10_000)
    drift = abs(fluid_volume[-1] - fluid_volume[0]) / fluid_volume[0]
    assert drift < 1e-4, drift
