"""The closed loop: scenario, schedule, sensor, plant, the loop itself and its result."""

from inertial_dr.sim.loop import DIVERGENCE_MARGIN, initial_configuration, load_cached, robot_for, simulate
from inertial_dr.sim.plant import INTEGRATORS, Plant, RigidBodyPlant
from inertial_dr.sim.result import SimResult, errors_from_poses
from inertial_dr.sim.scenario import Scenario
from inertial_dr.sim.schedule import Event, Schedule
from inertial_dr.sim.sensor import EndPointSensor, SensorModel

__all__ = ["DIVERGENCE_MARGIN", "INTEGRATORS", "EndPointSensor", "Event", "Plant", "RigidBodyPlant", "Scenario",
           "Schedule", "SensorModel", "SimResult", "errors_from_poses", "initial_configuration", "load_cached", "robot_for",
           "simulate"]
