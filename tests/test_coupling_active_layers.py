"""The coupling's grid passes (mass source, nodal fields, force) cover only a slab of layers
around the beads (``coupling.active_layers``): a coupled bed in a pipe much taller than the
bed gives bitwise the same beads and fluid as the passes over the whole column."""

import numpy as np

from conftest import tiny_bed_config
from solver.config import load_config
from solver.coupling import active_layers, bead_layers
from solver.simulation import COUPLING_LAYER_MARGIN, FluidizedBed


def test_slab_of_layers_gives_the_whole_column_result():
    cfg = tiny_bed_config()
    cfg["pipe"]["height"] = 0.2  # 52 layers, the bed in the lowest few
    beds = []
    for margin in (-1, COUPLING_LAYER_MARGIN):
        bed = FluidizedBed(load_config(cfg).lattice())
        bed.coupling_layer_margin = margin
        beds.append(bed)
    whole, slab = beds
    nz = whole.coupling.phi.shape[2]
    for _ in range(200):
        whole.step()
        slab.step()
    k_first, k_end = slab.active_layers
    assert whole.active_layers == (0, nz)
    assert k_first == 0 and k_end < 0.6 * nz  # the slab really is shorter than the column
    assert np.abs(slab.fluid.mass_source).max() > 0 and np.abs(slab.fluid.force).max() > 0
    for a, b in ((whole.particles.position, slab.particles.position),
                 (whole.particles.velocity, slab.particles.velocity),
                 (whole.fluid.velocity, slab.fluid.velocity),
                 (whole.fluid.mass_source, slab.fluid.mass_source),
                 (whole.fluid.force, slab.fluid.force)):
        assert np.array_equal(a, b)


def test_active_layers_widen_the_beads_layers_and_fall_back_to_the_whole_column():
    z = np.array([3.2, 7.9])
    assert bead_layers(z) == (2, 10)  # floor(z) and the layer above, one more each way
    assert active_layers((2, 10), (3, 11), 8, 64, False) == (0, 19)
    assert active_layers((30, 40), (30, 41), 8, 64, False) == (22, 49)
    assert active_layers((30, 40), (30, 41), 8, 45, False) == (22, 45)  # clamped to the pipe
    assert active_layers((30, 40), (30, 41), -1, 64, False) == (0, 64)  # switched off
    assert active_layers((30, 40), (30, 41), 8, 64, True) == (0, 64)  # periodic in z
    assert active_layers((30, 40), (20, 41), 8, 64, False) == (0, 64)  # a jump: blow-up
