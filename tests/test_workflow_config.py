"""The workflow's configuration: lint-clean, and a bad config stops it before any job, naming the key.

Every case runs Snakemake in a fresh copy of the workflow (tests/test_workflow_synthetic.py's
`copy_workflow`), so no .snakemake/ state or results/ of the checkout is touched or read.
"""

from __future__ import annotations

import pytest
import yaml

from test_workflow_synthetic import copy_workflow, snakemake


@pytest.fixture
def workdir(tmp_path):
    return copy_workflow(tmp_path / "campaign")


def test_workflow_is_lint_clean(workdir):
    result = snakemake(workdir, "--lint", check=False)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    assert "Congratulations, your workflow is in a good condition!" in output, output


@pytest.mark.parametrize("campaign", ["config/config.yaml", "config/smoke.yaml"])
def test_shipped_campaigns_pass_the_schema_and_the_solver_checks(workdir, campaign):
    result = snakemake(workdir, "-n", "--configfile", campaign)
    assert "simulate" in result.stdout


def test_paper_campaign_sweeps_the_paper_velocities(workdir):
    campaign = yaml.safe_load((workdir / "config/config.yaml").read_text())
    velocities = campaign["velocities"]
    assert {9.45, 15.25, 18.14} <= set(velocities)
    assert len(velocities) >= 7 and min(velocities) <= 6.5 and max(velocities) >= 21.5
    dry_run = snakemake(workdir, "-n").stdout
    for value in velocities:
        assert f"output: results/runs/U{value:.2f}.nc" in dry_run


BAD_CAMPAIGNS = {
    # schema (workflow/schemas/config.schema.yaml)
    "threads: 0": "threads",
    "velocities: [9.45, fast, 18.14]": "velocities",
    "velocities: [9.45]": "velocities",
    "fit: {weighted: maybe}": "weighted",
    "set: {'particles count': 3}": "set",
    "veloctiy_sweep: [1, 2, 3]": "veloctiy_sweep",
    # campaign checks (workflow/rules/common.smk)
    "velocities: [9.45, 9.451, 18.14]": "velocities[1]",
    "set: {inlet.superficial_velocity: 0.1}": "inlet.superficial_velocity",
    "fit: {exclude_velocities: [7.77]}": "fit.exclude_velocities[0]",
    # the solver's own validation of each run (solver.config.load_config)
    "set: {particles.count: 100000000}": "particles.count",
    "set: {particles.radius: -1.0}": "particles.radius",
    "set: {run.averaging_start: 50.0}": "run.averaging_start",
    "set: {fluid.colour: blue}": "fluid.colour",
}


@pytest.mark.parametrize("line", list(BAD_CAMPAIGNS))
def test_bad_config_stops_before_any_job_naming_the_key(workdir, line):
    (workdir / "bad.yaml").write_text(line + "\n")
    result = snakemake(workdir, "-j2", "--configfile", "bad.yaml", check=False)
    output = result.stdout + result.stderr
    assert result.returncode != 0, output
    assert BAD_CAMPAIGNS[line] in output, output
    assert not (workdir / "results").exists(), "a job ran"
    assert "Error validating config file" in output or "is invalid" in output \
        or "config:" in output, output
