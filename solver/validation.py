"""The validation campaign across particles: each material's Richardson-Zaki fit against what it
is judged by (docs/validation.md).

A material's fit (the ``richardson_zaki.json`` of :mod:`solver.analysis`, one per material) is
set beside:

* the correlations for n at the material's Re_t, Ar and d/D (Richardson-Zaki 1954, Khan-Richardson
  1989, Garside-Al-Dibouni 1977, Rowe 1987), Re_t from Clift-Gauvin's standard drag curve like
  u_t, and the target: the mean of Richardson-Zaki and Khan-Richardson, within
  :data:`EXPONENT_TOLERANCE`;
* the wall-corrected intercept u_t 10^(-d/D) of Richardson-Zaki (1954), with u_t the
  Clift-Gauvin terminal velocity (the standard drag curve, not the law under test), within
  :data:`INTERCEPT_TOLERANCE`;
* the run's drag law's own 1-D homogeneous bed at the same velocities
  (:mod:`solver.homogeneous_bed`): how far the 3-D bed departs from its closure's verdict;
* the published measurement where there is one (n and intercept u_i, in its own column), flagged
  as directly comparable only where it was measured at the campaign's d/D (within
  :data:`SAME_WALL_RATIO`): Richardson and Zaki's own wall terms move n and u_i with d/D.

n and u_t carry the fit's statistical error (time averaging, scaled by the reduced chi^2) and the
analysis' systematic error (the spread over the solids fraction's definitions and the fit's other
choices: :func:`solver.analysis.fit_variants`). Neither includes the model's choices (grid, closures,
DEM, start-up window).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from . import homogeneous_bed
from .correlations import BedProperties, richardson_zaki_correlations, richardson_zaki_wall_factor

__all__ = ["EXPONENT_TOLERANCE", "INTERCEPT_TOLERANCE", "SAME_WALL_RATIO", "material_verdict",
           "collect", "markdown_table"]

#: |n - mean(Richardson-Zaki 1954, Khan-Richardson 1989)| a material's fit must stay within
#: (issue 21's target; docs/validation.md)
EXPONENT_TOLERANCE = 0.10
#: |u_t / (u_t,Clift-Gauvin 10^(-d/D)) - 1| a material's fitted intercept must stay within
#: (issue 21's target; docs/validation.md)
INTERCEPT_TOLERANCE = 0.03
#: relative difference of d/D within which a published measurement counts as made in the
#: campaign's pipe (docs/validation.md, "The beds")
SAME_WALL_RATIO = 0.1


def _bed(correlations: Mapping[str, Any]) -> BedProperties:
    bed = correlations["bed"]
    return BedProperties(d=bed["particle_diameter"], rho_p=bed["particle_density"],
                         rho_f=bed["fluid_density"], nu=bed["kinematic_viscosity"],
                         g=bed["gravity"], D=bed["pipe_diameter"], count=bed["particle_count"])


def material_verdict(fit_verdict: Mapping[str, Any], *, label: str, source: str, drag_law: str,
                     measured: Mapping[str, float] | None = None) -> dict[str, Any]:
    """One material's row: its fit with both errors, the correlations, the targets met or not,
    the drag law's homogeneous bed and the published measurement (``measured``: n, u_i [m/s],
    column_diameter [m], or None)."""
    fit = fit_verdict["fit"]
    bed = _bed(fit_verdict["correlations"])
    # the correlations at the Clift-Gauvin Re_t, the standard drag curve the intercept uses
    # (the fit's own JSON evaluates them at the Re_t of its law's single sphere)
    corr = richardson_zaki_correlations(bed, drag_law="clift_gauvin")
    systematics = fit_verdict.get("systematics", {})
    n_corr = corr["n"]
    d_over_D = corr["d_over_D"]
    u_t_cg = corr["u_t"]
    intercept = u_t_cg * richardson_zaki_wall_factor(d_over_D)
    target_n = 0.5 * (n_corr["richardson_zaki_1954"] + n_corr["khan_richardson_1989"])
    velocities = [point["superficial_velocity"] for point in fit["points_used"]]
    homogeneous = homogeneous_bed.fit_exponent(drag_law, bed, velocities)
    row = {
        "label": label,
        "source": source,
        "drag_law": drag_law,
        "archimedes_number": corr["archimedes_number"],
        "Re_t": corr["Re_t"],
        "d_over_D": d_over_D,
        "velocities": velocities,
        "solids_fractions": [point["solids_fraction"] for point in fit["points_used"]],
        "n": fit["n"],
        "n_stderr": fit["n_stderr"],
        "n_systematic": systematics.get("n_systematic_analysis"),
        "u_t": fit["u_t"],
        "u_t_stderr": fit["u_t_stderr"],
        "u_t_systematic": systematics.get("u_t_systematic_analysis"),
        "correlations": dict(n_corr),
        "u_t_clift_gauvin": u_t_cg,
        "u_t_wall_corrected": intercept,
        "homogeneous_bed": {"n": homogeneous["n"], "u_t": homogeneous["u_t"]},
        "targets": {
            "n": target_n,
            "n_tolerance": EXPONENT_TOLERANCE,
            "n_difference": fit["n"] - target_n,
            "n_met": abs(fit["n"] - target_n) <= EXPONENT_TOLERANCE,
            "u_t": intercept,
            "u_t_tolerance": INTERCEPT_TOLERANCE,
            "u_t_relative_difference": fit["u_t"] / intercept - 1.0,
            "u_t_met": abs(fit["u_t"] / intercept - 1.0) <= INTERCEPT_TOLERANCE,
        },
        "measured": None,
    }
    if measured:
        measured_d_over_D = bed.d / measured["column_diameter"]
        row["measured"] = {
            **measured,
            "d_over_D": measured_d_over_D,
            "same_d_over_D": abs(measured_d_over_D / d_over_D - 1.0) <= SAME_WALL_RATIO,
            "n_difference": fit["n"] - measured["n"],
            "u_i_relative_difference": fit["u_t"] / measured["u_i"] - 1.0,
        }
    return row


def collect(rows: Mapping[str, Mapping[str, Any]], *, purpose: str = "measurement") -> dict[str, Any]:
    """Every material's row (:func:`material_verdict`), ordered by Re_t, and the campaign's
    verdict: how many materials meet each target."""
    ordered = dict(sorted(rows.items(), key=lambda item: item[1]["Re_t"]))
    met_n = [name for name, row in ordered.items() if row["targets"]["n_met"]]
    met_u = [name for name, row in ordered.items() if row["targets"]["u_t_met"]]
    return {
        "purpose": purpose,
        "targets": {
            "n": f"within {EXPONENT_TOLERANCE} of the mean of Richardson-Zaki (1954) and "
                 "Khan-Richardson (1989), at the material's Re_t, Ar and d/D",
            "u_t": f"within {INTERCEPT_TOLERANCE:.0%} of u_t 10^(-d/D), u_t from Clift-Gauvin",
        },
        "errors": "n and u_t: statistical (time averaging, scaled by the reduced chi^2) and "
                  "systematic (the analysis' choices: solids fraction definitions, weighting, end "
                  "points, measured velocity); neither includes the model's choices",
        "materials_meeting_n": met_n,
        "materials_meeting_u_t": met_u,
        "materials": ordered,
    }


def _pm(value: float, stat: float, syst: float | None, digits: int) -> str:
    syst_text = "" if syst is None or not math.isfinite(syst) else f" ± {syst:.{digits}f}"
    return f"{value:.{digits}f} ± {stat:.{digits}f}{syst_text}"


def markdown_table(collected: Mapping[str, Any]) -> str:
    """The campaign as a Markdown table: one row per material (docs/validation.md)."""
    lines = [
        "| material | Re_t | d/D | n (stat, syst) | target n (RZ, KR mean) | GAD | Rowe | "
        "n, 1-D law | measured n | u_t m/s (stat, syst) | u_t 10^(-d/D) | u_t 1-D law | "
        "measured u_i |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in collected["materials"].values():
        t, c, m = row["targets"], row["correlations"], row["measured"]
        n_mark = "met" if t["n_met"] else "not met"
        u_mark = "met" if t["u_t_met"] else "not met"
        measured_n = "-" if m is None else (
            f"{m['n']:.2f} (d/D {m['d_over_D']:.3f}"
            + (")" if m["same_d_over_D"] else ", another pipe)"))
        measured_u = "-" if m is None else f"{m['u_i']:.4f}"
        lines.append(
            f"| {row['label']} | {row['Re_t']:.0f} | {row['d_over_D']:.3f} | "
            f"{_pm(row['n'], row['n_stderr'], row['n_systematic'], 3)} | "
            f"{t['n']:.3f} ({t['n_difference']:+.3f}, {n_mark}) | "
            f"{c['garside_al_dibouni_1977']:.3f} | {c['rowe_1987']:.3f} | "
            f"{row['homogeneous_bed']['n']:.3f} | {measured_n} | "
            f"{_pm(row['u_t'], row['u_t_stderr'], row['u_t_systematic'], 4)} | "
            f"{t['u_t']:.4f} ({t['u_t_relative_difference']:+.1%}, {u_mark}) | "
            f"{row['homogeneous_bed']['u_t']:.4f} | {measured_u} |"
        )
    return "\n".join(lines) + "\n"
