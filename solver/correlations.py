"""Single-sphere drag, terminal velocity and the Richardson-Zaki correlations (docs/model.md §9).

The facts a config check and the analysis of a campaign both need, for a bead, a fluid and a
pipe in SI units: six single-sphere drag laws C_D(Re), the terminal velocity they give in
unbounded fluid (Brent's method on the force balance), the Archimedes number, and the exponent
n of Richardson & Zaki (1954), Garside & Al-Dibouni (1977), Khan & Richardson (1989) and Rowe
(1987); and the Richardson-Zaki law itself (paper eq. 10). A leaf: it imports nothing of the package, so solver.config and solver.analysis both
import it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np


def richardson_zaki_velocity(phi: Any, u_t: float, n: float) -> Any:
    """U = u_t (1 - phi)^n (paper eq. 10)."""
    return u_t * (1.0 - np.asarray(phi, dtype=float)) ** n


def richardson_zaki_solids_fraction(U: Any, u_t: float, n: float) -> Any:
    """phi = 1 - (U/u_t)^(1/n), the inverse of the Richardson-Zaki law."""
    return 1.0 - (np.asarray(U, dtype=float) / u_t) ** (1.0 / n)

@dataclass(frozen=True)
class BedProperties:
    """The SI properties the correlations need: bead diameter d [m], densities [kg/m3],
    kinematic viscosity nu [m2/s], gravity g [m/s2], pipe diameter D [m], bead count."""

    d: float = 2e-3
    rho_p: float = 2540.0
    rho_f: float = 1000.0
    nu: float = 1e-6
    g: float = 9.81
    D: float = 0.1016
    count: int = 45000

    @classmethod
    def from_config(cls, cfg: Any) -> "BedProperties":
        """From a validated :class:`solver.config.Config` (``load_config`` of a path or dict)."""
        return cls(
            d=2.0 * cfg.particles.radius,
            rho_p=cfg.particles.density,
            rho_f=cfg.fluid.density,
            nu=cfg.fluid.kinematic_viscosity,
            g=cfg.gravity,
            D=cfg.pipe.diameter,
            count=cfg.particles.count,
        )

    @property
    def archimedes(self) -> float:
        return archimedes_number(self.d, self.rho_p, self.rho_f, self.nu, self.g)

    @property
    def solid_height(self) -> float:
        """Height [m] of the beads' volume spread over the pipe section (H = this / phi)."""
        return self.count * math.pi * self.d**3 / 6.0 / (math.pi * self.D**2 / 4.0)


def archimedes_number(d: float, rho_p: float, rho_f: float, nu: float, g: float) -> float:
    """Ar = g d^3 (rho_p/rho_f - 1) / nu^2 (1.209e5 for the paper's bead; docs/model.md §9)."""
    return g * d**3 * (rho_p / rho_f - 1.0) / nu**2


def _cd_schiller_naumann(Re):
    # the model's own law (docs/model.md §4.1): 24/Re below 0.5, 0.44 from 1000
    if Re < 0.5:
        return 24.0 / Re
    if Re < 1000.0:
        return 24.0 / Re * (1.0 + 0.15 * Re**0.687)
    return 0.44


def _cd_clift_gauvin(Re):
    return 24.0 / Re * (1.0 + 0.152 * Re**0.677) + 0.417 / (1.0 + 5070.0 * Re**-0.94)


def _cd_brown_lawler(Re):
    return 24.0 / Re * (1.0 + 0.150 * Re**0.681) + 0.407 / (1.0 + 8710.0 / Re)


def _cd_morrison(Re):
    a, b = Re / 5.0, Re / 263000.0
    return 24.0 / Re + 2.6 * a / (1.0 + a**1.52) + 0.411 * b**-7.94 / (1.0 + b**-8.0) + Re**0.8 / 461000.0


def _cd_khan_richardson(Re):
    return (2.49 * Re**-0.328 + 0.34 * Re**0.067) ** 3.18


_MORSI_ALEXANDER = (  # (upper Re, a1, a2, a3): C_D = a1/Re + a2/Re^2 + a3
    (0.1, 24.0, 0.0, 0.0),
    (1.0, 22.73, 0.0903, 3.69),
    (10.0, 29.1667, -3.8889, 1.222),
    (100.0, 46.5, -116.67, 0.6167),
    (1000.0, 98.33, -2778.0, 0.3644),
    (5000.0, 148.62, -4.75e4, 0.357),
    (10000.0, -490.546, 57.87e4, 0.46),
    (math.inf, -1662.5, 5.4167e6, 0.5191),
)


def _cd_morsi_alexander(Re):
    for upper, a1, a2, a3 in _MORSI_ALEXANDER:
        if Re < upper:
            return a1 / Re + a2 / Re**2 + a3
    raise AssertionError("unreachable")


#: Single-sphere drag laws C_D(Re) (forms as in CalebBell/fluids ``fluids/drag.py``).
DRAG_LAWS: dict[str, Callable[[float], float]] = {
    "schiller_naumann": _cd_schiller_naumann,
    "clift_gauvin": _cd_clift_gauvin,
    "brown_lawler": _cd_brown_lawler,
    "morrison": _cd_morrison,
    "khan_richardson_1987": _cd_khan_richardson,
    "morsi_alexander": _cd_morsi_alexander,
}


def drag_coefficient(Re: float, law: str = "schiller_naumann") -> float:
    """C_D of a smooth sphere at particle Reynolds number Re > 0."""
    try:
        return DRAG_LAWS[law](float(Re))
    except KeyError:
        raise ValueError(f"law = {law!r}: must be one of {', '.join(DRAG_LAWS)}") from None


def terminal_velocity(
    d: float, rho_p: float, rho_f: float, nu: float, g: float, law: str = "schiller_naumann"
) -> tuple[float, float]:
    """Single-sphere terminal velocity u_t [m/s] and Re_t = u_t d / nu in unbounded fluid.

    Solves the force balance C_D(Re) Re^2 = (4/3) Ar (Ar of :func:`archimedes_number`)
    for Re with Brent's method (scipy.optimize.brentq) on a bracket 1e-10..1e8.
    Schiller-Naumann for the paper's bead: 0.2717 m/s, Re_t = 543 (docs/model.md §9).
    """
    if not rho_p > rho_f:
        raise ValueError(f"rho_p = {rho_p}: must exceed rho_f = {rho_f} for a settling sphere")
    from scipy.optimize import brentq  # imported here: keeps `import solver.analysis` light

    target = 4.0 / 3.0 * archimedes_number(d, rho_p, rho_f, nu, g)

    def balance(log_re):
        Re = math.exp(log_re)
        return math.log(drag_coefficient(Re, law) * Re**2) - math.log(target)

    log_re = brentq(balance, math.log(1e-10), math.log(1e8), xtol=1e-14, rtol=1e-14, maxiter=500)
    Re_t = math.exp(log_re)
    return Re_t * nu / d, Re_t


def richardson_zaki_wall_factor(d_over_D: float) -> float:
    """Richardson & Zaki's (1954) intercept of log U against log eps for a pipe, over the
    unbounded terminal velocity: u_i / u_t = 10^(-d/D) (docs/model.md §9)."""
    return 10.0 ** (-d_over_D)


def n_richardson_zaki_1954(Re_t: float, d_over_D: float) -> float:
    """Richardson & Zaki (1954) exponent, with their wall term below Re_t = 200."""
    if Re_t < 0.2:
        return 4.65 + 19.5 * d_over_D
    if Re_t < 1.0:
        return (4.35 + 17.5 * d_over_D) * Re_t**-0.03
    if Re_t < 200.0:
        return (4.45 + 18.0 * d_over_D) * Re_t**-0.1
    if Re_t < 500.0:
        return 4.45 * Re_t**-0.1
    return 2.39


def n_garside_al_dibouni_1977(Re_t: float) -> float:
    """Garside & Al-Dibouni (1977): (5.1 - n)/(n - 2.7) = 0.1 Re_t^0.9."""
    a = 0.1 * Re_t**0.9
    return (5.1 + 2.7 * a) / (1.0 + a)


def n_khan_richardson_1989(Ar: float, d_over_D: float, wall_factor: float = 1.24) -> float:
    """Khan & Richardson (1989): (4.8 - n)/(n - 2.4) = 0.043 Ar^0.57 [1 - 1.24 (d/D)^0.27].

    ``wall_factor=0`` gives the unbounded value (2.47 for the paper's bead; 2.52 with the
    wall term). docs/model.md §9 explains why 1.24, not 2.4, is taken as the published factor.
    """
    a = 0.043 * Ar**0.57 * (1.0 - wall_factor * d_over_D**0.27)
    return (4.8 + 2.4 * a) / (1.0 + a)


def n_rowe_1987(Re_t: float) -> float:
    """Rowe (1987): n = (4.7 + 0.41 Re_t^0.75)/(1 + 0.175 Re_t^0.75), 4.7 at Re_t -> 0 and
    0.41/0.175 = 2.343 at Re_t -> infinity: the explicit form with its coefficient 0.41, as
    Lethe's and REEF3D's hindered settling write it. The implicit (4.7 - n)/(n - 2.35) =
    0.175 Re_t^0.75 has 0.175 x 2.35 = 0.41125 there: n 0.007 higher at the paper's Re_t."""
    a = Re_t**0.75
    return (4.7 + 0.41 * a) / (1.0 + 0.175 * a)


#: the solver's drag laws (numerics.drag_law) whose single sphere is Schiller-Naumann's
_SCHILLER_NAUMANN_LAWS = ("superficial", "DF", "paper", "mixed")


def single_sphere_drag_law(drag_law: str) -> str:
    """The single-sphere C_D of the solver's ``drag_law`` (docs/model.md §4.1) among
    ``DRAG_LAWS``: Schiller-Naumann for the three Schiller-Naumann forms, Clift-Gauvin for
    ``richardson_zaki``, which is built on it; the others (Dallavalle's C_D0, Tang's and
    Beetstra's fits) have no entry here and get Clift-Gauvin, the standard drag curve."""
    return "schiller_naumann" if drag_law in _SCHILLER_NAUMANN_LAWS else "clift_gauvin"


def richardson_zaki_correlations(
    bed: BedProperties | Any = None, drag_law: str = "schiller_naumann"
) -> dict[str, Any]:
    """Terminal velocities and correlation exponents for a bead, fluid and pipe.

    ``bed`` is a :class:`BedProperties`, a validated Config, or None for the paper's case. Re_t for the n-correlations comes from ``drag_law``
    (default Schiller-Naumann, the model's own law). Returns a JSON-ready dict.
    """
    if bed is None:
        bed = BedProperties()
    elif not isinstance(bed, BedProperties):
        bed = BedProperties.from_config(bed)
    Ar = bed.archimedes
    d_over_D = bed.d / bed.D
    terminal = {}
    for law in DRAG_LAWS:
        u_t, Re_t = terminal_velocity(bed.d, bed.rho_p, bed.rho_f, bed.nu, bed.g, law)
        terminal[law] = {"u_t": u_t, "Re_t": Re_t}
    u_t, Re_t = terminal[drag_law]["u_t"], terminal[drag_law]["Re_t"]
    n_values = {
        "richardson_zaki_1954": n_richardson_zaki_1954(Re_t, d_over_D),
        "garside_al_dibouni_1977": n_garside_al_dibouni_1977(Re_t),
        "khan_richardson_1989": n_khan_richardson_1989(Ar, d_over_D),
        "rowe_1987": n_rowe_1987(Re_t),
    }
    return {
        "bed": {
            "particle_diameter": bed.d,
            "particle_density": bed.rho_p,
            "fluid_density": bed.rho_f,
            "kinematic_viscosity": bed.nu,
            "gravity": bed.g,
            "pipe_diameter": bed.D,
            "particle_count": bed.count,
        },
        "archimedes_number": Ar,
        "d_over_D": d_over_D,
        "drag_law_for_Re_t": drag_law,
        "u_t": u_t,
        "Re_t": Re_t,
        "terminal_velocity": terminal,
        "n": n_values,
        "n_khan_richardson_1989_without_wall_term": n_khan_richardson_1989(Ar, d_over_D, 0.0),
    }
