"""Lattice constants (docs/model.md §10, test 1): sum w = 1; odd moments vanish; second moment
c_s^2 delta; fourth moment lambda (delta delta + ...), on D3Q19 and FCHC18; the moments of f^eq
are rho, rho u and rho c_s^2 I + rho u u + rho u.u (1/2 - c_s^4/(2 lambda)) I. Tolerance 1e-14."""

import itertools

import numpy as np
import pytest

from solver.lattice import D3Q19, FCHC18, get_lattice

LATTICES = [D3Q19, FCHC18]
TOL = 1e-14


def delta4():
    d = np.eye(3)
    return (np.einsum("ab,cd->abcd", d, d) + np.einsum("ac,bd->abcd", d, d)
            + np.einsum("ad,bc->abcd", d, d))


@pytest.mark.parametrize("lat", LATTICES, ids=lambda l: l.name)
def test_velocity_moments_are_isotropic(lat):
    c = lat.c.astype(float)
    w = lat.w
    assert abs(w.sum() - 1) < TOL
    assert np.abs(np.einsum("q,qa->a", w, c)).max() < TOL
    assert np.abs(np.einsum("q,qa,qb->ab", w, c, c) - lat.cs2 * np.eye(3)).max() < TOL
    assert np.abs(np.einsum("q,qa,qb,qc->abc", w, c, c, c)).max() < TOL
    fourth = np.einsum("q,qa,qb,qc,qd->abcd", w, c, c, c, c)
    assert np.abs(fourth - lat.lam * delta4()).max() < TOL
    assert np.array_equal(lat.c[lat.opp], -lat.c)


def test_lattice_constants_match_the_spec_table():
    assert (D3Q19.q, D3Q19.cs2, D3Q19.lam, D3Q19.weight_rest) == (19, 1 / 3, 1 / 9, 1 / 3)
    assert (FCHC18.q, FCHC18.cs2, FCHC18.lam, FCHC18.has_rest) == (18, 1 / 2, 1 / 6, False)
    assert FCHC18.weight_axis == 1 / 12 and FCHC18.weight_diagonal == 1 / 24
    assert abs(FCHC18.kappa - 1 / 3) < TOL and abs(D3Q19.kappa - 1 / 3) < TOL
    # FCHC18 is the lattice where lambda differs from c_s^4 (docs/model.md §1.1)
    assert abs(FCHC18.lam - FCHC18.cs2 ** 2) > 0.05


@pytest.mark.parametrize("lat", LATTICES, ids=lambda l: l.name)
def test_equilibrium_moments(lat):
    rng = np.random.default_rng(1)
    c = lat.c.astype(float)
    for rho, u in itertools.product([8.0, 7.3], [rng.normal(0, 0.03, 3) for _ in range(3)]):
        cu = c @ u
        feq = lat.w * rho * (1 + cu / lat.cs2 + (cu ** 2 - lat.cs2 * u @ u) / (2 * lat.lam))
        assert abs(feq.sum() - rho) < TOL * rho
        assert np.abs(feq @ c - rho * u).max() < TOL * rho
        second = np.einsum("q,qa,qb->ab", feq, c, c)
        expected = (rho * lat.cs2 * np.eye(3) + rho * np.outer(u, u)
                    + rho * (u @ u) * (0.5 - lat.cs2 ** 2 / (2 * lat.lam)) * np.eye(3))
        assert np.abs(second - expected).max() < TOL * rho


def test_get_lattice_names_and_unknown_name():
    assert get_lattice("d3q19") is D3Q19
    assert get_lattice("FCHC-18") is FCHC18
    with pytest.raises(ValueError, match=r"lattice.*'D3Q27'.*D3Q19"):
        get_lattice("D3Q27")
