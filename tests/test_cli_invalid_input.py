"""Bad input to `fluidbed run` exits with status 2 and one line naming the key, the value and
the limit, before any compute and without a traceback (issues 4 and 7)."""

import subprocess
import sys

import pytest
import yaml

CASES = [
    ({"particles": {"radius": -1e-3}}, "particles.radius"),
    ({"particles": {"restitution": 1.3}}, "particles.restitution"),
    ({"particles": {"friction": -0.1}}, "particles.friction"),
    ({"particles": {"count": "many"}}, "particles.count"),
    ({"particles": {"count": 10_000_000}}, "particles.count"),
    ({"fluid": {"density": float("nan")}}, "fluid.density"),
    ({"fluid": {"viscosity": 1e-6}}, "fluid.viscosity"),
    ({"pipe": {"diameter": True}}, "pipe.diameter"),
    ({"numerics": {"particle_radius_cells": 0.6}}, "numerics.particle_radius_cells"),
    ({"numerics": {"lattice": "D3Q27"}}, "numerics.lattice"),
    ({"inlet": {"superficial_velocity": 5.0}}, "inlet.superficial_velocity"),
    ({"run": {"averaging_start": 20.0}}, "run.averaging_start"),
    ({"numerics": {"dem_substeps": 0}}, "numerics.dem_substeps"),
    ({"surprise": {}}, "surprise"),
    # beds that cannot be fluidized (issue 24): beads that do not sink, or no gravity
    ({"particles": {"density": 1000.0}}, "particles.density"),
    ({"particles": {"density": 900.0}, "fluid": {"density": 1000.0}}, "particles.density"),
    ({"gravity": 0.0}, "gravity"),
]


def run_cli(tmp_path, config, *extra):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    return subprocess.run([sys.executable, "-m", "solver", "run", str(path), "--out",
                           str(tmp_path / "out.nc"), *extra], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("config, key", CASES)
def test_invalid_config_exits_2_with_one_line_naming_the_key(tmp_path, config, key):
    result = run_cli(tmp_path, config)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert key in lines[0]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out.nc").exists()


def test_bad_override_is_refused_the_same_way(tmp_path):
    result = run_cli(tmp_path, {}, "--set", "particles.restitution=0")
    assert result.returncode == 2
    assert "particles.restitution" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_check_prints_the_lattice_parameters_of_the_paper_case(tmp_path):
    result = subprocess.run([sys.executable, "-m", "solver", "check", "config/paper.yaml"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    table = dict(line.split(None, 1) for line in result.stdout.strip().splitlines())
    assert int(table["fluid_node_count"]) == 540
    assert float(table["wall_radius"]) == pytest.approx(13.11, abs=0.005)


@pytest.mark.parametrize("config, key, reason", [
    ({"particles": {"density": 1000.0}}, "particles.density", "do not sink"),
    ({"gravity": 0.0}, "gravity", "without gravity"),
])
def test_check_refuses_a_bed_that_cannot_be_fluidized_with_the_reason(tmp_path, config, key,
                                                                      reason):
    path = tmp_path / "bed.yaml"
    path.write_text(yaml.safe_dump(config))
    result = subprocess.run([sys.executable, "-m", "solver", "check", str(path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stdout
    line, = result.stderr.strip().splitlines()
    assert line.startswith(f"fluidbed: error: {key} = ") and reason in line, line
