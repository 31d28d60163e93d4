"""The controller interface.

Sampled form: ``compute(t, q, v, q_d, v_d, a_d) -> tau`` at sample times, and ``reset()``.
Continuous-time form: a state vector of length ``state_size`` starting at
``initial_state()``, and ``evaluate(t, x, q, v, q_d, v_d, a_d)`` giving the torque, dx/dt
and the observer's estimates at state x, so a simulator can integrate controller and
plant together.

What a simulator may ask of a controller is declared here and nothing else: the torque,
the continuous-time form, and -- where :attr:`Controller.has_observer` is True -- the
observer's estimates ``d_hat`` and ``gamma_hat``.

A controller of one's own is one module: subclass :class:`Controller`, validate gains
in ``__init__`` with :mod:`adsmc.checks` (raising :class:`adsmc.GainError`), and implement
``_control`` on arguments this base class has already checked. A stateless law needs
nothing else; a controller with internal state also overrides ``state_size``,
``initial_state`` and ``_evaluate``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from ..checks import FINITE, as_vector, instance, number
from ..dynamics.base import Dynamics
from .limits import saturate

__all__ = ["Controller", "Evaluation"]


class Evaluation(NamedTuple):
    """The continuous-time form of a controller evaluated at one instant."""

    tau: np.ndarray  #: applied (saturated) torque [N·m]
    dx: np.ndarray  #: derivative of the controller state (empty if it has none)
    d_hat: np.ndarray | None = None  #: lumped-disturbance estimate [rad/s^2], None without an observer
    gamma_hat: float | None = None  #: estimated bound of the lumped disturbance [1/s], None without an observer


class Controller(ABC):
    """A joint-torque controller for ``dynamics`` (its model of the robot).

    ``compute`` checks its arguments (shapes, finiteness) and returns a finite torque
    [N·m] of length nv; subclasses implement :meth:`_control`.

    Raises
    ------
    InputError
        ``dynamics`` is not an :class:`adsmc.Dynamics`.
    """

    #: True for a controller with a disturbance observer: after each ``compute`` it offers
    #: ``d_hat`` (the lumped-disturbance estimate [rad/s^2], length nv) and ``gamma_hat``
    #: (the estimate of its bound [1/s]), and ``evaluate`` returns both
    has_observer: bool = False
    #: per-joint torque bounds [N·m] (see :func:`adsmc.controllers.limits.torque_limits`), or None
    torque_limit: np.ndarray | None = None

    def __init__(self, dynamics: Dynamics):
        self.dynamics = instance("dynamics", dynamics, Dynamics, "an adsmc Dynamics object")

    def _saturate(self, tau: np.ndarray) -> np.ndarray:
        """``tau`` clipped to ``torque_limit`` (unchanged where there is none)."""
        return saturate(tau, self.torque_limit)

    def _checked(self, t, q, v, q_d, v_d, a_d) -> tuple:
        robot = self.dynamics
        return (
            number("t", t, FINITE, "s"),
            as_vector("q", q, robot.nq),
            as_vector("v", v, robot.nv),
            as_vector("q_d", q_d, robot.nq),
            as_vector("v_d", v_d, robot.nv),
            as_vector("a_d", a_d, robot.nv),
        )

    def compute(self, t, q, v, q_d, v_d, a_d) -> np.ndarray:
        """Torque at time ``t`` [s] for measured (q, v) and reference (q_d, v_d, a_d).

        A stateful controller first advances its state to ``t``.

        Returns
        -------
        numpy.ndarray
            The (saturated) joint torque [N·m], shape (nv,).

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """
        return self._control(*self._checked(t, q, v, q_d, v_d, a_d))

    @abstractmethod
    def _control(self, t: float, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The control law on checked arguments."""

    def reset(self) -> None:
        """Forget all internal state (stateless controllers have none)."""

    # -- continuous-time form ---------------------------------------------------------
    @property
    def state_size(self) -> int:
        """Length of the continuous-time controller state."""
        return 0

    def initial_state(self) -> np.ndarray:
        """The controller state at t = 0 (after ``reset``)."""
        return np.zeros(0)

    def evaluate(self, t, x, q, v, q_d, v_d, a_d) -> Evaluation:
        """Torque, state derivative and observer estimates at controller state ``x``
        (length ``state_size``), without changing the sampled form's state.

        Returns
        -------
        Evaluation

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """
        t, q, v, q_d, v_d, a_d = self._checked(t, q, v, q_d, v_d, a_d)
        return self._evaluate(t, as_vector("x", x, self.state_size), q, v, q_d, v_d, a_d)

    def _evaluate(self, t, x, q, v, q_d, v_d, a_d) -> Evaluation:
        """Stateless laws: the sampled law itself, no state, no estimate."""
        return Evaluation(self._control(t, q, v, q_d, v_d, a_d), np.zeros(0))
