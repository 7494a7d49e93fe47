"""A bed still expanding while it is averaged: the summary carries each run's drift of the bed
solids fraction across its averaging window, and the systematic error of n includes the fit of
the window's last half (docs/model.md §9.2)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from solver.analysis import (WINDOW_DRIFT, averaging_window_drift, fit_richardson_zaki,
                             fit_variants, summarize_runs, synthetic_run)

TIME = np.arange(0.015, 10.0, 0.015)  # s, the paper campaign's samples
START = 5.0  # s, its averaging start


def _run(U, phi_of_time, n=2.4):
    run = synthetic_run(U, n=n)
    run = run.drop_vars([v for v in run.variables if "time" in run[v].dims])
    run["bed_solids_fraction"] = ("time", phi_of_time(TIME))
    run = run.assign_coords(time=TIME)
    run.attrs["config_json"] = json.dumps({"run": {"averaging_start": START}})
    return run


def test_a_linear_drift_by_hand():
    # phi = 0.1 (1 - 0.01 (t - 5)) over 5-10 s: the halves' means differ by 2.5 s x 0.001,
    # over the window mean 0.1 (1 - 0.025) = 0.0975
    run = _run(0.2, lambda t: 0.1 * (1.0 - 0.01 * (t - START)))
    window = TIME[TIME >= START]
    half = window.size // 2
    phi = 0.1 * (1.0 - 0.01 * (window - START))
    expected = (phi[-half:].mean() - phi[:half].mean()) / phi.mean()
    assert expected == pytest.approx(-0.0025 / 0.0975, rel=5e-3)  # 333 discrete samples
    assert averaging_window_drift(run) == pytest.approx(expected, rel=1e-12)


def test_a_steady_bed_has_no_drift_and_no_shift():
    U = np.array([0.06, 0.09, 0.12, 0.15, 0.18, 0.22])
    runs = [_run(u, lambda t: np.full(t.shape, 0.3)) for u in U]
    summary = summarize_runs(runs)
    assert np.all(summary[WINDOW_DRIFT].values == 0.0)
    out = fit_variants(summary, weighted=False)
    assert out["variants"]["the last half of the averaging window"]["n_shift"] == pytest.approx(
        0.0, abs=1e-12)


def test_dilute_beds_still_expanding_move_n_by_the_fit_of_their_last_half():
    # the three most dilute beds lose 4 % of their phi across the window, as a 22 cm/s paper
    # bed still expanding: their halves differ by 2 %, the last half 1 % below the window mean
    U = np.array([0.06, 0.09, 0.12, 0.15, 0.18, 0.22])
    drifting = {0.15, 0.18, 0.22}
    runs = [_run(u, (lambda t: 1.0 - 0.008 * (t - START)) if u in drifting
                 else (lambda t: np.ones(t.shape))) for u in U]
    summary = summarize_runs(runs)
    drift = summary[WINDOW_DRIFT].values
    assert np.all(drift[:3] == 0.0) and np.all(drift[3:] == pytest.approx(-0.02 / 0.98, rel=2e-3))
    out = fit_variants(summary, weighted=False)
    variant = out["variants"]["the last half of the averaging window"]
    phi = summary["bed_mean_solids_fraction"].values
    expected = fit_richardson_zaki(U, phi * (1.0 + 0.5 * drift))
    assert variant["n"] == pytest.approx(expected.n, rel=1e-9)
    assert variant["u_t"] == pytest.approx(expected.u_t, rel=1e-9)
    # more dilute dilute beds: 1 - phi closer to 1 where U is highest, a smaller exponent
    assert variant["n_shift"] < -0.005
    assert out["n_systematic_analysis"] >= abs(variant["n_shift"])


def test_runs_without_the_series_leave_the_variant_out():
    U = [0.06, 0.12, 0.18]
    summary = summarize_runs([synthetic_run(u) for u in U])
    assert np.all(np.isnan(summary[WINDOW_DRIFT].values))
    assert "the last half of the averaging window" not in fit_variants(summary)["variants"]
    assert np.isnan(averaging_window_drift(xr.Dataset()))
