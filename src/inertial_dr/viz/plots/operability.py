"""Operability maps: the share of time the tool is held within tolerance, per sea state, and how
its estimate converges with the simulated duration."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from inertial_dr.viz.plots import finish

__all__ = ["convergence_plot", "operability_heatmaps"]


def operability_heatmaps(panels, path: str | Path | None = None,
                         label: str = "time within tolerance (%)") -> Figure:
    """One heat map per panel of a percentage over (Tp, Hs), each cell with its own text.

    Parameters
    ----------
    panels : sequence of (str, array_like, array_like, array_like, sequence)
        (title, hs_m (A,), tp_s (B,), the coloured value in % (A, B), text (A, B) of str).
    path : str, pathlib.Path or None, optional
        Also write the figure here (atomically; format from the suffix).
    label : str
        The colour bar's label.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per panel, in a row of up to three.
    """
    n = max(1, len(panels))
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.6 * cols, 3.8 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    image = None
    for ax, (title, hs, tp, pct, text) in zip(axes, panels):
        hs, tp, pct = np.asarray(hs, dtype=float), np.asarray(tp, dtype=float), np.asarray(pct, dtype=float)
        image = ax.imshow(pct, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=100.0, aspect="auto")
        ax.set_xticks(range(tp.size), [f"{v:g}" for v in tp])
        ax.set_yticks(range(hs.size), [f"{v:g}" for v in hs])
        ax.set_xlabel("Tp (s)")
        ax.set_ylabel("Hs (m)")
        ax.set_title(title, fontsize=10)
        for i in range(hs.size):
            for j in range(tp.size):
                ax.text(j, i, text[i][j], ha="center", va="center", fontsize=7)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=list(axes[:len(panels)]), label=label, shrink=0.9)
    return finish(fig, path)


def convergence_plot(panels, required_pct: float, path: str | Path | None = None) -> Figure:
    """Per panel, each cell's estimate (line) and 90 % interval (band) against the simulated
    duration behind it, with the requirement.

    Parameters
    ----------
    panels : sequence of (str, sequence of (str, array_like, array_like, array_like, array_like))
        (title, lines): each line (label, hours (k,), estimate (k,), low (k,), high (k,)), in %.
    required_pct : float
        Drawn as a horizontal line.
    path : str, pathlib.Path or None, optional
        Also write the figure here.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = max(1, len(panels))
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.8 * cols, 3.8 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, (title, lines) in zip(axes, panels):
        for label, hours, est, low, high in lines:
            (line,) = ax.plot(hours, est, marker=".", linewidth=1, label=label)
            ax.fill_between(hours, low, high, color=line.get_color(), alpha=0.12, linewidth=0)
        ax.axhline(required_pct, color="k", linestyle="--", linewidth=0.8)
        ax.set_ylim(0.0, 101.0)
        ax.set_xlabel("simulated sea state (h)")
        ax.set_ylabel("time within tolerance (%)")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=6, ncol=2, loc="lower left")
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    return finish(fig, path)
