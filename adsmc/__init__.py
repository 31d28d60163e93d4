"""adsmc: the adaptive disturbance-observer-based exponential sliding mode controller of
Liu, Liu and Sheng (2020) for any fixed-base robot, on Pinocchio's rigid-body dynamics."""

from .controllers import ADSMC, ClassicSMC, ComputedTorque, Controller, GainError
from .disturbances import Disturbance, Friction, Sensor, paper_disturbance
from .dynamics import Dynamics, PaperTwoDof, RobotDynamics
from .errors import (
    AdsmcError,
    InputError,
    MissingDependencyError,
    ModelError,
    NotPositiveDefiniteError,
    OutputError,
    RobotFileError,
    RobotNotFoundError,
    StudyError,
    UnknownRobotError,
)
from .robots import bundled_robots, load_robot
from .simulate import Result, SimulationError, simulate
from .sweep import Study, SweepResult, sweep
from .trajectories import MultiSine, Quintic, Reference, Sinusoid, Spline, TrajectoryError

__version__ = "0.1.0"

__all__ = [
    "ADSMC",
    "AdsmcError",
    "ClassicSMC",
    "ComputedTorque",
    "Controller",
    "Disturbance",
    "Dynamics",
    "Friction",
    "GainError",
    "InputError",
    "MissingDependencyError",
    "ModelError",
    "MultiSine",
    "NotPositiveDefiniteError",
    "OutputError",
    "PaperTwoDof",
    "Quintic",
    "Reference",
    "Result",
    "RobotDynamics",
    "RobotFileError",
    "RobotNotFoundError",
    "Sensor",
    "SimulationError",
    "Sinusoid",
    "Spline",
    "Study",
    "StudyError",
    "SweepResult",
    "TrajectoryError",
    "UnknownRobotError",
    "bundled_robots",
    "load_robot",
    "paper_disturbance",
    "simulate",
    "sweep",
]
