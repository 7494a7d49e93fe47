"""A run's warnings reach the log once per kind, and the result file in full.

The tiny bed with a spring ten times softer than the paper's overlaps by more than 5 % of the
bead radius in many steps: the log names the first occurrence once and ends with one summary
line (count, worst value, first step); the result file's attributes carry the same three
figures, and the per-step record of the overlap (``max_overlap_ratio``) agrees with them.
"""

import logging

import numpy as np

from solver.simulation import run
from conftest import tiny_bed_config


def test_overlaps_are_logged_once_and_summarized(tmp_path, caplog):
    cfg = tiny_bed_config()
    cfg["particles"]["stiffness"] = 1.67  # N/m: a tenth of the paper's, overlaps above 5 %
    cfg["numerics"] = {"dem_substeps": 1}
    with caplog.at_level(logging.WARNING):
        ds = run(cfg, out=tmp_path / "soft.nc", threads=1)
    first = [r for r in caplog.records if "particle overlap above 5 % of the radius at step" in r.getMessage()]
    summary = [r for r in caplog.records if r.getMessage().startswith("particle overlap above 5 % of the radius:")]
    assert len(first) == 1 and len(summary) == 1, [r.getMessage() for r in caplog.records]
    assert not any("particle overlap reached" in r.getMessage() for r in caplog.records)
    count = ds.attrs["warnings_overlap_above_5_percent"]
    worst = ds.attrs["warnings_overlap_above_5_percent_worst"]
    assert count > 10 and f"{count} times" in summary[0].getMessage()
    assert worst > 0.05 and f"worst overlap / r_p {worst:.3g}" in summary[0].getMessage()
    assert ds.attrs["warnings_overlap_above_5_percent_first_step"] >= 1
    # the sampled per-step record never exceeds the worst value the watchdog kept
    assert float(np.nanmax(ds["max_overlap_ratio"].values)) <= worst + 1e-12
