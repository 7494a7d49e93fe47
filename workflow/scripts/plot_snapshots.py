"""Rule `plot_snapshots`: run files -> central-plane snapshots, the paper's Figure 1."""

import logging
import sys

import matplotlib

matplotlib.use("Agg")
import xarray as xr  # noqa: E402

from solver.plotting import plot_snapshots  # noqa: E402

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)

sm = snakemake  # noqa: F821
datasets = [xr.open_dataset(path).load() for path in sm.input.runs]
figure = plot_snapshots(datasets)
for path in (sm.output.png, sm.output.pdf):
    figure.savefig(path, dpi=200, bbox_inches="tight")
