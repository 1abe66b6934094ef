"""Figures of the stability analysis: the λ-plane of Figure 3.2, the kinematic and full-loop
stability maps over (δ, k_c) and over the servo gain scale, and the simulation check."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Wedge

from inertial_dr.stability import STABLE_BELOW, T_LAW_S, analytic_boundary_kc, rho
from inertial_dr.viz.plots import finish

__all__ = ["dynamic_vs_kinematic", "kinematic_maps", "lambda_plane", "servo_gain_maps", "validation", "write_figures"]

#: Colour range of the full-loop maps: growth rate ln(ρ)/T_J in 1/s.
_RATE_LIMIT = 6.0


def lambda_plane(eigenvalues, alpha_rad: float, title: str = "", path: str | Path | None = None) -> Figure:
    """Figure 3.2: the stable disc |λ − 1| ≤ 1, the wedge |arg λ| ≤ α, the points at distance
    ρ(α) = 2 cos α on the disc boundary, and the eigenvalues of M_k.

    Parameters
    ----------
    eigenvalues : array_like of complex
        Eigenvalues of M_k (any shape; flattened).
    alpha_rad : float
        Largest eigenvalue rotation α (rad) that the wedge shows.
    title : str, optional
        Axes title (default: one naming α in degrees).
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        One axes, the complex λ-plane with equal aspect.
    """
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    fig = Figure(figsize=(5.2, 5.0))
    ax = fig.subplots()
    ax.add_patch(Circle((1.0, 0.0), 1.0, facecolor="tab:green", alpha=0.12, edgecolor="tab:green", lw=1.5,
                        label="stable: $|\\lambda - 1| \\leq 1$"))
    a_deg = math.degrees(alpha_rad)
    r = rho(alpha_rad)
    ax.add_patch(Wedge((0, 0), 2.3, -a_deg, a_deg, facecolor="tab:blue", alpha=0.08, edgecolor="none"))
    for s in (1, -1):
        ax.plot([0, 2.3 * math.cos(alpha_rad)], [0, s * 2.3 * math.sin(alpha_rad)], color="tab:blue", lw=1, ls="--")
        ax.plot([r * math.cos(alpha_rad)], [s * r * math.sin(alpha_rad)], "s", color="tab:blue", ms=5)
    ax.add_patch(Circle((0, 0), r, fill=False, edgecolor="tab:blue", lw=0.8, ls=":"))
    ax.annotate(f"$(x_0, y_0)$, ρ = 2 cos α = {r:.3f}", (r * math.cos(alpha_rad), r * math.sin(alpha_rad)),
                xytext=(8, 8), textcoords="offset points", color="tab:blue", fontsize=9)
    ax.plot(lam.real, lam.imag, "x", color="tab:red", ms=9, mew=2, label="eigenvalues of $M_k$")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlim(-0.4, 2.4)
    ax.set_ylim(-1.4, 1.4)
    ax.set_aspect("equal")
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title(title or f"Region of stability in the λ-plane (α = {a_deg:.1f}°)")
    ax.legend(loc="lower left", fontsize=8)
    return finish(fig, path)


def _axes_names(smap):
    return list(dict.fromkeys(smap.axis.tolist()))


def _analytic(ax, delta_deg):
    d = np.linspace(max(delta_deg.min(), -89.9), min(delta_deg.max(), 89.9), 721)
    ax.plot(d, analytic_boundary_kc(np.radians(d)), "--", color="tab:blue", lw=1.4, label="kinematic $k_c = 2\\cos\\delta$")


def kinematic_maps(smap, boundary_deg: dict[str, float] | None = None, path: str | Path | None = None) -> Figure:
    """Spectral radius of I − M_k over (δ, k_c) for each axis, the computed boundary (black)
    and the analytic 2 cos δ (dashed).

    Parameters
    ----------
    smap : inertial_dr.stability.StabilityMap
        The kinematic loop's map (servo gain 1).
    boundary_deg : dict of str to float, optional
        Bisected boundary δ (deg) at k_c = 1 per axis, marked as points.
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        One axes per disturbed axis: k_c against δ (deg), with a colour bar.
    """
    names = _axes_names(smap)
    fig = Figure(figsize=(5.2 * len(names), 4.2), layout="constrained")
    axs = fig.subplots(1, len(names), squeeze=False)
    for ax, name in zip(axs[0], names):
        kc, dd, radius = smap.select(name)
        mesh = ax.pcolormesh(dd, kc, np.clip(radius.T, 0, 2), cmap="RdYlGn_r", vmin=0, vmax=2, shading="auto")
        ax.contour(dd, kc, radius.T, levels=[1.0], colors="k", linewidths=1.6)
        _analytic(ax, dd)
        ax.plot([], [], "k-", label="spectral radius = 1")
        if boundary_deg and name in boundary_deg:
            b = boundary_deg[name]
            ax.plot([b, -b], [1, 1], "o", color="k", ms=5, label=f"bisection at $k_c=1$: ±{b:.2f}°")
        ax.set_xlabel(f"{name} disturbance δ (deg)")
        ax.set_ylabel("$k_c$")
        ax.set_title(f"kinematic loop, {name} (perfect servo)")
        ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(mesh, ax=axs[0].tolist(), label="spectral radius of $I - M_k$")
    return finish(fig, path)


def _rate(radius):
    """Growth rate ln(ρ)/T_J (1/s) of a per-J‡-period spectral radius."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(radius) / T_LAW_S


def _rate_image(ax, x, kc, radius):
    rate = np.clip(_rate(radius), -_RATE_LIMIT, _RATE_LIMIT)
    mesh = ax.pcolormesh(x, kc, rate.T, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -_RATE_LIMIT, _RATE_LIMIT),
                         shading="auto")
    finite = np.where(np.isfinite(radius), radius, 2.0)  # no equilibrium counts as unstable
    ax.contour(x, kc, finite.T, levels=[STABLE_BELOW], colors="k", linewidths=1.6)
    ax.set_yscale("log")
    return mesh


def _mark_unreachable(ax, dd, kc, radius):
    """Hatch the offsets with no equilibrium (the desired pose is out of the arm's reach)."""
    none = np.all(np.isnan(radius), axis=1)
    if np.any(none):
        ax.contourf(dd, kc, np.repeat(none[:, None], kc.size, axis=1).T.astype(float), levels=[0.5, 1.5],
                    colors="none", hatches=["//"])
        ax.text(float(np.mean(dd[none])), float(np.sqrt(kc.min() * kc.max())), "no equilibrium\n(pose out of reach)",
                ha="center", va="center", fontsize=8, bbox=dict(facecolor="white", edgecolor="none", alpha=0.8))


def dynamic_vs_kinematic(kin_map, dyn_map, servo_gain: float = 1.0, path: str | Path | None = None) -> Figure:
    """Full-loop growth rate over (δ, k_c) with the kinematic boundary drawn over it.
    White: no equilibrium (the offset puts the desired pose out of reach).

    Parameters
    ----------
    kin_map : inertial_dr.stability.StabilityMap
        The kinematic loop's map (its boundary is drawn in closed form, 2 cos δ).
    dyn_map : inertial_dr.stability.StabilityMap
        The full sampled-data loop's map.
    servo_gain : float, optional
        Which servo gain scale of ``dyn_map`` to draw (default 1, the nominal gains).
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        One axes per disturbed axis: k_c (log scale) against δ (deg), growth rate ln ρ / T_J
        (1/s) in colour.
    """
    names = _axes_names(dyn_map)
    fig = Figure(figsize=(5.4 * len(names), 4.4), layout="constrained")
    axs = fig.subplots(1, len(names), squeeze=False)
    for ax, name in zip(axs[0], names):
        kc, dd, radius = dyn_map.select(name, servo_gain)
        mesh = _rate_image(ax, dd, kc, radius)
        _mark_unreachable(ax, dd, kc, radius)
        _analytic(ax, dd)
        ax.plot([], [], "k-", label="full loop: spectral radius = 1")
        ax.set_ylim(kc.min(), kc.max())
        ax.set_xlabel(f"{name} disturbance δ (deg)")
        ax.set_ylabel("$k_c$")
        ax.set_title(f"full sampled-data loop, {name}")
        ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(mesh, ax=axs[0].tolist(), label="growth rate ln ρ / $T_J$ (1/s); < 0 stable")
    return finish(fig, path)


def servo_gain_maps(dyn_map, deltas_deg, path: str | Path | None = None) -> Figure:
    """Full-loop growth rate over (servo gain scale, k_c) at each δ of ``deltas_deg`` and axis,
    with the kinematic bound 2 cos δ (independent of the servo) as a dashed line.

    Parameters
    ----------
    dyn_map : inertial_dr.stability.StabilityMap
        The full loop's map, including its servo-gain grid.
    deltas_deg : sequence of float
        Platform offsets δ (deg) of the servo-gain grid, one column of axes each.
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        A grid of axes (disturbed axis × δ): k_c against the servo gain scale, both log scale.
    """
    names = _axes_names(dyn_map)
    fig = Figure(figsize=(5.0 * len(deltas_deg), 4.0 * len(names)), layout="constrained")
    axs = fig.subplots(len(names), len(deltas_deg), squeeze=False)
    mesh = None
    for row, name in zip(axs, names):
        for ax, d in zip(row, deltas_deg):
            m = (dyn_map.axis == name) & np.isclose(dyn_map.delta_deg, d)
            g, kc = np.unique(dyn_map.servo_gain[m]), np.unique(dyn_map.kc[m])
            radius = np.full((g.size, kc.size), np.nan)
            radius[np.searchsorted(g, dyn_map.servo_gain[m]), np.searchsorted(kc, dyn_map.kc[m])] = \
                dyn_map.spectral_radius[m]
            mesh = _rate_image(ax, g, kc, radius)
            ax.axhline(float(rho(math.radians(d))), color="tab:blue", ls="--", label="kinematic $2\\cos\\delta$")
            ax.axvline(1.0, color="0.3", lw=0.8, ls=":")
            ax.set_xscale("log")
            ax.set_xlabel("arm servo gain scale (× nominal Kp, Ki, Kd)")
            ax.set_ylabel("$k_c$")
            ax.set_title(f"{name}, δ = {d:g}°")
            ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(mesh, ax=axs.ravel().tolist(), label="growth rate ln ρ / $T_J$ (1/s)")
    return finish(fig, path)


def validation(kin_map, dyn_map, runs, path: str | Path | None = None) -> Figure:
    """Simulation outcomes (o converged, x not) over both predicted boundaries (servo gain 1).

    Parameters
    ----------
    kin_map : inertial_dr.stability.StabilityMap
        The kinematic loop's map (its boundary is drawn in closed form, 2 cos δ).
    dyn_map : inertial_dr.stability.StabilityMap
        The full loop's map; its stable region at servo gain 1 is shaded.
    runs : inertial_dr.stability.ValidationRuns
        Nonlinear simulations at grid points and their outcomes.
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        One axes per disturbed axis: k_c (log scale) against δ (deg).
    """
    names = _axes_names(dyn_map)
    fig = Figure(figsize=(5.4 * len(names), 4.4), layout="constrained")
    axs = fig.subplots(1, len(names), squeeze=False)
    for ax, name in zip(axs[0], names):
        kc, dd, radius = dyn_map.select(name, 1.0)
        finite = np.where(np.isfinite(radius), radius, 2.0)
        ax.pcolormesh(dd, kc, (finite < STABLE_BELOW).T.astype(float), cmap=ListedColormap(["white", "#cdeccd"]),
                      vmin=0, vmax=1, shading="nearest")
        ax.contour(dd, kc, finite.T, levels=[STABLE_BELOW], colors="k", linewidths=1.2)
        _mark_unreachable(ax, dd, kc, radius)
        _analytic(ax, dd)
        m = runs.axis == name
        conv = runs.converged.astype(bool)
        ax.plot(runs.delta_deg[m & conv], runs.kc[m & conv], "o", mfc="none", color="tab:green", ms=8, mew=1.8,
                label="simulation: converged")
        ax.plot(runs.delta_deg[m & ~conv], runs.kc[m & ~conv], "x", color="tab:red", ms=8, mew=2,
                label="simulation: not converged")
        ax.plot([], [], "k-", label="full-loop prediction (shaded: stable)")
        ax.set_yscale("log")
        ax.set_xlim(dd.min(), dd.max())
        ax.set_ylim(kc.min(), kc.max())
        ax.set_xlabel(f"{name} disturbance δ (deg)")
        ax.set_ylabel("$k_c$")
        a_dyn = runs.agreement("dynamic", name)
        a_kin = runs.agreement("kinematic", name)
        ax.set_title(f"{name}: agreement full loop {a_dyn:.0f} %, kinematic {a_kin:.0f} %", fontsize=10)
        ax.legend(loc="lower left", fontsize=7)
    return finish(fig, path)


def write_figures(results, out_dir) -> list[Path]:
    """All stability figures of a stability analysis, as PNGs in ``out_dir``.

    Parameters
    ----------
    results : inertial_dr.stability.StabilityResults
        What [`inertial_dr.stability.analyse`][inertial_dr.stability.analysis.analyse] returns.
    out_dir : str or pathlib.Path
        Output folder (created if missing).

    Returns
    -------
    list of pathlib.Path
        The files written (four, five with the validation runs).
    """
    out = Path(out_dir)
    s = results.summary
    ex = s["example"]
    paths = [out / "stability_lambda_plane.png", out / "stability_kinematic.png", out / "stability_dynamic.png",
             out / "stability_servo_gain.png"]
    lambda_plane(results.example_eigenvalues, results.example_alpha_rad,
                 f"M_k eigenvalues, {ex['axis']} δ = {ex['delta_deg']:g}°, $K_c$ = I "
                 f"(α = {math.degrees(results.example_alpha_rad):.1f}°)", paths[0])
    kinematic_maps(results.kinematic, s["kinematic_boundary_deg_at_Kc_I"], paths[1])
    dynamic_vs_kinematic(results.kinematic, results.dynamic, path=paths[2])
    servo_gain_maps(results.dynamic, s["grids"]["servo_gain_deltas_deg"], paths[3])
    if results.validation is not None:
        paths.append(out / "stability_validation.png")
        validation(results.kinematic, results.dynamic, results.validation, paths[4])
    return paths
