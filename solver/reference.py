"""A campaign against a reference campaign (``fluidbed compare``): a rerun as a regression test.

Two campaigns of the same config agree when every bed solids fraction and the fitted n and
u_t differ by no more than their combined time-averaging standard errors allow. For each
velocity present in both summaries this gives

    z = (phi - phi_ref) / sqrt(se^2 + se_ref^2),

with se the block standard error of the run's time average (``bed_mean_solids_fraction_std``),
and the same for n and u_t with the fits' standard errors. The chaotic bed makes reruns on
another machine, another thread count or another compiler differ in their last bits and
then in their trajectories, so agreement is statistical: |z| <= 3 everywhere (the default
``max_deviation``) is what a correct rerun gives with 0.3 % odds per point.

``fluidbed compare RESULTS --reference FOLDER`` runs this comparison; FOLDER is another
campaign's results/ (e.g. the same campaign on another machine or commit).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import SUMMARY_DIMENSION
from .errors import ConfigError, DamagedFileError
from .io import open_result

#: files a campaign's results folder and a reference folder hold
SUMMARY_FILE = "summary.nc"
VERDICT_FILE = "richardson_zaki.json"
#: the largest |z| a rerun that agrees may show (3 standard errors)
DEFAULT_MAX_DEVIATION = 3.0
#: velocities closer than this [m/s] are the same point of the sweep
VELOCITY_MATCH = 5e-5


def deviation(value: float, reference: float, stderr: float, reference_stderr: float) -> float | None:
    """(value - reference) in combined standard errors; None without two finite values and a
    positive finite error (which `compare` reports as a failure, never as agreement)."""
    combined = math.hypot(stderr, reference_stderr)
    if not (math.isfinite(value) and math.isfinite(reference) and math.isfinite(combined)
            and combined > 0.0):
        return None
    return (value - reference) / combined


def compare_solids_fractions(summary: Any, reference: Any) -> dict[str, Any]:
    """Per velocity of both summaries: phi, phi_ref, their errors and z; and the velocities
    that only one of them holds."""
    def table(ds):
        U = np.asarray(ds[SUMMARY_DIMENSION].values, dtype=float)
        phi = np.asarray(ds["bed_mean_solids_fraction"].values, dtype=float)
        se = (np.asarray(ds["bed_mean_solids_fraction_std"].values, dtype=float)
              if "bed_mean_solids_fraction_std" in ds else np.full(U.size, np.nan))
        return U, phi, se

    U, phi, se = table(summary)
    U_ref, phi_ref, se_ref = table(reference)
    points, matched_ref = [], set()
    for i, velocity in enumerate(U):
        close = np.flatnonzero(np.abs(U_ref - velocity) <= VELOCITY_MATCH)
        if close.size == 0:
            continue
        j = int(close[0])
        matched_ref.add(j)
        points.append({
            "superficial_velocity_m_s": float(velocity),
            "solids_fraction": float(phi[i]),
            "solids_fraction_stderr": float(se[i]),
            "reference_solids_fraction": float(phi_ref[j]),
            "reference_solids_fraction_stderr": float(se_ref[j]),
            "difference": float(phi[i] - phi_ref[j]),
            "deviation_in_stderr": deviation(phi[i], phi_ref[j], se[i], se_ref[j]),
        })
    matched = {p["superficial_velocity_m_s"] for p in points}
    return {
        "points": points,
        "only_in_campaign_m_s": [float(v) for v in U if float(v) not in matched],
        "only_in_reference_m_s": [float(U_ref[j]) for j in range(U_ref.size) if j not in matched_ref],
    }


def compare_fits(verdict: dict[str, Any], reference: dict[str, Any]) -> dict[str, Any]:
    """n and u_t of two richardson_zaki.json verdicts, and their deviations."""
    out = {}
    for key in ("n", "u_t"):
        value, ref = verdict["fit"][key], reference["fit"][key]
        se, se_ref = verdict["fit"].get(f"{key}_stderr"), reference["fit"].get(f"{key}_stderr")
        numbers = [x if isinstance(x, (int, float)) else math.nan for x in (value, ref, se, se_ref)]
        out[key] = {
            "campaign": value, "campaign_stderr": se, "reference": ref, "reference_stderr": se_ref,
            "deviation_in_stderr": deviation(*numbers),
        }
    return out


def read_verdict(path: Path) -> dict[str, Any]:
    """A richardson_zaki.json with its fit's n and u_t; anything else is refused in one line."""
    try:
        verdict = json.loads(path.read_text(encoding="utf-8"))
        for key in ("n", "u_t"):
            verdict["fit"][key]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DamagedFileError(f"{path}: not a Richardson-Zaki verdict ({type(exc).__name__}: "
                               f"{exc}); rerun its fit rule") from None
    return verdict


def compare_campaigns(results: str | os.PathLike, reference: str | os.PathLike,
                      max_deviation: float = DEFAULT_MAX_DEVIATION) -> dict[str, Any]:
    """Compare the campaign in folder ``results`` with the one in ``reference`` (each holding
    summary.nc and richardson_zaki.json). ``agrees`` is True when every shared velocity's phi
    and the fitted n and u_t lie within ``max_deviation`` combined standard errors, and every
    reference velocity was run. Files are read through their checksums."""
    if not (isinstance(max_deviation, (int, float)) and math.isfinite(max_deviation) and max_deviation > 0):
        raise ConfigError(f"--max-deviation = {max_deviation!r}: must be a finite number > 0")
    results, reference = Path(results), Path(reference)
    for folder, name in ((results, "campaign"), (reference, "reference")):
        for file in (SUMMARY_FILE, VERDICT_FILE):
            if not (folder / file).is_file():
                raise ConfigError(f"{name} folder {folder}: has no {file}; need the summary and "
                                  "the fit of a finished campaign (snakemake's results/)")
    with open_result(results / SUMMARY_FILE) as summary, open_result(reference / SUMMARY_FILE) as ref:
        for path, ds in ((results / SUMMARY_FILE, summary), (reference / SUMMARY_FILE, ref)):
            for name in (SUMMARY_DIMENSION, "bed_mean_solids_fraction"):
                if name not in ds:
                    raise DamagedFileError(f"{path}: has no {name}; not a campaign summary "
                                           "(rerun its summarize rule)")
        phi = compare_solids_fractions(summary, ref)
    verdict = read_verdict(results / VERDICT_FILE)
    reference_verdict = read_verdict(reference / VERDICT_FILE)
    fits = compare_fits(verdict, reference_verdict)
    deviations = [p["deviation_in_stderr"] for p in phi["points"]] + \
                 [fits[k]["deviation_in_stderr"] for k in fits]
    failures = []
    for p in phi["points"]:
        z = p["deviation_in_stderr"]
        if z is None or abs(z) > max_deviation:
            failures.append(f"phi at {100 * p['superficial_velocity_m_s']:.2f} cm/s: "
                            + ("no standard error" if z is None else f"{z:+.2f} standard errors"))
    for key, item in fits.items():
        z = item["deviation_in_stderr"]
        if z is None or abs(z) > max_deviation:
            failures.append(f"{key}: " + ("no standard error" if z is None else f"{z:+.2f} standard errors"))
    if phi["only_in_reference_m_s"]:
        failures.append("velocities of the reference not run: "
                        + ", ".join(f"{100 * v:.2f} cm/s" for v in phi["only_in_reference_m_s"]))
    if verdict.get("purpose") == "smoke test":
        failures.append("the campaign is a smoke test (purpose: smoke test), not a measurement")
    finite = [abs(z) for z in deviations if z is not None]
    return {
        "campaign": str(results), "reference": str(reference),
        "reference_commit": reference_verdict.get("provenance", {}).get("git_commit"),
        "max_deviation": float(max_deviation),
        "largest_deviation_in_stderr": max(finite) if finite else None,
        "solids_fraction": phi, "fit": fits,
        "failures": failures, "agrees": not failures,
    }


def _number(value: Any, spec: str) -> str:
    return format(value, spec) if isinstance(value, (int, float)) else "n/a"


def format_comparison(result: dict[str, Any]) -> str:
    """The comparison as a plain-text table, one velocity a row, then n, u_t and the verdict."""
    lines = [f"campaign {result['campaign']} against reference {result['reference']}",
             f"{'U (cm/s)':>9} {'phi':>8} {'+-':>7} {'phi_ref':>8} {'+-':>7} {'diff':>8} {'z':>6}"]
    for p in result["solids_fraction"]["points"]:
        z = p["deviation_in_stderr"]
        lines.append(f"{100 * p['superficial_velocity_m_s']:9.2f} {p['solids_fraction']:8.4f} "
                     f"{p['solids_fraction_stderr']:7.4f} {p['reference_solids_fraction']:8.4f} "
                     f"{p['reference_solids_fraction_stderr']:7.4f} {p['difference']:+8.4f} "
                     + (f"{z:+6.2f}" if z is not None else "   n/a"))
    for key, item in result["fit"].items():
        z = item["deviation_in_stderr"]
        lines.append(f"{key:>9}: {_number(item['campaign'], '.4g')} +- "
                     f"{_number(item['campaign_stderr'], '.2g')} against {_number(item['reference'], '.4g')}"
                     f" +- {_number(item['reference_stderr'], '.2g')}, z = {_number(z, '+.2f')}")
    if result["agrees"]:
        lines.append(f"agrees: every |z| <= {result['max_deviation']:g}")
    else:
        lines.append("DISAGREES: " + "; ".join(result["failures"]))
    return "\n".join(lines)
