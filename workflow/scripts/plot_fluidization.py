"""Rule `plot_fluidization`: summary + verdict -> the paper's Figure 2 (solver.plotting)."""

import json
import logging

from solver.cli import script_logging
from solver.io import open_result
from solver.plotting import plot_fluidization, save_figure

script_logging(snakemake.log[0])  # noqa: F821 (snakemake is injected); one-line errors
sm = snakemake  # noqa: F821

with open(sm.input.verdict, encoding="utf-8") as handle:
    verdict = json.load(handle)
figure = plot_fluidization(open_result(sm.input.summary), verdict)
logging.info("wrote %s", save_figure(figure, sm.output.png))
