"""Named columns into pandas (an optional dependency, the ``data`` extra)."""

from __future__ import annotations

from inertial_dr.core.errors import MissingDependencyError


def dataframe(columns: dict):
    """A pandas DataFrame of named, equal-length columns.

    Parameters
    ----------
    columns : dict
        Column name → sequence (all of one length).

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    MissingDependencyError
        pandas is not installed (``pip install "inertial_dr[data]"``).
    """
    try:
        import pandas as pd
    except ImportError:
        raise MissingDependencyError('to_dataframe needs pandas: pip install "inertial_dr[data]"') from None
    return pd.DataFrame(columns)
