"""The watchdog (issues 4, 7): an unstable run stops with a message saying when and where,
exits non-zero well before it would have finished, and leaves no result file."""

import subprocess
import sys

import yaml


def test_underresolved_viscosity_without_les_is_stopped_early(tmp_path):
    # tau_0 - 1/2 = 1e-6 without LES, inlet at 0.5 m/s: not a usable flow, and the watchdog
    # must say so long before the 6667 steps of the run
    config = {
        "particles": {"count": 300},
        "pipe": {"diameter": 0.025, "height": 0.06},
        "fluid": {"kinematic_viscosity": 3.34e-8},
        "numerics": {"collision": "regularized", "smagorinsky_constant": 0.0},
        "inlet": {"superficial_velocity": 0.5, "ramp_time": 0.01},
        "run": {"duration": 1.0, "averaging_start": 0.5, "threads": 1},
    }
    path = tmp_path / "unstable.yaml"
    path.write_text(yaml.safe_dump(config))
    out = tmp_path / "unstable.nc"
    proc = subprocess.run([sys.executable, "-m", "solver", "run", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 3, proc.stderr
    message = proc.stderr.strip().splitlines()[-1]
    assert message.startswith("fluidbed: unstable:")
    assert "at step" in message and "node (" in message and "cm above the inlet screen" in message
    step = int(message.split("at step ")[1].split()[0])
    assert step < 6667 // 10
    assert not out.exists()
    assert "Traceback" not in proc.stderr
