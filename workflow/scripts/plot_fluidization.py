"""Rule `plot_fluidization`: summary + verdict -> the paper's Figure 2 (solver.plotting)."""

import json
import logging
import sys

import xarray as xr

from solver.plotting import plot_fluidization, save_figure

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)
sm = snakemake  # noqa: F821

with open(sm.input.verdict, encoding="utf-8") as handle:
    verdict = json.load(handle)
with xr.open_dataset(sm.input.summary) as summary:
    figure = plot_fluidization(summary.load(), verdict)
logging.info("wrote %s", save_figure(figure, sm.output.png))
