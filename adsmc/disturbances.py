"""What acts on the plant besides the controller: the paper's matched and mismatched
disturbances (or any callables), joint friction, and the sensor between plant and
controller.

Plant (2) with friction: ``q' = v + d1(t, q, v)`` (d1 mismatched [rad/s]),
``v' = M^-1 (tau - n(q, v) + tau_friction(v)) + d2(t, q, v)`` (d2 matched [rad/s^2]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .checks import as_vector
from .controllers.gains import per_joint
from .errors import InputError

__all__ = ["Disturbance", "Friction", "Sensor", "paper_disturbance"]

Signal = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Disturbance:
    """``d1`` (mismatched, in q' = v + d1) and ``d2`` (matched, added to v'): callables
    ``(t, q, v) -> array of length nv``, or None."""

    d1: Signal | None = None
    d2: Signal | None = None

    def __post_init__(self):
        for name in ("d1", "d2"):
            value = getattr(self, name)
            if value is not None and not callable(value):
                raise InputError(f"disturbance {name} must be a callable (t, q, v) -> array or None, got {type(value).__name__}")


def paper_disturbance(plant, d1_scale: float = 1.0, d2_scale: float = 1.0, frequency: float = 0.5) -> Disturbance:
    """The paper's disturbances (section 4), for a 2-DOF ``plant``:
    d1 = (0.1 cos wt, 0.05 cos wt) [rad/s],
    d2 = (0.01 sin(wt) / m11(q), 0.01 cos(wt) / m22(q)) [rad/s^2], M from ``plant``,
    with w = 0.5 rad/s; ``d1_scale``, ``d2_scale`` multiply them and ``frequency`` [rad/s]
    replaces w (the parameters of a robustness study)."""
    for name, value in (("d1_scale", d1_scale), ("d2_scale", d2_scale), ("frequency", frequency)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise InputError(f"paper_disturbance {name} must be a number >= 0, got {value!r}")
    if plant.nv != 2:
        raise InputError(f"the paper's disturbances are for a 2-DOF robot; {plant.name!r} has nv = {plant.nv}")
    a1, a2, w = 0.1 * d1_scale, 0.01 * d2_scale, frequency

    def d1(t, q, v):
        return np.array([a1 * math.cos(w * t), 0.5 * a1 * math.cos(w * t)])

    def d2(t, q, v):
        M = plant.mass_matrix(q)
        return np.array([a2 * math.sin(w * t) / M[0, 0], a2 * math.cos(w * t) / M[1, 1]])

    return Disturbance(d1, d2)


@dataclass(frozen=True)
class Friction:
    """Joint friction torque ``-viscous v - coulomb sgn(v)`` [N·m]: viscous [N·m·s/rad],
    coulomb [N·m], each a number or one per joint (>= 0)."""

    viscous: np.ndarray
    coulomb: np.ndarray

    @classmethod
    def of(cls, robot, viscous=0.0, coulomb=0.0) -> "Friction":
        return cls(per_joint("viscous", viscous, robot.nv, "nonnegative"), per_joint("coulomb", coulomb, robot.nv, "nonnegative"))

    @classmethod
    def from_urdf(cls, robot) -> "Friction":
        """The URDF's ``<dynamics damping friction>``."""
        return cls.of(robot, robot.damping, robot.friction)

    def torque(self, v: np.ndarray) -> np.ndarray:
        return -self.viscous * v - self.coulomb * np.sign(v)


VELOCITY_MODELS = ("state", "derivative")


@dataclass(frozen=True)
class Sensor:
    """What the controller measures (GUIDE §2.7).

    velocity : ``"state"`` — v = x2, the paper's (d1 is invisible to velocity feedback) —
        or ``"derivative"`` — v = dq/dt = x2 + d1.
    position_noise, velocity_noise : standard deviations of white Gaussian noise [rad], [rad/s].
    bits_per_turn : encoder resolution, positions rounded to 2 pi / 2**bits [rad]; None for exact.
    delay : measurement delay in samples (sampled mode).
    seed : seed of the noise generator.
    """

    velocity: str = "state"
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    bits_per_turn: int | None = None
    delay: int = 0
    seed: int = 0

    def __post_init__(self):
        if self.velocity not in VELOCITY_MODELS:
            raise InputError(f"sensor velocity must be 'state' or 'derivative', got {self.velocity!r}")
        for name in ("position_noise", "velocity_noise"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InputError(f"sensor {name} must be a number >= 0, got {value!r}")
        if self.bits_per_turn is not None and not (isinstance(self.bits_per_turn, int) and 1 <= self.bits_per_turn <= 52):
            raise InputError(f"sensor bits_per_turn must be an integer in [1, 52] or None, got {self.bits_per_turn!r}")
        if not (isinstance(self.delay, int) and self.delay >= 0):
            raise InputError(f"sensor delay must be an integer >= 0 (samples), got {self.delay!r}")

    @property
    def ideal(self) -> bool:
        """True if the sensor adds nothing to (q, v) (noise, quantization or delay)."""
        return self.position_noise == 0 and self.velocity_noise == 0 and self.bits_per_turn is None and self.delay == 0

    def corrupt(self, robot, q: np.ndarray, v: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) after quantization and noise, in the robot's tangent space."""
        if self.bits_per_turn is None and self.position_noise == 0 and self.velocity_noise == 0:
            return q, v
        offset = robot.difference(robot.neutral(), q)
        if self.bits_per_turn is not None:
            step = 2 * math.pi / 2**self.bits_per_turn
            offset = np.round(offset / step) * step
        if self.position_noise:
            offset = offset + rng.normal(0.0, self.position_noise, offset.size)
        if self.velocity_noise:
            v = v + rng.normal(0.0, self.velocity_noise, v.size)
        return robot.integrate(robot.neutral(), offset), v


def evaluate_signal(name: str, signal: Signal, t: float, q: np.ndarray, v: np.ndarray, size: int) -> np.ndarray:
    """``signal(t, q, v)`` checked: a finite vector of length ``size``, or a clear error."""
    try:
        value = signal(t, q, v)
    except Exception as error:  # a user's callable: report which one failed, and when
        raise InputError(f"disturbance {name} raised {type(error).__name__} at t = {t:g} s: {error}") from error
    return as_vector(f"disturbance {name}(t = {t:g} s)", value, size)
