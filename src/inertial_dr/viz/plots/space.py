"""Figures of the orbit study (``inertial-dr space``): the tool's error and the bus's attitude over
runs that differ in the Jacobian their law inverts, and the dynamic-singularity map."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from inertial_dr.viz.plots import finish

__all__ = ["orbit_runs", "singularity_map"]


def orbit_runs(runs: dict, title: str = "", path: str | Path | None = None) -> Figure:
    """Position error, attitude error and the bus's attitude change against time, one line per run.

    Parameters
    ----------
    runs : dict of str to tuple
        Label → (t s, position error norm m, angle error rad, bus attitude change rad), arrays of
        one length per run.
    title : str, optional
        Figure title.
    path : str, pathlib.Path or None, optional
        Also write the figure here.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes.
    """
    fig = Figure(figsize=(7.5, 7.0))
    axes = fig.subplots(3, 1, sharex=True)
    for label, (t, pos, ang, att) in runs.items():
        axes[0].plot(t, np.asarray(pos) * 1e3, label=label)
        axes[1].plot(t, np.degrees(ang), label=label)
        axes[2].plot(t, np.degrees(att), label=label)
    axes[0].set_ylabel("tool position error (mm)")
    axes[1].set_ylabel("tool angle error (deg)")
    axes[2].set_ylabel("bus attitude change (deg)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return finish(fig, path)


def singularity_map(smap, threshold: float = 0.02, path: str | Path | None = None) -> Figure:
    """σ_min of J and of J*, and the norms of the law's inverse of each, over the map's slice; the
    dynamic singularities (σ_min(J*) < threshold ≤ σ_min(J)) outlined.

    Parameters
    ----------
    smap : SingularityMap
        From [`inertial_dr.studies.orbit.singularities.singularity_map`][inertial_dr.studies.orbit.singularities.singularity_map] (read by attribute).
    threshold : float
        The σ level that counts as rank loss.
    path : str, pathlib.Path or None, optional
        Also write the figure here.

    Returns
    -------
    matplotlib.figure.Figure
        Four axes: σ_min(J), σ_min(J*), ‖J⁻‖, ‖J*⁻‖.
    """
    fig = Figure(figsize=(9.5, 8.0))
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
    extent = np.degrees([smap.angles_b[0], smap.angles_b[-1], smap.angles_a[0], smap.angles_a[-1]])
    lo = max(min(smap.sigma_fixed.min(), smap.sigma_star.min()), 1e-4)
    hi = max(smap.sigma_fixed.max(), smap.sigma_star.max())
    panels = [(smap.sigma_fixed, "σ_min(J), fixed base", LogNorm(lo, hi), "viridis"),
              (smap.sigma_star, "σ_min(J*), free-floating", LogNorm(lo, hi), "viridis"),
              (smap.inverse_fixed, f"‖{smap.inverse}(J)‖", None, "magma"),
              (smap.inverse_star, f"‖{smap.inverse}(J*)‖", None, "magma")]
    top = max(smap.inverse_fixed.max(), smap.inverse_star.max())
    dynamic = smap.dynamic_singular(threshold).astype(float)
    for ax, (values, label, norm, cmap) in zip(axes.ravel(), panels):
        kw = dict(norm=norm) if norm is not None else dict(vmin=0.0, vmax=top)
        im = ax.imshow(np.maximum(values, lo) if norm is not None else values, origin="lower", extent=extent,
                       aspect="auto", cmap=cmap, **kw)
        fig.colorbar(im, ax=ax, shrink=0.85)
        if dynamic.any():
            ax.contour(np.degrees(smap.angles_b), np.degrees(smap.angles_a), dynamic, levels=[0.5], colors="cyan",
                       linewidths=1.0)
        ax.set_title(label, fontsize=10)
    for ax in axes[1]:
        ax.set_xlabel(f"{smap.joints[1]} (deg)")
    for ax in axes[:, 0]:
        ax.set_ylabel(f"{smap.joints[0]} (deg)")
    fig.suptitle(f"dynamic singularities (cyan: σ_min(J*) < {threshold:g} ≤ σ_min(J)); σ_min = {smap.sigma_min:g}")
    fig.tight_layout()
    return finish(fig, path)
