"""Momentum balance of a small fluidized bed (issue 4): once the bed is steady, the pressure drop
across it should equal its buoyant weight per fluid cross-section area within 3 %.

Runs a 1500-bead bed in a 4 cm pipe at 15.25 cm/s for 5000 steps and prints, averaged over the
last 2000: the fluid force the beads feel (sum F_h,z) against their buoyant weight, the fluid
force received per layer, and the section-averaged pressure per layer. Exits 1 when the balance
misses 3 %. This is a verification script, not a test: at the time of writing it fails (see
docs/coupling.md), and it is kept to measure the fix.

    python verification/bed_momentum_balance.py
"""

import logging
import sys

import numpy as np

from solver.config import load_config
from solver.simulation import FluidizedBed


def main(steps=5000, average_from=3000):
    logging.getLogger("solver.particles").setLevel(logging.ERROR)
    cfg = load_config({"particles": {"count": 1500}, "pipe": {"diameter": 0.04, "height": 0.12},
                       "run": {"duration": 1.2, "averaging_start": 0.6},
                       "inlet": {"ramp_time": 0.1}})
    p = cfg.lattice()
    bed = FluidizedBed(p)
    section = ~bed.geometry.solid_mask[:, :, 0]
    layer_force = np.zeros(p.nz)
    pressure = np.zeros(p.nz)
    bead_support = 0.0
    samples = 0
    for step in range(steps):
        bed.step()
        if step >= average_from:
            fluid_fraction = 1 - np.minimum(bed.coupling.phi, 0.62)
            layer_force += (bed.fluid.force[2] * fluid_fraction)[section].sum(axis=0)
            pressure += p.cs2 * (bed.fluid.density[section].mean(axis=0) - p.rho_f)
            bead_support += bed.reaction_buffer[:, 2].sum()
            samples += 1
    layer_force /= samples
    pressure /= samples
    bead_support /= samples
    weight = bed.particles.n * bed.particle_parameters.volume * (p.rho_p - p.rho_f) * p.g
    area = p.fluid_node_count
    expected = weight / area
    drop = pressure[2] - pressure[-3]
    np.set_printoptions(precision=6, suppress=True, linewidth=150)
    print(f"fluid force on the beads / buoyant weight: {bead_support / weight:.4f}")
    print(f"fluid force received / buoyant weight:     {-layer_force.sum() / weight:.4f}")
    print(f"pressure drop layer 2 -> top: {drop:.3e}, expected W/A = {expected:.3e} "
          f"(ratio {drop / expected:.3f})")
    print("pressure per layer:", pressure)
    print("fluid force per layer / A:", layer_force / area)
    return 0 if abs(drop / expected - 1) < 0.03 else 1


if __name__ == "__main__":
    sys.exit(main())
