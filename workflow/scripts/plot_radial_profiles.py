"""Rule `plot_radial_profiles`: summary -> results/plots/radial_profiles.png/.pdf (solver.plotting)."""

import logging

from solver.cli import script_logging
from solver.io import open_result
from solver.plotting import plot_radial_profiles, save_figure

script_logging(snakemake.log[0])  # noqa: F821 (snakemake is injected); one-line errors
sm = snakemake  # noqa: F821

figure = plot_radial_profiles(open_result(sm.input.summary))  # checked against its checksum
logging.info("wrote %s", save_figure(figure, sm.output.png))
