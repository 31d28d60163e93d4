"""Dynamics models: Pinocchio for any fixed-base URDF, and the paper's eq. (28)."""

from .base import Dynamics
from .paper import FORMS, PaperTwoDof, table1
from .robot import RobotDynamics

__all__ = ["FORMS", "Dynamics", "PaperTwoDof", "RobotDynamics", "table1"]
