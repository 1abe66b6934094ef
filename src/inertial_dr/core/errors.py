"""One exception hierarchy for the toolkit.

Every error subclasses [`InertialDRError`][inertial_dr.core.errors.InertialDRError] *and* the builtin a caller would
naturally catch (``ValueError`` for bad values and shapes, ``KeyError`` for
unknown names, ``FileNotFoundError`` for missing files), so both
``except InertialDRError`` and ``except ValueError`` work.
"""

from __future__ import annotations

import numpy as np


class InertialDRError(Exception):
    """Base class of every error raised by inertial_dr."""


class ShapeError(InertialDRError, ValueError):
    """An array has the wrong shape, or contains NaN/inf."""


class UnknownFrameError(InertialDRError, KeyError):
    """A frame or joint name is not in the model."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""


class URDFError(InertialDRError, ValueError):
    """A URDF file is malformed or does not describe a usable robot."""


class ModelFileNotFoundError(InertialDRError, FileNotFoundError):
    """The URDF file given does not exist."""


class ResultFileNotFoundError(InertialDRError, FileNotFoundError):
    """A saved run (.npz) to load does not exist."""


class NotSphericalWristError(InertialDRError, ValueError):
    """J‡ needs a block lower-triangular Jacobian (spherical wrist)."""


class SingularMatrixError(InertialDRError, np.linalg.LinAlgError):
    """An exact inverse was asked for a (numerically) singular matrix."""


class ConfigurationError(InertialDRError, ValueError):
    """A scenario, gain or option is outside its valid range."""


class SimulationDivergedError(InertialDRError, RuntimeError):
    """A closed-loop run diverged; ``partial`` holds the result up to the failure.

    Parameters
    ----------
    message : str
        What diverged, and when.
    partial : inertial_dr.sim.result.SimResult, optional
        The run up to the last logged sample.
    time_s : float, optional
        Simulated time of the divergence (s).
    """

    def __init__(self, message: str, partial=None, time_s: float | None = None):
        super().__init__(message)
        self.partial = partial
        self.time_s = time_s


class ViewerError(InertialDRError, RuntimeError):
    """The 3-D viewer's server could not start (busy port, bad host) or stopped answering."""


class MissingDependencyError(InertialDRError, ImportError):
    """An optional dependency a function needs is not installed (the message says how to add it)."""


class MainGuardError(InertialDRError, SystemExit):
    """A script started worker processes at import time, without ``if __name__ == "__main__":``.

    Each spawned worker imports the script and would run it again, so the program cannot go
    on: the error is also a ``SystemExit``, and a script stops with its one-line message rather
    than a traceback (``except InertialDRError`` still catches it).

    Parameters
    ----------
    message : str
        What happened and where the guard goes.
    """

    def __init__(self, message: str):
        super().__init__(message)
        self.code = message  # what the interpreter prints, on its own line, when it exits


class UnstableGainWarning(UserWarning):
    """A control gain violates a stability bound (the run still proceeds)."""
