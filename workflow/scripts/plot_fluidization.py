"""Rule `plot_fluidization`: summary + verdict -> the paper's Figure 2 (solver.plotting)."""

import json
import logging
import sys

import matplotlib

matplotlib.use("Agg")
import xarray as xr  # noqa: E402

from solver.plotting import plot_fluidization  # noqa: E402

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO)

sm = snakemake  # noqa: F821
with open(sm.input.verdict, encoding="utf-8") as handle:
    verdict = json.load(handle)
with xr.open_dataset(sm.input.summary) as summary:
    figure = plot_fluidization(summary.load(), verdict)
for path in (sm.output.png, sm.output.pdf):
    figure.savefig(path, dpi=200, bbox_inches="tight")
