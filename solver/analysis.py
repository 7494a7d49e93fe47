"""Analysis of a velocity sweep: Richardson-Zaki fit, literature correlations, run summaries.

* :func:`fit_richardson_zaki`: least squares of ln U against ln(1 - phi) for the
  Richardson-Zaki law U = u_t (1 - phi)^n (paper eq. 10), optionally weighted by each
  point's time-averaging uncertainty of phi.
* The correlations of docs/model.md §9 (``solver.correlations``, re-exported here) evaluated
  for the configured bead, fluid and pipe; values and citations live in
  ``config/literature.yaml``.
* :func:`rz_comparison`: the content of ``results/richardson_zaki.json``.
* :func:`summarize_runs`: per-run result Datasets concatenated along ``superficial_velocity``
  (``results/summary.nc``).

Everything is SI. Nothing here imports numba.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr
import yaml

from . import __version__
from .correlations import (
    richardson_zaki_solids_fraction,
    richardson_zaki_velocity,
    BedProperties,
    DRAG_LAWS,
    archimedes_number,
    drag_coefficient,
    n_garside_al_dibouni_1977,
    n_khan_richardson_1989,
    n_richardson_zaki_1954,
    n_rowe_1987,
    richardson_zaki_correlations,
    richardson_zaki_wall_factor,
    terminal_velocity,
)

__all__ = [
    "RichardsonZakiFit",
    "fit_richardson_zaki",
    "fit_summary",
    "richardson_zaki_velocity",
    "richardson_zaki_solids_fraction",
    "BedProperties",
    "archimedes_number",
    "DRAG_LAWS",
    "drag_coefficient",
    "terminal_velocity",
    "n_richardson_zaki_1954",
    "n_garside_al_dibouni_1977",
    "n_khan_richardson_1989",
    "n_rowe_1987",
    "richardson_zaki_correlations",
    "load_literature",
    "DEFAULT_LITERATURE_PATH",
    "rz_comparison",
    "summarize_runs",
    "synthetic_run",
    "SUMMARY_DIMENSION",
]

#: ``config/literature.yaml`` of the source tree (the package is installed editable).
DEFAULT_LITERATURE_PATH = Path(__file__).resolve().parents[1] / "config" / "literature.yaml"
#: The dimension runs are concatenated along in the summary.
SUMMARY_DIMENSION = "superficial_velocity"

# What a campaign with `purpose: smoke test` writes beside its fit (richardson_zaki.json, and
# the fluidization figure's banner): its beds are too small and too short to be steady.
SMOKE_TEST_WARNING = ("smoke test of the pipeline, not a measurement: the beds are a few layers "
                      "deep and not yet steady, so the fitted n and u_t mean nothing")


# ======================================================================================
# Richardson-Zaki fit
@dataclass(frozen=True)
class RichardsonZakiFit:
    """Result of :func:`fit_richardson_zaki` (SI: velocities in m/s).

    ``covariance`` is the 2 x 2 covariance of (n, ln u_t); ``u_t_stderr`` follows by the
    delta method, u_t * se(ln u_t). Standard errors are NaN with fewer than 3 points.
    ``superficial_velocity``, ``solids_fraction``, ``sigma`` are the points used;
    ``excluded`` lists (index, reason) of input points left out.
    """

    n: float
    n_stderr: float
    u_t: float
    u_t_stderr: float
    ln_u_t: float
    ln_u_t_stderr: float
    covariance: tuple[tuple[float, float], tuple[float, float]]
    r_squared: float
    chi_squared: float
    degrees_of_freedom: int
    weighted: bool
    absolute_sigma: bool
    superficial_velocity: tuple[float, ...]
    solids_fraction: tuple[float, ...]
    sigma: tuple[float, ...] | None
    indices: tuple[int, ...]
    excluded: tuple[tuple[int, str], ...] = field(default=())

    def velocity(self, phi: Any) -> Any:
        """Fitted law U = u_t (1 - phi)^n."""
        return richardson_zaki_velocity(phi, self.u_t, self.n)

    def interval(self, k: float = 2.0) -> tuple[float, float]:
        """n -/+ k standard errors."""
        return (self.n - k * self.n_stderr, self.n + k * self.n_stderr)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (NaN becomes None)."""
        points = [
            {
                "index": int(i),
                "superficial_velocity": u,
                "solids_fraction": p,
                "solids_fraction_sigma": None if self.sigma is None else s,
            }
            for i, u, p, s in zip(
                self.indices,
                self.superficial_velocity,
                self.solids_fraction,
                self.sigma if self.sigma is not None else [None] * len(self.indices),
            )
        ]
        return _json_clean(
            {
                "law": "U = u_t (1 - phi)^n",
                "method": (
                    "least squares of ln U on ln(1 - phi)"
                    + (
                        ", weights ((1 - phi)/sigma_phi)^2"
                        + (" (absolute sigma)" if self.absolute_sigma else " (scaled by reduced chi^2)")
                        if self.weighted
                        else ", unweighted"
                    )
                ),
                "n": self.n,
                "n_stderr": self.n_stderr,
                "u_t": self.u_t,
                "u_t_stderr": self.u_t_stderr,
                "u_t_units": "m/s",
                "ln_u_t": self.ln_u_t,
                "ln_u_t_stderr": self.ln_u_t_stderr,
                "covariance_n_ln_u_t": [list(row) for row in self.covariance],
                "r_squared": self.r_squared,
                "chi_squared": self.chi_squared,
                "degrees_of_freedom": self.degrees_of_freedom,
                "weighted": self.weighted,
                "points_used": points,
                "points_excluded": [{"index": int(i), "reason": r} for i, r in self.excluded],
            }
        )


def fit_richardson_zaki(
    U: Sequence[float],
    phi: Sequence[float],
    sigma: Sequence[float] | None = None,
    *,
    absolute_sigma: bool = False,
) -> RichardsonZakiFit:
    """Fit U = u_t (1 - phi)^n by linear least squares of ln U against ln(1 - phi).

    ``U``: superficial velocities [m/s]; ``phi``: bed-mean solids fractions; ``sigma``
    (optional): standard uncertainty of each phi (time-averaging error). The uncertainty of
    x = ln(1 - phi) is sigma/(1 - phi), which the model carries into ln U as
    n sigma/(1 - phi) (effective variance), so the weights are ((1 - phi)/sigma)^2 (the
    constant 1/n^2 does not change the estimate). By default the covariance is scaled by
    the reduced chi^2 (as for an unweighted fit); ``absolute_sigma=True`` uses sigma as an
    absolute uncertainty, with the fitted n in the effective variance.

    Points with non-finite values, U <= 0, phi outside [0, 1) or a non-positive sigma are
    excluded and reported. Raises ValueError with fewer than 2 usable points or fewer than
    2 distinct phi.
    """
    U_arr = np.atleast_1d(np.asarray(U, dtype=float))
    phi_arr = np.atleast_1d(np.asarray(phi, dtype=float))
    if U_arr.shape != phi_arr.shape or U_arr.ndim != 1:
        raise ValueError(f"U and phi must be 1-D of equal length (got {U_arr.shape}, {phi_arr.shape})")
    sigma_arr = None
    if sigma is not None:
        sigma_arr = np.atleast_1d(np.asarray(sigma, dtype=float))
        if sigma_arr.shape != U_arr.shape:
            raise ValueError(f"sigma must match U (got {sigma_arr.shape}, {U_arr.shape})")
    excluded: list[tuple[int, str]] = []
    keep = np.ones(U_arr.size, dtype=bool)
    for i in range(U_arr.size):
        reason = None
        if not (np.isfinite(U_arr[i]) and np.isfinite(phi_arr[i])):
            reason = "non-finite U or phi"
        elif U_arr[i] <= 0:
            reason = "U <= 0"
        elif not 0.0 <= phi_arr[i] < 1.0:
            reason = "phi outside [0, 1)"
        elif sigma_arr is not None and not (np.isfinite(sigma_arr[i]) and sigma_arr[i] > 0):
            reason = "sigma not finite and positive"
        if reason:
            keep[i] = False
            excluded.append((i, reason))
    m = int(keep.sum())
    if m < 2 or np.unique(phi_arr[keep]).size < 2:
        raise ValueError(f"need at least 2 usable points with distinct phi (got {m})")
    u, p = U_arr[keep], phi_arr[keep]
    x, y = np.log1p(-p), np.log(u)
    if sigma_arr is None:
        w = np.ones(m)
    else:
        w = ((1.0 - p) / sigma_arr[keep]) ** 2
    X = np.column_stack([x, np.ones(m)])
    normal = X.T @ (w[:, None] * X)
    beta = np.linalg.solve(normal, X.T @ (w * y))
    n, ln_ut = float(beta[0]), float(beta[1])
    resid = y - X @ beta
    dof = m - 2
    wrss = float(np.sum(w * resid**2))
    y_bar = np.sum(w * y) / np.sum(w)
    ss_tot = float(np.sum(w * (y - y_bar) ** 2))
    r_squared = 1.0 - wrss / ss_tot if ss_tot > 0 else float("nan")
    inv = np.linalg.inv(normal)
    chi2 = float("nan")
    if sigma_arr is not None and absolute_sigma:
        # effective variance of ln U: (n sigma / (1 - phi))^2 = w^-1 n^2
        scale = 1.0 / n**2 if n != 0 else float("nan")
        cov = inv / scale if np.isfinite(scale) else np.full((2, 2), np.nan)
        chi2 = wrss * scale
    elif dof > 0:
        cov = inv * (wrss / dof)
        if sigma_arr is not None:
            chi2 = wrss / n**2 if n != 0 else float("nan")
    else:
        cov = np.full((2, 2), np.nan)
    n_se = float(math.sqrt(cov[0, 0])) if np.isfinite(cov[0, 0]) else float("nan")
    ln_se = float(math.sqrt(cov[1, 1])) if np.isfinite(cov[1, 1]) else float("nan")
    u_t = math.exp(ln_ut)
    return RichardsonZakiFit(
        n=n,
        n_stderr=n_se,
        u_t=u_t,
        u_t_stderr=u_t * ln_se,
        ln_u_t=ln_ut,
        ln_u_t_stderr=ln_se,
        covariance=((float(cov[0, 0]), float(cov[0, 1])), (float(cov[1, 0]), float(cov[1, 1]))),
        r_squared=float(r_squared),
        chi_squared=chi2,
        degrees_of_freedom=dof,
        weighted=sigma_arr is not None,
        absolute_sigma=bool(absolute_sigma and sigma_arr is not None),
        superficial_velocity=tuple(float(v) for v in u),
        solids_fraction=tuple(float(v) for v in p),
        sigma=None if sigma_arr is None else tuple(float(v) for v in sigma_arr[keep]),
        indices=tuple(int(i) for i in np.flatnonzero(keep)),
        excluded=tuple(excluded),
    )


def fit_summary(
    summary: xr.Dataset,
    *,
    weighted: bool = True,
    velocity: str = "imposed",
    absolute_sigma: bool = False,
) -> RichardsonZakiFit:
    """Fit the Richardson-Zaki law to a :func:`summarize_runs` Dataset.

    ``velocity="imposed"`` uses the ``superficial_velocity`` coordinate (the paper's U);
    ``"measured"`` uses ``superficial_velocity_measured``. ``weighted`` uses
    ``bed_mean_solids_fraction_std`` when present.
    """
    if velocity == "imposed":
        U = summary[SUMMARY_DIMENSION].values
    elif velocity == "measured":
        U = summary["superficial_velocity_measured"].values
    else:
        raise ValueError(f"velocity = {velocity!r}: must be 'imposed' or 'measured'")
    phi = summary["bed_mean_solids_fraction"].values
    sigma = None
    if weighted and "bed_mean_solids_fraction_std" in summary:
        sigma = summary["bed_mean_solids_fraction_std"].values
    return fit_richardson_zaki(U, phi, sigma, absolute_sigma=absolute_sigma)


# ======================================================================================
# Definitions of the bed's solids fraction (docs/model.md §9.2)
#: the definitions :func:`solids_fraction_definitions` computes besides the paper's own
SOLIDS_FRACTION_DEFINITIONS = ("bed height", "mid-bed section", "pressure slope",
                               "fractional top layer")


def _layer_weights(z: np.ndarray, low: float, high: float) -> np.ndarray:
    """The share of each axial layer (centre ``z``, width the layer spacing) inside [low, high]."""
    dz = float(np.median(np.diff(z)))
    return np.clip((np.minimum(z + dz / 2, high) - np.maximum(z - dz / 2, low)) / dz, 0.0, 1.0)


def solids_fraction_definitions(summary: xr.Dataset, bed: BedProperties) -> dict[str, np.ndarray]:
    """The bed solids fraction of every run of a summary under each of
    :data:`SOLIDS_FRACTION_DEFINITIONS`, from its time-averaged profiles and bed height H
    (z = 0 at the inlet screen):

    * ``bed height``: N V_p / (A H), the beads' volume over the section times the height;
    * ``mid-bed section``: the section-averaged phi over the middle half of the bed, H/4 to 3H/4,
      away from the distributor and the diffuse top;
    * ``pressure slope``: phi = -(dp/dz) / ((rho_p - rho_f) g) from a straight-line fit of the
      section-averaged pressure over H/4 to 3H/4 (as Lethe computes it; it includes the wall
      friction gradient, 1-2 % of the bed's weight in the paper pipe);
    * ``fractional top layer``: the paper's section average from the screen to H, with the
      layer that H cuts counted by the share of it below H instead of wholly in or out.

    The paper's own definition (``bed_mean_solids_fraction``) counts every layer whose centre
    lies in [0, H] wholly. A definition the summary cannot give is NaN: the mid-bed section
    without a layer in the middle half, the pressure slope without ``pressure_axial`` or with
    fewer than three layers there."""
    z = np.asarray(summary["z"].values, dtype=float)
    heights = np.asarray(summary["mean_bed_height"].values, dtype=float)
    axial = np.asarray(summary["solids_fraction_axial"].values, dtype=float)
    pressure = (np.asarray(summary["pressure_axial"].values, dtype=float)
                if "pressure_axial" in summary else None)
    out = {name: np.full(heights.size, np.nan) for name in SOLIDS_FRACTION_DEFINITIONS}
    weight_density = (bed.rho_p - bed.rho_f) * bed.g
    for i, height in enumerate(heights):
        out["bed height"][i] = bed.solid_height / height
        middle = (z >= 0.25 * height) & (z <= 0.75 * height)
        if middle.sum() >= 1:
            out["mid-bed section"][i] = float(axial[i, middle].mean())
        if pressure is not None and middle.sum() >= 3:
            slope = np.polyfit(z[middle], pressure[i, middle], 1)[0]
            out["pressure slope"][i] = -float(slope) / weight_density
        w = _layer_weights(z, 0.0, height)
        out["fractional top layer"][i] = float(np.sum(w * axial[i]) / np.sum(w))
    return out


def _with_solids_fraction(summary: xr.Dataset, phi: np.ndarray) -> xr.Dataset:
    """The summary with its bed solids fraction replaced, the standard error scaled with it
    (the time-averaging error is a relative one, docs/model.md §9.2)."""
    replaced = summary.copy()
    old = summary["bed_mean_solids_fraction"].values
    replaced["bed_mean_solids_fraction"] = (SUMMARY_DIMENSION, np.asarray(phi, dtype=float))
    if "bed_mean_solids_fraction_std" in summary:
        replaced["bed_mean_solids_fraction_std"] = (
            SUMMARY_DIMENSION, summary["bed_mean_solids_fraction_std"].values * phi / old)
    return replaced


def _summary_bed(summary: xr.Dataset) -> BedProperties | None:
    """The bead, fluid and pipe of a summary's first run (all runs of a campaign share them)."""
    if "run_config_json" not in summary:
        return None
    from .config import load_config  # the analysis stays importable without the solver's config

    first = np.atleast_1d(summary["run_config_json"].values)[0]
    return BedProperties.from_config(load_config(json.loads(str(first)), warn=False))


def fit_variants(summary: xr.Dataset, *, weighted: bool = True,
                 bed: BedProperties | None = None) -> dict[str, Any]:
    """The analysis part of the systematic error of n and u_t: the same summary fitted as the
    campaign fits it (``weighted``, imposed U, the paper's solids fraction) and with each other
    defensible choice of the analysis.

    Variants: the other weighting; the measured instead of the imposed superficial velocity;
    the lowest and the highest velocity the fit used left out (the packed-bed end and the dilute
    end, where the law holds least); and, where the summary has its profiles and bed height,
    each of :data:`SOLIDS_FRACTION_DEFINITIONS` (``bed`` gives the bead, fluid and pipe they
    need; by default the summary's first run's); and, where the summary has every run's
    ``bed_solids_fraction_window_drift``, the bed solids fraction of the last half of the
    averaging window only (a bed still expanding or settling while it was averaged moves it).
    A weighted variant also leaves out points without a positive error, as the weighted fit
    does. ``n_systematic_analysis`` is the largest |n_variant - n| and
    ``u_t_systematic_analysis`` the largest |u_t_variant - u_t|. They cover the choices of the
    analysis and the drift within the averaging window, not the model's (resolution, closures,
    DEM) nor a drift slower than the run, which need other simulations. Returns a JSON-ready dict (NaN becomes None)."""
    base = fit_summary(summary, weighted=weighted)
    variants = {}
    if "bed_mean_solids_fraction_std" in summary:  # without errors both weightings are one fit
        variants["the other weighting"] = fit_summary(summary, weighted=not weighted)
    if "superficial_velocity_measured" in summary:
        variants["measured superficial velocity"] = fit_summary(summary, weighted=weighted,
                                                                velocity="measured")
    used = np.asarray(base.indices)  # the rows the fit used, by increasing U
    used = used[np.argsort(np.asarray(summary[SUMMARY_DIMENSION].values, dtype=float)[used])]
    if used.size >= 5:
        variants["without the lowest and highest velocity"] = fit_summary(
            summary.isel({SUMMARY_DIMENSION: np.sort(used[1:-1])}), weighted=weighted)
    definitions = {}
    has_profiles = all(k in summary for k in ("solids_fraction_axial", "mean_bed_height"))
    bed = bed if bed is not None else (_summary_bed(summary) if has_profiles else None)
    if has_profiles and bed is not None:
        definitions = solids_fraction_definitions(summary, bed)
        for name, phi in definitions.items():
            if np.all(np.isfinite(phi)):
                variants[f"solids fraction: {name}"] = fit_summary(
                    _with_solids_fraction(summary, phi), weighted=weighted)
    if WINDOW_DRIFT in summary:
        drift = np.asarray(summary[WINDOW_DRIFT].values, dtype=float)
        if np.all(np.isfinite(drift)):
            # the second half's mean is the whole window's times (1 + drift/2)
            phi = np.asarray(summary["bed_mean_solids_fraction"].values, dtype=float)
            variants["the last half of the averaging window"] = fit_summary(
                _with_solids_fraction(summary, phi * (1.0 + 0.5 * drift)), weighted=weighted)
    shifts = {name: fit.n - base.n for name, fit in variants.items()}
    u_t_shifts = {name: fit.u_t - base.u_t for name, fit in variants.items()}
    return _json_clean({
        "n": base.n,
        "n_stderr": base.n_stderr,
        "u_t": base.u_t,
        "u_t_stderr": base.u_t_stderr,
        "weighted": weighted,
        "variants": {name: {"n": fit.n, "n_stderr": fit.n_stderr, "u_t": fit.u_t,
                            "n_shift": shifts[name], "u_t_shift": u_t_shifts[name]}
                     for name, fit in variants.items()},
        "n_systematic_analysis": max((abs(v) for v in shifts.values()), default=float("nan")),
        "u_t_systematic_analysis": max((abs(v) for v in u_t_shifts.values()),
                                       default=float("nan")),
        "solids_fraction_definitions": {
            "superficial_velocity": [float(u) for u in summary[SUMMARY_DIMENSION].values],
            "paper": [float(v) for v in summary["bed_mean_solids_fraction"].values],
            **{name: [float(v) for v in phi] for name, phi in definitions.items()}},
        "covers": "the analysis' choices (weighting, which velocity, end points, the "
                  "definition of the bed's solids fraction) and, where the summary has it, the "
                  "drift within the averaging window; not the model's (resolution, closures, "
                  "DEM) nor a drift slower than the run",
    })


# ======================================================================================
# Literature and the verdict
def load_literature(source: str | os.PathLike | Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The literature data file (default ``config/literature.yaml``) as a dict."""
    if isinstance(source, Mapping):
        data = dict(source)
    else:
        path = Path(source) if source is not None else DEFAULT_LITERATURE_PATH
        with open(path, encoding="utf-8") as handle:
            data = yaml.safe_load(handle)
    for section in ("richardson_zaki_references", "richardson_zaki_correlations"):
        if section not in data:
            raise ValueError(f"literature data: missing section {section!r}")
    return data


def rz_comparison(
    fit: RichardsonZakiFit,
    bed: BedProperties | Any = None,
    literature: str | os.PathLike | Mapping[str, Any] | None = None,
    *,
    drag_law: str = "schiller_naumann",
    k_sigma: float = 2.0,
) -> dict[str, Any]:
    """Build the ``results/richardson_zaki.json`` content: the fit and its comparison.

    For every reference exponent (``richardson_zaki_references`` of the literature file:
    Zenit et al. 2.4, the paper's 2.15) and every correlation evaluated for ``bed``
    (Richardson-Zaki 1954, Garside-Al-Dibouni, Khan-Richardson, Rowe): the difference
    n_fit - n_ref, that difference in standard errors, and whether n_ref lies within the
    fit's ``k_sigma`` (2) standard-error interval. The fitted u_t is compared with the
    single-sphere u_t of ``drag_law`` and with Richardson and Zaki's intercept for the pipe,
    u_t 10^(-d/D) with u_t from Clift-Gauvin (``u_t_wall_corrected``). A fit without a standard error (2 points) gives
    ``within_interval: null``.
    """
    lit = load_literature(literature)
    corr = richardson_zaki_correlations(bed, drag_law=drag_law)
    lo, hi = fit.interval(k_sigma)
    have_se = math.isfinite(fit.n_stderr)

    def compare(n_ref):
        diff = fit.n - n_ref
        return {
            "difference": diff,
            "difference_in_stderr": diff / fit.n_stderr if have_se and fit.n_stderr > 0 else None,
            "within_interval": bool(lo <= n_ref <= hi) if have_se else None,
        }

    references = []
    for ref in lit["richardson_zaki_references"]:
        references.append(
            {"key": ref["key"], "label": ref.get("label", ref["key"]), "kind": ref.get("kind", "reference"),
             "n": float(ref["n"]), "citation": ref.get("citation", ""), **compare(float(ref["n"]))}
        )
    for entry in lit["richardson_zaki_correlations"]:
        key = entry["key"]
        if key not in corr["n"]:
            raise ValueError(f"literature correlation {key!r}: no implementation in solver.analysis")
        n_ref = corr["n"][key]
        references.append(
            {"key": key, "label": entry.get("label", key), "kind": "correlation", "n": n_ref,
             "formula": entry.get("formula", ""), "citation": entry.get("citation", ""),
             **compare(n_ref)}
        )
    zenit = next((r for r in references if r["key"] == "zenit_1997"), None)
    target = lit.get("target_n_range")
    u_t_model = corr["u_t"]
    # Richardson and Zaki's intercept for this pipe, from the standard drag curve
    # (docs/model.md §9)
    u_t_wall_corrected = (corr["terminal_velocity"]["clift_gauvin"]["u_t"]
                          * richardson_zaki_wall_factor(corr["d_over_D"]))
    result = {
        "fit": fit.to_dict(),
        "interval_k_sigma": k_sigma,
        "n_interval": [lo, hi] if have_se else None,
        "references": references,
        "correlations": corr,
        "terminal_velocity_comparison": {
            "drag_law": drag_law,
            "u_t_single_sphere": u_t_model,
            "u_t_fit": fit.u_t,
            "relative_difference": fit.u_t / u_t_model - 1.0,
            "u_t_wall_corrected": u_t_wall_corrected,
            "relative_difference_wall_corrected": fit.u_t / u_t_wall_corrected - 1.0,
            "reference": lit.get("terminal_velocity_reference"),
        },
        "verdict": {
            "n": fit.n,
            "n_stderr": fit.n_stderr,
            "zenit_2_4_within_interval": None if zenit is None else zenit["within_interval"],
            "target_n_range": target,
            "n_in_target_range": None if target is None else bool(target[0] <= fit.n <= target[1]),
        },
        "provenance": {
            "solver_version": __version__,
            "git_commit": _git_commit(),  # `fluidbed compare` reports it as the reference's
            "date_created": _utc_now(),
            "literature_file": str(literature) if isinstance(literature, (str, os.PathLike))
            else ("mapping" if literature is not None else str(DEFAULT_LITERATURE_PATH)),
        },
    }
    return _json_clean(result)


# ======================================================================================
# Summary of a sweep
#: the summary's per-run drift of the bed solids fraction across the averaging window
WINDOW_DRIFT = "bed_solids_fraction_window_drift"


def averaging_window_drift(run: xr.Dataset) -> float:
    """How far a run's bed was from steady while it was averaged: (mean of the second half -
    mean of the first half) / mean of the instantaneous bed solids fraction
    (``bed_solids_fraction(time)``) over the window from the run's ``run.averaging_start``.
    A bed still expanding when averaging starts gives a negative drift. NaN for a run without
    that series, its config, or 4 samples in the window."""
    if "bed_solids_fraction" not in run or "config_json" not in run.attrs:
        return float("nan")
    start = json.loads(str(run.attrs["config_json"])).get("run", {}).get("averaging_start")
    if start is None:
        return float("nan")
    time = np.asarray(run["time"].values, dtype=float)
    phi = np.asarray(run["bed_solids_fraction"].values, dtype=float)[time >= float(start)]
    if phi.size < 4:
        return float("nan")
    half = phi.size // 2
    return float((phi[-half:].mean() - phi[:half].mean()) / phi.mean())


def summarize_runs(
    datasets: Iterable[xr.Dataset | str | os.PathLike],
    *,
    profile_dims: Sequence[str] = ("z", "r"),
    sources: Sequence[str] | None = None,
) -> xr.Dataset:
    """Concatenate per-run result Datasets along a ``superficial_velocity`` dimension.

    Each run (a Dataset or a netCDF path) must hold the scalar ``superficial_velocity``
    [m/s] (imposed); it becomes the coordinate, sorted ascending (duplicates are an error).
    Kept: every data variable whose dimensions are a subset of ``profile_dims`` (scalars
    such as ``bed_mean_solids_fraction``, ``bed_mean_solids_fraction_std``,
    ``bed_pressure_drop``, ``superficial_velocity_measured``, and profiles
    ``solids_fraction_axial(z)``, ``solids_fraction(z, r)``, ...), with their attributes;
    time series and snapshots are left in the run files. Runs on different grids are
    outer-joined (NaN where a run has no value). Per-run provenance becomes string
    variables ``run_source``, ``run_git_commit``, ``run_date_created``,
    ``run_config_json``; global attributes record how the summary was made.
    """
    items = list(datasets)
    if not items:
        raise ValueError("summarize_runs: no runs given")
    if sources is not None and len(sources) != len(items):
        raise ValueError("summarize_runs: sources must match datasets")
    allowed = set(profile_dims)
    pieces, velocities, names = [], [], []
    for index, item in enumerate(items):
        if isinstance(item, xr.Dataset):
            ds, name = item, (sources[index] if sources else f"dataset[{index}]")
        else:
            from .io import open_result  # verified against the checksum stored in it

            ds = open_result(item)
            name = sources[index] if sources else str(item)
        if SUMMARY_DIMENSION not in ds or ds[SUMMARY_DIMENSION].ndim != 0:
            raise ValueError(f"{name}: needs a scalar variable {SUMMARY_DIMENSION!r} (m/s)")
        U = float(ds[SUMMARY_DIMENSION].values)
        keep = [v for v, da in ds.data_vars.items() if v != SUMMARY_DIMENSION and set(da.dims) <= allowed]
        piece = ds[keep].copy()
        piece = piece.drop_vars([c for c in piece.coords if not set(piece[c].dims) <= allowed])
        attrs = ds.attrs
        for var, key in (("run_git_commit", "git_commit"), ("run_date_created", "date_created"),
                         ("run_config_json", "config_json")):
            piece[var] = xr.DataArray(str(attrs.get(key, "")))
        piece["run_source"] = xr.DataArray(name)
        piece[WINDOW_DRIFT] = xr.DataArray(averaging_window_drift(ds), attrs={
            "units": "1", "long_name": "(mean of the second half - mean of the first half) of "
            "the bed solids fraction over the averaging window, over its mean"})
        piece = piece.expand_dims({SUMMARY_DIMENSION: [U]})
        pieces.append(piece)
        velocities.append(U)
        names.append(name)
    duplicates = sorted({u for u in velocities if velocities.count(u) > 1})
    if duplicates:
        raise ValueError(f"summarize_runs: duplicate superficial_velocity {duplicates} m/s")
    summary = xr.concat(pieces, dim=SUMMARY_DIMENSION, join="outer", combine_attrs="drop_conflicts",
                        data_vars="all", coords="different", compat="equals")
    summary = summary.sortby(SUMMARY_DIMENSION)
    u_attrs = {"units": "m/s", "long_name": "imposed superficial velocity"}
    first_u = pieces[0][SUMMARY_DIMENSION]
    summary[SUMMARY_DIMENSION].attrs = {**u_attrs, **{k: v for k, v in first_u.attrs.items() if k in u_attrs}}
    for var, long_name in (("run_source", "result file of the run"), ("run_git_commit", "solver commit of the run"),
                           ("run_date_created", "creation date of the run file (UTC)"),
                           ("run_config_json", "full configuration of the run (JSON)")):
        summary[var].attrs = {"long_name": long_name}
    summary.attrs = {
        "title": "fluidbed: summary of a superficial-velocity sweep",
        "Conventions": "CF-1.10",
        "source_runs": json.dumps(names),
        "run_count": len(pieces),
        "solver_version": __version__,
        "git_commit": _git_commit(),
        "date_created": _utc_now(),
        "created_by": "solver.analysis.summarize_runs",
    }
    return summary


def synthetic_run(
    U: float,
    u_t: float = 0.2717,
    n: float = 2.4,
    *,
    bed: BedProperties | None = None,
    nz: int = 128,
    domain_height: float = 0.4961,
    n_radial: int = 8,
    n_plane: int = 26,
    snapshot_times: Sequence[float] = (5.0, 10.0),
    phi_std: float = 0.004,
    seed: int = 0,
) -> xr.Dataset:
    """A run-file-shaped Dataset whose bed obeys U = u_t (1 - phi)^n exactly (for tests, demos).

    Same variable names, dimensions and SI units as a ``fluidbed run`` result (see
    ``docs/config.md``): scalars ``superficial_velocity``, ``bed_mean_solids_fraction``
    (= 1 - (U/u_t)^(1/n)), ``bed_mean_solids_fraction_std``, ``bed_pressure_drop`` (buoyant
    weight per area, also ``bed_buoyant_weight_per_area``), ``superficial_velocity_measured``
    (= U), ``mean_bed_height`` (solid height / phi); profiles
    ``solids_fraction_axial(z)``, ``pressure_axial(z)`` (the beads' buoyant weight above z),
    ``solids_fraction(z, r)`` (``r`` with a ``bin_edges``
    attribute of equal-area rings; a bed of height
    solid_height/phi, smoothed top, central low-concentration core of -30 %),
    ``fluid_velocity_z(z, r)``; time series ``bed_height(time)``; and
    ``snapshot_solids_fraction(snapshot_time, x, z)`` with random bubbles (``seed``).
    The axial grid is ``nz`` layers over ``domain_height`` [m], the same for every U.
    """
    bed = bed or BedProperties()
    rng = np.random.default_rng(seed)
    phi_bed = float(richardson_zaki_solids_fraction(U, u_t, n))
    height = bed.solid_height / phi_bed
    R = bed.D / 2.0
    z = (np.arange(nz) + 0.5) * (domain_height / nz)
    r_edges = np.sqrt(np.linspace(0.0, 1.0, n_radial + 1)) * R  # equal-area rings
    r = 0.5 * (r_edges[:-1] + r_edges[1:])
    top = 0.5 * (1.0 - np.tanh((z - height) / (0.05 * height)))
    shape_r = 1.0 - 0.3 * np.exp(-((r / (0.45 * R)) ** 2))
    shape_r /= shape_r.mean()  # equal-area rings: the section mean stays phi_bed
    phi_zr = phi_bed * top[:, None] * shape_r[None, :]
    axial = phi_zr.mean(axis=1)
    x = (np.arange(n_plane) - (n_plane - 1) / 2.0) * (bed.D / n_plane)
    snaps = []
    for _ in snapshot_times:
        plane = phi_bed * top[None, :] * (1.0 - 0.3 * np.exp(-((x[:, None] / (0.45 * R)) ** 2)))
        for _bubble in range(4):
            xc, zc = rng.uniform(-0.5 * R, 0.5 * R), rng.uniform(0.2, 0.9) * height
            plane *= 1.0 - 0.6 * np.exp(-((x[:, None] - xc) ** 2 + (z[None, :] - zc) ** 2) / (0.2 * R) ** 2)
        snaps.append(np.clip(plane * (1.0 + rng.normal(0.0, 0.08, plane.shape)), 0.0, 0.62))
    time = np.linspace(5.0, 10.0, 51)
    g_buoyant = (bed.rho_p - bed.rho_f) * bed.g * bed.solid_height
    ds = xr.Dataset(
        {
            "superficial_velocity": ((), U, {"units": "m/s", "long_name": "imposed superficial velocity"}),
            "bed_mean_solids_fraction": ((), phi_bed, {"units": "1", "long_name": "bed-mean solids fraction"}),
            "bed_mean_solids_fraction_std": ((), phi_std, {"units": "1", "long_name": "standard error of the bed-mean solids fraction"}),
            "bed_pressure_drop": ((), g_buoyant, {"units": "Pa", "long_name": "pressure drop across the bed",
                                                  "layers": np.array([1, int(nz * 1.25 * height / domain_height) + 3])}),
            "bed_buoyant_weight_per_area": ((), g_buoyant, {"units": "Pa", "long_name": "buoyant weight of the beads per section area"}),
            "mean_bed_height": ((), height, {"units": "m", "long_name": "time-averaged bed height"}),
            "superficial_velocity_measured": ((), U, {"units": "m/s", "long_name": "measured superficial velocity in the bed"}),
            "solids_fraction_axial": (("z",), axial, {"units": "1", "long_name": "section-averaged solids fraction"}),
            # the dynamic pressure of a bed at rest on its drag: dp/dz = -phi (rho_p - rho_f) g
            "pressure_axial": (("z",), (bed.rho_p - bed.rho_f) * bed.g * (domain_height / nz)
                               * np.cumsum(axial[::-1])[::-1],
                               {"units": "Pa", "long_name": "section-averaged dynamic pressure"}),
            "solids_fraction": (("z", "r"), phi_zr, {"units": "1", "long_name": "time-averaged solids fraction"}),
            # the tomograph's planes at 1/3 and 2/3 of the bed: the local profile, rms a quarter of it
            **{f"tomography_{plane}_{kind}": (("r",), factor * phi_zr[int(np.argmin(np.abs(z - share * height)))],
                                              {"units": "1", "long_name": f"{kind} of phi on the {plane} tomography plane"})
               for plane, share in (("lower", 1 / 3), ("upper", 2 / 3))
               for kind, factor in (("solids_fraction_mean", 1.0), ("solids_fraction_rms", 0.25))},
            "fluid_velocity_z": (("z", "r"), U / (1.0 - phi_zr), {"units": "m/s", "long_name": "axial fluid velocity"}),
            "bed_height": (("time",), height * (1.0 + 0.02 * rng.standard_normal(time.size)), {"units": "m", "long_name": "bed height"}),
            "snapshot_solids_fraction": (("snapshot_time", "x", "z"), np.array(snaps), {"units": "1", "long_name": "solids fraction on the central plane"}),
        },
        coords={
            "z": ("z", z, {"units": "m", "long_name": "height above the inlet screen"}),
            "r": ("r", r, {"units": "m", "long_name": "radial distance from the axis (bin centre)",
                           "bin_edges": r_edges}),
            "x": ("x", x, {"units": "m", "long_name": "position across the central plane"}),
            "time": ("time", time, {"units": "s", "long_name": "simulated time"}),
            "snapshot_time": ("snapshot_time", np.asarray(snapshot_times, dtype=float), {"units": "s", "long_name": "snapshot time"}),
        },
        attrs={"title": "synthetic fluidized-bed run (solver.analysis.synthetic_run)",
               "git_commit": "synthetic", "date_created": _utc_now(),
               "config_json": json.dumps({"inlet": {"superficial_velocity": U}})},
    )
    return ds


# ======================================================================================
def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _git_commit() -> str:
    try:
        from .io import git_commit
    except ImportError:  # pragma: no cover - io is optional for the analysis
        return "unknown"
    return git_commit()


def _json_clean(value: Any) -> Any:
    """Recursively turn numpy scalars to Python and NaN/inf to None (strict JSON)."""
    if isinstance(value, Mapping):
        return {str(k): _json_clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_clean(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value
