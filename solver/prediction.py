"""``fluidbed predict``: what a configured bead, fluid and pipe will do, without a simulation.

It gathers, in SI units, what is known before a run (docs/model.md §9.1):
- the single bead: Ar, the Clift-Gauvin terminal velocity u_t and Re_t (the standard drag
  curve), the model's Schiller-Naumann u_t, and Richardson and Zaki's wall-corrected
  intercept u_t 10^(-d/D);
- the Richardson-Zaki exponent n of the four correlations, with their wall terms at this d/D;
- for every drag law, the homogeneous bed it implies (:mod:`solver.homogeneous_bed`): its n
  and u_t, and the solids fraction and bed height at the configured inlet velocity;
- the contact spring: its expected overlap (docs/model.md §6.1) and the sub-steps per contact.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

from . import correlations, forces, homogeneous_bed, particles
from .config import Config, expected_overlap


def predict(cfg: Config, velocities: Sequence[float] | None = None) -> dict[str, Any]:
    """The prediction of a validated config as a JSON-ready dict. ``velocities`` [m/s] are the
    superficial velocities the drag laws' n and u_t are fitted at (default: phi 0.05-0.5)."""
    bed = correlations.BedProperties.from_config(cfg)
    d_over_D = bed.d / bed.D
    u_t, re_t = correlations.terminal_velocity(bed.d, bed.rho_p, bed.rho_f, bed.nu, bed.g, "clift_gauvin")
    u_t_sn, re_t_sn = correlations.terminal_velocity(bed.d, bed.rho_p, bed.rho_f, bed.nu, bed.g,
                                                     "schiller_naumann")
    n_correlations = {
        "richardson_zaki_1954": correlations.n_richardson_zaki_1954(re_t, d_over_D),
        "khan_richardson_1989": correlations.n_khan_richardson_1989(bed.archimedes, d_over_D),
        "garside_al_dibouni_1977": correlations.n_garside_al_dibouni_1977(re_t),
        "rowe_1987": correlations.n_rowe_1987(re_t),
    }
    U = cfg.inlet.superficial_velocity
    laws = {}
    for law in forces.DRAG_LAWS:
        # one law outside its range (or without a bed at the given velocities) must not hide
        # the others: its row says why instead
        try:
            fit = homogeneous_bed.fit_exponent(law, bed, velocities)
            phi = homogeneous_bed.solids_fraction(law, U, bed) if U > 0 else forces.SOLIDS_FRACTION_CLIP
        except ValueError as exc:
            laws[law] = {"n": None, "u_t": None, "single_bead_terminal_velocity": None,
                         "solids_fraction": None, "bed_height": None, "unavailable": str(exc)}
            continue
        height = homogeneous_bed.bed_height(phi, bed)
        laws[law] = {"n": fit["n"], "u_t": fit["u_t"],
                     "single_bead_terminal_velocity": fit["single_bead_terminal_velocity"],
                     "solids_fraction": phi,
                     # None (JSON null) where the bed is carried away: U at or above the law's u_t
                     "bed_height": height if math.isfinite(height) else None}
    lp = cfg.lattice()
    overlap = expected_overlap(cfg)
    return {
        "bed": {"particle_diameter": bed.d, "particle_density": bed.rho_p, "fluid_density": bed.rho_f,
                "kinematic_viscosity": bed.nu, "gravity": bed.g, "pipe_diameter": bed.D,
                "particle_count": bed.count, "superficial_velocity": U, "drag_law": cfg.numerics.drag_law},
        "archimedes_number": bed.archimedes,
        "d_over_D": d_over_D,
        "terminal_velocity": {"clift_gauvin": u_t, "schiller_naumann": u_t_sn},
        "terminal_reynolds": {"clift_gauvin": re_t, "schiller_naumann": re_t_sn},
        "wall_corrected_intercept": u_t * correlations.richardson_zaki_wall_factor(d_over_D),
        "n_correlations": n_correlations,
        "target_n": 0.5 * (n_correlations["richardson_zaki_1954"] + n_correlations["khan_richardson_1989"]),
        "fit_velocities": None if velocities is None else [float(v) for v in velocities],
        "drag_laws": laws,
        "contact": {"stiffness": cfg.particles.stiffness, "expected_overlap": overlap,
                    "impact_speed": particles.IMPACT_SPEED_FRACTION * u_t,
                    "dem_substeps": cfg.numerics.dem_substeps,
                    "substeps_per_contact": lp.substeps_per_contact},
    }


def format_prediction(result: dict[str, Any]) -> str:
    """The prediction as the lines ``fluidbed predict`` prints."""
    b = result["bed"]
    u_t = result["terminal_velocity"]["clift_gauvin"]
    lines = [
        f"bead d = {1e3 * b['particle_diameter']:.4g} mm, rho_p = {b['particle_density']:.5g} kg/m3; "
        f"fluid rho_f = {b['fluid_density']:.5g} kg/m3, nu = {b['kinematic_viscosity']:.4g} m2/s; "
        f"pipe D = {1e2 * b['pipe_diameter']:.4g} cm (d/D = {result['d_over_D']:.4f}); "
        f"{b['particle_count']} beads at U = {1e2 * b['superficial_velocity']:.4g} cm/s",
        f"Ar = {result['archimedes_number']:.5g}; "
        f"u_t = {u_t:.4f} m/s, Re_t = {result['terminal_reynolds']['clift_gauvin']:.4g} (Clift-Gauvin); "
        f"u_t = {result['terminal_velocity']['schiller_naumann']:.4f} m/s (Schiller-Naumann); "
        f"u_t 10^(-d/D) = {result['wall_corrected_intercept']:.4f} m/s",
        "n: " + ", ".join(f"{name} {value:.3f}" for name, value in result["n_correlations"].items())
        + f"; mean of Richardson-Zaki and Khan-Richardson {result['target_n']:.3f}",
        "",
        "homogeneous bed of each drag law"
        + (" (fitted at the given velocities)" if result["fit_velocities"] else " (fitted over phi 0.05-0.5)"),
        f"{'drag law':17s} {'n':>6s} {'u_t m/s':>8s} {'u_t/u_t,CG':>10s} {'phi(U)':>7s} {'H(U) cm':>8s}",
    ]
    for law, row in result["drag_laws"].items():
        mark = "  <- configured" if law == b["drag_law"] else ""
        if row["n"] is None:
            lines.append(f"{law:17s} {'unavailable: ' + row['unavailable']}{mark}")
            continue
        height = "carried away" if row["bed_height"] is None else f"{1e2 * row['bed_height']:8.4g}"
        lines.append(f"{law:17s} {row['n']:6.3f} {row['u_t']:8.4f} {row['u_t'] / u_t:10.3f} "
                     f"{row['solids_fraction']:7.4f} {height:>8s}{mark}")
    c = result["contact"]
    lines += ["", f"contact: k_n = {c['stiffness']:.4g} N/m; expected overlap {100 * c['expected_overlap']:.3g} % "
              f"of the radius (head-on pair at u_t/2 = {c['impact_speed']:.3g} m/s); "
              f"{c['substeps_per_contact']:.3g} sub-steps per contact ({c['dem_substeps']} per fluid step)"]
    return "\n".join(lines)
