"""The controller interface: ``compute(t, q, v, q_d, v_d, a_d) -> tau`` and ``reset()``.

A controller of one's own is one module: subclass :class:`Controller`, validate gains
in ``__init__`` with :mod:`adsmc.controllers.gains`, and implement ``_control`` on
arguments this base class has already checked.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..checks import as_vector
from ..dynamics.base import Dynamics

__all__ = ["Controller"]


class Controller(ABC):
    """A joint-torque controller for ``dynamics`` (its model of the robot).

    ``compute`` checks its arguments (shapes, finiteness) and returns a finite torque
    [N·m] of length nv; subclasses implement :meth:`_control`.
    """

    #: per-joint torque bounds [N·m] (see :func:`adsmc.controllers.limits.torque_limits`), or None
    torque_limit: np.ndarray | None = None

    def __init__(self, dynamics: Dynamics):
        if not isinstance(dynamics, Dynamics):
            raise TypeError(f"dynamics must be an adsmc Dynamics object, got {type(dynamics).__name__}")
        self.dynamics = dynamics

    def _saturate(self, tau: np.ndarray) -> np.ndarray:
        """``tau`` clipped to ``torque_limit`` (unchanged where there is none)."""
        if self.torque_limit is None:
            return tau
        return np.clip(tau, -self.torque_limit, self.torque_limit)

    def compute(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        """Torque at time ``t`` [s] for measured (q, v) and reference (q_d, v_d, a_d)."""
        robot = self.dynamics
        t = float(as_vector("t", [t], 1)[0])
        return self._control(
            t,
            as_vector("q", q, robot.nq),
            as_vector("v", v, robot.nv),
            as_vector("q_d", q_d, robot.nq),
            as_vector("v_d", v_d, robot.nv),
            as_vector("a_d", a_d, robot.nv),
        )

    @abstractmethod
    def _control(self, t: float, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The control law on checked arguments."""

    def reset(self) -> None:
        """Forget all internal state (stateless controllers have none)."""
