"""summarize_runs builds one Dataset along superficial_velocity with the runs' scalars and profiles."""

import json

import numpy as np
import pytest
import xarray as xr

from solver.analysis import (
    BedProperties,
    fit_summary,
    richardson_zaki_solids_fraction,
    summarize_runs,
    synthetic_run,
)
from solver.io import write_dataset_atomic

VELOCITIES = [0.1814, 0.0945, 0.1525, 0.06, 0.12, 0.20, 0.22]


@pytest.fixture(scope="module")
def runs():
    return [synthetic_run(U, u_t=0.27, n=2.4, seed=i) for i, U in enumerate(VELOCITIES)]


def test_summary_structure(runs):
    s = summarize_runs(runs)
    assert list(s[ "superficial_velocity"].values) == sorted(VELOCITIES)
    assert s["superficial_velocity"].attrs["units"] == "m/s"
    for name in ("bed_mean_solids_fraction", "bed_mean_solids_fraction_std", "bed_pressure_drop",
                 "superficial_velocity_measured"):
        assert s[name].dims == ("superficial_velocity",)
    assert s["solids_fraction_axial"].dims == ("superficial_velocity", "z")
    assert s["solids_fraction"].dims == ("superficial_velocity", "z", "r")
    assert s["solids_fraction"].attrs["units"] == "1"
    # time series and snapshots stay in the run files
    assert "bed_height" not in s and "snapshot_solids_fraction" not in s
    assert s.sizes["z"] == runs[0].sizes["z"]


def test_summary_values_follow_their_runs(runs):
    s = summarize_runs(runs)
    for run in runs:
        U = float(run["superficial_velocity"])
        row = s.sel(superficial_velocity=U)
        assert float(row["bed_mean_solids_fraction"]) == float(run["bed_mean_solids_fraction"])
        np.testing.assert_array_equal(row["solids_fraction"].values, run["solids_fraction"].values)
    expected = richardson_zaki_solids_fraction(s["superficial_velocity"].values, 0.27, 2.4)
    np.testing.assert_allclose(s["bed_mean_solids_fraction"].values, expected, rtol=1e-14)


def test_summary_provenance(runs):
    s = summarize_runs(runs, sources=[f"run_{i}.nc" for i in range(len(runs))])
    assert s.attrs["run_count"] == len(runs)
    assert json.loads(s.attrs["source_runs"])[0] == "run_0.nc"
    assert s.attrs["created_by"] == "solver.analysis.summarize_runs"
    assert "date_created" in s.attrs and "solver_version" in s.attrs
    assert set(s["run_git_commit"].values) == {"synthetic"}
    row = s.sel(superficial_velocity=0.0945)
    assert str(row["run_source"].values) == "run_1.nc"
    assert json.loads(str(row["run_config_json"].values))["inlet"]["superficial_velocity"] == 0.0945


def test_summary_round_trips_through_netcdf_and_fits(tmp_path, runs):
    paths = []
    for i, run in enumerate(runs):
        path = tmp_path / f"run_{i}.nc"
        write_dataset_atomic(run, path)
        paths.append(path)
    s = summarize_runs(paths)
    out = tmp_path / "summary.nc"
    s.to_netcdf(out)
    with xr.open_dataset(out) as back:
        fit = fit_summary(back)
    assert fit.weighted
    assert fit.n == pytest.approx(2.4, abs=1e-6)
    assert fit.u_t == pytest.approx(0.27, rel=1e-6)
    assert fit_summary(s, velocity="measured").n == pytest.approx(2.4, abs=1e-6)
    assert not fit_summary(s, weighted=False).weighted


def test_runs_on_different_grids_are_outer_joined():
    a = synthetic_run(0.1, nz=32)
    b = synthetic_run(0.15, nz=64)
    s = summarize_runs([a, b])
    assert s.sizes["z"] == len(np.union1d(a.z.values, b.z.values))
    assert np.isnan(s["solids_fraction_axial"].sel(superficial_velocity=0.1)).any()


def test_duplicate_or_missing_velocity_is_an_error(runs):
    with pytest.raises(ValueError, match="duplicate"):
        summarize_runs([runs[0], runs[0]])
    with pytest.raises(ValueError, match="superficial_velocity"):
        summarize_runs([runs[0].drop_vars("superficial_velocity")])
    with pytest.raises(ValueError):
        summarize_runs([])


def test_synthetic_bed_height_and_pressure_drop_match_physics_section9():
    """docs/model.md §9: solid height 2.33 cm; phi 0.355/0.212/0.153 (n = 2.4, u_t = 0.2705);
    bed pressure drop 351 Pa."""
    bed = BedProperties()
    assert bed.solid_height == pytest.approx(0.0233, abs=5e-5)
    for U, phi, H_cm in ((0.0945, 0.355, 6.6), (0.1525, 0.212, 10.9), (0.1814, 0.153, 15.2)):
        got = float(richardson_zaki_solids_fraction(U, 0.2705, 2.4))
        assert abs(got - phi) <= 5e-4
        assert abs(100 * bed.solid_height / got - H_cm) <= 0.06
    run = synthetic_run(0.1525)
    assert float(run["bed_pressure_drop"]) == pytest.approx(351.0, rel=2e-3)
    # the profiles average back to the bed-mean fraction inside the bed
    z_in = run.z.values < 0.5 * bed.solid_height / float(run["bed_mean_solids_fraction"])
    assert float(run["solids_fraction_axial"][z_in].mean()) == pytest.approx(
        float(run["bed_mean_solids_fraction"]), rel=1e-3)
