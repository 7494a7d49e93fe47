"""The Richardson-Zaki fit recovers a known exponent, and the correlations match docs/model.md §9."""

import json
import math

import numpy as np
import pytest

from solver import analysis
from solver.analysis import (
    BedProperties,
    fit_richardson_zaki,
    richardson_zaki_correlations,
    richardson_zaki_solids_fraction,
    richardson_zaki_velocity,
    rz_comparison,
    terminal_velocity,
)

PHI = np.array([0.08, 0.12, 0.17, 0.22, 0.28, 0.34, 0.40, 0.46])


# --------------------------------------------------------------------------------- fit
@pytest.mark.parametrize("n_true, u_t_true", [(2.4, 0.2717), (2.15, 0.25), (3.6, 0.01045)])
def test_noise_free_data_recovers_n_and_u_t_to_1e_6(n_true, u_t_true):
    U = richardson_zaki_velocity(PHI, u_t_true, n_true)
    fit = fit_richardson_zaki(U, PHI)
    assert abs(fit.n - n_true) < 1e-6
    assert abs(fit.u_t - u_t_true) < 1e-6 * u_t_true
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    assert fit.n_stderr < 1e-9
    weighted = fit_richardson_zaki(U, PHI, sigma=np.linspace(0.002, 0.02, PHI.size))
    assert abs(weighted.n - n_true) < 1e-6 and abs(weighted.u_t - u_t_true) < 1e-6 * u_t_true


def test_noisy_fits_fall_within_their_standard_error_in_most_trials():
    """ln U with 2 % Gaussian noise: the 1-sigma interval should cover ~68 %, 2-sigma ~95 %."""
    n_true, u_t_true, trials = 2.4, 0.27, 400
    rng = np.random.default_rng(5)
    within1 = within2 = within_ut = 0
    for _ in range(trials):
        U = richardson_zaki_velocity(PHI, u_t_true, n_true) * np.exp(rng.normal(0, 0.02, PHI.size))
        fit = fit_richardson_zaki(U, PHI)
        within1 += abs(fit.n - n_true) <= fit.n_stderr
        within2 += abs(fit.n - n_true) <= 2 * fit.n_stderr
        within_ut += abs(fit.u_t - u_t_true) <= 2 * fit.u_t_stderr
    # t-distribution with 6 dof: 1 se covers 64 %, 2 se covers 91 %
    assert 0.55 < within1 / trials < 0.75
    assert within2 / trials > 0.85
    assert within_ut / trials > 0.85


def test_weighting_by_phi_uncertainty_is_efficient_and_calibrated():
    """Heteroscedastic errors in phi: the weighted fit scatters less than the unweighted one,
    and with absolute sigma its standard error matches the scatter of n across trials."""
    n_true, u_t_true = 2.4, 0.27
    sigma = np.array([0.001, 0.001, 0.001, 0.02, 0.02, 0.001, 0.02, 0.001])
    rng = np.random.default_rng(11)
    n_w, n_u, se_abs = [], [], []
    for _ in range(400):
        phi_obs = PHI + rng.normal(0.0, sigma)
        U = richardson_zaki_velocity(PHI, u_t_true, n_true)
        n_w.append(fit_richardson_zaki(U, phi_obs, sigma).n)
        n_u.append(fit_richardson_zaki(U, phi_obs).n)
        se_abs.append(fit_richardson_zaki(U, phi_obs, sigma, absolute_sigma=True).n_stderr)
    assert np.std(n_w) < 0.7 * np.std(n_u)
    assert np.median(se_abs) == pytest.approx(np.std(n_w), rel=0.25)
    assert abs(np.mean(n_w) - n_true) < 3 * np.std(n_w) / math.sqrt(400) + 0.01


def test_invalid_points_are_excluded_and_reported():
    U = list(richardson_zaki_velocity(PHI, 0.27, 2.4)) + [float("nan"), -0.1, 0.1]
    phi = list(PHI) + [0.2, 0.2, 1.2]
    fit = fit_richardson_zaki(U, phi)
    assert fit.n == pytest.approx(2.4, abs=1e-9)
    assert [i for i, _ in fit.excluded] == [8, 9, 10]
    assert len(fit.superficial_velocity) == PHI.size
    assert json.dumps(fit.to_dict())


def test_two_points_fit_exactly_without_standard_errors():
    fit = fit_richardson_zaki(richardson_zaki_velocity([0.1, 0.3], 0.27, 2.4), [0.1, 0.3])
    assert fit.n == pytest.approx(2.4, abs=1e-12)
    assert math.isnan(fit.n_stderr)
    assert fit.to_dict()["n_stderr"] is None  # strict JSON


@pytest.mark.parametrize("U, phi", [([0.1], [0.2]), ([0.1, 0.2], [0.2, 0.2]), ([0.1, 0.2], [0.2])])
def test_unusable_input_raises(U, phi):
    with pytest.raises(ValueError):
        fit_richardson_zaki(U, phi)


def test_inverse_law_round_trip():
    phi = richardson_zaki_solids_fraction(richardson_zaki_velocity(PHI, 0.27, 2.4), 0.27, 2.4)
    assert np.allclose(phi, PHI, rtol=0, atol=1e-14)


# ------------------------------------------------------------------------- correlations
def test_archimedes_number_of_the_paper_bead():
    assert BedProperties().archimedes == pytest.approx(1.209e5, rel=5e-4)


@pytest.mark.parametrize(
    "law, u_t, Re_t",
    [("schiller_naumann", 0.2717, 543), ("clift_gauvin", 0.2705, 541), ("brown_lawler", 0.2702, 540),
     ("morrison", 0.2691, 538), ("khan_richardson_1987", 0.2673, 535), ("morsi_alexander", 0.2746, 549)],
)
def test_terminal_velocity_table_of_physics_section9(law, u_t, Re_t):
    """docs/model.md §9 gives u_t to 4 decimals (m/s) and Re_t to 3 digits: tolerances 5e-5 and 0.5."""
    got, re = terminal_velocity(2e-3, 2540.0, 1000.0, 1e-6, 9.81, law)
    assert abs(got - u_t) <= 5e-5
    assert abs(re - Re_t) <= 0.5 + 1e-9
    assert re == pytest.approx(got * 2e-3 / 1e-6, rel=1e-12)


def test_schiller_naumann_terminal_velocity_in_lattice_units():
    # docs/model.md §9: 0.2717 m/s = 0.010515 lattice (dx/dt = 25.84 m/s)
    u_t, _ = terminal_velocity(2e-3, 2540.0, 1000.0, 1e-6, 9.81)
    assert u_t / (1e-3 / 0.258 / 150e-6) == pytest.approx(0.010515, rel=5e-4)


@pytest.mark.parametrize(
    "key, expected",
    [("richardson_zaki_1954", 2.39), ("garside_al_dibouni_1977", 2.78),
     ("khan_richardson_1989", 2.52), ("rowe_1987", 2.46)],
)
def test_exponent_correlations_of_physics_section9(key, expected):
    """docs/model.md §9 prints n to 2 decimals: tolerance 0.005."""
    corr = richardson_zaki_correlations()
    assert abs(corr["n"][key] - expected) <= 0.005


def test_correlation_branches_and_limits():
    assert analysis.n_khan_richardson_1989(1.209e5, 0.0197, wall_factor=0.0) == pytest.approx(2.47, abs=0.005)
    assert analysis.n_richardson_zaki_1954(300.0, 0.02) == pytest.approx(4.45 * 300**-0.1, rel=1e-14)
    assert analysis.n_richardson_zaki_1954(543.0, 0.02) == 2.39
    # docs/model.md §9: the 200-500 branch at Re_t = 543 would give 2.37
    assert 4.45 * 543**-0.1 == pytest.approx(2.37, abs=0.005)
    assert analysis.n_richardson_zaki_1954(1e-3, 0.0) == pytest.approx(4.65)
    # Stokes limits: GAD -> 5.1, Rowe -> 4.7, KR -> 4.8; inertial limits 2.7, 0.41/0.175 = 2.343, 2.4
    # (the explicit form with 0.41; the implicit (4.7 - n)/(n - 2.35) = 0.175 Re^0.75 has
    # 0.41125 in its place and gives n 0.007 higher at the paper's Re_t)
    assert analysis.n_garside_al_dibouni_1977(1e-9) == pytest.approx(5.1, abs=1e-6)
    assert analysis.n_garside_al_dibouni_1977(1e12) == pytest.approx(2.7, abs=1e-6)
    assert analysis.n_rowe_1987(1e-9) == pytest.approx(4.7, abs=1e-6)
    assert analysis.n_rowe_1987(1e16) == pytest.approx(0.41 / 0.175, abs=1e-6)
    # hand value: 541^0.75 = 112.175, (4.7 + 0.41 * 112.175)/(1 + 0.175 * 112.175) = 2.4571
    assert analysis.n_rowe_1987(541.0) == pytest.approx(2.4571, abs=1e-4)
    # a Stokes-regime bead settles at the Stokes velocity (all laws tend to 24/Re)
    d, rho_p, rho_f, nu, g = 20e-6, 2540.0, 1000.0, 1e-6, 9.81
    stokes = (rho_p - rho_f) * g * d**2 / (18 * rho_f * nu)
    assert terminal_velocity(d, rho_p, rho_f, nu, g)[0] == pytest.approx(stokes, rel=1e-3)


def test_correlations_follow_the_config():
    from solver.config import load_config

    # half the radius: a contact lasts 4.6 fluid steps, so 2 DEM sub-steps would be refused
    cfg = load_config({"particles": {"radius": 0.5e-3}, "pipe": {"diameter": 0.05},
                       "numerics": {"dem_substeps": 4}})
    corr = richardson_zaki_correlations(cfg)
    assert corr["bed"]["particle_diameter"] == 1e-3
    assert corr["d_over_D"] == pytest.approx(0.02)
    assert corr["u_t"] < 0.2717
    assert corr["n"]["garside_al_dibouni_1977"] > 2.78  # smaller Re_t, larger n


def test_buoyant_sphere_has_no_terminal_velocity():
    with pytest.raises(ValueError):
        terminal_velocity(2e-3, 900.0, 1000.0, 1e-6, 9.81)


# ---------------------------------------------------------------------- rz_comparison
def test_rz_comparison_judges_each_reference():
    rng = np.random.default_rng(2)
    U = richardson_zaki_velocity(PHI, 0.27, 2.2) * np.exp(rng.normal(0, 0.01, PHI.size))
    fit = fit_richardson_zaki(U, PHI)
    result = rz_comparison(fit)
    text = json.dumps(result, allow_nan=False)  # strict JSON
    assert json.loads(text) == result
    refs = {r["key"]: r for r in result["references"]}
    assert set(refs) == {"zenit_1997", "kroll_rabotin_simulation", "richardson_zaki_1954",
                         "garside_al_dibouni_1977", "khan_richardson_1989", "rowe_1987"}
    lo, hi = fit.n - 2 * fit.n_stderr, fit.n + 2 * fit.n_stderr
    for ref in refs.values():
        assert ref["difference"] == pytest.approx(fit.n - ref["n"], abs=1e-12)
        assert ref["within_interval"] == (lo <= ref["n"] <= hi)
        assert ref["citation"]
    assert refs["zenit_1997"]["n"] == 2.4 and refs["kroll_rabotin_simulation"]["n"] == 2.15
    assert refs["garside_al_dibouni_1977"]["within_interval"] is False  # 2.78 vs 2.2 +- ~0.05
    assert result["verdict"]["zenit_2_4_within_interval"] == refs["zenit_1997"]["within_interval"]
    assert result["verdict"]["n_in_target_range"] is True
    assert result["terminal_velocity_comparison"]["u_t_single_sphere"] == pytest.approx(0.2717, abs=5e-5)
    assert result["fit"]["points_used"][0]["superficial_velocity"] == pytest.approx(U[0])
    # Richardson and Zaki's intercept for the paper's pipe: Clift-Gauvin's 0.27050 m/s for the
    # 2 mm glass bead in water (the Re_t = 541 root of C_D Re^2 = 4/3 Ar), times 10^(-2/101.6)
    tv = result["terminal_velocity_comparison"]
    assert tv["u_t_wall_corrected"] == pytest.approx(0.27050 * 10 ** (-2.0 / 101.6), abs=5e-5)
    assert tv["relative_difference_wall_corrected"] == pytest.approx(
        fit.u_t / tv["u_t_wall_corrected"] - 1.0, rel=1e-12)


@pytest.mark.parametrize("law, single", [("superficial", "schiller_naumann"),
                                          ("DF", "schiller_naumann"), ("paper", "schiller_naumann"),
                                          ("mixed", "schiller_naumann"),
                                          ("richardson_zaki", "clift_gauvin"),
                                          ("di_felice", "clift_gauvin"), ("tang", "clift_gauvin")])
def test_each_drag_law_is_compared_with_its_own_single_sphere(law, single):
    from solver.correlations import DRAG_LAWS, single_sphere_drag_law

    assert single_sphere_drag_law(law) == single and single in DRAG_LAWS
    fit = fit_richardson_zaki(richardson_zaki_velocity(PHI, 0.27, 2.4), PHI)
    result = rz_comparison(fit, drag_law=single)
    assert result["correlations"]["drag_law_for_Re_t"] == single
    assert result["terminal_velocity_comparison"]["u_t_single_sphere"] == pytest.approx(
        0.27050 if single == "clift_gauvin" else 0.27174, abs=5e-5)


def test_rz_comparison_with_custom_literature_mapping():
    lit = {"richardson_zaki_references": [{"key": "zenit_1997", "n": 2.4, "citation": "x"}],
           "richardson_zaki_correlations": [{"key": "rowe_1987", "citation": "y"}]}
    fit = fit_richardson_zaki(richardson_zaki_velocity(PHI, 0.27, 2.4), PHI)
    result = rz_comparison(fit, literature=lit)
    assert [r["key"] for r in result["references"]] == ["zenit_1997", "rowe_1987"]
    bad = {"richardson_zaki_references": [], "richardson_zaki_correlations": [{"key": "nope"}]}
    with pytest.raises(ValueError, match="nope"):
        rz_comparison(fit, literature=bad)


def test_literature_file_values_match_the_implementation():
    lit = analysis.load_literature()
    corr = richardson_zaki_correlations()
    for entry in lit["richardson_zaki_correlations"]:
        assert abs(corr["n"][entry["key"]] - entry["expected_paper_case"]) <= 0.005
    for entry in lit["drag_laws"]:
        assert abs(corr["terminal_velocity"][entry["key"]]["u_t"] - entry["expected_paper_case"]) <= 5e-5


# ------------------------------------------------------------------ analysis systematics
def _summary(U, phi, sigma, U_measured=None):
    import xarray as xr

    return xr.Dataset(
        {"bed_mean_solids_fraction": ("superficial_velocity", phi),
         "bed_mean_solids_fraction_std": ("superficial_velocity", sigma),
         "superficial_velocity_measured": ("superficial_velocity", U if U_measured is None else U_measured)},
        coords={"superficial_velocity": U})


def test_fit_variants_agree_on_data_that_obey_the_law():
    U = richardson_zaki_velocity(PHI, 0.26, 2.5)
    out = analysis.fit_variants(_summary(U, PHI, np.linspace(0.002, 0.02, PHI.size)))
    assert out["n"] == pytest.approx(2.5, abs=1e-9)
    assert set(out["variants"]) == {"the other weighting", "measured superficial velocity",
                                    "without the lowest and highest velocity"}
    assert out["n_systematic_analysis"] < 1e-9


def test_fit_variants_measure_what_each_choice_moves():
    """A dense end point off the law and a measured velocity 1 % high at the dilute end: each
    variant's shift is the difference of two independent fits."""
    U = richardson_zaki_velocity(PHI, 0.26, 2.5)
    phi = PHI.copy()
    phi[-1] += 0.03  # the densest bed, packed beyond the law
    sigma = np.full(PHI.size, 0.005)
    U_measured = U.copy()
    U_measured[0] *= 1.01
    out = analysis.fit_variants(_summary(U, phi, sigma, U_measured), weighted=False)
    base = fit_richardson_zaki(U, phi).n
    ends = fit_richardson_zaki(U[1:-1], phi[1:-1]).n
    measured = fit_richardson_zaki(U_measured, phi).n
    weighted = fit_richardson_zaki(U, phi, sigma=sigma).n
    shifts = {k: v["n_shift"] for k, v in out["variants"].items()}
    assert shifts["without the lowest and highest velocity"] == pytest.approx(ends - base, rel=1e-9)
    assert shifts["measured superficial velocity"] == pytest.approx(measured - base, rel=1e-9)
    assert shifts["the other weighting"] == pytest.approx(weighted - base, abs=1e-12)
    assert out["n_systematic_analysis"] == pytest.approx(max(abs(v) for v in shifts.values()))
    assert abs(ends - base) > 0.05  # the perturbed end point matters


def test_the_schiller_naumann_laws_are_the_solvers():
    # correlations names the solver's Schiller-Naumann forms; forces owns their codes
    from solver import forces
    from solver.correlations import single_sphere_drag_law

    for name, code in forces.DRAG_LAW_CODES.items():
        expected = "schiller_naumann" if code <= forces.DRAG_LAW_MIXED else "clift_gauvin"
        assert single_sphere_drag_law(name) == expected, name
