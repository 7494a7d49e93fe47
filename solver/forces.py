"""Fluid-particle force closures of the paper's eq. 7 and eq. 8 (docs/model.md §4 and 5).

Every closure is a small pure ``@njit`` function on scalars, named for its physics and citing its
source, so a ``numba.cuda`` port can reuse it unchanged. ``fluid_particle_forces`` evaluates them
for all particles at once (parallel over particles) and returns the three things the coupling
needs (docs/architecture.md, "Particles as the coupling sees them"):

(a) the non-contact force on each particle's equation of motion: V_p times the right-hand side of
    eq. 7 without F_c, i.e. drag + lifts + rho_f (1 + C_M) Du/Dt + (1 - phi)(rho_p - rho_f) g;
(b) the fluid-on-particle force F_h spread back onto the fluid (docs/model.md §3.4):
    V_p [f_D + f_LS + f_LR + rho_f ((1 + C_M) Du/Dt - C_M dv_p/dt)], no gravity term, with
    dv_p/dt from the previous fluid step;
(c) the fluid torque of eq. 8, (rho_f/2) r_p^5 C_R |Omega| Omega.

Lattice units throughout (dx = dt = 1). All kernels and their jitted callees live in this module
(numba issue 1833: cross-module callees go stale in the on-disk cache).
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from . import vecmath

# Drag laws of docs/model.md §4.1 (config key ``numerics.drag_law``), selected by an integer
# code inside the kernel. The first three are the Schiller-Naumann forms the model began with;
# the others are the hindered-drag correlations as published (docs/model.md §4.1, table 4.1b).
DRAG_LAW_SUPERFICIAL = 0  # Schiller-Naumann C_D, Di Felice beta, superficial slip and Re
DRAG_LAW_PAPER = 1  # eq. 7 as printed: interstitial slip and Re, (1-phi)^(-beta)
DRAG_LAW_MIXED = 2  # interstitial Re, (1-phi)^(2-beta)
DRAG_LAW_DI_FELICE = 3  # Di Felice (1994) with the Dallavalle C_D0 it was fitted with
DRAG_LAW_RONG = 4  # Rong, Dong & Yu (2013), Dallavalle C_D0
DRAG_LAW_TANG = 5  # Tang et al. (2015)
DRAG_LAW_BEETSTRA = 6  # Beetstra, van der Hoef & Kuipers (2007)
DRAG_LAW_RICHARDSON_ZAKI = 7  # Clift-Gauvin C_D, hindrance from Rowe's (1987) n(Re_t)
#: config and library names -> code; "DF" is the library's older name of "superficial"
DRAG_LAW_CODES = {
    "superficial": DRAG_LAW_SUPERFICIAL,
    "DF": DRAG_LAW_SUPERFICIAL,
    "paper": DRAG_LAW_PAPER,
    "mixed": DRAG_LAW_MIXED,
    "di_felice": DRAG_LAW_DI_FELICE,
    "rong": DRAG_LAW_RONG,
    "tang": DRAG_LAW_TANG,
    "beetstra": DRAG_LAW_BEETSTRA,
    "richardson_zaki": DRAG_LAW_RICHARDSON_ZAKI,
}
#: the config's names, in the order the docs list them
DRAG_LAWS = ("superficial", "paper", "mixed", "di_felice", "rong", "tang", "beetstra",
             "richardson_zaki")

#: the largest Reynolds number a law's fit covers, where the publication states one: Beetstra
#: et al. and Tang et al. fitted lattice-Boltzmann simulations of static arrays up to Re = 1000
#: (far beyond, Tang's inertial term turns the drag negative; docs/model.md §4.1)
DRAG_LAW_FITTED_REYNOLDS = {"beetstra": 1000.0, "tang": 1000.0}

# docs/model.md §3.2: (1 - phi) as a divisor or a power base is evaluated with phi <= 0.62.
SOLIDS_FRACTION_CLIP = 0.62

# Paper's drag regimes (Stokes / Schiller-Naumann / Newton), docs/model.md §4.1.
SCHILLER_NAUMANN_EXPONENT = 0.687
STOKES_REGIME_END = 0.5
NEWTON_REGIME_START = 1000.0
NEWTON_DRAG_COEFFICIENT = 0.44

# Saffman (1965) lift constant in Mei's (1992) coefficient form C_LS = 4.1126/sqrt(Re_S) f
# (Sommerfeld 2000; OpenFOAM SaffmanMeiLiftForce.C). 4.1126 = 6.46 * 2/pi rounded as published.
SAFFMAN_MEI_CONSTANT = 4.1126
MEI_LOW_REYNOLDS_END = 40.0  # Mei's correction: the exp(-Re_p/10) branch up to Re_p = 40

# Rotational drag: Rubinow & Keller (1961) up to Re_R = 32, Dennis, Singh & Ingham (1980) above.
ROTATIONAL_STOKES_REGIME_END = 32.0


# --------------------------------------------------------------------------------------------
# Scalar closures
# --------------------------------------------------------------------------------------------
_INVERSE_LN10 = 1.0 / math.log(10.0)


@njit(cache=True, inline="always")
def _power(x, a):
    """x**a for x > 0 as exp(a ln x): measured 16.5 ns against 28 ns for libm's pow (and
    ln x / ln 10: 7 ns against 15 ns for log10) in these scalar loops, where the force kernel
    spends most of its time; the relative difference is ~|a ln x| 1e-16."""
    return math.exp(a * math.log(x))


@njit(cache=True)
def drag_coefficient(reynolds):
    """C_D(Re) with the paper's three regimes: 24/Re (Re < 0.5), Schiller & Naumann (1933)
    24/Re (1 + 0.15 Re^0.687) (0.5 <= Re < 1000), 0.44 (Re >= 1000). docs/model.md §4.1."""
    if reynolds < STOKES_REGIME_END:
        return 24.0 / reynolds
    if reynolds < NEWTON_REGIME_START:
        return 24.0 / reynolds * (1.0 + 0.15 * _power(reynolds, 0.687))
    return NEWTON_DRAG_COEFFICIENT


@njit(cache=True)
def drag_coefficient_times_slip(slip_speed, radius, viscosity):
    """C_D(Re) |du| with Re = 2 r_p |du|/nu, written as 12 nu/r_p (1 + ...) so that a particle at
    rest relative to the fluid (Re = 0) needs no division by Re (docs/model.md §4.1)."""
    reynolds = 2.0 * radius * slip_speed / viscosity
    return _drag_coefficient_times_slip_of_log(slip_speed, reynolds, _log_or_minus_infinity(reynolds),
                                               radius, viscosity)


@njit(cache=True, inline="always")
def _log_or_minus_infinity(x):
    """ln x for x > 0, -inf for x = 0 (a bead at rest relative to the fluid: every closure below
    takes its Re -> 0 limit from it)."""
    if x > 0.0:
        return math.log(x)
    return -math.inf


@njit(cache=True, inline="always")
def _drag_coefficient_times_slip_of_log(slip_speed, reynolds, log_reynolds, radius, viscosity):
    """``drag_coefficient_times_slip`` given Re and ln Re: the force kernel takes one logarithm
    of Re_p per bead and shares it between the drag, its hindrance and the rotation lift."""
    return _drag_coefficient_times_slip_of_power(slip_speed, reynolds,
                                                 math.exp(SCHILLER_NAUMANN_EXPONENT * log_reynolds),
                                                 radius, viscosity)


@njit(cache=True, inline="always")
def _drag_coefficient_times_slip_of_power(slip_speed, reynolds, reynolds_power, radius, viscosity):
    """``drag_coefficient_times_slip`` given Re and Re^0.687 (the force kernel computes the
    power with the other exponentials of a chunk of beads, in one vectorized loop)."""
    if reynolds < STOKES_REGIME_END:
        return 12.0 * viscosity / radius
    if reynolds < NEWTON_REGIME_START:
        return 12.0 * viscosity / radius * (1.0 + 0.15 * reynolds_power)
    return NEWTON_DRAG_COEFFICIENT * slip_speed


@njit(cache=True)
def hindrance_exponent(reynolds):
    """Di Felice (1994) beta(Re) = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2), the squared Gaussian
    form (the paper's eq. 6 lacks the square: docs/model.md §11.2). Re -> 0 gives 3.7."""
    if reynolds <= 0.0:
        return 3.7
    return _hindrance_exponent_of_log(math.log(reynolds))


@njit(cache=True, inline="always")
def _hindrance_exponent_of_log(log_reynolds):
    """``hindrance_exponent`` given ln Re (-inf for Re = 0 gives the limit 3.7)."""
    return _hindrance_exponent_of_gaussian(math.exp(_hindrance_gaussian_argument(log_reynolds)))


@njit(cache=True, inline="always")
def _hindrance_gaussian_argument(log_reynolds):
    """-(1.5 - log10 Re)^2 / 2, the argument of the exponential in beta(Re)."""
    a = 1.5 - log_reynolds * _INVERSE_LN10
    return -0.5 * a * a


@njit(cache=True, inline="always")
def _hindrance_exponent_of_gaussian(gaussian):
    """beta = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2) given the exponential."""
    return 3.7 - 0.65 * gaussian


@njit(cache=True)
def drag_factor_per_volume(slip_speed, solids_fraction, radius, viscosity, fluid_density, drag_law):
    """K such that the drag per unit particle volume is f_D = K (u - v_p); docs/model.md §4.1.

    ``slip_speed`` is the interstitial |u - v_p|; ``solids_fraction`` must already be clipped
    (<= 0.62). f_D is the drag without the mean pressure gradient: in a homogeneous bed it
    holds (1 - phi)(rho_p - rho_f) g (docs/model.md §4). With eps = 1 - phi:
    - superficial: f_D = 3/(8 r) rho_f C_D(Re_s) eps^(2-beta(Re_s)) |du| du, U_s = eps |du|,
      so K = 3/(8 r) rho_f [C_D |U_s|](U_s) eps^(1-beta(Re_s))  (no division by eps);
    - paper: K = 3/(8 r) rho_f [C_D |du|](du) eps^(-beta(Re_p));
    - mixed: K = 3/(8 r) rho_f [C_D |du|](du) eps^(2-beta(Re_p));
    - the published laws: ``library_drag_factor``.
    """
    if drag_law > DRAG_LAW_MIXED:
        return library_drag_factor(slip_speed, solids_fraction, radius, viscosity,
                                   fluid_density, drag_law)
    porosity = 1.0 - solids_fraction
    reynolds = 2.0 * radius * slip_speed / viscosity
    return _drag_factor_of_logs(slip_speed, porosity, math.log(porosity), reynolds,
                                _log_or_minus_infinity(reynolds), radius, viscosity,
                                fluid_density, drag_law)


@njit(cache=True)
def dallavalle_drag_coefficient_times_slip(slip_speed, radius, viscosity):
    """C_D0 |U| with Dallavalle's (1948) C_D0 = (0.63 + 4.8/sqrt(Re))^2, Re = 2 r |U|/nu, the
    single-sphere law Di Felice (1994) and Rong et al. (2013) fitted their exponents with;
    written as (0.63 sqrt|U| + 4.8 sqrt(nu/2r))^2 so that U = 0 needs no division."""
    root = 0.63 * math.sqrt(slip_speed) + 4.8 * math.sqrt(viscosity / (2.0 * radius))
    return root * root


@njit(cache=True)
def rong_hindrance_exponent(reynolds, porosity):
    """Rong, Dong & Yu (2013): beta = 2.65 (eps + 1) - (5.3 - 3.5 eps) eps^2
    exp(-(1.5 - log10 Re)^2 / 2), Re the superficial particle Reynolds number; Re -> 0 gives
    2.65 (eps + 1). docs/model.md §4.1."""
    gaussian = math.exp(_hindrance_gaussian_argument(_log_or_minus_infinity(reynolds)))
    return 2.65 * (porosity + 1.0) - (5.3 - 3.5 * porosity) * porosity * porosity * gaussian


@njit(cache=True)
def beetstra_normalized_drag(solids_fraction, reynolds):
    """Beetstra, van der Hoef & Kuipers (2007), monodisperse: the drag F_d normalized by
    the Stokes drag of the superficial slip, F = F_d / (3 pi mu d eps |du|), with Re the
    superficial d eps |du| / nu:
    F = 10 phi/eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + 0.413 Re/(24 eps^2) [1/eps + 3 phi eps + 8.4 Re^-0.343] / [1 + 10^(3 phi) Re^-(1 + 4 phi)/2].
    docs/model.md §4.1."""
    phi = solids_fraction
    eps = 1.0 - phi
    low = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * math.sqrt(phi))
    if reynolds <= 0.0:
        return low
    log_re = math.log(reynolds)
    inertial = (0.413 * reynolds / (24.0 * eps * eps)
                * (1.0 / eps + 3.0 * phi * eps + 8.4 * math.exp(-0.343 * log_re))
                / (1.0 + math.exp(3.0 * phi * math.log(10.0) - 0.5 * (1.0 + 4.0 * phi) * log_re)))
    return low + inertial


@njit(cache=True)
def tang_normalized_drag(solids_fraction, reynolds):
    """Tang et al. (2015): the drag F_d normalized as in ``beetstra_normalized_drag``,
    Re the superficial d eps |du| / nu:
    F = 10 phi/eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + Re [0.11 phi (1 + phi) - 0.00456/eps^4 + (0.169 eps + 0.0644/eps^4) Re^-0.343].
    docs/model.md §4.1."""
    phi = solids_fraction
    eps = 1.0 - phi
    eps4 = eps * eps * eps * eps
    low = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * math.sqrt(phi))
    if reynolds <= 0.0:
        return low
    return low + reynolds * (0.11 * phi * (1.0 + phi) - 0.00456 / eps4
                             + (0.169 * eps + 0.0644 / eps4) * math.exp(-0.343 * math.log(reynolds)))


@njit(cache=True)
def clift_gauvin_drag_coefficient_times_reynolds(reynolds):
    """C_D Re of Clift & Gauvin (1970), the standard drag curve to 6 % up to Re = 3e5:
    C_D = 24/Re (1 + 0.152 Re^0.677) + 0.417/(1 + 5070 Re^-0.94); C_D Re -> 24 as Re -> 0.
    (solver.correlations holds the same law for the terminal velocities; a test holds the two
    equal.) docs/model.md §4.1, §9."""
    if reynolds <= 0.0:
        return 24.0
    return _clift_gauvin_of_log(reynolds, vecmath.log(reynolds))


@njit(cache=True, inline="always")
def _clift_gauvin_of_log(reynolds, log_reynolds):
    """Clift-Gauvin's C_D Re given Re > 0 and ln Re (the force kernel's rows share ln Re_t)."""
    return (24.0 * (1.0 + 0.152 * vecmath.exp(0.677 * log_reynolds))
            + 0.417 * reynolds / (1.0 + 5070.0 * vecmath.exp(-0.94 * log_reynolds)))


@njit(cache=True)
def rowe_exponent(terminal_reynolds):
    """Rowe (1987): n = (4.7 + 0.41 Re_t^0.75)/(1 + 0.175 Re_t^0.75), written with
    a = 0.175 Re_t^0.75 as (4.7 + ROWE_HIGH_REYNOLDS_LIMIT a)/(1 + a) (solver.correlations holds
    the same correlation; a test holds the two equal)."""
    if terminal_reynolds <= 0.0:
        return 4.7
    return _rowe_exponent_of_power(_rowe_power_of_log(vecmath.log(terminal_reynolds)))


ROWE_HIGH_REYNOLDS_LIMIT = 0.41 / 0.175  # n at Re_t -> infinity, 2.343


@njit(cache=True, inline="always")
def _rowe_power_of_log(log_terminal_reynolds):
    """a = 0.175 Re_t^0.75, Rowe's power of Re_t, given ln Re_t."""
    return 0.175 * vecmath.exp(0.75 * log_terminal_reynolds)


@njit(cache=True, inline="always")
def _rowe_exponent_of_power(a):
    """Rowe's n given a = 0.175 Re_t^0.75."""
    return (4.7 + ROWE_HIGH_REYNOLDS_LIMIT * a) / (1.0 + a)


# Newton steps of the Richardson-Zaki law's Re_t: from the first guess ln Re_t = ln Re_s -
# n(Re_s) ln eps, the residual after 4 steps is below 1e-12 everywhere in 1e-6 <= Re_s <= 1e6,
# eps >= 0.38 (tests/test_forces_drag_laws.py); after 3 it is up to 1.6e-9
RICHARDSON_ZAKI_NEWTON_STEPS = 4


@njit(cache=True, inline="always")
def _richardson_zaki_first_guess(log_superficial_reynolds, log_porosity):
    """ln Re_t = ln Re_s - n(Re_s) ln eps: Rowe's n taken at Re_s instead of Re_t."""
    return (log_superficial_reynolds
            - _rowe_exponent_of_power(_rowe_power_of_log(log_superficial_reynolds)) * log_porosity)


@njit(cache=True, inline="always")
def _richardson_zaki_newton_step(log_terminal_reynolds, log_porosity, log_superficial_reynolds):
    """One Newton step on x = ln Re_t of the residual x + n(e^x) ln eps - ln Re_s."""
    x = log_terminal_reynolds
    a = _rowe_power_of_log(x)
    n = _rowe_exponent_of_power(a)
    # dn/da = (limit - 4.7)/(1 + a)^2, da/dx = 0.75 a
    dn_dx = (ROWE_HIGH_REYNOLDS_LIMIT - 4.7) * 0.75 * a / ((1.0 + a) * (1.0 + a))
    return x - (x + n * log_porosity - log_superficial_reynolds) / (1.0 + dn_dx * log_porosity)


@njit(cache=True)
def richardson_zaki_terminal_reynolds(superficial_reynolds, porosity):
    """Re_t of the single bead whose homogeneous bed at porosity eps would carry the superficial
    Re_s: the root of Re_s = Re_t eps^n(Re_t) (Richardson-Zaki with Rowe's n), by Newton on
    ln Re_t. 0 for Re_s = 0."""
    if superficial_reynolds <= 0.0:
        return 0.0
    log_eps = vecmath.log(porosity)
    target = vecmath.log(superficial_reynolds)
    x = _richardson_zaki_first_guess(target, log_eps)
    for _ in range(RICHARDSON_ZAKI_NEWTON_STEPS):
        x = _richardson_zaki_newton_step(x, log_eps, target)
    return vecmath.exp(x)


# the kernel's floor on ln Re_s: below Re_s = e^-60 the law is its Stokes limit to about 1e-17,
# below round-off, and the floor keeps ln 0 = -inf out of the Newton residual (inf - inf)
_RICHARDSON_ZAKI_LOG_REYNOLDS_FLOOR = -60.0


@njit(cache=True, inline="always")
def _richardson_zaki_drag_factors(log_reynolds, log_porosity, m, stokes, log_terminal,
                                  terminal_power, drag_factor):
    """The ``richardson_zaki`` law's K (docs/model.md §4.1) for the first ``m`` beads of a
    force-kernel chunk, given the rows ln Re_p (interstitial) and ln eps; ``log_terminal`` and
    ``terminal_power`` are scratch rows. The steps of ``richardson_zaki_terminal_reynolds`` and
    ``library_drag_factor``, each a loop over the rows so that it vectorizes: ln Re_s =
    ln Re_p + ln eps needs no logarithm, each Newton step one exponential (10 a bead in all,
    against 13 exponentials and 3 logarithms in the scalar closure)."""
    for t in range(m):
        target = max(log_reynolds[t] + log_porosity[t], _RICHARDSON_ZAKI_LOG_REYNOLDS_FLOOR)
        log_terminal[t] = _richardson_zaki_first_guess(target, log_porosity[t])
    for _ in range(RICHARDSON_ZAKI_NEWTON_STEPS):
        for t in range(m):
            target = max(log_reynolds[t] + log_porosity[t], _RICHARDSON_ZAKI_LOG_REYNOLDS_FLOOR)
            log_terminal[t] = _richardson_zaki_newton_step(log_terminal[t], log_porosity[t],
                                                           target)
    # K = (3/4) rho_f nu [C_D Re](Re_t) eps^(2 - n(Re_t)) / d^2, Clift-Gauvin's C_D Re
    for t in range(m):
        n = _rowe_exponent_of_power(_rowe_power_of_log(log_terminal[t]))
        terminal_power[t] = vecmath.exp((2.0 - n) * log_porosity[t])
    for t in range(m):
        x = log_terminal[t]
        drag_factor[t] = (stokes / 24.0 * _clift_gauvin_of_log(vecmath.exp(x), x)
                          * terminal_power[t])


@njit(cache=True)
def library_drag_factor(slip_speed, solids_fraction, radius, viscosity, fluid_density, drag_law):
    """K = f_D / (u - v_p) of the published laws (``drag_factor_per_volume`` has the others);
    slip interstitial, U_s = eps |du|, Re_s = 2 r U_s / nu, d = 2 r. docs/model.md §4.1.
    - di_felice: 3/(8 r) rho_f [C_D0 |U_s|] eps^(1 - beta_DF(Re_s)), Dallavalle's C_D0;
    - rong: the same with beta_Rong(Re_s, eps);
    - tang, beetstra: F_d = 3 pi mu d U_s F(phi, Re_s), so K = 18 rho_f nu eps F / d^2;
    - richardson_zaki: a homogeneous bed follows U = u_t eps^n(Re_t) exactly: with Re_t the
      root of Re_s = Re_t eps^n(Re_t), F_d = eps x (the single bead's terminal drag at Re_t),
      K = (3/4) rho_f nu [C_D Re](Re_t) eps^(2 - n(Re_t)) / d^2 (Clift-Gauvin C_D, Rowe n).
    """
    porosity = 1.0 - solids_fraction
    diameter = 2.0 * radius
    superficial_slip = porosity * slip_speed
    superficial_reynolds = diameter * superficial_slip / viscosity
    if drag_law == DRAG_LAW_DI_FELICE or drag_law == DRAG_LAW_RONG:
        if drag_law == DRAG_LAW_DI_FELICE:
            beta = hindrance_exponent(superficial_reynolds)
        else:
            beta = rong_hindrance_exponent(superficial_reynolds, porosity)
        return (3.0 / (8.0 * radius) * fluid_density
                * dallavalle_drag_coefficient_times_slip(superficial_slip, radius, viscosity)
                * math.exp((1.0 - beta) * math.log(porosity)))
    stokes = 18.0 * fluid_density * viscosity / (diameter * diameter)
    if drag_law == DRAG_LAW_TANG:
        return stokes * porosity * tang_normalized_drag(solids_fraction, superficial_reynolds)
    if drag_law == DRAG_LAW_BEETSTRA:
        return stokes * porosity * beetstra_normalized_drag(solids_fraction, superficial_reynolds)
    if drag_law == DRAG_LAW_RICHARDSON_ZAKI:
        terminal_reynolds = richardson_zaki_terminal_reynolds(superficial_reynolds, porosity)
        n = rowe_exponent(terminal_reynolds)
        return (stokes / 24.0 * clift_gauvin_drag_coefficient_times_reynolds(terminal_reynolds)
                * vecmath.exp((2.0 - n) * vecmath.log(porosity)))
    return math.nan


@njit(cache=True, inline="always")
def _drag_factor_of_logs(slip_speed, porosity, log_porosity, reynolds, log_reynolds, radius,
                         viscosity, fluid_density, drag_law):
    """``drag_factor_per_volume`` given eps, ln eps, the interstitial Re_p and ln Re_p. The
    superficial Reynolds number's logarithm is ln eps + ln Re_p, and eps^x is exp(x ln eps),
    so the drag needs no logarithm of its own."""
    log_drag_reynolds = _drag_log_reynolds(log_porosity, log_reynolds, drag_law)
    beta = _hindrance_exponent_of_log(log_drag_reynolds)
    return _drag_factor_of_exponentials(
        slip_speed, porosity, reynolds, math.exp(SCHILLER_NAUMANN_EXPONENT * log_drag_reynolds),
        math.exp((_porosity_power_offset(drag_law) - beta) * log_porosity), radius, fluid_density,
        viscosity, drag_law)


@njit(cache=True, inline="always")
def _drag_log_reynolds(log_porosity, log_reynolds, drag_law):
    """ln of the Re the drag closures take: superficial eps Re_p (DF), else Re_p."""
    if drag_law == DRAG_LAW_SUPERFICIAL:
        return log_porosity + log_reynolds
    return log_reynolds


@njit(cache=True, inline="always")
def _porosity_power_offset(drag_law):
    """The eps power is eps^(offset - beta): 1 (DF, per unit |du|), 0 (paper), 2 (mixed)."""
    if drag_law == DRAG_LAW_SUPERFICIAL:
        return 1.0
    if drag_law == DRAG_LAW_PAPER:
        return 0.0
    return 2.0


@njit(cache=True, inline="always")
def _drag_factor_of_exponentials(slip_speed, porosity, reynolds, reynolds_power, porosity_power,
                                 radius, fluid_density, viscosity, drag_law):
    """``drag_factor_per_volume`` given Re^0.687 of the drag's Re and eps^(offset - beta)."""
    prefactor = 3.0 / (8.0 * radius) * fluid_density
    if drag_law == DRAG_LAW_SUPERFICIAL:
        cd_slip = _drag_coefficient_times_slip_of_power(porosity * slip_speed, porosity * reynolds,
                                                        reynolds_power, radius, viscosity)
    else:
        cd_slip = _drag_coefficient_times_slip_of_power(slip_speed, reynolds, reynolds_power,
                                                        radius, viscosity)
    return prefactor * cd_slip * porosity_power


@njit(cache=True)
def mei_lift_correction(particle_reynolds, shear_reynolds):
    """Mei (1992) correction f of Saffman's lift, beta* = Re_S/(2 Re_p) (Sommerfeld 2000):
    f = (1 - 0.3314 sqrt(beta*)) exp(-Re_p/10) + 0.3314 sqrt(beta*)   for Re_p <= 40,
    f = 0.0524 sqrt(beta* Re_p)                                       for Re_p > 40,
    fitted up to Re_p ~ 100; beyond, extrapolated and capped at 1 (docs/model.md §4.2)."""
    return _mei_lift_correction_of_exponential(particle_reynolds, shear_reynolds,
                                               math.exp(-particle_reynolds / 10.0))


@njit(cache=True, inline="always")
def _mei_lift_correction_of_exponential(particle_reynolds, shear_reynolds, decay):
    """``mei_lift_correction`` given decay = exp(-Re_p/10)."""
    beta_star = shear_reynolds / (2.0 * particle_reynolds)
    if particle_reynolds <= MEI_LOW_REYNOLDS_END:
        a = 0.3314 * math.sqrt(beta_star)
        return (1.0 - a) * decay + a
    return min(1.0, 0.0524 * math.sqrt(beta_star * particle_reynolds))


@njit(cache=True)
def saffman_mei_lift_coefficient(particle_reynolds, shear_reynolds):
    """C_LS = 4.1126/sqrt(Re_S) f(Re_p, Re_S), Re_S = d^2 |curl u|/nu (docs/model.md §4.2)."""
    return SAFFMAN_MEI_CONSTANT / math.sqrt(shear_reynolds) * mei_lift_correction(particle_reynolds, shear_reynolds)


@njit(cache=True)
def oesterle_bui_dinh_lift_coefficient(particle_reynolds, rotation_reynolds):
    """C_LR = 0.45 + (Re_R/Re_p - 0.45) exp(-0.05684 Re_R^0.4 Re_p^0.3), Oesterle & Bui Dinh (1998)
    as in Sommerfeld (2000); tends to the Rubinow-Keller value Re_R/Re_p as Re -> 0 (docs/model.md §4.3)."""
    return _oesterle_bui_dinh_of_logs(particle_reynolds, rotation_reynolds,
                                      math.log(particle_reynolds), math.log(rotation_reynolds))


@njit(cache=True, inline="always")
def _oesterle_bui_dinh_of_logs(particle_reynolds, rotation_reynolds, log_particle_reynolds,
                               log_rotation_reynolds):
    """``oesterle_bui_dinh_lift_coefficient`` given ln Re_p (shared with the drag) and ln Re_R."""
    return _oesterle_bui_dinh_of_exponential(particle_reynolds, rotation_reynolds, math.exp(
        _oesterle_bui_dinh_argument(math.exp(_oesterle_bui_dinh_power_argument(
            log_particle_reynolds, log_rotation_reynolds)))))


@njit(cache=True, inline="always")
def _oesterle_bui_dinh_power_argument(log_particle_reynolds, log_rotation_reynolds):
    """ln(Re_R^0.4 Re_p^0.3)."""
    return 0.4 * log_rotation_reynolds + 0.3 * log_particle_reynolds


@njit(cache=True, inline="always")
def _oesterle_bui_dinh_argument(power):
    """-0.05684 Re_R^0.4 Re_p^0.3 given the power."""
    return -0.05684 * power


@njit(cache=True, inline="always")
def _oesterle_bui_dinh_of_exponential(particle_reynolds, rotation_reynolds, decay):
    """C_LR given decay = exp(-0.05684 Re_R^0.4 Re_p^0.3)."""
    return 0.45 + (rotation_reynolds / particle_reynolds - 0.45) * decay


@njit(cache=True)
def rotational_drag_coefficient(rotation_reynolds):
    """C_R = 64 pi/Re_R (Re_R <= 32, Rubinow & Keller 1961), 12.9/sqrt(Re_R) + 128.4/Re_R above
    (Dennis, Singh & Ingham 1980); docs/model.md §5."""
    if rotation_reynolds <= ROTATIONAL_STOKES_REGIME_END:
        return 64.0 * math.pi / rotation_reynolds
    return 12.9 / math.sqrt(rotation_reynolds) + 128.4 / rotation_reynolds


@njit(cache=True)
def rotational_drag_coefficient_times_rotation(relative_rotation, radius, viscosity):
    """C_R |Omega|, with Re_R = d^2 |Omega|/nu, written as 64 pi nu/d^2 in the Stokes regime so
    Omega = 0 needs no division (docs/model.md §5)."""
    return _rotational_drag_coefficient_times_rotation(relative_rotation, radius, viscosity)


@njit(cache=True, inline="always")
def _rotational_drag_coefficient_times_rotation(relative_rotation, radius, viscosity):
    """``rotational_drag_coefficient_times_rotation``, inlined into the force kernel's loops."""
    diameter_sq = 4.0 * radius * radius
    rotation_reynolds = diameter_sq * relative_rotation / viscosity
    if rotation_reynolds <= ROTATIONAL_STOKES_REGIME_END:
        return 64.0 * math.pi * viscosity / diameter_sq
    return (12.9 / math.sqrt(rotation_reynolds) + 128.4 / rotation_reynolds) * relative_rotation


# --------------------------------------------------------------------------------------------
# Per-particle kernel
# --------------------------------------------------------------------------------------------
# beads per chunk of the force kernel: its 21 rows of 64 values (10.5 KiB) stay in L1
FORCE_CHUNK = 64
(_ROW_SLIP, _ROW_ROTATION, _ROW_RE, _ROW_EPS, _ROW_RE_R, _ROW_LN_RE, _ROW_LN_EPS, _ROW_LN_RE_R,
 _ROW_GAUSSIAN, _ROW_RE_POWER, _ROW_MEI, _ROW_OBD_POWER, _ROW_EPS_POWER, _ROW_OBD,
 _ROW_VORTICITY, _ROW_DRAG, _ROW_SHEAR_LIFT, _ROW_ROTATION_LIFT, _ROW_TORQUE, _ROW_LN_RE_T,
 _ROW_RZ_EPS_POWER) = range(21)
_NROWS = 21
_TINY = 1e-300  # keeps vecmath.log's argument normal where Re is 0 (that log is then unused)


@njit(cache=True, inline="always")
def _slip_vorticity_rotation(fluid_velocity, particle_velocity, fluid_vorticity,
                             particle_angular_velocity, t):
    """Bead t's slip u - v_p, the fluid's vorticity w and the relative rotation
    Omega = w/2 - omega_p (docs/model.md §4.3 / 11.3: half the vorticity), as nine scalars."""
    dux = fluid_velocity[t, 0] - particle_velocity[t, 0]
    duy = fluid_velocity[t, 1] - particle_velocity[t, 1]
    duz = fluid_velocity[t, 2] - particle_velocity[t, 2]
    wx = fluid_vorticity[t, 0]
    wy = fluid_vorticity[t, 1]
    wz = fluid_vorticity[t, 2]
    ox = 0.5 * wx - particle_angular_velocity[t, 0]
    oy = 0.5 * wy - particle_angular_velocity[t, 1]
    oz = 0.5 * wz - particle_angular_velocity[t, 2]
    return dux, duy, duz, wx, wy, wz, ox, oy, oz


# error_model="numpy": the python model guards every division with a branch, which keeps the
# loops over the rows scalar (vecmath); every division here has a nonzero divisor
@njit(parallel=True, cache=True, error_model="numpy")
def fluid_particle_forces_kernel(
    fluid_velocity,
    fluid_vorticity,
    fluid_material_acceleration,
    solids_fraction,
    mixture_solids_fraction,
    particle_velocity,
    particle_angular_velocity,
    previous_acceleration,
    radius,
    particle_density,
    fluid_density,
    viscosity,
    added_mass_coefficient,
    gravity_x,
    gravity_y,
    gravity_z,
    drag_law,
    use_drag,
    use_shear_lift,
    use_rotation_lift,
    use_added_mass,
    use_stress_gradient,
    use_gravity,
    use_rotational_drag,
    particle_force,
    fluid_force_on_particle,
    fluid_torque,
):
    """Fill (a) particle_force, (b) fluid_force_on_particle, (c) fluid_torque (all (N, 3));
    return the number of particles whose solids fraction was clipped at 0.62.

    ``solids_fraction`` is the phi a bead's drag is hindered by (without its own volume when
    the self-volume switch is on); ``mixture_solids_fraction`` the local phi of the suspension
    in rho_bar = phi rho_p + (1 - phi) rho_f of the gravity term (always the whole phi).

    The added-mass switch sets C_M to 0 here; the caller must use the same C_M in the particle's
    virtual mass (ParticleParameters does). The stress-gradient switch drops the rho_f Du/Dt part
    of rho_f (1 + C_M) Du/Dt (paper eq. 7: the "1" is the fluid's own acceleration, i.e. the
    pressure and viscous stress gradient acting on the displaced volume).
    """
    n = particle_velocity.shape[0]
    volume = 4.0 / 3.0 * math.pi * radius**3
    diameter = 2.0 * radius
    c_m = added_mass_coefficient if use_added_mass else 0.0
    stress = 1.0 if use_stress_gradient else 0.0
    lift_shear_prefactor = 0.75 * fluid_density
    lift_rotation_prefactor = 3.0 / (8.0 * radius) * fluid_density
    torque_prefactor = 0.5 * fluid_density * radius**5
    buoyant_density = particle_density - fluid_density
    n_clipped = 0
    superficial = 1.0 if drag_law == DRAG_LAW_SUPERFICIAL else 0.0
    power_offset = _porosity_power_offset(drag_law)
    schiller_naumann = drag_law <= DRAG_LAW_MIXED  # superficial, paper, mixed
    stokes = 18.0 * fluid_density * viscosity / (diameter * diameter)
    nchunks = (n + FORCE_CHUNK - 1) // FORCE_CHUNK
    for chunk in prange(nchunks):
        lo = chunk * FORCE_CHUNK
        m = min(FORCE_CHUNK, n - lo)
        # the closures' exponentials and logarithms are most of the work: they are taken chunk
        # by chunk in loops of their own over contiguous rows, which vectorize (vecmath);
        # the rows of a chunk stay in L1
        rows = np.empty((_NROWS, FORCE_CHUNK))
        slip_speed = rows[_ROW_SLIP]
        relative_rotation = rows[_ROW_ROTATION]
        reynolds = rows[_ROW_RE]
        porosity = rows[_ROW_EPS]
        rotation_reynolds = rows[_ROW_RE_R]
        log_reynolds = rows[_ROW_LN_RE]
        log_porosity = rows[_ROW_LN_EPS]
        log_rotation_reynolds = rows[_ROW_LN_RE_R]
        gaussian = rows[_ROW_GAUSSIAN]
        reynolds_power = rows[_ROW_RE_POWER]
        mei_decay = rows[_ROW_MEI]
        obd_power = rows[_ROW_OBD_POWER]
        porosity_power = rows[_ROW_EPS_POWER]
        obd_decay = rows[_ROW_OBD]
        vorticity_magnitude = rows[_ROW_VORTICITY]
        drag_factor = rows[_ROW_DRAG]
        shear_lift_factor = rows[_ROW_SHEAR_LIFT]
        rotation_lift_factor = rows[_ROW_ROTATION_LIFT]
        torque_factor = rows[_ROW_TORQUE]
        log_terminal_reynolds = rows[_ROW_LN_RE_T]  # richardson_zaki's ln Re_t
        terminal_porosity_power = rows[_ROW_RZ_EPS_POWER]  # and its eps^(2 - n(Re_t))
        clipped = 0
        # the chunk's beads as views: every loop index then counts from 0, provably
        # non-negative, so numba drops its negative-index wraparound select (as in fluid.py)
        u_f = fluid_velocity[lo:lo + m]
        w_f = fluid_vorticity[lo:lo + m]
        a_f = fluid_material_acceleration[lo:lo + m]
        phi_hinder = solids_fraction[lo:lo + m]
        phi_mix = mixture_solids_fraction[lo:lo + m]
        v_p = particle_velocity[lo:lo + m]
        omega_p = particle_angular_velocity[lo:lo + m]
        a_p = previous_acceleration[lo:lo + m]
        force_p = particle_force[lo:lo + m]
        force_h = fluid_force_on_particle[lo:lo + m]
        torque_p = fluid_torque[lo:lo + m]
        # (1) the arguments: |u - v_p|, |omega/2 - omega_p|, Re_p, eps = 1 - phi, Re_R, |omega|
        for t in range(m):
            phi = phi_hinder[t]
            clipped += phi > SOLIDS_FRACTION_CLIP
            phi = max(min(phi, SOLIDS_FRACTION_CLIP), 0.0)
            dux, duy, duz, wx, wy, wz, ox, oy, oz = _slip_vorticity_rotation(u_f, v_p, w_f,
                                                                             omega_p, t)
            vorticity_magnitude[t] = math.sqrt(wx * wx + wy * wy + wz * wz)
            slip = math.sqrt(dux * dux + duy * duy + duz * duz)
            rotation = math.sqrt(ox * ox + oy * oy + oz * oz)
            slip_speed[t] = slip
            relative_rotation[t] = rotation
            reynolds[t] = diameter * slip / viscosity
            porosity[t] = 1.0 - phi
            rotation_reynolds[t] = diameter * diameter * rotation / viscosity
        # (2) one logarithm of Re_p, eps and Re_R per bead, shared by the closures; ln 0 = -inf
        # gives every closure its Re -> 0 limit (Re_R = 0 switches the rotation lift off below)
        for t in range(m):
            ln_re = vecmath.log(max(reynolds[t], _TINY))
            log_reynolds[t] = ln_re if reynolds[t] > 0.0 else -math.inf
            log_porosity[t] = vecmath.log(porosity[t])
            log_rotation_reynolds[t] = vecmath.log(max(rotation_reynolds[t], _TINY))
        # (3) the exponentials that need only the logarithms; the Schiller-Naumann forms' two
        # only for those laws
        if schiller_naumann:
            for t in range(m):
                # the drag's Re: superficial eps Re_p (DF) or Re_p; superficial is 0 or 1
                log_drag_re = log_reynolds[t] + superficial * log_porosity[t]
                gaussian[t] = vecmath.exp(_hindrance_gaussian_argument(log_drag_re))
                reynolds_power[t] = vecmath.exp(SCHILLER_NAUMANN_EXPONENT * log_drag_re)
        for t in range(m):
            obd_power[t] = vecmath.exp(_oesterle_bui_dinh_power_argument(log_reynolds[t],
                                                                           log_rotation_reynolds[t]))
        # exp(-Re_p/10) enters only Mei's branch for Re_p <= 40: taken for the chunks that
        # have such a bead (none in the paper's beds, where 99 % of the beads have Re_p > 120)
        low_reynolds = False
        for t in range(m):
            low_reynolds |= reynolds[t] <= MEI_LOW_REYNOLDS_END
        if low_reynolds:
            for t in range(m):
                mei_decay[t] = vecmath.exp(-reynolds[t] / 10.0)
        else:
            for t in range(m):
                mei_decay[t] = 0.0  # not used
        # (4) the two that need the first ones: eps^(offset - beta) and the lift's decay
        if schiller_naumann:
            for t in range(m):
                beta = _hindrance_exponent_of_gaussian(gaussian[t])
                porosity_power[t] = vecmath.exp((power_offset - beta) * log_porosity[t])
        for t in range(m):
            obd_decay[t] = vecmath.exp(_oesterle_bui_dinh_argument(obd_power[t]))
        # (5) the scalar factors of the drag, the two lifts and the rotational drag, for every
        # bead (regime branches become selects; a lift's value where its slip, vorticity or
        # rotation is 0 is not used): a loop over the rows, which vectorizes like (2)-(4)
        if schiller_naumann:
            for t in range(m):
                drag_factor[t] = _drag_factor_of_exponentials(
                    slip_speed[t], porosity[t], reynolds[t], reynolds_power[t],
                    porosity_power[t], radius, fluid_density, viscosity, drag_law)
        elif drag_law == DRAG_LAW_RICHARDSON_ZAKI:
            _richardson_zaki_drag_factors(log_reynolds, log_porosity, m, stokes,
                                          log_terminal_reynolds, terminal_porosity_power,
                                          drag_factor)
        else:
            # the other published laws (docs/model.md §4.1): one scalar closure per bead
            for t in range(m):
                drag_factor[t] = library_drag_factor(slip_speed[t], 1.0 - porosity[t], radius,
                                                     viscosity, fluid_density, drag_law)
        for t in range(m):
            shear_reynolds = diameter * diameter * vorticity_magnitude[t] / viscosity
            shear_lift_factor[t] = lift_shear_prefactor * (
                SAFFMAN_MEI_CONSTANT / math.sqrt(shear_reynolds)
                * _mei_lift_correction_of_exponential(reynolds[t], shear_reynolds, mei_decay[t]))
            rotation_lift_factor[t] = (
                lift_rotation_prefactor
                * _oesterle_bui_dinh_of_exponential(reynolds[t], rotation_reynolds[t],
                                                    obd_decay[t])
                * slip_speed[t]
                / relative_rotation[t]
            )
            torque_factor[t] = torque_prefactor * _rotational_drag_coefficient_times_rotation(
                relative_rotation[t], radius, viscosity)
        # (6) the forces
        for t in range(m):
            dux, duy, duz, wx, wy, wz, ox, oy, oz = _slip_vorticity_rotation(u_f, v_p, w_f,
                                                                             omega_p, t)
            slip = slip_speed[t]
            rotation = relative_rotation[t]

            fx = 0.0
            fy = 0.0
            fz = 0.0
            if use_drag:
                k = drag_factor[t]
                fx += k * dux
                fy += k * duy
                fz += k * duz
            # a lift without slip, vorticity or rotation is 0 (its factor, then not finite, is
            # selected away: adding that 0 changes at most the sign of a zero force)
            if use_shear_lift:
                c = shear_lift_factor[t] if slip > 0.0 and vorticity_magnitude[t] > 0.0 else 0.0
                fx += c * (duy * wz - duz * wy)
                fy += c * (duz * wx - dux * wz)
                fz += c * (dux * wy - duy * wx)
            if use_rotation_lift:
                c = rotation_lift_factor[t] if slip > 0.0 and rotation > 0.0 else 0.0
                fx += c * (oy * duz - oz * duy)
                fy += c * (oz * dux - ox * duz)
                fz += c * (ox * duy - oy * dux)
            # Fluid acceleration terms of eq. 7 (added mass + stress gradient).
            acc = fluid_density * (stress + c_m)
            fx += acc * a_f[t, 0]
            fy += acc * a_f[t, 1]
            fz += acc * a_f[t, 2]
            # F_h (docs/model.md §3.4): the same interaction terms minus the added-mass reaction
            # rho_f C_M dv_p/dt (from the previous step), and no gravity.
            reaction = fluid_density * c_m
            force_h[t, 0] = volume * (fx - reaction * a_p[t, 0])
            force_h[t, 1] = volume * (fy - reaction * a_p[t, 1])
            force_h[t, 2] = volume * (fz - reaction * a_p[t, 2])
            if use_gravity:
                # (rho_p - rho_bar) g = (1 - phi)(rho_p - rho_f) g: buoyancy plus the mean pressure
                # gradient that holds the bed up (docs/model.md §4); no separate -V grad p.
                # the mixture is the whole suspension, the bead included: rho_bar uses the whole
                # phi even when the hindrance leaves the bead's own volume out (measured: with the
                # hindrance phi here, a self-excluded paper bed carried 1.044 of its weight)
                phi_mixture = min(max(phi_mix[t], 0.0), SOLIDS_FRACTION_CLIP)
                w = (1.0 - phi_mixture) * buoyant_density
                fx += w * gravity_x
                fy += w * gravity_y
                fz += w * gravity_z
            force_p[t, 0] = volume * fx
            force_p[t, 1] = volume * fy
            force_p[t, 2] = volume * fz
            if use_rotational_drag:
                c = torque_factor[t]
                torque_p[t, 0] = c * ox
                torque_p[t, 1] = c * oy
                torque_p[t, 2] = c * oz
            else:
                torque_p[t, 0] = 0.0
                torque_p[t, 1] = 0.0
                torque_p[t, 2] = 0.0
        n_clipped += clipped
    return n_clipped


class FluidParticleForces(NamedTuple):
    """Result of ``fluid_particle_forces``; arrays (N, 3) in lattice units."""

    particle_force: np.ndarray  # (a) eq. 7 right-hand side times V_p, without contacts
    fluid_force_on_particle: np.ndarray  # (b) F_h for back-coupling (docs/model.md §3.4)
    fluid_torque: np.ndarray  # (c) eq. 8 fluid torque
    n_clipped: int  # particles whose phi was clipped at 0.62


def _as_particle_vectors(name, array, n):
    a = np.ascontiguousarray(array, dtype=np.float64)
    if a.shape != (n, 3):
        raise ValueError(f"{name} must have shape ({n}, 3), got {a.shape}")
    return a


def fluid_particle_forces(
    state,
    params,
    fluid_velocity,
    fluid_vorticity,
    fluid_material_acceleration,
    solids_fraction,
    out=None,
    mixture_solids_fraction=None,
):
    """Fluid forces on every particle (docs/model.md §3.4, 4, 5; paper eq. 7 and 8).

    state: a ``ParticleState`` (uses velocity, angular_velocity, previous_acceleration);
    params: a ``ParticleParameters``;
    fluid_velocity, fluid_vorticity (curl u, not half of it), fluid_material_acceleration (Du/Dt):
    (N, 3) arrays interpolated at the particle centres; solids_fraction: (N,) phi_p, the phi
    that hinders the drag; mixture_solids_fraction: (N,) the whole local phi of the mixture
    density in the gravity term (default: solids_fraction).
    out: optional ``FluidParticleForces`` whose arrays are overwritten (avoids allocation).
    """
    n = state.velocity.shape[0]
    u = _as_particle_vectors("fluid_velocity", fluid_velocity, n)
    w = _as_particle_vectors("fluid_vorticity", fluid_vorticity, n)
    a = _as_particle_vectors("fluid_material_acceleration", fluid_material_acceleration, n)
    phi = np.ascontiguousarray(solids_fraction, dtype=np.float64)
    if phi.shape != (n,):
        raise ValueError(f"solids_fraction must have shape ({n},), got {phi.shape}")
    if mixture_solids_fraction is None:
        phi_mixture = phi
    else:
        phi_mixture = np.ascontiguousarray(mixture_solids_fraction, dtype=np.float64)
        if phi_mixture.shape != (n,):
            raise ValueError(f"mixture_solids_fraction must have shape ({n},), "
                             f"got {phi_mixture.shape}")
    if out is None:
        out = FluidParticleForces(np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), 0)
    g = params.gravity_acceleration
    n_clipped = fluid_particle_forces_kernel(
        u,
        w,
        a,
        phi,
        phi_mixture,
        state.velocity,
        state.angular_velocity,
        state.previous_acceleration,
        params.radius,
        params.particle_density,
        params.fluid_density,
        params.viscosity,
        params.added_mass_coefficient,
        float(g[0]),
        float(g[1]),
        float(g[2]),
        DRAG_LAW_CODES[params.drag_law],
        params.drag,
        params.shear_lift,
        params.rotation_lift,
        params.added_mass,
        params.stress_gradient,
        params.gravity,
        params.rotational_drag,
        out.particle_force,
        out.fluid_force_on_particle,
        out.fluid_torque,
    )
    return out._replace(n_clipped=int(n_clipped))
