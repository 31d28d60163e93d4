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
from .trajectories import MultiSine, Quintic, Reference, Sinusoid, Spline

__all__ = [
    "Disturbance",
    "Friction",
    "MuJoCoPlant",
    "MultiSine",
    "Plant",
    "Quintic",
    "Reference",
    "Result",
    "RigidBodyPlant",
    "Scenario",
    "Sensor",
    "Sinusoid",
    "Spline",
    "load_result",
    "metrics",
    "settling_time",
    "simulate",
]
