"""Matplotlib figures. This subpackage is the only place that imports matplotlib;
nothing else in the library imports it. One module per topic (chapter2, chapter5, stability).

Every plot function returns a `matplotlib.figure.Figure` built without pyplot, so
importing this package leaves matplotlib's backend alone (a notebook's inline plots keep
working: a returned figure displays as the cell's value) and a script on a machine without
a display draws and saves figures all the same. Pass ``path`` to also write the figure.
"""

from __future__ import annotations

import io
from pathlib import Path

from matplotlib.figure import Figure

from inertial_dr.core.files import atomic_write_bytes

__all__ = ["finish", "save_figure"]


def save_figure(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write a figure atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to write.
    path : str or pathlib.Path
        Output file; the format follows its suffix (PNG without one). Parent folders are
        created.
    dpi : int, optional
        Resolution in dots per inch (default 130).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())


def finish(fig: Figure, path: str | Path | None) -> Figure:
    """Write ``fig`` to ``path`` if one is given; the last step of every plot function.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The finished figure.
    path : str, pathlib.Path or None
        Where to write it (see [`save_figure`][inertial_dr.viz.plots.save_figure]), or None to only return it.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig`` itself.
    """
    if path is not None:
        save_figure(fig, path)
    return fig
