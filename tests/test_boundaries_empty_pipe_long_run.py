"""Long verification runs of the empty paper pipe (docs/model.md §7.2, 7.3, 10 test 17); slow.

* 100 000 steps (about 9 flow-throughs at Nz = 64): no NaN, Ma < 0.1, rho within 8(1 +- 2 %)
  everywhere, outflow within 1 % of the imposed flux averaged over the second half;
  noise acceptance after 50 000 steps: interior rms transverse velocity < 0.1 U and roughness
  ratio < 0.5.
* The paper-literal zero-gradient closures (both ends) drift in density: they must leave the
  2 % band (or blow up) within 60 000 steps, which is why they are not the default.

Run with: NUMBA_NUM_THREADS=2 pytest -m slow -s tests/test_boundaries_empty_pipe_long_run.py
"""

import json
import os

import numpy as np
import pytest

from solver.boundaries import pipe_fluid, pipe_flow_diagnostics

NU = 9.985e-6
U = 5.902e-3  # 15.25 cm/s in lattice units (docs/model.md §8)
NZ = 64


def run_pipe(steps, checkpoints, inlet_closure="extrapolation", outlet_closure="extrapolation",
             flux_window=None, stop_when_unhealthy=False):
    fluid, geometry = pipe_fluid(NU, U, nz=NZ, ramp_steps=5000, inlet_closure=inlet_closure,
                                 outlet_closure=outlet_closure)
    flux_sum = np.zeros(NZ)
    flux_samples = 0
    history = {}
    worst = {"rho_min": 8.0, "rho_max": 8.0, "mach_max": 0.0}
    while fluid.time_step < steps:
        fluid.step(10)
        t = fluid.time_step
        if flux_window and flux_window[0] < t <= flux_window[1]:
            flux_sum += fluid.velocity[2][geometry.section_fluid].sum(axis=0)
            flux_samples += 1
        if t % 500 == 0 or t in checkpoints:
            d = pipe_flow_diagnostics(fluid, geometry, U)
            if t > 5000:  # after the ramp
                worst["rho_min"] = min(worst["rho_min"], d["rho_min"])
                worst["rho_max"] = max(worst["rho_max"], d["rho_max"])
                worst["mach_max"] = max(worst["mach_max"], d["mach_max"])
            if t in checkpoints:
                history[t] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in d.items()}
            healthy = d["finite"] and 0.98 * 8 < d["rho_min"] and d["rho_max"] < 1.02 * 8
            if stop_when_unhealthy and not healthy:
                return t, history, worst, None
    mean_flux = flux_sum / max(flux_samples, 1) / (geometry.fluid_nodes_per_section * U)
    return fluid.time_step, history, worst, mean_flux


@pytest.mark.slow
def test_empty_pipe_100k_steps_stable_physical_and_smooth():
    steps = 100_000
    t, history, worst, mean_flux = run_pipe(steps, checkpoints={10_000, 30_000, 50_000, 100_000},
                                            flux_window=(50_000, 100_000))
    summary = {"steps": t, "worst_after_ramp": worst, "mean_flux_ratio_second_half": mean_flux.tolist(),
               "checkpoints": {k: {kk: vv for kk, vv in v.items() if kk != "flux_ratio"} for k, v in history.items()}}
    print(json.dumps(summary, indent=1))
    out = os.environ.get("FLUIDBED_LONG_RUN_JSON")
    if out:
        with open(out, "w") as fh:
            json.dump(summary, fh, indent=1)
    assert all(h["finite"] for h in history.values())
    assert worst["mach_max"] < 0.1
    assert 0.98 * 8 < worst["rho_min"] and worst["rho_max"] < 1.02 * 8, worst
    assert np.abs(mean_flux[2:NZ - 1] - 1).max() < 0.01, mean_flux
    at50k = history[50_000]
    assert at50k["transverse_rms"] < 0.1, at50k
    assert at50k["roughness"] < 0.5, at50k


@pytest.mark.slow
def test_paper_literal_zero_gradient_closures_drift():
    t, history, worst, _ = run_pipe(60_000, checkpoints=set(), inlet_closure="zero_gradient",
                                    outlet_closure="zero_gradient", stop_when_unhealthy=True)
    print(f"literal closures left the 2 % density band at step {t}")
    assert t < 60_000
