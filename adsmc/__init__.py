"""adsmc: the adaptive disturbance-observer-based exponential sliding mode controller of
Liu, Liu and Sheng (2020) for any fixed-base robot, on Pinocchio's rigid-body dynamics."""

from .controllers import ADSMC, ClassicSMC, ComputedTorque, Controller, GainError
from .dynamics import Dynamics, PaperTwoDof, RobotDynamics
from .errors import (
    AdsmcError,
    InputError,
    ModelError,
    NotPositiveDefiniteError,
    OutputError,
    RobotFileError,
    RobotNotFoundError,
    UnknownRobotError,
)
from .robots import bundled_robots, load_robot

__version__ = "0.1.0"

__all__ = [
    "ADSMC",
    "AdsmcError",
    "ClassicSMC",
    "ComputedTorque",
    "Controller",
    "Dynamics",
    "GainError",
    "InputError",
    "ModelError",
    "NotPositiveDefiniteError",
    "OutputError",
    "PaperTwoDof",
    "RobotDynamics",
    "RobotFileError",
    "RobotNotFoundError",
    "UnknownRobotError",
    "bundled_robots",
    "load_robot",
]
