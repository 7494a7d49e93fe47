"""Taylor-Green vortex (docs/model.md §10, test 4): the 2-D mode u_a = U0 sin(k a) cos(k b),
u_b = -U0 cos(k a) sin(k b) in a periodic N x N box, k = 2 pi / N, U0 = 0.01, tau = 0.8:
kinetic energy decays as exp(-4 nu k^2 t) (0.01542 per step at N = 32). Rate error < 1 % and
falling roughly as N^-2; with LES on, the decay is at least as fast and monotonic.

The mode lies in the x-z plane (ny = 1) so the box runs on the kernel's z-contiguous path; the
spec's x-y orientation is the same problem rotated."""

import numpy as np

from solver.fluid import FluidSolver

TAU = 0.8
NU = (TAU - 0.5) / 3
U0 = 0.01


def energy_history(n, collision="regularized", smagorinsky=0.0, steps=None):
    k = 2 * np.pi / n
    x = np.arange(n)[:, None]
    z = np.arange(n)[None, :]
    u = np.zeros((3, n, 1, n))
    u[0, :, 0, :] = U0 * np.sin(k * x) * np.cos(k * z)
    u[2, :, 0, :] = -U0 * np.cos(k * x) * np.sin(k * z)
    fluid = FluidSolver(np.zeros((n, 1, n), bool), NU, collision=collision,
                        smagorinsky_constant=smagorinsky, periodic=True, initial_velocity=u)
    rate_expected = 4 * NU * k ** 2
    steps = steps or int(1.5 / rate_expected)
    energies = []
    for _ in range(steps):
        fluid.step(1)
        energies.append(0.5 * (fluid.density * (fluid.velocity ** 2).sum(0)).sum())
    return np.array(energies), rate_expected


def decay_rate(energies, skip=20):
    t = np.arange(len(energies))[skip:]
    return -np.polyfit(t, np.log(energies[skip:]), 1)[0]


def test_taylor_green_rate_within_one_percent_and_converging():
    errors = {}
    for n in (16, 32):
        energies, expected = energy_history(n)
        errors[n] = abs(decay_rate(energies) / expected - 1)
        if n == 32:
            assert abs(expected - 0.01542) < 1e-5
    assert errors[32] < 0.01, errors
    # second-order convergence: doubling N should cut the error about fourfold (accept > 2.5x)
    assert errors[32] < errors[16] / 2.5, errors


def test_taylor_green_with_les_decays_faster_and_monotonically():
    laminar, _ = energy_history(32, steps=300)
    les, _ = energy_history(32, collision="hybrid", smagorinsky=0.1, steps=300)
    assert np.all(np.diff(les) < 0)
    assert np.all(les <= laminar * (1 + 1e-12))
    assert les[-1] < laminar[-1]
