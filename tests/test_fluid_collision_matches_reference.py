"""Operator identity: one fused step equals a direct NumPy transcription of docs/model.md §1.2-1.4,
2 and 7.2 (periodic pull streaming, Guo velocity, raw and forcing-corrected Pi^neq, Smagorinsky
tau_eff from the quadratic, hybrid blend with the central-difference strain of the previous
velocity, regularized collision with Guo forcing and the mass source), on both lattices and for
plain BGK. Random non-equilibrium state, random force and mass source. Tolerance 1e-12 relative."""

import numpy as np
import pytest

from solver.fluid import FluidSolver
from solver.lattice import get_lattice

SHAPE = (4, 5, 6)


def reference_step(lat, f_post, u_prev, force, phi, tau0, c_s, sigma, bgk):
    c = lat.c.astype(float)
    f = np.stack([np.roll(f_post[q], shift=tuple(lat.c[q]), axis=(0, 1, 2)) for q in range(lat.q)])
    rho = f.sum(0)
    j = np.einsum("qa,qxyz->axyz", c, f)
    u = (j + force / 2) / rho
    usq = (u * u).sum(0)
    eye = np.eye(3)[:, :, None, None, None]
    pi = np.einsum("qa,qb,qxyz->abxyz", c, c, f)
    second_eq = (rho * lat.cs2 + rho * usq * (0.5 - lat.cs2 ** 2 / (2 * lat.lam))) * eye + rho * np.einsum("axyz,bxyz->abxyz", u, u)
    pineq = pi - second_eq
    uf = 0.5 * (np.einsum("axyz,bxyz->abxyz", u, force) + np.einsum("axyz,bxyz->abxyz", force, u))
    pihat = pineq + uf
    qn = np.sqrt(2 * (pihat * pihat).sum((0, 1)))
    kappa = lat.kappa
    tau = 0.5 * (tau0 + np.sqrt(tau0 ** 2 + 2 * c_s ** 2 * qn / (rho * kappa ** 2)))
    grad = np.stack([np.stack([(np.roll(u_prev[a], -1, axis=b) - np.roll(u_prev[a], 1, axis=b)) / 2
                               for b in range(3)]) for a in range(3)])  # grad[a, b] = d u_a / d x_b
    strain = 0.5 * (grad + grad.transpose(1, 0, 2, 3, 4))
    pused = sigma * pineq + (1 - sigma) * (-2 * rho * kappa * tau * strain - uf)
    cu = np.einsum("qa,axyz->qxyz", c, u)
    cf = np.einsum("qa,axyz->qxyz", c, force)
    w = lat.w[:, None, None, None]
    feq = w * rho * (1 + cu / lat.cs2 + (cu ** 2 - lat.cs2 * usq) / (2 * lat.lam))
    ccd = np.einsum("qa,qb->qab", c, c) - lat.cs2 * np.eye(3)
    fneq = w * (np.einsum("qa,axyz->qxyz", c, -force / 2) / lat.cs2
                + np.einsum("qab,abxyz->qxyz", ccd, pused) / (2 * lat.lam))
    sf = (1 - 1 / (2 * tau)) * w * (cf / lat.cs2 + (cu * cf - lat.cs2 * (u * force).sum(0)) / lat.lam)
    sm = phi * w * (1 + cu / lat.cs2 + (cu ** 2 - lat.cs2 * usq) / (2 * lat.lam))
    if bgk:
        fstar = f - (f - feq) / tau + sf + sm
    else:
        fstar = feq + (1 - 1 / tau) * fneq + sf + sm
    return fstar, rho, u, kappa * (tau - tau0)


@pytest.mark.parametrize("lattice,collision", [("D3Q19", "hybrid"), ("FCHC18", "hybrid"),
                                               ("D3Q19", "regularized"), ("D3Q19", "bgk"),
                                               ("FCHC18", "bgk")])
def test_fused_step_equals_reference_formulas(lattice, collision):
    lat = get_lattice(lattice)
    rng = np.random.default_rng(7)
    mask = np.zeros(SHAPE, dtype=bool)
    tau0 = 0.6 if collision == "bgk" else 0.5 + 3e-5
    viscosity = lat.viscosity_from_tau(tau0)
    u0 = rng.normal(0, 0.02, (3,) + SHAPE)
    fluid = FluidSolver(mask, viscosity, lattice=lattice, collision=collision, smagorinsky_constant=0.1,
                        periodic=True, initial_velocity=u0)
    f_post = fluid.populations * (1 + rng.normal(0, 1e-3, fluid.populations.shape))
    fluid.set_populations(f_post)
    force = rng.normal(0, 1e-3, (3,) + SHAPE)
    phi = rng.normal(0, 1e-3, SHAPE)
    fluid.force[...] = force
    fluid.mass_source[...] = phi
    u_prev = fluid.velocity.copy()
    fluid.step(1)
    sigma = 0.99 if collision == "hybrid" else 1.0
    fstar, rho, u, nut = reference_step(lat, f_post, u_prev, force, phi, tau0, 0.1, sigma, collision == "bgk")
    assert np.abs(fluid.populations - fstar).max() < 1e-12 * np.abs(fstar).max()
    # the reported density is the step's midpoint: sum f plus half the mass source
    assert np.abs(fluid.density - (rho + phi / 2)).max() < 1e-12 * 8
    assert np.abs(fluid.velocity - u).max() < 1e-12
    assert np.abs(fluid.eddy_viscosity - nut).max() < 1e-12 * max(nut.max(), 1e-8)
    assert nut.max() > 10 * viscosity or collision == "bgk"  # the LES term is exercised


def test_float32_step_tracks_float64():
    lat = get_lattice("D3Q19")
    rng = np.random.default_rng(3)
    u0 = rng.normal(0, 0.02, (3,) + SHAPE)
    results = []
    for dtype in (np.float64, np.float32):
        fluid = FluidSolver(np.zeros(SHAPE, bool), lat.viscosity_from_tau(0.5 + 3e-4), periodic=True,
                            initial_velocity=u0, dtype=dtype)
        fluid.step(20)
        assert fluid.velocity.dtype == dtype and fluid.populations.dtype == dtype
        results.append(fluid.velocity.astype(np.float64))
    assert np.abs(results[0] - results[1]).max() < 1e-5 * np.abs(results[0]).max() * 10
