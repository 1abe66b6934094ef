"""A closed-loop run as arrays ([`SimResult`][inertial_dr.sim.result.SimResult]), saved and loaded atomically as ``.npz``."""

from __future__ import annotations

import json
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError
from inertial_dr.core.tables import dataframe
from inertial_dr.core.files import atomic_write
from inertial_dr.core.csv_files import write_sidecar
from inertial_dr.core.inputs import npz_headers
from inertial_dr.kinematics.attitude import rotation_angles

_ARRAYS = ("t", "q", "v", "tau", "q_setpoint", "T_0_E", "T_0_E_desired", "error", "delta_theta_d")


@dataclass(frozen=True, eq=False)
class SimResult:
    """A run as arrays, one row per logged sensor sample (N rows).

    Parameters
    ----------
    t : numpy.ndarray, shape (N,)
        Sample times, s.
    q, v : numpy.ndarray, shape (N, nq), (N, nv)
        Configuration and velocity (base and arm).
    tau : numpy.ndarray, shape (N, nv)
        Joint torques/forces held at the sample (N·m, N).
    q_setpoint : numpy.ndarray, shape (N, nq)
        The servo setpoints.
    T_0_E : numpy.ndarray, shape (N, 4, 4)
        True tool poses in frame 0.
    T_0_E_desired : numpy.ndarray, shape (4, 4)
        The desired tool pose (the start pose).
    error : numpy.ndarray, shape (N, 4)
        X, Y, Z of the actual minus the desired end-effector position (m, frame 0) and the
        equivalent angle φ_e ≥ 0 of ΔR (rad, Eq. 5.1).
    delta_theta_d : numpy.ndarray, shape (N, n_arm)
        The law's latest Δθ_d (rad, or m for a prismatic joint).
    meta : dict
        JSON-serialisable: the scenario, robot, column names and provenance.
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

    def columns(self) -> dict[str, np.ndarray]:
        """The run as named columns of equal length (SI units in the names): time, the four errors,
        the tool position, and per coordinate q, v, τ, the setpoint and Δθ_d.

        Returns
        -------
        dict of str to numpy.ndarray, each shape (N,)
        """
        q_names = self.meta.get("q_names") or [f"{i}" for i in range(self.q.shape[1])]
        v_names = self.meta.get("v_names") or [f"{i}" for i in range(self.v.shape[1])]
        arm_names = self.meta.get("arm_v_names") or [f"{i}" for i in range(self.delta_theta_d.shape[1])]
        cols = {"t_s": self.t, "error_x_m": self.error[:, 0], "error_y_m": self.error[:, 1],
                "error_z_m": self.error[:, 2], "error_phi_rad": self.error[:, 3],
                "tool_x_m": self.T_0_E[:, 0, 3], "tool_y_m": self.T_0_E[:, 1, 3], "tool_z_m": self.T_0_E[:, 2, 3]}
        for prefix, names, arr in (("q", q_names, self.q), ("v", v_names, self.v), ("tau", v_names, self.tau),
                                   ("setpoint", q_names, self.q_setpoint), ("dtheta", arm_names, self.delta_theta_d)):
            cols.update({f"{prefix}_{n}": arr[:, i] for i, n in enumerate(names)})
        return cols

    def to_dataframe(self):
        """The run as a pandas DataFrame, one row per logged sample ([`columns`][inertial_dr.sim.result.SimResult.columns]).

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        MissingDependencyError
            pandas is not installed (``pip install "inertial_dr[data]"``).
        """
        return dataframe(self.columns())

    def to_time_response(self, outputs: str = "error"):
        """The run as python-control's ``TimeResponseData``, for its plotting and analysis tools
        (``response.plot()``, ``response.to_pandas()``).

        Parameters
        ----------
        outputs : {"error", "q"}
            The outputs: ``"error"`` the tool's pose error X, Y, Z (m) and φ_e (rad), as
            [`error`][inertial_dr.sim.result.SimResult]; ``"q"`` the configuration.

        Returns
        -------
        control.TimeResponseData
            ``time`` is [`t`][inertial_dr.sim.result.SimResult]; ``outputs`` as chosen (one row per
            output); ``inputs`` the joint torques τ (one row per velocity coordinate); ``states``
            q stacked over v. Labels are the columns' names of
            [`columns`][inertial_dr.sim.result.SimResult.columns]; ``sysname`` the scenario's name.

        Raises
        ------
        ConfigurationError
            ``outputs`` is neither ``"error"`` nor ``"q"``.
        """
        import control

        if outputs not in ("error", "q"):
            raise ConfigurationError(f'to_time_response: outputs must be "error" or "q", got {outputs!r}')
        q_names = self.meta.get("q_names") or [f"{i}" for i in range(self.q.shape[1])]
        v_names = self.meta.get("v_names") or [f"{i}" for i in range(self.v.shape[1])]
        if outputs == "error":
            y, y_labels = self.error.T, ["error_x_m", "error_y_m", "error_z_m", "error_phi_rad"]
        else:
            y, y_labels = self.q.T, [f"q_{n}" for n in q_names]
        return control.TimeResponseData(
            self.t, y, states=np.vstack([self.q.T, self.v.T]), inputs=self.tau.T,
            output_labels=y_labels, state_labels=[f"q_{n}" for n in q_names] + [f"v_{n}" for n in v_names],
            input_labels=[f"tau_{n}" for n in v_names], sysname=self.meta.get("scenario", {}).get("name"),
            title=f"closed-loop run: {outputs}", issiso=False)

    def to_csv(self, path: str | Path) -> Path:
        """Write [`columns`][inertial_dr.sim.result.SimResult.columns] as a plain CSV (atomically), the header first, so
        ``pandas.read_csv(path)`` reads it; the provenance and the scenario go beside it in
        ``PATH.json`` ([`sidecar_path`][inertial_dr.core.csv_files.sidecar_path]).

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
            The file written.
        """
        cols = self.columns()
        data = np.column_stack(list(cols.values()))

        def write(f):
            f.write((",".join(cols) + "\n").encode())
            np.savetxt(f, data, delimiter=",", fmt="%.17g")

        write_sidecar(path, provenance=self.meta.get("provenance", {}), scenario=self.meta.get("scenario", {}))
        return atomic_write(path, write)

    def scenario(self):
        """The Scenario that produced this run (from ``meta["scenario"]``), to rerun it.

        Returns
        -------
        Scenario

        Raises
        ------
        ConfigurationError
            The result records no scenario, or the recorded one is invalid.
        """
        from inertial_dr.sim.scenario_file import scenario_from_dict

        if "scenario" not in self.meta:
            raise ConfigurationError("this result records no scenario")
        return scenario_from_dict(self.meta["scenario"])

    def save(self, path: str | Path) -> Path:
        """Write an .npz atomically: an interrupted save leaves no half-written file.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
            The file written.
        """
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        meta = json.dumps(self.meta)

        def write(f):
            np.savez_compressed(f, meta=np.array(meta), **arrays)

        return atomic_write(path, write)

    @classmethod
    def load(cls, path: str | Path) -> "SimResult":
        """Read a run written by [`save`][inertial_dr.sim.result.SimResult.save].

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        SimResult

        Raises
        ------
        ResultFileNotFoundError
            No file at ``path``.
        ConfigurationError
            The file is unreadable or damaged, lacks a SimResult's arrays, holds arrays of
            inconsistent shapes or more than ``core.inputs.MAX_ARCHIVE_BYTES``, or its meta is
            not a JSON object naming its robot and coordinates.
        """
        path = Path(path)
        _check_headers(path, npz_headers(path, "saved run"))  # shapes and sizes before any data is inflated
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in _ARRAYS}
                meta = json.loads(str(z["meta"]))
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            raise ConfigurationError(f"cannot read {path} as a saved SimResult: {exc}") from None
        except RecursionError:  # a meta of JSON arrays nested thousands deep
            raise ConfigurationError(f"cannot read {path} as a saved SimResult: its meta is nested too deeply") from None
        _check_meta(path, meta, arrays)
        return cls(meta=meta, **arrays)


def _check_headers(path: Path, headers: dict) -> None:
    """Refuse a saved run whose arrays are missing or of inconsistent shapes, from the headers."""
    missing = [k for k in _ARRAYS + ("meta",) if k not in headers]
    if missing:
        raise ConfigurationError(f"{path} is not a saved SimResult (missing {missing})")
    shape = {k: headers[k][0] for k in _ARRAYS}
    n = shape["t"][0] if len(shape["t"]) == 1 else -1
    sizes = {"nq": shape["q"][1:2], "nv": shape["v"][1:2], "n_arm": shape["delta_theta_d"][1:2]}
    nq, nv, na = (s[0] if s else -1 for s in sizes.values())
    expected = {"t": (n,), "q": (n, nq), "v": (n, nv), "tau": (n, nv), "q_setpoint": (n, nq), "T_0_E": (n, 4, 4),
                "T_0_E_desired": (4, 4), "error": (n, 4), "delta_theta_d": (n, na)}
    wrong = [f"{k} {shape[k]}" for k in _ARRAYS if shape[k] != expected[k] or -1 in expected[k]]
    if wrong:
        raise ConfigurationError(f"{path}: a saved SimResult's arrays are t (N,), q and q_setpoint (N, nq), v and tau "
                                 f"(N, nv), T_0_E (N, 4, 4), T_0_E_desired (4, 4), error (N, 4), delta_theta_d "
                                 f"(N, n_arm); got {', '.join(wrong)}")
    not_float = [k for k in _ARRAYS if headers[k][1].kind != "f"]
    if not_float or headers["meta"][0] != () or headers["meta"][1].kind != "U":
        raise ConfigurationError(f"{path}: a saved SimResult holds float arrays and a text meta; got "
                                 f"{', '.join(f'{k} {headers[k][1]}' for k in not_float + ['meta'])}")


def _check_meta(path: Path, meta, arrays: dict) -> None:
    """Refuse a meta that is not a JSON object, or that names its robot or coordinates wrongly."""
    if not isinstance(meta, dict):
        raise ConfigurationError(f"{path}: a saved SimResult's meta must be a JSON object, got {type(meta).__name__}")
    robot = meta.get("robot")
    if robot is not None and (not isinstance(robot, str) or not robot):
        raise ConfigurationError(f"{path}: meta robot must be a robot name or URDF path, got {robot!r}")
    for key, n in (("q_names", arrays["q"].shape[1]), ("v_names", arrays["v"].shape[1]),
                   ("arm_v_names", arrays["delta_theta_d"].shape[1])):
        names = meta.get(key)
        if names is not None and not (isinstance(names, list) and len(names) == n
                                      and all(isinstance(x, str) for x in names)):
            raise ConfigurationError(f"{path}: meta {key} must be a list of {n} names, got {names!r:.80}")


def errors_from_poses(T_0_E: np.ndarray, T_0_E_desired: np.ndarray) -> np.ndarray:
    """[X, Y, Z, φ_e] per pose: position of actual minus desired, equivalent angle of ΔR = R_d Rᵀ.

    Parameters
    ----------
    T_0_E : numpy.ndarray, shape (N, 4, 4)
        Actual tool poses.
    T_0_E_desired : numpy.ndarray, shape (4, 4) or (N, 4, 4)
        Desired tool pose (one, or one per pose: a moving reference).

    Returns
    -------
    numpy.ndarray, shape (N, 4)
        Position errors (m) and φ_e (rad).
    """
    dp = T_0_E[:, :3, 3] - T_0_E_desired[..., :3, 3]
    dR = T_0_E_desired[..., :3, :3] @ np.swapaxes(T_0_E[:, :3, :3], -1, -2)
    return np.column_stack([dp, rotation_angles(dR)])


class Log:
    """Preallocated log buffers of ``n`` rows; ``result()`` gives the rows written as a SimResult.

    Parameters
    ----------
    n : int
        Rows to allocate.
    nq, nv, n_arm : int
        Configuration, velocity and arm sizes.
    T_des : numpy.ndarray, shape (4, 4)
        Desired tool pose (the start of a moving reference).
    meta : dict
        Copied into the result.

    Attributes
    ----------
    T_ref : numpy.ndarray, shape (n, 4, 4), or None
        The reference at each logged instant, when it moves: the errors are taken against it.
    """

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
        self.T_ref = None
        self.meta = meta

    @staticmethod
    def row_bytes(nq: int, nv: int, n_arm: int) -> int:
        """Bytes one logged row takes (to bound a run's memory before allocating).

        Parameters
        ----------
        nq, nv, n_arm : int
            Configuration, velocity and arm sizes.

        Returns
        -------
        int
        """
        return 8 * (1 + 2 * nq + 2 * nv + 16 + n_arm)

    def result(self) -> SimResult:
        """The ``k`` rows written so far, copied, with their errors.

        Returns
        -------
        SimResult
        """
        k = self.k
        T = self.T[:k]
        return SimResult(t=self.t[:k].copy(), q=self.q[:k].copy(), v=self.v[:k].copy(), tau=self.tau[:k].copy(),
                         q_setpoint=self.sp[:k].copy(), T_0_E=T.copy(), T_0_E_desired=self.T_des.copy(),
                         error=errors_from_poses(T, self.T_des if self.T_ref is None else self.T_ref[:k]),
                         delta_theta_d=self.dth[:k].copy(),
                         meta=dict(self.meta))

