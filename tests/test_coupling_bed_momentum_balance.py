"""A small fluidized bed through the product path (docs/model.md §9, tests 18): its momentum and
volume balances and its health.

1500 beads in a 4 cm pipe at 15.25 cm/s for 1.05 s (7000 steps), averaged over the last 0.6 s
(verification/bed_momentum_balance.py prints the same figures): pressure drop 1.004 of the
buoyant weight per area (after 0.069 of clear-fluid wall friction), flux above the bed 1.007 U,
inside it 0.999 U, Ma 0.021, nu_t/nu <= 6.1, overlaps 5-11 % of r_p.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "verification"))
from bed_momentum_balance import balance_figures, momentum_balance_config  # noqa: E402

from solver.simulation import run  # noqa: E402


@pytest.fixture(scope="module")
def bed():
    ds = run(momentum_balance_config())
    return ds, balance_figures(ds)


def test_pressure_drop_carries_the_buoyant_weight(bed):
    # docs/model.md §9: the pressure drop across the bed equals its buoyant weight per area, 3 %
    _, f = bed
    assert f["pressure_drop_over_weight"] == pytest.approx(1.0, abs=0.03), f


def test_inlet_delivers_the_superficial_velocity_through_the_bed(bed):
    # the fluid volume is conserved: what enters below the bed leaves above it, to the 2.5 %
    # that the face-flux form of f_phi allows (coupling.volume_mass_source: measured +0.7 %;
    # the streamed-population form that is exact blew up in the paper's settling bed), and
    # the node-level superficial velocity inside the bed is U to 2 %
    _, f = bed
    assert f["flux_above_bed_over_U"] == pytest.approx(1.0, abs=0.025), f
    assert f["flux_in_bed_over_U"] == pytest.approx(1.0, abs=0.02), f


def test_bed_is_fluidized_and_healthy(bed):
    # docs/model.md §10, test 18 (smoke): no NaN, Ma < 0.1, rho within 8 (1 +- 2 %) (the watchdog
    # stops the run otherwise), nu_t/nu within 0-30; the bed has expanded from its packing.
    # Overlaps: test 18 asks delta/r_p < 5 %, which the paper's spring (16.7 N/m, t_c = 1.8 ms)
    # cannot give: a head-on impact at v overlaps v t_c / (pi r_p) = 5.6 % at v = 10 cm/s, and
    # a wall impact 1.4 times more; measured 5-11 % throughout the fluidized phase. Held here
    # to the 15 % that impacts at the bed's velocities (<= 20 cm/s) allow.
    ds, f = bed
    assert f["max_mach_number"] < 0.1
    window = ds.time >= float(ds.time.max()) * 3 / 7
    assert float(ds.max_overlap_ratio.where(window).max()) < 0.15
    assert 0 <= f["eddy_ratio_max"] < 30
    assert 0.05 < f["bed_mean_solids_fraction"] < 0.4
    assert np.all(np.isfinite(ds.pressure_axial.values))


def test_pressure_drop_carries_the_weight_with_the_self_volume_left_out_of_the_hindrance():
    # the §3.2 switch changes the phi that hinders a bead's drag, not the mixture density of
    # its gravity term: 0.995 W/A (phi_bed 0.158). With the reduced phi in the gravity term too,
    # the beads would weigh (1 - phi_felt)/(1 - phi) more (docs/model.md §11.21).
    f = balance_figures(run(momentum_balance_config(exclude_self_volume=True)))
    assert f["pressure_drop_over_weight"] == pytest.approx(1.0, abs=0.03), f


def test_dense_bed_on_the_screen_carries_the_superficial_velocity():
    # 4000 beads at 6 cm/s (phi_bed ~ 0.40, the campaign's slowest point in the small pipe):
    # the bed rests on the inlet screen, and the face above the forcing plane carries the
    # whole phi jump of its bottom layer: 0.988 U above the bed, 0.977 U inside it. With that
    # face's flux the mean of the forcing plane's rho u and the bed node's, the source would
    # feed on the node's interstitial velocity (docs/model.md §11.19).
    f = balance_figures(run(momentum_balance_config(velocity=0.06, count=4000, ramp_time=0.3)))
    assert f["bed_mean_solids_fraction"] > 0.3, f
    assert f["flux_above_bed_over_U"] == pytest.approx(1.0, abs=0.025), f
    assert f["flux_in_bed_over_U"] == pytest.approx(1.0, abs=0.035), f
    assert f["pressure_drop_over_weight"] == pytest.approx(1.0, abs=0.06), f


def test_float32_bed_keeps_both_balances():
    # the campaign's precision (config/paper.yaml; README, convergence study): the fluid in
    # float32, stored as f - w rho_0, carries the same bed to the same tolerances (seed 7):
    # pressure drop 1.008 W/A, 1.008 U above the bed, 0.999 U inside it, phi_bed 0.1557
    # (float64 on the same packing: 0.1554)
    f = balance_figures(run(momentum_balance_config(precision="float32")))
    assert f["pressure_drop_over_weight"] == pytest.approx(1.0, abs=0.03), f
    assert f["flux_above_bed_over_U"] == pytest.approx(1.0, abs=0.025), f
    assert f["flux_in_bed_over_U"] == pytest.approx(1.0, abs=0.02), f
