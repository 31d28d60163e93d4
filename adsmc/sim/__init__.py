"""Simulation: references, what acts on the plant (disturbances, friction, the sensor),
plants, the closed loop, its record and metrics, and the :class:`Scenario` that bundles
a run's task."""

from .disturbances import Disturbance, Friction
from .metrics import metrics, settling_time
from .mujoco_plant import MuJoCoPlant
from .plants import Plant, RigidBodyPlant
from .result import Result, load_result
from .scenario import Scenario
from .sensors import Sensor
from .simulate import simulate
from .reference import FunctionReference, OffsetReference, Reference
from .trajectories import MultiSine, Quintic, Sinusoid, Spline
from .sampled import Trajectory
from .waypoints import Waypoints
from .cartesian import CartesianReference, frame_error
from .trajectory_file import read_trajectory

__all__ = [
    "CartesianReference",
    "Disturbance",
    "Friction",
    "FunctionReference",
    "MuJoCoPlant",
    "MultiSine",
    "OffsetReference",
    "Plant",
    "Quintic",
    "Reference",
    "Result",
    "RigidBodyPlant",
    "Scenario",
    "Sensor",
    "Sinusoid",
    "Spline",
    "Trajectory",
    "Waypoints",
    "frame_error",
    "load_result",
    "metrics",
    "read_trajectory",
    "settling_time",
    "simulate",
]
