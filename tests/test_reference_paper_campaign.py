"""The shipped reference (reference/paper/) is the paper campaign's, and says what it holds.

* its summary covers the velocities of config/config.yaml, with the paper's bead count, and is
  a measurement (not the smoke test);
* its richardson_zaki.json is the fit of its summary: refitting the shipped summary with the
  campaign's fit settings gives the same n and u_t (to round-off);
* ``fluidbed compare`` reports it as agreeing with itself (exit 0, every z = 0), the check a
  rerun elsewhere is held to;
* the figures the README shows are there, and the bed solids fractions, n and u_t printed in
  reference/paper/README.md and in the README are the shipped files', rounded as printed.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from solver.analysis import SOLIDS_FRACTION_DEFINITIONS, fit_summary, fit_variants
from solver.cli import main
from solver.io import open_result
from solver.reference import compare_campaigns

REPO = Path(__file__).resolve().parents[1]
FOLDER = REPO / "reference" / "paper"
FIGURES = ("fluidization.png", "axial_profiles.png", "radial_profiles.png", "snapshots.png")


@pytest.fixture(scope="module")
def campaign():
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@pytest.fixture(scope="module")
def verdict():
    return json.loads((FOLDER / "richardson_zaki.json").read_text())


@pytest.fixture(scope="module")
def fitted(campaign):
    """The shipped summary less the velocities the campaign's fit excludes (as the fit rule)."""
    excluded = [round(float(u), 2) for u in campaign["fit"]["exclude_velocities"]]
    with open_result(FOLDER / "summary.nc") as summary:
        keep = [round(100 * float(u), 2) not in excluded for u in summary["superficial_velocity"].values]
        return summary.load().isel(superficial_velocity=keep)


def test_the_reference_is_the_paper_campaign(campaign, verdict):
    with open_result(FOLDER / "summary.nc") as summary:
        velocities_cm_s = sorted(round(100 * float(u), 2) for u in summary["superficial_velocity"].values)
        configs = [json.loads(str(c)) for c in summary["run_config_json"].values]
    assert velocities_cm_s == sorted(round(float(u), 2) for u in campaign["velocities"])
    paper = yaml.safe_load((REPO / campaign["base_config"]).read_text())
    law = paper["numerics"]["drag_law"]
    for config in configs:
        assert config["particles"]["count"] == paper["particles"]["count"]
        assert config["run"]["duration"] == pytest.approx(campaign["set"]["run.duration"])
        # a rerun of the main job is compared with a campaign of the same law (drag_form is
        # the key's older name)
        numerics = config["numerics"]
        assert numerics.get("drag_law", numerics.get("drag_form")) == law
    assert verdict.get("purpose", "measurement") != "smoke test"


def test_the_shipped_fit_is_the_fit_of_the_shipped_summary(campaign, verdict, fitted):
    fit = fit_summary(fitted, weighted=campaign["fit"]["weighted"])
    assert fit.n == pytest.approx(verdict["fit"]["n"], rel=1e-9)
    assert fit.u_t == pytest.approx(verdict["fit"]["u_t"], rel=1e-9)
    assert fit.n_stderr == pytest.approx(verdict["fit"]["n_stderr"], rel=1e-9)


def test_the_reference_agrees_with_itself():
    result = compare_campaigns(FOLDER, FOLDER)
    assert result["agrees"], result["failures"]
    assert all(p["deviation_in_stderr"] == 0.0 for p in result["solids_fraction"]["points"])
    assert main(["compare", str(FOLDER), "--reference", str(FOLDER)]) == 0


def test_the_readmes_print_the_shipped_figures(verdict):
    with open_result(FOLDER / "summary.nc") as summary:
        order = summary["superficial_velocity"].values.argsort()
        phi = [f"{v:.4f}" for v in summary["bed_mean_solids_fraction"].values[order]]
    n = verdict["fit"]["n"]
    n_err = verdict["fit"]["n_stderr"]
    u_t = verdict["fit"]["u_t"]
    for readme in (FOLDER / "README.md", REPO / "README.md"):
        text = readme.read_text()
        printed = re.search(r"n = (\d\.\d{3}) \+- (\d\.\d{3})", text)
        assert printed, f"{readme}: no 'n = X.XXX +- Y.YYY'"
        assert printed.groups() == (f"{n:.3f}", f"{n_err:.3f}"), readme
        assert f"u_t = {u_t:.3f}" in text, readme
        row = re.search(r"^\| phi_bed \|(.*)\|\s*$", text, flags=re.M)
        assert row, f"{readme}: no '| phi_bed | ... |' row"
        assert [c.strip() for c in row.group(1).split("|")] == phi, readme
        assert "reference/paper/fluidization.png" in text or readme.parent == FOLDER
    for figure in FIGURES:
        path = FOLDER / figure
        assert path.is_file() and path.stat().st_size > 10_000, figure


def test_the_reference_readme_prints_the_analysis_systematic(campaign, verdict, fitted):
    systematics = fit_variants(fitted, weighted=campaign["fit"]["weighted"])
    shipped = verdict["systematics"]
    assert shipped["n_systematic_analysis"] == pytest.approx(systematics["n_systematic_analysis"], rel=1e-9)
    assert shipped["u_t_systematic_analysis"] == pytest.approx(systematics["u_t_systematic_analysis"], rel=1e-9)
    # the four other definitions of the bed's solids fraction are among the variants
    assert {f"solids fraction: {name}" for name in SOLIDS_FRACTION_DEFINITIONS} <= set(systematics["variants"])
    text = (FOLDER / "README.md").read_text()
    assert f"+- {systematics['n_systematic_analysis']:.3f} (analysis)" in text
    assert f"+- {systematics['u_t_systematic_analysis']:.3f} m/s (analysis)" in text
    for name, variant in systematics["variants"].items():
        assert f"| {name} | {variant['n']:.3f} |" in text, name


def test_the_shipped_correlations_are_the_codes(verdict):
    """A correction to a correlation (Rowe's coefficients were one) must reach the shipped record:
    its n and terminal velocities are recomputed here from its own bead, fluid and pipe."""
    from solver.correlations import BedProperties, richardson_zaki_correlations

    shipped = verdict["correlations"]
    bed = shipped["bed"]
    now = richardson_zaki_correlations(BedProperties(
        d=bed["particle_diameter"], rho_p=bed["particle_density"], rho_f=bed["fluid_density"],
        nu=bed["kinematic_viscosity"], g=bed["gravity"], D=bed["pipe_diameter"],
        count=bed["particle_count"]), drag_law=shipped["drag_law_for_Re_t"])
    for key, n in now["n"].items():
        assert shipped["n"][key] == pytest.approx(n, rel=1e-12), key
    for reference in verdict["references"]:
        if reference["kind"] == "correlation":
            assert reference["n"] == pytest.approx(now["n"][reference["key"]], rel=1e-12)
            assert reference["difference"] == pytest.approx(verdict["fit"]["n"] - reference["n"], rel=1e-9)
