"""A campaign SIGKILLed at random moments, Snakemake and its jobs together, and resumed after
each kill ends with the summary and verdict of an uninterrupted campaign (issue 24): the small
case of verification/chaos_campaign.py, three kills of a three-velocity smoke campaign."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "verification"))

import chaos_campaign  # noqa: E402


@pytest.mark.slow
def test_three_kills_of_a_small_campaign_change_nothing(tmp_path):
    report_path = tmp_path / "chaos.json"
    status = chaos_campaign.main(["--kills", "3", "--seed", "4", "--velocities", "6", "15.25",
                                  "22", "--workdir", str(tmp_path / "w"),
                                  "--json", str(report_path)])
    report = json.loads(report_path.read_text())
    assert status == 0, report["differences"]
    assert report["results_equal"]
    assert report["kills"] >= 2, report  # the campaign may end before the last kill is due
