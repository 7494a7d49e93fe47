"""Rule `plot_axial_profiles`: summary -> the axial_profiles figure (solver.plotting.plot_axial_profiles)."""

import logging
import sys

import matplotlib

matplotlib.use("Agg")
import xarray as xr  # noqa: E402

from solver.plotting import plot_axial_profiles  # noqa: E402

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)

sm = snakemake  # noqa: F821
with xr.open_dataset(sm.input.summary) as summary:
    figure = plot_axial_profiles(summary.load())
for path in (sm.output.png, sm.output.pdf):
    figure.savefig(path, dpi=200, bbox_inches="tight")
