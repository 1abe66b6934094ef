"""Figures 2.2–2.4: 2-norms of J† (solid), J‡ (dashed) and J⁻¹ (dotted) near each singularity."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from inertial_dr.studies.cirsse130.chapter2 import FIGURES, NormSweep

TITLES = {
    "hand_over_head": "Hand Over Head",
    "arm_fully_stretched": "Arm Fully Stretched",
    "wrist": "Wrist",
}


def norm_sweep_figure(sweep: NormSweep):
    """One of Figures 2.2–2.4 (log-scale y), with the J‡ and J† wells shaded."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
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
        f"Figure {FIGURES[sweep.kind]}: near the {TITLES[sweep.kind]} singularity "
        f"($\\sigma_{{min}}$ = {sweep.sigma_min:g}); J‡ well {sweep.well_width_deg:.1f}°"
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, which="both", alpha=0.25)
    return fig
