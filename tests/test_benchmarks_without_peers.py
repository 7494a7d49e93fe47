"""A benchmark run on a machine without the optional peers (lammps) still gives our figures,
and names the missing peer's figures null with the reason (issue 22's bad input). Nothing is
timed against a limit here: the figures' values are benchmarks/' business."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


@pytest.fixture
def without_lammps(monkeypatch):
    monkeypatch.setitem(sys.modules, "lammps", None)  # import lammps raises ImportError


def test_missing_lammps_gives_null_figures_with_the_reason(without_lammps):
    import dem_lammps

    lmp, note = dem_lammps.open_lammps()
    assert lmp is None and "lammps not installed" in note
    import numba

    threads = numba.get_num_threads()
    figures = dem_lammps.side_by_side(n=400, rounds=1, steps=1, triad=False)
    assert numba.get_num_threads() == threads  # the benchmark's 1 thread does not leak
    assert figures["lammps_over_ours"] is None and figures["lammps_ns_per_particle_substep"] is None
    assert figures["lammps_note"] == note
    assert figures["ours_ns_per_particle_substep"] > 0
    assert "LAMMPS: n/a (lammps not installed" in dem_lammps.report(figures)
