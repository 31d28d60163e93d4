"""Rigid-body dynamics of fixed-base robots: the interface every model offers
(:class:`Dynamics`) and its Pinocchio implementation for any URDF (:class:`RobotDynamics`).
The paper's closed-form model, eq. (28), is :class:`adsmc.PaperTwoDof` (:mod:`adsmc.paper`)."""

from .base import Dynamics
from .robot import RobotDynamics

__all__ = ["Dynamics", "RobotDynamics"]
