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

from ..checks import NONNEGATIVE, as_vector, per_joint
from ..errors import InputError

__all__ = ["Disturbance", "Friction", "evaluate_signal"]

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
        """The URDF's ``<dynamics damping friction>``."""
        return cls.of(robot, robot.damping, robot.friction)

    def torque(self, v: np.ndarray) -> np.ndarray:
        return -self.viscous * v - self.coulomb * np.sign(v)


def evaluate_signal(name: str, signal: Signal, t: float, q: np.ndarray, v: np.ndarray, size: int) -> np.ndarray:
    """``signal(t, q, v)`` checked: a finite vector of length ``size``, or a clear error."""
    try:
        value = signal(t, q, v)
    except Exception as error:  # a user's callable: report which one failed, and when
        raise InputError(f"disturbance {name} raised {type(error).__name__} at t = {t:g} s: {error}") from error
    return as_vector(f"disturbance {name}(t = {t:g} s)", value, size)
