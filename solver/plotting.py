"""Publication figures of a velocity sweep (the paper's Figures 1 and 2, and bed profiles).

Every function builds a :class:`matplotlib.figure.Figure` without pyplot (no global state,
no GUI backend; rendering is Agg for PNG and the PDF backend for PDF), returns it, and if
``path`` is given writes both ``path.png`` and ``path.pdf`` (the suffix of ``path`` is
replaced). Inputs are the Datasets of :func:`solver.analysis.summarize_runs` and of
``fluidbed run`` (variable names in ``docs/config.md``); velocities are plotted in cm/s and
lengths in cm, as in the paper.

* :func:`plot_fluidization`: U against phi with error bars, the fitted Richardson-Zaki law,
  the n = 2.4 (Zenit et al. 1997) and n = 2.15 (the paper) laws and the correlations of
  docs/model.md §9 (Figure 2).
* :func:`plot_axial_profiles`: section-averaged solids fraction against height, per run.
* :func:`plot_radial_profiles`: bed-averaged radial profile, showing the low-concentration
  core (docs/model.md §9; Foscolo & Gibilaro 1984).
* :func:`plot_snapshots`: central-plane solids fraction snapshots (Figure 1).
* :func:`plot_validation`: U/u_t against 1 - phi of every material of the validation campaign
  across particles, with the correlations as lines (docs/validation.md).
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from . import analysis, correlations

__all__ = [
    "plot_fluidization",
    "plot_axial_profiles",
    "plot_radial_profiles",
    "plot_snapshots",
    "plot_validation",
    "save_figure",
    "SNAPSHOT_VARIABLE",
    "STYLE",
]

#: Name of the snapshot variable in a run file: dims (snapshot_time, x, z), SI coordinates.
SNAPSHOT_VARIABLE = "snapshot_solids_fraction"

#: rcParams used for every figure (a journal-like style, 8-9 pt text).
STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.3,
    "lines.markersize": 5,
    "legend.frameon": False,
    "savefig.dpi": 300,
    "pdf.fonttype": 42,
    "figure.dpi": 100,
}

_CM = 100.0  # m -> cm, m/s -> cm/s
_PHI_LABEL = r"Solids fraction $\varphi$ (-)"


def save_figure(figure: Figure, path: str | os.PathLike | None) -> list[Path]:
    """Write ``figure`` as ``path`` with suffixes .png and .pdf; return the paths written."""
    if path is None:
        return []
    base = Path(path)
    if base.suffix.lower() in (".png", ".pdf"):
        base = base.with_suffix("")
    base.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for suffix in (".png", ".pdf"):
        target = base.with_name(base.name + suffix)
        figure.savefig(target, dpi=STYLE["savefig.dpi"], bbox_inches="tight")
        written.append(target)
    return written


def _new_figure(width: float, height: float, ncols: int = 1, sharey: bool = False):
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(width, height), layout="constrained")
        axes = fig.subplots(1, ncols, sharey=sharey, squeeze=False)[0]
    return fig, axes


def _style(func):
    """Run a plotting function inside the figure style."""

    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return func(*args, **kwargs)

    wrapper.__name__, wrapper.__doc__, wrapper.__wrapped__ = func.__name__, func.__doc__, func
    return wrapper


# --------------------------------------------------------------------------------------
# Figure 2
def _points(source: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(U [m/s], phi, sigma or None) from a summary Dataset, a fit, or a (U, phi[, sigma]) tuple."""
    if isinstance(source, xr.Dataset):
        U = source[analysis.SUMMARY_DIMENSION].values.astype(float)
        phi = source["bed_mean_solids_fraction"].values.astype(float)
        sigma = (source["bed_mean_solids_fraction_std"].values.astype(float)
                 if "bed_mean_solids_fraction_std" in source else None)
        return U, phi, sigma
    if isinstance(source, analysis.RichardsonZakiFit):
        sigma = None if source.sigma is None else np.asarray(source.sigma)
        return np.asarray(source.superficial_velocity), np.asarray(source.solids_fraction), sigma
    items = list(source)
    if len(items) not in (2, 3):
        raise ValueError("points must be (U, phi) or (U, phi, sigma)")
    U, phi = np.asarray(items[0], dtype=float), np.asarray(items[1], dtype=float)
    sigma = np.asarray(items[2], dtype=float) if len(items) == 3 and items[2] is not None else None
    return U, phi, sigma


def _fit_values(fit: Any) -> dict[str, Any] | None:
    """n, n_stderr, u_t and the used indices from a fit object, fit dict or rz_comparison dict."""
    if fit is None:
        return None
    if isinstance(fit, analysis.RichardsonZakiFit):
        return {"n": fit.n, "n_stderr": fit.n_stderr, "u_t": fit.u_t, "used": list(fit.superficial_velocity)}
    if isinstance(fit, Mapping):
        inner = fit.get("fit", fit)
        used = [p["superficial_velocity"] for p in inner.get("points_used", [])] or None
        return {"n": inner["n"], "n_stderr": inner.get("n_stderr"), "u_t": inner["u_t"], "used": used}
    raise TypeError(f"fit: expected a RichardsonZakiFit or a dict, got {type(fit).__name__}")


@_style
def plot_fluidization(
    summary_or_points: Any,
    fit: Any = None,
    references: Any = None,
    path: str | os.PathLike | None = None,
    *,
    reference_u_t: float | str = "single_sphere",
    bed: Any = None,
    literature: Any = None,
) -> Figure:
    """Fluidization velocity against solids fraction (the paper's Figure 2).

    ``summary_or_points``: a summary Dataset (``bed_mean_solids_fraction``, optional
    ``bed_mean_solids_fraction_std`` as horizontal error bars), a RichardsonZakiFit, or
    ``(U, phi[, sigma])`` in m/s. ``fit``: a RichardsonZakiFit, its ``to_dict()``, or the
    whole :func:`solver.analysis.rz_comparison` dict (then ``references`` default to its
    ``references`` and the single-sphere u_t to its correlations). ``references``: a list of
    dicts with ``n`` and ``label`` (and ``kind``); by default the literature file evaluated
    for ``bed``. Reference laws use ``reference_u_t``: ``"single_sphere"`` (the u_t of the
    comparison's single sphere: its run's drag law's, ``correlations.single_sphere_drag_law``;
    Schiller-Naumann without a comparison), ``"fit"`` (the fitted u_t), or a number [m/s].
    Points left out of the fit are drawn open.
    """
    U, phi, sigma = _points(summary_or_points)
    fit_vals = _fit_values(fit)
    comparison = fit if isinstance(fit, Mapping) and "references" in fit else None
    if references is None:
        references = comparison["references"] if comparison is not None else _default_references(bed, literature)
    if reference_u_t == "single_sphere":
        if comparison is not None:
            u_ref = comparison["correlations"]["u_t"]
        else:
            u_ref = analysis.richardson_zaki_correlations(bed)["u_t"]
        u_ref_label = "single-sphere $u_t$"
    elif reference_u_t == "fit":
        if fit_vals is None:
            raise ValueError("reference_u_t='fit' needs a fit")
        u_ref, u_ref_label = fit_vals["u_t"], "fitted $u_t$"
    else:
        u_ref, u_ref_label = float(reference_u_t), "$u_t$"
    fig, (ax,) = _new_figure(6.8, 3.4)
    phi_max = max(0.6, float(np.nanmax(phi)) * 1.15 if np.isfinite(phi).any() else 0.6)
    grid = np.linspace(0.0, min(phi_max, 0.64), 200)
    styles = {"experiment": ("k", "--"), "simulation": ("0.35", ":")}
    corr_colors = iter(["tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive"])
    for ref in references:
        color, line = styles.get(ref.get("kind"), (None, "-."))
        if color is None:
            color = next(corr_colors, "0.5")
        ax.plot(grid, _CM * analysis.richardson_zaki_velocity(grid, u_ref, ref["n"]), color=color,
                linestyle=line, linewidth=1.0, label=f"{ref.get('label', ref.get('key'))}: n = {ref['n']:.2f}")
    if fit_vals is not None:
        se = fit_vals.get("n_stderr")
        se_text = f" $\\pm$ {se:.2g}" if se is not None and math.isfinite(se) else ""
        systematic = (comparison or {}).get("systematics", {}).get("n_systematic_analysis")
        if se_text and systematic is not None:
            se_text += f" $\\pm$ {systematic:.2g} syst."
        ax.plot(grid, _CM * analysis.richardson_zaki_velocity(grid, fit_vals["u_t"], fit_vals["n"]),
                color="tab:blue", linewidth=1.8,
                label=f"fit: n = {fit_vals['n']:.2f}{se_text}, $u_t$ = {_CM * fit_vals['u_t']:.1f} cm/s")
    if fit_vals and fit_vals.get("used") is not None:  # match points to the fit by velocity
        used = np.asarray(fit_vals["used"], dtype=float)
        inside = np.isclose(U[:, None], used[None, :], rtol=1e-9, atol=0.0).any(axis=1)
    else:
        inside = np.ones(len(U), dtype=bool)
    _draw_solids_fraction_spread(ax, comparison)
    xerr = None if sigma is None else np.where(np.isfinite(sigma), sigma, 0.0)
    ax.errorbar(phi[inside], _CM * U[inside], xerr=None if xerr is None else xerr[inside], fmt="o",
                color="tab:red", markeredgecolor="k", markeredgewidth=0.6, ecolor="k", elinewidth=0.8,
                capsize=2, zorder=5, label="simulation" + (" ($\\pm$1 s.e.)" if sigma is not None else ""))
    if (~inside).any():
        ax.errorbar(phi[~inside], _CM * U[~inside], xerr=None if xerr is None else xerr[~inside], fmt="o",
                    mfc="none", color="tab:red", ecolor="k", elinewidth=0.8, capsize=2, zorder=5,
                    label="simulation, not fitted")
    ax.set_xlim(0.0, grid[-1])
    ax.set_ylim(0.0, None)
    ax.set_xlabel(r"Bed-mean solids fraction $\varphi$ (-)")
    ax.set_ylabel(r"Superficial velocity $U$ (cm/s)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, alignment="left", title=f"$U = u_t (1-\\varphi)^n$; references at\n{u_ref_label} "
              f"= {_CM * u_ref:.1f} cm/s", title_fontsize=7.5)
    _mark_smoke_test(fig, ax, comparison)
    save_figure(fig, path)
    return fig


def _mark_smoke_test(fig, ax, verdict: Mapping[str, Any] | None) -> None:
    """A figure of a `purpose: smoke test` campaign says, across it, that it measures nothing."""
    if verdict is not None and verdict.get("purpose") == "smoke test":
        fig.suptitle("SMOKE TEST OF THE PIPELINE: NOT A MEASUREMENT", color="tab:red",
                     fontsize=11, fontweight="bold")
        ax.text(0.5, 0.5, "smoke test", transform=ax.transAxes, ha="center", va="center",
                rotation=25, fontsize=40, color="tab:red", alpha=0.25, zorder=0)


def _draw_solids_fraction_spread(ax, comparison: Mapping[str, Any] | None) -> None:
    """A grey bar at each velocity from the lowest to the highest solids fraction the bed's
    definitions give (``systematics.solids_fraction_definitions`` of the fit's JSON): the
    systematic error of each point, beside its statistical error bar."""
    definitions = ((comparison or {}).get("systematics") or {}).get("solids_fraction_definitions")
    if not definitions or len(definitions) < 3:
        return
    U = np.asarray(definitions["superficial_velocity"], dtype=float)
    values = np.array([[np.nan if v is None else v for v in phi]
                       for name, phi in definitions.items() if name != "superficial_velocity"])
    low, high = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
    ax.hlines(_CM * U, low, high, colors="0.6", linewidth=4.0, alpha=0.7, zorder=3,
              label=f"range of {values.shape[0]} definitions of $\\varphi$ (systematic)")


def _default_references(bed: Any, literature: Any) -> list[dict[str, Any]]:
    """Reference exponents of the literature file and the correlations evaluated for ``bed``."""
    lit = analysis.load_literature(literature)
    corr = analysis.richardson_zaki_correlations(bed)
    refs = [{"key": r["key"], "label": r.get("label", r["key"]), "kind": r.get("kind", "reference"),
             "n": float(r["n"])} for r in lit["richardson_zaki_references"]]
    refs += [{"key": e["key"], "label": e.get("label", e["key"]), "kind": "correlation",
              "n": corr["n"][e["key"]]} for e in lit["richardson_zaki_correlations"]]
    return refs


# --------------------------------------------------------------------------------------
# The drag laws' homogeneous beds
_CORRELATION_LABELS = {"richardson_zaki_1954": "Richardson & Zaki (1954)",
                       "khan_richardson_1989": "Khan & Richardson (1989)",
                       "garside_al_dibouni_1977": "Garside & Al-Dibouni (1977)",
                       "rowe_1987": "Rowe (1987)"}


@_style
def plot_drag_law_survey(survey: Mapping[str, Any], path: str | os.PathLike | None = None) -> Figure:
    """Every drag law's homogeneous-bed n and u_t against Re_t (:func:`solver.homogeneous_bed.survey`):
    n beside the unbounded correlations (left), u_t over the Clift-Gauvin terminal velocity
    (right)."""
    rows = survey["rows"]
    re_t = np.array([row["Re_t"] for row in rows])
    laws = list(rows[0]["laws"])
    fig, (ax_n, ax_u) = _new_figure(8.6, 3.4, ncols=2)
    colors = matplotlib.colormaps["tab10"]
    for i, law in enumerate(laws):
        kw = {"color": colors(i % 10), "linewidth": 1.2, "marker": "o", "markersize": 2.5, "label": law}
        ax_n.plot(re_t, [row["laws"][law]["n"] for row in rows], **kw)
        ax_u.plot(re_t, [row["laws"][law]["u_t_ratio"] for row in rows], **kw)
    for key, style in zip(_CORRELATION_LABELS, ("--", "-.", ":", (0, (5, 1, 1, 1)))):
        ax_n.plot(re_t, [row["correlations"][key] for row in rows], color="k", linestyle=style,
                  linewidth=1.0, label=_CORRELATION_LABELS[key])
    ax_n.plot(re_t, [row["target_n"] for row in rows], color="0.5", linewidth=4.0, alpha=0.4,
              zorder=0, label="target: mean of RZ and KR")
    ax_u.axhline(1.0, color="k", linewidth=0.8)
    for ax in (ax_n, ax_u):
        ax.set_xscale("log")
        ax.set_xlabel(r"Terminal Reynolds number $Re_t$ (Clift-Gauvin)")
    ax_n.set_ylabel(r"Homogeneous-bed exponent $n$")
    ax_u.set_ylabel(r"Homogeneous $u_t$ / Clift-Gauvin $u_t$")
    ax_u.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7)
    handles, labels = ax_n.get_legend_handles_labels()
    keep = [i for i, label in enumerate(labels) if label not in laws]
    ax_n.legend([handles[i] for i in keep], [labels[i] for i in keep], loc="upper right", fontsize=6.5)
    save_figure(fig, path)
    return fig


@_style
def plot_validation(summaries: Mapping[str, xr.Dataset], collected: Mapping[str, Any],
                    path: str | os.PathLike | None = None) -> Figure:
    """U/u_t against 1 - phi on log axes for every material of ``collected``
    (:func:`solver.validation.collect`), u_t the Clift-Gauvin terminal velocity. Points: the
    runs of ``summaries[material]`` with their time-averaging errors; solid: the fit; dashed:
    Richardson-Zaki (1954) and dotted: Khan-Richardson (1989), both through u_t 10^(-d/D)."""
    fig, (ax,) = _new_figure(7.0, 4.4)
    colors = matplotlib.colormaps["tab10"]
    for i, (name, row) in enumerate(collected["materials"].items()):
        color = colors(i % 10)
        u_t = row["u_t_clift_gauvin"]
        U, phi, sigma = _points(summaries[name])
        ax.errorbar(1.0 - phi, U / u_t, xerr=sigma, fmt="o", color=color, markersize=4,
                    capsize=1.5, label=f"{row['label']} (Re$_t$ {row['Re_t']:.0f})")
        voidage = np.linspace(max(0.5, float(np.min(1.0 - phi)) - 0.03), 1.0, 50)
        wall = correlations.richardson_zaki_wall_factor(row["d_over_D"])
        corr = row["correlations"]
        ax.plot(voidage, wall * voidage ** corr["richardson_zaki_1954"], "--", color=color,
                linewidth=0.9)
        ax.plot(voidage, wall * voidage ** corr["khan_richardson_1989"], ":", color=color,
                linewidth=1.1)
        ax.plot(voidage, row["u_t"] / u_t * voidage ** row["n"], "-", color=color, linewidth=0.8,
                alpha=0.7)
    ax.plot([], [], "k-", linewidth=0.8, label="fit, U = u$_t$ (1 - $\\varphi$)$^n$")
    ax.plot([], [], "k--", linewidth=0.9, label="Richardson & Zaki (1954), through u$_t$ 10$^{-d/D}$")
    ax.plot([], [], "k:", linewidth=1.1, label="Khan & Richardson (1989), same intercept")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"Voidage $1 - \varphi$ (-)")
    ax.set_ylabel(r"$U / u_t$ (u$_t$: Clift-Gauvin, unbounded)")
    _legend_outside(ax)
    _mark_smoke_test(fig, ax, collected)
    save_figure(fig, path)
    return fig


# --------------------------------------------------------------------------------------
# Profiles
def _legend_outside(ax) -> None:
    """The legend right of the axes, where it cannot cover data (save_figure trims to it)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def _run_colors(count: int):
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.9, max(count, 1))]


def _require(ds: xr.Dataset, name: str, dims: Sequence[str]) -> xr.DataArray:
    if name not in ds:
        raise ValueError(f"dataset has no variable {name!r} (expected dims {tuple(dims)})")
    da = ds[name]
    missing = [d for d in dims if d not in da.dims]
    if missing:
        raise ValueError(f"variable {name!r} has dims {da.dims}, missing {missing}")
    return da


@_style
def plot_axial_profiles(summary: xr.Dataset, path: str | os.PathLike | None = None) -> Figure:
    """Section-averaged solids fraction ``solids_fraction_axial(z)`` against height, one line per run.

    A dashed vertical mark shows each run's ``bed_mean_solids_fraction`` when present.
    """
    da = _require(summary, "solids_fraction_axial", (analysis.SUMMARY_DIMENSION, "z"))
    velocities = summary[analysis.SUMMARY_DIMENSION].values
    fig, (ax,) = _new_figure(3.6, 3.8)
    z = summary["z"].values * _CM
    top = 0.0
    for color, U in zip(_run_colors(len(velocities)), velocities):
        profile = da.sel({analysis.SUMMARY_DIMENSION: U}).values
        ax.plot(profile, z, color=color, label=f"U = {_CM * U:.2f} cm/s")
        filled = np.flatnonzero(np.nan_to_num(profile) > 0.01)
        if filled.size:
            top = max(top, z[filled[-1]])
        if "bed_mean_solids_fraction" in summary:
            mean = float(summary["bed_mean_solids_fraction"].sel({analysis.SUMMARY_DIMENSION: U}))
            ax.axvline(mean, color=color, linestyle="--", linewidth=0.6, alpha=0.7)
    ax.set_ylim(0.0, top * 1.25 if top > 0 else None)
    ax.set_xlim(0.0, None)
    ax.set_xlabel(r"Section-averaged solids fraction $\varphi$ (-)")
    ax.set_ylabel("Height above the inlet $z$ (cm)")
    _legend_outside(ax)
    save_figure(fig, path)
    return fig


def _bed_rows(summary: xr.Dataset, U: float) -> np.ndarray:
    """Boolean mask over z of the bed of run U: between the screen and the bed top.

    z >= 0 (above the screen) and z <= the top: ``mean_bed_height`` [m] when the summary has
    it, else the highest layer where the axial profile exceeds half the bed-mean fraction.
    """
    z = summary["z"].values
    sel = {analysis.SUMMARY_DIMENSION: U}
    for name in ("mean_bed_height", "bed_height_mean"):
        if name in summary:
            height = float(summary[name].sel(sel))
            if math.isfinite(height) and height > 0:
                return (z >= 0.0) & (z <= height)
    axial = summary["solids_fraction_axial"].sel(sel).values
    reference = (float(summary["bed_mean_solids_fraction"].sel(sel))
                 if "bed_mean_solids_fraction" in summary else np.nanmax(axial))
    dense = np.flatnonzero(np.nan_to_num(axial) > 0.5 * reference)
    if dense.size == 0:
        return np.zeros(z.size, dtype=bool)
    return (z >= 0.0) & (z <= z[dense[-1]])


@_style
def plot_radial_profiles(summary: xr.Dataset, path: str | os.PathLike | None = None) -> Figure:
    """Radial solids-fraction profile averaged over the bed height, per run (two panels, three
    with the tomograph's).

    Left: phi(r); middle: phi(r) / section mean, where the dip below 1 at the axis is the
    low-concentration core of the bubbling bed (docs/model.md §9); right, when the summary has
    ``tomography_{lower,upper}_solids_fraction_rms(r)``: the rms over time of phi at the two
    tomography planes (docs/model.md §9.3), what a tomograph's fluctuation maps give. Uses ``solids_fraction(z, r)``
    with ``r`` the bin centres [m]; bins are averaged over the bed rows (see
    :func:`_bed_rows`). The section mean weights each bin by its ring area, from the
    ``bin_edges`` attribute of ``r`` when present (else midpoints between centres).
    """
    da = _require(summary, "solids_fraction", (analysis.SUMMARY_DIMENSION, "z", "r"))
    velocities = summary[analysis.SUMMARY_DIMENSION].values
    r = summary["r"].values
    edges = np.asarray(summary["r"].attrs.get("bin_edges", []), dtype=float)
    if edges.size != r.size + 1:  # no stored bin edges: midpoints between the centres
        edges = np.concatenate([[0.0], 0.5 * (r[:-1] + r[1:]), [r[-1] + 0.5 * (r[-1] - r[-2]) if r.size > 1 else 2 * r[-1]]])
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    tomography = all(f"tomography_{plane}_solids_fraction_rms" in summary for plane in ("lower", "upper"))
    if tomography:
        fig, (ax_abs, ax_rel, ax_rms) = _new_figure(9.6, 2.9, ncols=3)
    else:
        fig, (ax_abs, ax_rel) = _new_figure(6.4, 2.9, ncols=2)
    empty_bins = 0
    for color, U in zip(_run_colors(len(velocities)), velocities):
        rows = _bed_rows(summary, U)
        if not rows.any():
            continue
        field = da.sel({analysis.SUMMARY_DIMENSION: U}).transpose("z", "r").values[rows]
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a bin with no fluid node: all NaN
            profile = np.nanmean(field, axis=0)
        held = np.isfinite(profile)  # bins that hold a fluid node: the line joins them only
        empty_bins = int(np.count_nonzero(~held))
        mean = np.sum(profile[held] * area[held]) / np.sum(area[held])
        label = f"U = {_CM * U:.2f} cm/s"
        ax_abs.plot(_CM * r[held], profile[held], "o-", color=color, markersize=3, label=label)
        ax_rel.plot(_CM * r[held], profile[held] / mean, "o-", color=color, markersize=3, label=label)
        if tomography:
            for plane, style in (("lower", "o-"), ("upper", "s--")):
                rms = summary[f"tomography_{plane}_solids_fraction_rms"].sel({analysis.SUMMARY_DIMENSION: U}).values
                ok = np.isfinite(rms)
                ax_rms.plot(_CM * r[ok], rms[ok], style, color=color, markersize=2.5, linewidth=0.9,
                            label=label if plane == "lower" else None)
    if empty_bins:
        ax_abs.text(0.02, 0.02, f"{empty_bins} of {r.size} radial bins hold no fluid node: left out",
                    transform=ax_abs.transAxes, fontsize=6.5, color="0.35")
    ax_rel.axhline(1.0, color="0.5", linewidth=0.6)
    if tomography:
        ax_rms.set_ylabel(r"rms of $\varphi$ in time (-)")
        ax_rms.set_ylim(0.0, None)
        ax_rms.set_title("tomography planes: 1/3 (o, solid) and 2/3 (s, dashed) of the bed height",
                         fontsize=6.5)
    for ax in (ax_abs, ax_rel) + ((ax_rms,) if tomography else ()):
        ax.set_xlabel("Radial position $r$ (cm)")
        ax.set_xlim(0.0, _CM * edges[-1])
    ax_abs.set_ylabel(r"Bed-averaged solids fraction $\varphi$ (-)")
    ax_abs.set_ylim(0.0, None)
    ax_rel.set_ylabel(r"$\varphi(r)$ / section mean (-)")
    _legend_outside(ax_rms if tomography else ax_rel)
    save_figure(fig, path)
    return fig


# --------------------------------------------------------------------------------------
# Figure 1
@_style
def plot_snapshots(
    dataset_or_list: xr.Dataset | Sequence[xr.Dataset],
    path: str | os.PathLike | None = None,
    *,
    time: float | None = None,
    variable: str = SNAPSHOT_VARIABLE,
) -> Figure:
    """Central-plane solids-fraction snapshots, one panel per run (the paper's Figure 1).

    Each run Dataset holds ``snapshot_solids_fraction(snapshot_time, x, z)`` (SI coordinates:
    x across the central plane [m], z height [m], snapshot_time [s]). The panel shows the
    snapshot nearest ``time`` (default: the last one). Panels share one colour scale and are
    cropped to 1.3 times the highest bed.
    """
    runs = [dataset_or_list] if isinstance(dataset_or_list, xr.Dataset) else list(dataset_or_list)
    if not runs:
        raise ValueError("plot_snapshots: no datasets")
    frames = []
    for ds in runs:
        da = _require(ds, variable, ("snapshot_time", "x", "z"))
        pick = da.isel(snapshot_time=-1) if time is None else da.sel(snapshot_time=time, method="nearest")
        U = float(ds[analysis.SUMMARY_DIMENSION]) if analysis.SUMMARY_DIMENSION in ds else float("nan")
        frames.append((U, float(pick["snapshot_time"]), pick.transpose("z", "x")))
    frames.sort(key=lambda item: (math.isnan(item[0]), item[0]))
    vmax = max(float(np.nanmax(f.values)) for _, _, f in frames)
    vmax = vmax if vmax > 0 else 1.0
    top = 0.0
    for _, _, f in frames:
        rows = np.flatnonzero(np.nanmean(np.nan_to_num(f.values), axis=1) > 0.1 * vmax)
        if rows.size:
            top = max(top, float(f["z"].values[rows[-1]]))
    width_per = 1.3
    fig, axes = _new_figure(0.9 + width_per * len(frames), 3.8, ncols=len(frames), sharey=True)
    image = None
    for ax, (U, t, f) in zip(axes, frames):
        x, z = _CM * f["x"].values, _CM * f["z"].values
        dx = (x[1] - x[0]) if x.size > 1 else 1.0
        dz = (z[1] - z[0]) if z.size > 1 else 1.0
        image = ax.imshow(f.values, origin="lower", cmap="cividis", vmin=0.0, vmax=vmax, interpolation="nearest",
                          extent=(x[0] - dx / 2, x[-1] + dx / 2, z[0] - dz / 2, z[-1] + dz / 2), aspect="equal")
        title = f"U = {_CM * U:.2f} cm/s" if math.isfinite(U) else "run"
        ax.set_title(f"{title}\nt = {t:.2f} s")
        ax.set_xlabel("$x$ (cm)")
        if top > 0:
            ax.set_ylim(z[0] - dz / 2, min(z[-1] + dz / 2, _CM * top * 1.3))
    axes[0].set_ylabel("Height $z$ (cm)")
    fig.colorbar(image, ax=list(axes), label=_PHI_LABEL, shrink=0.9)
    save_figure(fig, path)
    return fig
