"""The sensor between plant and controller: what the controller measures of the state."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..checks import NONNEGATIVE, choice, integer, number

__all__ = ["VELOCITY_MODELS", "Sensor"]

VELOCITY_MODELS = ("state", "derivative")


@dataclass(frozen=True)
class Sensor:
    """What the controller measures (docs/paper-notes.md, "What the velocity sensor measures").

    Parameters
    ----------
    velocity : {"state", "derivative"}
        v = x2, the paper's (d1 is then invisible to velocity feedback), or
        v = dq/dt = x2 + d1.
    position_noise, velocity_noise : number
        Standard deviations of white Gaussian noise [rad], [rad/s], >= 0.
    bits_per_turn : int, optional
        Encoder resolution: positions rounded to 2 pi / 2**bits [rad], 1 to 52; None for exact.
    delay : int
        Measurement delay in samples (sampled mode), >= 0.
    seed : int or None
        Seed of the noise generator, >= 0; None draws fresh entropy (runs then differ).

    Raises
    ------
    InputError
        A field is of the wrong kind or out of its range.
    """

    velocity: str = "state"
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    bits_per_turn: int | None = None
    delay: int = 0
    seed: int | None = 0

    def __post_init__(self):
        choice("sensor velocity", self.velocity, VELOCITY_MODELS)
        for name, unit in (("position_noise", "rad"), ("velocity_noise", "rad/s")):
            object.__setattr__(self, name, number(f"sensor {name}", getattr(self, name), NONNEGATIVE, unit))
        if self.bits_per_turn is not None:
            object.__setattr__(self, "bits_per_turn", integer("sensor bits_per_turn", self.bits_per_turn, 1, 52))
        object.__setattr__(self, "delay", integer("sensor delay (samples)", self.delay, 0))
        if self.seed is not None:
            object.__setattr__(self, "seed", integer("sensor seed", self.seed, 0))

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
