"""The bed measures recover the known answers of uniform, synthetic beds."""

import numpy as np
import pytest

from solver import diagnostics


def paper_section(n=28, radius=13.1):
    i = np.arange(n) - (n - 1) / 2
    return (i[:, None] ** 2 + i[None, :] ** 2) >= radius ** 2


def test_bed_height_and_fraction_of_a_uniform_bed():
    rng = np.random.default_rng(1)
    z_floor, height, wall_radius, volume = 1.5, 20.0, 13.11, 0.0719
    n = 200_000
    z = z_floor + height * rng.random(n)
    measured = diagnostics.bed_height(z, z_floor)
    assert measured == pytest.approx(height, rel=5e-3)
    phi = diagnostics.bed_solids_fraction(n, volume, wall_radius, measured)
    assert phi == pytest.approx(n * volume / (np.pi * wall_radius ** 2 * height), rel=5e-3)


def test_radial_binning_covers_the_540_fluid_nodes_once():
    solid = paper_section()
    b = diagnostics.RadialBinning.for_section(solid, 13.5, 13.5, 13.11, 7)
    assert (b.node_bin >= 0).sum() == 540
    field = np.ones((28, 28, 4)) * 0.3
    np.testing.assert_allclose(b.node_average(field), 0.3)
    np.testing.assert_allclose(b.section_average(field), 0.3)
    # a field equal to the ring index is recovered ring by ring
    ring_field = np.repeat(np.where(b.node_bin >= 0, b.node_bin, 0)[:, :, None], 4, axis=2)
    np.testing.assert_allclose(b.node_average(ring_field.astype(float)),
                               np.tile(np.arange(7.0), (4, 1)))


@pytest.mark.parametrize("friction_gradient", [0.0, 2e-5])
def test_time_averager_returns_the_bed_pressure_drop_of_a_linear_profile(friction_gradient):
    """The drop is read from the inlet forcing plane (k_in = 1, below the screen at 1.5) to
    above the bed, less the clear fluid's wall friction over that length (its gradient fitted
    above the bed): a uniform friction gradient added everywhere must not change it."""
    solid = paper_section()
    nz = 40
    b = diagnostics.RadialBinning.for_section(solid, 13.5, 13.5, 13.11, 5)
    avg = diagnostics.TimeAverager((28, 28, nz), b)
    z = np.arange(nz)
    # dynamic pressure falling linearly through a bed from the floor (1.5) to 11.5, flat above
    pressure = np.where(z < 11.5, 1e-3 * (11.5 - np.maximum(z, 1.5)), 0.0)
    pressure = pressure + friction_gradient * (nz - 1 - z)
    cs2 = 1 / 3
    density = 8.0 + np.broadcast_to(pressure / cs2, (28, 28, nz))
    phi = np.broadcast_to(np.where((z >= 1.5) & (z <= 11.5), 0.3, 0.0), (28, 28, nz)).copy()
    velocity = np.zeros((3, 28, 28, nz))
    velocity[2] = 0.01
    position = np.column_stack([np.full(10, 13.5), np.full(10, 13.5), np.linspace(2, 11, 10)])
    for _ in range(3):
        avg.add(phi, velocity, density, 8.0, cs2, position, np.zeros((10, 3)), 10.0)
    res = avg.results(z_floor=1.5)
    assert res["pressure_drop_layers"][0] == 1
    assert res["bed_pressure_drop"] == pytest.approx(1e-3 * (11.5 - 1.5), rel=1e-9)
    k_low, k_high = res["pressure_drop_layers"]
    assert res["wall_friction_pressure_drop"] == pytest.approx(
        friction_gradient * (k_high - k_low), rel=1e-9, abs=1e-15)
    assert res["bed_mean_solids_fraction"] == pytest.approx(0.3, rel=1e-12)
    assert res["superficial_velocity_measured"] == pytest.approx(0.7 * 0.01, rel=1e-12)


def test_standard_error_of_white_noise_matches_sigma_over_sqrt_n():
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, 2.0, 4096)
    se = diagnostics.standard_error_of_mean(x)
    assert se == pytest.approx(2.0 / 64, rel=0.25)
    # correlated series: the block estimate is larger than the naive one
    y = np.repeat(rng.normal(size=256), 16)
    assert diagnostics.standard_error_of_mean(y) > 2.5 * y.std(ddof=1) / np.sqrt(y.size)


def test_share_near_ceiling_counts_the_beads_within_one_diameter_of_the_top():
    """Where the beads end up when U >= u_t: 3 of 8 beads sit within one diameter (0.5) of a
    ceiling at z = 10; a bead exactly one diameter below it is not counted."""
    z = np.array([1.0, 2.0, 3.0, 5.0, 9.5, 9.6, 9.9, 9.75])
    assert diagnostics.share_near_ceiling(z, 10.0, 0.5) == pytest.approx(3 / 8)
    assert diagnostics.share_near_ceiling(z[:4], 10.0, 0.5) == 0.0
    assert diagnostics.share_near_ceiling(np.array([]), 10.0, 0.5) == 0.0
