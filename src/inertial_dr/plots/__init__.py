"""Matplotlib figures. This subpackage is the only place that imports matplotlib;
nothing else in the library imports it. One module per topic (chapter2, chapter5, stability)."""

import matplotlib

matplotlib.use("Agg")  # files, not windows: figures are written by scripts and the CLI
