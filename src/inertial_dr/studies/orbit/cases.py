"""The orbit cases: hold the tool fixed in inertial space while the bus is disturbed, as in the
report but on a free-floating spacecraft; and the measures of a run (momentum drift, the J*
residual, the tool's final error, the bus's attitude change).

The disturbances are the bus's attitude-control actuators, sized to the robot so that every arm
sees a comparable slew: a reaction-wheel torque is ``α I_zz`` with I_zz the whole system's
locked inertia about the bus's z at the start and α a target angular acceleration; a thruster's
force is ``a M`` with M the system's mass.

* ``slew``: the wheel turns the bus about its z at α = 0.25 rad/s² for 1 s, then brakes it for
  1 s (the momentum back to zero; 37° of bus yaw for a UR5 on the light bus; the report's
  step, in orbit);
* ``sine``: a wheel torque ``α I_zz cos(2π t / 4 s)`` about the bus's z (the bus's rate
  oscillates about zero; the report's sine);
* ``thruster``: a thruster on the bus's −y face fires along +x for 0.2 s at a = 0.1 m/s² (an
  impulse that leaves the system drifting and turning);
* ``reach``: no actuator; the law carries the tool 10 cm along inertial y in 2 s
  (the scenario's [`ToolPath`][inertial_dr.sim.reference.ToolPath] reference, which any law
  follows): the bus reacts to the arm, the law compensates, and the tool's error is taken against
  the moving target.

Each case is a [`Scenario`][inertial_dr.sim.scenario.Scenario] on a
[`FreeFloatingBase`][inertial_dr.bases.spacecraft.FreeFloatingBase], zero gravity, and the actuators stop
before the run ends so that the momentum drift can be measured on the free tail.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from inertial_dr.bases.spacecraft import FreeFloatingBase, ThrusterPulse, WheelTorque
from inertial_dr.core.checks import check_choice, check_number
from inertial_dr.core.errors import ConfigurationError
from inertial_dr.kinematics.generalized_jacobian import centroidal_momentum, generalized_jacobian, zero_momentum_base_map
from inertial_dr.robots import Robot
from inertial_dr.robots.spacecraft import SPACECRAFT_JOINT, bus_body
from inertial_dr.sim.integrators import DEFAULT_INTEGRATOR
from inertial_dr.sim.result import SimResult
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.reference import ToolPath

#: The cases by name (module note), and the shortest run each needs (s).
CASES = {"slew": 3.0, "sine": 4.5, "thruster": 1.0, "reach": 2.5}
#: The case and the run length (s) when none are given: long enough for every case.
DEFAULT_CASE = "slew"
DEFAULT_DURATION_S = 5.0
#: The reach case's displacement (m, inertial coordinates, times the strength) and its duration (s).
REACH_DISPLACEMENT_M = np.array([0.0, 0.1, 0.0])
REACH_DURATION_S = 2.0
#: Target bus acceleration of the wheel cases (rad/s²) and the thruster's (m/s²).
WHEEL_ALPHA = 0.25
THRUSTER_ACCELERATION = 0.1


def _actuators(robot: Robot, case: str, duration_s: float, strength: float) -> tuple:
    model, data = robot.model, robot.model.createData()
    q0 = robot.nominal_q
    M = pin.crba(model, data, q0)
    yaw = robot.base_v[5]  # the bus's ω_z
    torque = strength * WHEEL_ALPHA * M[yaw, yaw]
    if case == "slew":
        return (WheelTorque(0.5, 1.0, [0, 0, torque]), WheelTorque(1.5, 1.0, [0, 0, -torque]))
    if case == "reach":
        return ()
    if case == "sine":  # whole periods, ending at least 0.5 s before the run does
        periods = max(1, int((duration_s - 0.5) // 4.0))
        return (WheelTorque(0.0, 4.0 * periods, [0, 0, torque], period_s=4.0, phase_rad=np.pi / 2),)
    mass = pin.computeTotalMass(model)
    half_width = bus_body(robot).size_m[1] / 2
    return (ThrusterPulse(0.2, 0.2, [strength * THRUSTER_ACCELERATION * mass, 0, 0], [0.0, -half_width, 0.0]),)


def orbit_scenario(robot: Robot, case: str, law, duration_s: float, law_jacobian: str = "generalized",
                   integrator: str = DEFAULT_INTEGRATOR, theta0=None, strength: float = 1.0,
                   servo_inertia: str = "auto") -> Scenario:
    """One orbit case on ``robot``.

    Parameters
    ----------
    robot : Robot
        An arm on a spacecraft bus (``load_robot(..., base="spacecraft")`` or ``"microsat"``).
    case : str
        A key of [`CASES`][inertial_dr.studies.orbit.cases.CASES].
    law : KinematicLaw or None
        None: no rejection.
    duration_s : float
        s, at least ``CASES[case]``.
    law_jacobian : {"generalized", "fixed"}
        The Jacobian the law inverts.
    integrator : str
        One of [`INTEGRATORS`][inertial_dr.sim.integrators.INTEGRATORS].
    theta0 : array_like, optional
        The arm's start (default its nominal pose).
    strength : float
        Scales the actuators' torque or force (> 0).
    servo_inertia : {"auto", "diagonal", "full"}
        The arm servo's inertia scaling (``Scenario.servo_inertia``).

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigurationError
        An unknown case, a run too short for it, or a robot not on a spacecraft.
    """
    check_choice(case, tuple(CASES), "case")
    duration_s = check_number(duration_s, "duration_s", positive=True)
    strength = check_number(strength, "strength", positive=True)
    if duration_s < CASES[case]:
        raise ConfigurationError(f"the {case!r} case needs at least {CASES[case]:g} s, got {duration_s:g} s")
    if robot.base_joints != (SPACECRAFT_JOINT,):
        raise ConfigurationError(f"{robot.name} is not on a spacecraft: load it with base='spacecraft' or 'microsat'")
    base = FreeFloatingBase(eta0=robot.nominal_q[robot.base_q], actuators=_actuators(robot, case, duration_s, strength),
                            law_jacobian=law_jacobian)
    reference = ToolPath(strength * REACH_DISPLACEMENT_M, REACH_DURATION_S) if case == "reach" else None
    return Scenario(duration_s=duration_s, base=base, law=law, robot=robot.name, reference=reference,
                    integrator=integrator, theta0=theta0, servo_inertia=servo_inertia, name=f"{case}/{law_jacobian}")


def actuators_end_s(base: FreeFloatingBase) -> float:
    """When the last actuator stops (0 for none), s.

    Parameters
    ----------
    base : FreeFloatingBase

    Returns
    -------
    float
    """
    return max((a.start_s + a.duration_s for a in base.actuators), default=0.0)


def momentum_drift(robot: Robot, result: SimResult, after_s: float = 0.0) -> dict:
    """How far the momentum about the centre of mass moved over the logged samples after
    ``after_s`` (where nothing external acts), relative to the largest momentum the arm's joint
    motion carries over the run, max ‖A_m q̇_m‖ (linear and angular apart; the larger ratio is
    reported).

    Parameters
    ----------
    robot : Robot
    result : SimResult
    after_s : float
        Start of the actuator-free tail, s.

    Returns
    -------
    dict
        ``drift_rel`` (the larger of the two ratios), ``drift_linear`` (kg·m/s),
        ``drift_angular`` (kg·m²/s), ``scale_linear``, ``scale_angular``.

    Raises
    ------
    ConfigurationError
        No logged sample after ``after_s``.
    """
    model, data = robot.model, robot.model.createData()
    tail = np.flatnonzero(result.t >= after_s)
    if tail.size == 0:
        raise ConfigurationError(f"no logged sample after {after_s:g} s to measure the momentum on")
    h = np.array([centroidal_momentum(model, data, result.q[k], result.v[k]) for k in tail])
    scale = np.zeros(2)
    for q, v in zip(result.q, result.v):
        hm = pin.computeCentroidalMap(model, data, q)[:, robot.arm_v] @ v[robot.arm_v]
        scale = np.maximum(scale, [np.linalg.norm(hm[:3]), np.linalg.norm(hm[3:])])
    dh = h - h[0]
    drift = np.array([np.linalg.norm(dh[:, :3], axis=1).max(), np.linalg.norm(dh[:, 3:], axis=1).max()])
    rel = drift / np.maximum(scale, np.finfo(float).tiny)
    return {"drift_rel": float(rel.max()), "drift_linear": float(drift[0]), "drift_angular": float(drift[1]),
            "scale_linear": float(scale[0]), "scale_angular": float(scale[1])}


def jstar_residual(robot: Robot, result: SimResult) -> float:
    """max over the samples of ‖V_tool − (J* q̇_m + J_b A_b⁻¹ h_G)‖ / max ‖V_tool‖: the simulated
    tool twist against the one J* and the momentum predict (at zero momentum, J* q̇_m alone).

    Parameters
    ----------
    robot : Robot
    result : SimResult

    Returns
    -------
    float
        Relative; 0 for a run whose tool never moved.
    """
    model, data = robot.model, robot.model.createData()
    fid = robot.frame_id(robot.roles.tool)
    worst, largest = 0.0, 0.0
    for q, v in zip(result.q, result.v):
        base_map = zero_momentum_base_map(model, data, q, robot.base_v, robot.arm_v)
        A_b = data.Ag[:, robot.base_v]
        h = data.Ag @ v
        pin.forwardKinematics(model, data, q, v)
        twist = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        predicted = (J[:, robot.arm_v] + J[:, robot.base_v] @ base_map) @ v[robot.arm_v] \
            + J[:, robot.base_v] @ np.linalg.solve(A_b, h)
        worst, largest = max(worst, np.abs(twist - predicted).max()), max(largest, np.abs(twist).max())
    return 0.0 if largest == 0 else worst / largest


def base_attitude_change(robot: Robot, result: SimResult) -> np.ndarray:
    """The bus's rotation angle from its start at each sample, rad.

    Parameters
    ----------
    robot : Robot
    result : SimResult

    Returns
    -------
    numpy.ndarray, shape (N,)
    """
    quat = result.q[:, robot.base_q][:, 3:]
    R0 = pin.Quaternion(quat[0]).toRotationMatrix()
    return np.array([np.linalg.norm(pin.log3(pin.Quaternion(x).toRotationMatrix() @ R0.T)) for x in quat])


def kinematic_loop_eigenvalues(robot: Robot, law, jacobian: str, q=None) -> np.ndarray:
    """Eigenvalues of J* G: the kinematic loop's gain matrix on orbit (the tool's inertial
    response J* to the law's step G = ∂Δθ_d/∂e, Eq. 3.6 linearised), at ``q``. The law on J* has
    J* G = I where J* is well-conditioned; the fixed-base law has J* J⁻¹.

    Parameters
    ----------
    robot : Robot
        An arm on a free-flyer bus.
    law : KinematicLaw
    jacobian : {"generalized", "fixed"}
        The Jacobian the law inverts.
    q : array_like, shape (nq,), optional
        Default the nominal configuration.

    Returns
    -------
    numpy.ndarray of complex, shape (6,)
    """
    q = robot.nominal_q if q is None else robot.check_q(q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    bound = law.bind(robot, q, data.oMf[robot.frame_id(robot.roles.tool)].homogeneous)
    bound.use_jacobian(jacobian)
    G = bound.linearization(q[robot.arm_q].copy())
    return np.linalg.eigvals(generalized_jacobian(robot, q) @ G)


def run_measures(robot: Robot, scenario: Scenario, result: SimResult) -> dict:
    """The keys ``space.json`` reports for one run.

    Parameters
    ----------
    robot : Robot
    scenario : Scenario
        The run's scenario (its base's actuators fix the free tail).
    result : SimResult

    Returns
    -------
    dict
        ``momentum_drift_rel``, ``jstar_residual``, ``final_position_error_m``,
        ``final_angle_error_rad``, ``base_attitude_change_rad`` (the largest over the run), and
        ``max_position_error_m``, ``max_angle_error_rad``, ``momentum`` (the drift's parts).
    """
    drift = momentum_drift(robot, result, actuators_end_s(scenario.base))
    attitude = base_attitude_change(robot, result)
    err = result.error  # against the moving target in the reach case
    return {"momentum_drift_rel": drift["drift_rel"], "jstar_residual": jstar_residual(robot, result),
            "final_position_error_m": float(np.linalg.norm(err[-1, :3])), "final_angle_error_rad": float(err[-1, 3]),
            "base_attitude_change_rad": float(attitude.max()),
            "max_position_error_m": float(np.linalg.norm(err[:, :3], axis=1).max()),
            "max_angle_error_rad": float(err[:, 3].max()), "momentum": drift}
