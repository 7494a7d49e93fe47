"""Rule `plot_axial_profiles`: summary -> results/plots/axial_profiles.png/.pdf (solver.plotting)."""

import logging
import sys

import xarray as xr

from solver.plotting import plot_axial_profiles, save_figure

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
sm = snakemake  # noqa: F821

with xr.open_dataset(sm.input.summary) as summary:
    figure = plot_axial_profiles(summary.load())
logging.info("wrote %s", save_figure(figure, sm.output.png))
