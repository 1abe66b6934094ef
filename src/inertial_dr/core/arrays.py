"""Small array helpers shared by the hot paths."""

from __future__ import annotations

import numpy as np


def as_slice(index: np.ndarray):
    """A contiguous index array as a slice (views, no fancy-indexing copies), else unchanged.

    Parameters
    ----------
    index : numpy.ndarray of int, shape (n,)
        Indices, e.g. a joint group's columns of v.

    Returns
    -------
    slice or numpy.ndarray
        ``slice(index[0], index[0] + n)`` when the indices are consecutive and increasing,
        else ``index`` itself.
    """
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index
