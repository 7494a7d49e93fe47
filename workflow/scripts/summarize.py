"""Rule `summarize`: the run files -> results/summary.nc (solver.analysis.summarize_runs)."""

import logging
import sys

import snakemake as snakemake_package

from solver.analysis import summarize_runs
from solver.errors import DamagedFileError
from solver.io import write_dataset_atomic

sys.stderr = open(snakemake.log[0], "w", buffering=1)  # noqa: F821 (snakemake is injected)
logging.basicConfig(stream=sys.stderr, level=logging.INFO,
                    format="%(asctime)s %(levelname)s %(name)s: %(message)s")
sm = snakemake  # noqa: F821

runs = list(sm.input.runs)
logging.info("summarizing %d runs: %s", len(runs), ", ".join(runs))
try:
    summary = summarize_runs(runs, sources=runs)  # each run file checked against its checksum
except DamagedFileError as exc:
    logging.error("%s", exc)
    sys.exit(2)
summary.attrs["created_by"] += f", Snakemake {snakemake_package.__version__} rule summarize"
write_dataset_atomic(summary, sm.output.summary)
logging.info("wrote %s", sm.output.summary)
