"""Rule `summarize`: the run files -> results/summary.nc (solver.analysis.summarize_runs)."""

import logging

import snakemake as snakemake_package

from solver.analysis import summarize_runs
from solver.cli import script_logging
from solver.io import write_dataset_atomic

script_logging(snakemake.log[0])  # noqa: F821 (snakemake is injected); one-line errors
sm = snakemake  # noqa: F821

runs = list(sm.input.runs)
logging.info("summarizing %d runs: %s", len(runs), ", ".join(runs))
summary = summarize_runs(runs, sources=runs)  # each run file checked against its checksum
summary.attrs["created_by"] += f", Snakemake {snakemake_package.__version__} rule summarize"
write_dataset_atomic(summary, sm.output.summary)
logging.info("wrote %s", sm.output.summary)
