"""`fluidbed compare`: a campaign against a reference campaign, in combined standard errors.

Campaigns built from synthetic runs that obey U = u_t (1 - phi)^n with known time-averaging
errors: a campaign agrees with itself (every z = 0); a bed solids fraction moved by 5 combined
standard errors, a velocity of the reference not run, and a smoke test each disagree (exit 6,
the point named); a folder without a summary is refused in one line (exit 2).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from solver.analysis import fit_summary, rz_comparison, summarize_runs, synthetic_run
from solver.cli import EXIT_DISAGREES, EXIT_INVALID, main
from solver.io import write_dataset_atomic
from solver.reference import compare_campaigns, deviation

REPO = Path(__file__).resolve().parents[1]
VELOCITIES = [0.06, 0.0945, 0.1525, 0.1814, 0.22]


def write_campaign(folder: Path, shift_at: float | None = None, shift: float = 0.0,
                   velocities=VELOCITIES, purpose: str = "measurement") -> Path:
    runs = [synthetic_run(U, u_t=0.265, n=2.5, seed=i, nz=32, n_plane=8) for i, U in enumerate(velocities)]
    summary = summarize_runs(runs)
    if shift_at is not None:
        i = velocities.index(shift_at)
        se = float(summary["bed_mean_solids_fraction_std"][i])
        summary["bed_mean_solids_fraction"][i] = summary["bed_mean_solids_fraction"][i] + shift * se
    folder.mkdir(parents=True)
    write_dataset_atomic(summary, folder / "summary.nc")
    verdict = rz_comparison(fit_summary(summary))
    verdict["purpose"] = purpose
    (folder / "richardson_zaki.json").write_text(json.dumps(verdict))
    return folder


def test_deviation_is_the_difference_in_combined_standard_errors():
    assert deviation(1.0, 0.0, 0.3, 0.4) == pytest.approx(2.0)
    assert deviation(1.0, 0.0, 0.0, 0.0) is None
    assert deviation(1.0, 0.0, math.nan, 0.1) is None


def test_a_campaign_agrees_with_itself(tmp_path, capsys):
    a = write_campaign(tmp_path / "a")
    result = compare_campaigns(a, a)
    assert result["agrees"], result["failures"]
    assert len(result["solids_fraction"]["points"]) == len(VELOCITIES)
    assert all(p["deviation_in_stderr"] == 0.0 for p in result["solids_fraction"]["points"])
    assert main(["compare", str(a), "--reference", str(a), "--json", str(tmp_path / "c.json")]) == 0
    assert "agrees" in capsys.readouterr().out
    assert json.loads((tmp_path / "c.json").read_text())["agrees"] is True


def test_a_bed_five_errors_away_is_named(tmp_path, capsys):
    reference = write_campaign(tmp_path / "ref")
    moved = write_campaign(tmp_path / "moved", shift_at=0.1525, shift=5.0 * math.sqrt(2.0))
    result = compare_campaigns(moved, reference)
    assert not result["agrees"]
    point = [p for p in result["solids_fraction"]["points"] if p["superficial_velocity_m_s"] == 0.1525][0]
    assert point["deviation_in_stderr"] == pytest.approx(5.0, rel=1e-6)
    assert any("15.25 cm/s: +5.00 standard errors" in f for f in result["failures"])
    assert main(["compare", str(moved), "--reference", str(reference)]) == EXIT_DISAGREES
    assert "DISAGREES" in capsys.readouterr().out
    # within a looser bound it agrees on that point
    assert not any("15.25" in f for f in compare_campaigns(moved, reference, max_deviation=6.0)["failures"])


def test_a_missing_velocity_and_a_smoke_test_disagree(tmp_path):
    reference = write_campaign(tmp_path / "ref")
    fewer = write_campaign(tmp_path / "fewer", velocities=VELOCITIES[:4])
    failures = compare_campaigns(fewer, reference)["failures"]
    assert any("not run: 22.00 cm/s" in f for f in failures)
    smoke = write_campaign(tmp_path / "smoke", purpose="smoke test")
    assert any("smoke test" in f for f in compare_campaigns(smoke, reference)["failures"])


def test_a_folder_without_a_summary_is_refused_in_one_line(tmp_path, capsys):
    reference = write_campaign(tmp_path / "ref")
    (tmp_path / "empty").mkdir()
    assert main(["compare", str(tmp_path / "empty"), "--reference", str(reference)]) == EXIT_INVALID
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "summary.nc" in err[0]
    assert main(["compare", str(reference), "--reference", str(reference), "--max-deviation", "-1"]) \
        == EXIT_INVALID


def test_a_nan_bed_and_an_exponent_outside_its_errors_disagree(tmp_path):
    reference = write_campaign(tmp_path / "ref")
    nan = write_campaign(tmp_path / "nan", shift_at=0.0945, shift=math.nan)
    assert any("9.45 cm/s: no standard error" in f for f in compare_campaigns(nan, reference)["failures"])
    steeper = write_campaign(tmp_path / "steeper")
    verdict = json.loads((steeper / "richardson_zaki.json").read_text())
    verdict["fit"]["n"] += 10 * verdict["fit"]["n_stderr"]
    (steeper / "richardson_zaki.json").write_text(json.dumps(verdict))
    result = compare_campaigns(steeper, reference)
    assert result["fit"]["n"]["deviation_in_stderr"] > 7.0  # 10 errors of one fit, sqrt(2) combined
    assert any(f.startswith("n: +7.") and "standard errors" in f for f in result["failures"])


def test_a_damaged_verdict_is_refused_in_one_line(tmp_path, capsys):
    reference = write_campaign(tmp_path / "ref")
    broken = write_campaign(tmp_path / "broken")
    (broken / "richardson_zaki.json").write_text("{not json")
    assert main(["compare", str(broken), "--reference", str(reference)]) == EXIT_INVALID
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "richardson_zaki.json" in err[0] and "verdict" in err[0]
