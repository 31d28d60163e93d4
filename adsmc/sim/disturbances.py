"""What acts on the plant besides the controller: the matched and mismatched
disturbances (any callables; the paper's are :func:`adsmc.paper_disturbance`) and joint
friction.

Plant (2) with friction: ``q' = v + d1(t, q, v)`` (d1 mismatched [rad/s]),
``v' = M^-1 (tau - n(q, v) + tau_friction(v)) + d2(t, q, v)`` (d2 matched [rad/s^2]).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..checks import NONNEGATIVE, as_vector, per_joint, shown
from ..errors import InputError

__all__ = ["Disturbance", "Friction", "evaluate_signal", "plant_friction"]

Signal = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Disturbance:
    """``d1`` (mismatched, in q' = v + d1 [rad/s]) and ``d2`` (matched, added to v'
    [rad/s^2]): callables ``(t, q, v) -> array of length nv``, or None.

    Raises
    ------
    InputError
        ``d1`` or ``d2`` is neither None nor callable.
    """

    d1: Signal | None = None
    d2: Signal | None = None

    def __post_init__(self):
        for name in ("d1", "d2"):
            value = getattr(self, name)
            if value is not None and not callable(value):
                raise InputError(f"disturbance {name} must be a callable (t, q, v) -> array or None, got {type(value).__name__}")


@dataclass(frozen=True)
class Friction:
    """Joint friction torque ``-viscous v - coulomb sgn(v)`` [N·m]: viscous [N·m·s/rad],
    coulomb [N·m], each a number or one per joint (>= 0)."""

    viscous: np.ndarray
    coulomb: np.ndarray

    @classmethod
    def of(cls, robot, viscous=0.0, coulomb=0.0) -> "Friction":
        """Friction on ``robot``'s joints.

        Raises
        ------
        InputError
            A coefficient is negative, not finite or of the wrong length.
        """
        return cls(per_joint("viscous", viscous, robot.nv, NONNEGATIVE, "N m s/rad"),
                   per_joint("coulomb", coulomb, robot.nv, NONNEGATIVE, "N m"))

    @classmethod
    def from_urdf(cls, robot) -> "Friction":
        """The robot's file's: a URDF's ``<dynamics damping friction>``, an MJCF's joint
        ``damping`` and ``frictionloss``."""
        return cls.of(robot, robot.damping, robot.friction)

    def __add__(self, other: "Friction") -> "Friction":
        """Both frictions acting together."""
        return Friction(self.viscous + other.viscous, self.coulomb + other.coulomb)

    def torque(self, v: np.ndarray) -> np.ndarray:
        return -self.viscous * v - self.coulomb * np.sign(v)


def plant_friction(plant, friction, file_friction: bool) -> tuple:
    """The friction a plant feels, and what of it comes from the robot's file: the file's
    damping and friction (with ``file_friction``, or ``friction == "urdf"``) and
    ``friction`` (a Friction, or None) together.

    Returns
    -------
    (Friction or None, dict)
        The friction (None where there is none), and the file's terms that act, by name
        (``damping``, ``friction``: one value per joint; where the file declares some).

    Raises
    ------
    InputError
        ``friction`` is not None, "urdf" or a Friction of the plant's joints.
    """
    urdf = isinstance(friction, str) and friction == "urdf"
    if friction is not None and not urdf and not isinstance(friction, Friction):
        raise InputError(f"friction must be None, 'urdf' or an adsmc Friction, got {shown(friction)}")
    if isinstance(friction, Friction) and friction.viscous.shape != (plant.nv,):
        raise InputError(f"friction has {friction.viscous.size} joints, the robot nv = {plant.nv}")
    declared = (file_friction or urdf) and (np.any(plant.damping) or np.any(plant.friction))
    terms = ([Friction.from_urdf(plant)] if declared else []) + ([friction] if isinstance(friction, Friction) else [])
    acting = {name: values.tolist() for name, values in (("damping", plant.damping), ("friction", plant.friction))
              if declared and np.any(values)}
    return (sum(terms[1:], terms[0]) if terms else None), acting


def evaluate_signal(name: str, signal: Signal, t: float, q: np.ndarray, v: np.ndarray, size: int) -> np.ndarray:
    """``signal(t, q, v)`` checked: a finite vector of length ``size``, or a clear error."""
    try:
        value = signal(t, q, v)
    except Exception as error:  # a user's callable: report which one failed, and when
        raise InputError(f"disturbance {name} raised {type(error).__name__} at t = {t:g} s: {error}") from error
    return as_vector(f"disturbance {name}(t = {t:g} s)", value, size)
