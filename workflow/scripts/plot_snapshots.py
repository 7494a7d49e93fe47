"""Rule `plot_snapshots`: run files -> central-plane snapshots, the paper's Figure 1."""

import logging
import sys

import xarray as xr

from solver.plotting import plot_snapshots, save_figure

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
sm = snakemake  # noqa: F821

runs = []
for path in sm.input.runs:
    with xr.open_dataset(path) as opened:
        runs.append(opened.load())
figure = plot_snapshots(runs)
logging.info("wrote %s", save_figure(figure, sm.output.png))
