"""Rule `fit`: results/summary.nc -> results/richardson_zaki.json.

Thin adapter: solver.analysis.fit_summary (log-linear least squares, optionally weighted by
each run's time-averaging standard error), solver.analysis.rz_comparison (references and
correlations of config/literature.yaml, evaluated for the campaign's bead, fluid and pipe) and
solver.analysis.fit_variants (the analysis' other choices, the bed solids fraction's other
definitions among them: the analysis part of the systematic error of n and u_t).
"""

import json
import logging

import numpy as np

from solver.analysis import (BedProperties, SMOKE_TEST_WARNING, SUMMARY_DIMENSION, fit_summary,
                             fit_variants, rz_comparison)
from solver.atomic import atomic_write
from solver.cli import script_logging
from solver.config import load_config
from solver.correlations import single_sphere_drag_law
from solver.io import open_result

script_logging(snakemake.log[0])  # noqa: F821 (snakemake is injected); one-line errors
sm = snakemake  # noqa: F821

summary = open_result(sm.input.summary)  # checked against its checksum
excluded = [float(v) / 100.0 for v in sm.params.exclude_velocities]  # cm/s -> m/s
velocities = summary[SUMMARY_DIMENSION].values
keep = ~np.isclose(velocities[:, None], np.asarray(excluded)[None, :], rtol=0, atol=5e-5).any(axis=1) \
    if excluded else np.ones(velocities.size, dtype=bool)
fitted = summary.isel({SUMMARY_DIMENSION: keep})
fit = fit_summary(fitted, weighted=sm.params.weighted)
run_config = load_config(sm.params.run_config)
bed = BedProperties.from_config(run_config)
# u_t and the correlations' Re_t from the single sphere of the run's own drag law
verdict = rz_comparison(fit, bed, literature=sm.input.literature,
                        drag_law=single_sphere_drag_law(run_config.numerics.drag_law))
# point indices refer to the whole summary (the figure draws the excluded points open)
kept = np.flatnonzero(keep)
for point in verdict["fit"]["points_used"]:
    point["index"] = int(kept[point["index"]])
for point in verdict["fit"]["points_excluded"]:
    point["index"] = int(kept[point["index"]])
verdict["fit"]["points_excluded"] += [
    {"index": int(i), "reason": "excluded by the campaign config (fit.exclude_velocities)"}
    for i in np.flatnonzero(~keep)
]
# the analysis part of n's systematic error: the same points under the fit's other choices,
# the solids fraction's other definitions among them
verdict["systematics"] = fit_variants(fitted, weighted=sm.params.weighted, bed=bed)
verdict["purpose"] = sm.params.purpose
if sm.params.purpose == "smoke test":
    verdict["not_a_measurement"] = SMOKE_TEST_WARNING
    logging.warning("%s", SMOKE_TEST_WARNING)
verdict["workflow"] = {
    "summary": sm.input.summary,
    "weighted": sm.params.weighted,
    "excluded_velocities_m_s": [float(v) for v in velocities[~keep]],
}
with atomic_write(sm.output.verdict, "verdict") as tmp:
    tmp.write_text(json.dumps(verdict, indent=2) + "\n", encoding="utf-8")
logging.info("n = %.4g +- %.2g, u_t = %.4g m/s (%d points); wrote %s", fit.n, fit.n_stderr,
             fit.u_t, len(fit.indices), sm.output.verdict)
