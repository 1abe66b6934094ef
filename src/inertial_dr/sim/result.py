"""A closed-loop run as arrays (:class:`SimResult`), saved and loaded atomically as ``.npz``."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
from inertial_dr.core.files import atomic_write
from inertial_dr.kinematics.attitude import rotation_angles

_ARRAYS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "T_0_E_desired", "error", "delta_theta_d")


@dataclass(frozen=True, eq=False)
class SimResult:
    """A run as arrays, one row per logged sensor sample.

    ``error`` is (N, 4): X, Y, Z of the actual minus the desired end-effector position (m,
    frame 0) and the equivalent angle φ_e ≥ 0 of ΔR (rad, Eq. 5.1).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    q_setpoint: np.ndarray
    T_0_E: np.ndarray
    T_0_E_desired: np.ndarray
    error: np.ndarray
    delta_theta_d: np.ndarray
    meta: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.t.size

    def save(self, path: str | Path) -> Path:
        """Write an .npz atomically: an interrupted save leaves no half-written file."""
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        meta = json.dumps(self.meta)

        def write(f):
            np.savez_compressed(f, meta=np.array(meta), **arrays)

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        path = Path(path)
        if not path.is_file():
            raise ResultFileNotFoundError(f"no saved run at {path}")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in _ARRAYS + ("meta",) if k not in z.files]
                if missing:
                    raise ConfigurationError(f"{path} is not a saved SimResult (missing {missing})")
                arrays = {k: z[k] for k in _ARRAYS}
                meta = json.loads(str(z["meta"]))
        except ConfigurationError:
            raise
        except (OSError, ValueError, zipfile.BadZipFile) as exc:
            raise ConfigurationError(f"cannot read {path} as a saved SimResult: {exc}") from None
        return cls(meta=meta, **arrays)


def errors_from_poses(T_0_E: np.ndarray, T_0_E_desired: np.ndarray) -> np.ndarray:
    """(N, 4) [X, Y, Z, φ_e]: position of actual minus desired, equivalent angle of ΔR = R_d Rᵀ."""
    dp = T_0_E[:, :3, 3] - T_0_E_desired[:3, 3]
    dR = T_0_E_desired[:3, :3] @ np.swapaxes(T_0_E[:, :3, :3], -1, -2)
    return np.column_stack([dp, rotation_angles(dR)])


class Log:
    """Preallocated log buffers of ``n`` rows; ``result()`` gives the rows written as a SimResult."""

    def __init__(self, n: int, nq: int, nv: int, n_arm: int, T_des: np.ndarray, meta: dict):
        self.t = np.empty(n)
        self.q = np.empty((n, nq))
        self.v = np.empty((n, nv))
        self.tau = np.empty((n, nv))
        self.sp = np.empty((n, nq))
        self.T = np.empty((n, 4, 4))
        self.dth = np.empty((n, n_arm))
        self.k = 0
        self.T_des = T_des
        self.meta = meta

    @staticmethod
    def row_bytes(nq: int, nv: int, n_arm: int) -> int:
        """Bytes one logged row takes (to bound a run's memory before allocating)."""
        return 8 * (1 + 2 * nq + 2 * nv + 16 + n_arm)

    def result(self) -> SimResult:
        k = self.k
        T = self.T[:k]
        return SimResult(t=self.t[:k].copy(), q=self.q[:k].copy(), v=self.v[:k].copy(), tau=self.tau[:k].copy(),
                         q_setpoint=self.sp[:k].copy(), T_0_E=T.copy(), T_0_E_desired=self.T_des.copy(),
                         error=errors_from_poses(T, self.T_des), delta_theta_d=self.dth[:k].copy(),
                         meta=dict(self.meta))

