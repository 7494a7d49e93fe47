"""Staircase pipe and inlet profile (docs/model.md §7.1, 7.2): the paper's D = 26.2 gives a 28 x 28
section, axis on the node corner (13.5, 13.5), 540 fluid nodes, R_w = sqrt(540/pi) = 13.11;
the 8-neighbour profile has 440 nodes at factor 1 and 24/32/16/28 at 0.5/0.625/0.75/0.875,
mean 0.9417; particle floor z_in = k_in + 0.5, ceiling z_out = Nz - 1.5."""

import numpy as np

from solver.boundaries import InletForcing, inlet_profile, stepped_pipe


def test_paper_pipe_has_540_fluid_nodes_and_area_equivalent_radius():
    g = stepped_pipe(26.2, nz=128)
    assert g.solid_mask.shape == (28, 28, 128)
    assert g.axis == (13.5, 13.5)
    assert g.fluid_nodes_per_section == 540
    assert abs(g.wall_radius - np.sqrt(540 / np.pi)) < 1e-12 and abs(g.wall_radius - 13.11) < 0.005
    assert np.array_equal(g.solid_mask[:, :, 0], ~g.section_fluid)
    assert np.all(g.solid_mask == g.solid_mask[:, :, :1])  # the same section on every layer
    assert (g.inlet_plane, g.particle_floor, g.particle_ceiling) == (1, 1.5, 126.5)
    # thresholds 13.0 to 13.2 give the same node set (docs/model.md §7.1)
    for d in (26.0, 26.4):
        assert np.array_equal(stepped_pipe(d, nz=4).section_fluid, g.section_fluid)


def test_inlet_profile_levels_and_mean():
    g = stepped_pipe(26.2, nz=8)
    shape, mean = inlet_profile(g.section_fluid)
    values = shape[g.section_fluid]
    counts = {v: int((values == v).sum()) for v in (1.0, 0.5, 0.625, 0.75, 0.875)}
    assert counts == {1.0: 440, 0.5: 24, 0.625: 32, 0.75: 16, 0.875: 28}
    assert abs(mean - 0.94167) < 1e-4
    assert np.all(shape[~g.section_fluid] == 0)
    inlet = InletForcing.for_pipe(g, 5.902e-3)
    assert abs(inlet.velocity_profile[g.section_fluid].mean() - 5.902e-3) < 1e-15
    assert abs(inlet.velocity_profile.max() - 5.902e-3 / mean) < 1e-15  # u_0 = U / 0.9417
