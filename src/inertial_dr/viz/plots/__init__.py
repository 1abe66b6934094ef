"""Matplotlib figures. This subpackage is the only place that imports matplotlib;
nothing else in the library imports it. One module per topic (chapter2, chapter5, stability)."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files, not windows: figures are written by scripts and the CLI

import matplotlib.pyplot as plt  # noqa: E402

from inertial_dr.core.files import atomic_write_bytes  # noqa: E402


def save_figure(fig, path: str | Path, dpi: int = 130) -> Path:
    """Write a figure atomically (format from the suffix, default PNG) and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip(".") or "png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
