"""Velocity sets of the lattice-Boltzmann fluid, as parameter sets (docs/model.md §1.1).

Every lattice is written through the numbers the collision needs: the velocities c (Q, 3),
weights w, the squared sound speed c_s^2 (sum w c_a c_b = c_s^2 delta_ab), the fourth-moment
constant lambda (sum w c_a c_b c_c c_d = lambda (delta_ab delta_cd + delta_ac delta_bd +
delta_ad delta_bc)) and the index of the opposite velocity.

Two sets are offered:

* ``D3Q19`` (default; Qian, d'Humieres & Lallemand 1992): rest weight 1/3, axes 1/18,
  face diagonals 1/36, c_s^2 = 1/3, lambda = 1/9 = c_s^4.
* ``FCHC18``: the paper's Eggels & Somers (1995) projection of the 4-D face-centred
  hyper-cubic lattice. No rest population, axes 1/12 (doubly degenerate in 4-D), diagonals
  1/24, c_s^2 = 1/2 and lambda = 1/6, which is *not* c_s^4 = 1/4. The textbook D3Q19
  equilibrium (coefficient 1/(2 c_s^4)) would give 2/3 of the advective momentum flux on it;
  the equilibrium, regularization and forcing of ``solver.fluid`` are therefore written with
  lambda (docs/model.md §1.2-1.4).

Both share the same 18 moving velocities, in the same order (``MOVING_VELOCITIES``); the fused
kernel of ``solver.fluid`` relies on that order and checks it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Lattice", "MOVING_VELOCITIES", "D3Q19", "FCHC18", "get_lattice", "LATTICE_NAMES",
           "REFERENCE_DENSITY"]

#: The lattice fluid density rho_0 (Derksen's convention; every force scales with it, so results
#: do not depend on it: docs/model.md §1.2, §8).
REFERENCE_DENSITY = 8.0

# The 18 moving velocities, paired so that opposite(m) = m ^ 1: 6 axis vectors, then the 12
# face diagonals grouped by plane (xy, xz, yz).
MOVING_VELOCITIES = np.array(
    [
        (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1),
        (1, 1, 0), (-1, -1, 0), (1, -1, 0), (-1, 1, 0),
        (1, 0, 1), (-1, 0, -1), (1, 0, -1), (-1, 0, 1),
        (0, 1, 1), (0, -1, -1), (0, 1, -1), (0, -1, 1),
    ],
    dtype=np.int64,
)


@dataclass(frozen=True)
class Lattice:
    """A velocity set. Arrays are read-only; ``opp[i]`` is the index of ``-c[i]``."""

    name: str
    c: np.ndarray  # (Q, 3) int64
    w: np.ndarray  # (Q,) float64
    cs2: float  # squared lattice sound speed
    lam: float  # fourth-moment constant lambda
    opp: np.ndarray  # (Q,) int64
    has_rest: bool  # True when population 0 is the rest velocity

    @property
    def q(self) -> int:
        """Number of populations."""
        return int(self.c.shape[0])

    @property
    def kappa(self) -> float:
        """lambda / c_s^2: shear viscosity nu = kappa (tau - 1/2) (docs/model.md §1.1, 2)."""
        return self.lam / self.cs2

    @property
    def weight_rest(self) -> float:
        return float(self.w[0]) if self.has_rest else 0.0

    @property
    def weight_axis(self) -> float:
        return float(self.w[1 if self.has_rest else 0])

    @property
    def weight_diagonal(self) -> float:
        return float(self.w[-1])

    def viscosity_from_tau(self, tau: float) -> float:
        return self.kappa * (tau - 0.5)

    def tau_from_viscosity(self, viscosity: float) -> float:
        return 0.5 + viscosity / self.kappa


def _make(name: str, w_rest: float | None, w_axis: float, w_diag: float, cs2: float, lam: float) -> Lattice:
    moving = MOVING_VELOCITIES
    w_moving = np.array([w_axis] * 6 + [w_diag] * 12, dtype=np.float64)
    opp_moving = np.arange(18) ^ 1
    if w_rest is None:
        c, w, opp = moving.copy(), w_moving, opp_moving
    else:
        c = np.vstack([np.zeros((1, 3), dtype=np.int64), moving])
        w = np.concatenate([[w_rest], w_moving])
        opp = np.concatenate([[0], opp_moving + 1])
    opp = opp.astype(np.int64)
    for array in (c, w, opp):
        array.setflags(write=False)
    return Lattice(name=name, c=c, w=w, cs2=cs2, lam=lam, opp=opp, has_rest=w_rest is not None)


D3Q19 = _make("D3Q19", 1.0 / 3.0, 1.0 / 18.0, 1.0 / 36.0, 1.0 / 3.0, 1.0 / 9.0)
FCHC18 = _make("FCHC18", None, 1.0 / 12.0, 1.0 / 24.0, 1.0 / 2.0, 1.0 / 6.0)

_LATTICES = {"D3Q19": D3Q19, "FCHC18": FCHC18}
LATTICE_NAMES = tuple(_LATTICES)


def get_lattice(name: str | Lattice) -> Lattice:
    """Return the lattice called ``name`` (case-insensitive; "FCHC-18" is accepted)."""
    if isinstance(name, Lattice):
        return name
    key = str(name).upper().replace("-", "").replace("_", "")
    if key not in _LATTICES:
        raise ValueError(f"lattice: unknown name {name!r}; expected one of {', '.join(LATTICE_NAMES)}")
    return _LATTICES[key]
