"""docs/model.md §10, test 10: a single bead settling in the quiescent pipe with two-way coupling.

The bead drags the fluid it falls through, and the distributed-particle model makes it see
its own volume in the hindrance (§3.2), so its settling speed is biased both ways. With the
self-volume switch on, the test asks |v - u_t|/u_t < 10 % against the model's own
Schiller-Naumann terminal velocity u_t = 0.010515 (docs/model.md §9); with it off the result is
reported as well. Measured here: +0.46 % with the switch on, -1.6 % with it off.
"""

import numpy as np
import pytest

from solver.config import load_config
from solver.simulation import FluidizedBed

TERMINAL_VELOCITY = 0.010515  # lattice units, docs/model.md §9 / test 9


def settling_speed(exclude_self_volume, steps=2200, window=400):
    cfg = load_config({"particles": {"count": 1}, "pipe": {"height": 0.2},
                       "inlet": {"superficial_velocity": 0.0, "ramp_time": 0.0},
                       "numerics": {"exclude_self_volume": exclude_self_volume},
                       "run": {"duration": 0.4, "averaging_start": 0.2}})
    p = cfg.lattice()
    # on the axis, 8 cells below the outlet: it falls ~17 cells before the window ends
    bed = FluidizedBed(p, position=np.array([[13.5, 13.5, p.nz - 8.0]]))
    v = np.empty(steps)
    for n in range(steps):
        bed.step()
        v[n] = -bed.particles.velocity[0, 2]
    assert bed.particles.position[0, 2] > p.particle_floor + 5
    return v[-window:].mean(), v[-window:].std()


@pytest.mark.parametrize("exclude_self_volume", [True, False])
def test_single_bead_settles_at_the_terminal_velocity_within_10_percent(exclude_self_volume):
    mean, spread = settling_speed(exclude_self_volume)
    assert spread < 0.01 * mean, "not yet terminal"
    assert abs(mean - TERMINAL_VELOCITY) / TERMINAL_VELOCITY < 0.10, mean / TERMINAL_VELOCITY
