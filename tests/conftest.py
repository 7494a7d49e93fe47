"""Shared fixtures: small SI configurations of the coupled bed that run in seconds."""

import pytest


def tiny_bed_config(**run):
    """A 2.5 cm pipe, 6 cm tall, 300 beads, 0.06 s (400 steps): exercises every part of the
    coupled step, the schedule and the result file, not the physics of a developed bed."""
    schedule = {"duration": 0.06, "averaging_start": 0.03, "sample_interval": 0.0075,
                "snapshot_times": [0.03, 0.06], "seed": 7, "threads": 1}
    schedule.update(run)
    return {
        "particles": {"count": 300},
        "pipe": {"diameter": 0.025, "height": 0.06},
        "inlet": {"superficial_velocity": 0.1525, "ramp_time": 0.015},
        "run": schedule,
    }


@pytest.fixture
def tiny_config():
    return tiny_bed_config()
