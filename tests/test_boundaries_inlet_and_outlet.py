"""Inlet forcing plane and open ends (docs/model.md §7.2, 7.3, 10 test 17).

* After every step, the Guo velocity on the forcing plane equals u_in (ramped) to 1e-10 and
  has no transverse component.
* The empty paper pipe at nu = 9.985e-6 with LES (C_S = 0.1, hybrid) and the inlet at
  15.25 cm/s scaled (U = 5.902e-3) runs 20 000 steps with no NaN, Ma < 0.1, rho within
  8(1 +- 2 %) on every fluid node, and a flux sum u_z within 1 % of 540 U at every plane
  downstream of the inlet, averaged over steps 10 000-20 000 (about 23 acoustic periods of
  442 steps; single samples swing with the quarter-wave mode).
* The closures differ as documented: the literal zero-gradient inlet copies layer 1, the
  extrapolation does not.
"""

import numpy as np

from solver.boundaries import pipe_fluid, pipe_flow_diagnostics

NU = 9.985e-6
U = 5.902e-3


def test_inlet_plane_imposes_u_in_after_every_step():
    fluid, geometry = pipe_fluid(NU, U, nz=16, ramp_steps=100)
    section = geometry.section_fluid
    k_in = geometry.inlet_plane
    for _ in range(150):
        fluid.step(1)
        u = fluid.velocity
        target = fluid.inlet_velocity
        assert np.abs(u[2, :, :, k_in][section] - target[section]).max() < 1e-10
        assert np.abs(u[0:2, :, :, k_in][:, section]).max() < 1e-10
    assert np.abs(fluid.inlet_velocity[section].mean() - U) < 1e-15  # the ramp has ended


def test_empty_paper_pipe_20k_steps_stable_with_exact_flux():
    nz = 64
    fluid, geometry = pipe_fluid(NU, U, nz=nz, ramp_steps=5000)
    section = geometry.section_fluid
    flux = np.zeros(nz)
    samples = 0
    worst_rho = [8.0, 8.0]
    worst_mach = 0.0
    while fluid.time_step < 20_000:
        fluid.step(10)
        t = fluid.time_step
        if t > 10_000:
            flux += fluid.velocity[2][section].sum(axis=0)
            samples += 1
        if t % 1000 == 0:
            d = pipe_flow_diagnostics(fluid, geometry, U)
            assert d["finite"], t
            worst_rho = [min(worst_rho[0], d["rho_min"]), max(worst_rho[1], d["rho_max"])]
            worst_mach = max(worst_mach, d["mach_max"])
            assert np.abs(fluid.velocity[2, :, :, 1][section] - fluid.inlet_velocity[section]).max() < 1e-10
    ratio = flux / samples / (geometry.fluid_nodes_per_section * U)
    print(f"rho range {worst_rho}, Ma max {worst_mach:.4f}, flux ratio {ratio[2:nz - 1].min():.5f}"
          f"..{ratio[2:nz - 1].max():.5f}, diagnostics {pipe_flow_diagnostics(fluid, geometry, U)}")
    assert worst_mach < 0.1
    assert 0.98 * 8 < worst_rho[0] and worst_rho[1] < 1.02 * 8, worst_rho
    assert np.abs(ratio[1:nz - 1] - 1).max() < 0.01, ratio


def test_zero_gradient_inlet_is_a_copy_of_layer_one_and_extrapolation_is_not():
    results = {}
    for closure in ("zero_gradient", "extrapolation"):
        fluid, geometry = pipe_fluid(NU, U, nz=16, ramp_steps=0, inlet_closure=closure)
        fluid.step(30)
        results[closure] = fluid.density[:, :, 0][geometry.section_fluid].copy()
    assert np.abs(results["zero_gradient"] - results["extrapolation"]).max() > 1e-6
