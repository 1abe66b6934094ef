"""Figures 2.2–2.4: 2-norms of J† (solid), J‡ (dashed) and J⁻¹ (dotted) near each singularity."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from inertial_dr.viz.plots import finish

__all__ = ["norm_sweep_figure"]

TITLES = {
    "hand_over_head": "Hand Over Head",
    "arm_fully_stretched": "Arm Fully Stretched",
    "wrist": "Wrist",
}


def norm_sweep_figure(sweep, figure: str, path: str | Path | None = None) -> Figure:
    """One of Figures 2.2–2.4 (log-scale y), with the J‡ and J† wells shaded.

    Parameters
    ----------
    sweep : inertial_dr.studies.cirsse130.chapter2.NormSweep
        Norms of J†, J‡ and J⁻¹ along a sweep of one joint through a singularity.
    figure : str
        The report's figure number, for the title (e.g. "2.2").
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, one axes: 2-norm (log scale) against the swept joint angle (deg).
    """
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.subplots()
    x = sweep.angle_deg
    ax.semilogy(x, sweep.norm_pseudo_inverse, "-", color="k", lw=1.4, label=r"$\|J^\dagger\|_2$")
    ax.semilogy(x, sweep.norm_approx_pseudo_inverse, "--", color="tab:red", lw=1.4, label=r"$\|J^\ddagger\|_2$")
    ax.semilogy(x, sweep.norm_inverse, ":", color="tab:blue", lw=1.6, label=r"$\|J^{-1}\|_2$")
    for sigma, color, name in ((sweep.sigma_J, "0.5", "J†"), (sweep.sigma_blocks, "tab:red", "J‡")):
        well = sigma < sweep.sigma_min
        ax.fill_between(x, 0, 1, where=well, color=color, alpha=0.08, transform=ax.get_xaxis_transform(),
                        label=rf"{name} well ($\sigma_r < \sigma_{{min}}$)")
    ax.axvline(sweep.singular_angle_deg, color="0.4", lw=0.8)
    finite = np.r_[sweep.norm_pseudo_inverse, sweep.norm_approx_pseudo_inverse]
    finite = finite[np.isfinite(finite) & (finite > 0)]
    ax.set_ylim(0.5 * finite.min(), 10 * finite.max())
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel(f"$q_{sweep.joint}$ (deg)")
    ax.set_ylabel("2-norm")
    ax.set_title(
        f"Figure {figure}: near the {TITLES[sweep.kind]} singularity "
        f"($\\sigma_{{min}}$ = {sweep.sigma_min:g}); J‡ well {sweep.well_width_deg:.1f}°"
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, which="both", alpha=0.25)
    return finish(fig, path)
