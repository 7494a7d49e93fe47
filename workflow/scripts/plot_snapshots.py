"""Rule `plot_snapshots`: run files -> central-plane snapshots, the paper's Figure 1."""

import logging

from solver.cli import script_logging
from solver.io import open_result
from solver.plotting import plot_snapshots, save_figure

script_logging(snakemake.log[0])  # noqa: F821 (snakemake is injected); one-line errors
sm = snakemake  # noqa: F821

runs = [open_result(path) for path in sm.input.runs]  # each checked against its checksum
figure = plot_snapshots(runs)
logging.info("wrote %s", save_figure(figure, sm.output.png))
