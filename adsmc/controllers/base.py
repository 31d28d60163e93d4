"""The controller interface: what every controller offers, bundled or a user's, and how
to write one.

How to write a controller (``examples/pd_gravity.py`` is one, its class in 20 lines):

1. **Subclass** :class:`Controller`. Its ``__init__(self, dynamics, ...)`` takes the
   controller's model of the robot first (an :class:`adsmc.Dynamics`: ``dynamics.nq``,
   ``nv``, ``mass_matrix``, ``gravity``, ``inverse_dynamics``, ... in SI units), then its
   gains as keyword arguments with defaults, and calls ``super().__init__(dynamics,
   torque_limit)``.
2. **Declare the gains** in the class attribute ``gain_names`` (the keyword arguments that
   are gains or bounds, each a number or one per joint): ``adsmc run --gain NAME=...``,
   a study's gains (and a robot file's ``[gains.<name>]`` for the bundled controllers)
   and :meth:`adsmc.Scenario.controller` set them by these names, and :func:`adsmc.controllers.gains_of` records them in every
   Result; keep each under its own name as an attribute. Check each value in
   ``__init__`` with :mod:`adsmc.checks` (``per_joint``, ``number``), raising
   :class:`adsmc.GainError`.
3. **Implement the law**: ``law(t, q, v, q_d, v_d, a_d) -> tau``. It receives the time
   [s], the measured configuration (nq) and velocity (nv) and the reference (q_d: nq,
   v_d, a_d: nv), already checked (float64 arrays of those shapes, finite; the law must
   not change them: in a run they are the plant's own state and the reference's
   samples, and :func:`adsmc.testing.check_controller` refuses a law that does), and returns
   the joint torque [N·m; N on a prismatic joint], an array of nv. :meth:`compute` calls
   it and clips the result to ``torque_limit``. ``dynamics.difference_unchecked(q, q_d)``
   is the tracking error q_d (-) q, a continuous joint's on the circle.
4. **State.** A controller whose law has state keeps it in attributes, advances it in
   ``law`` (the calls come at increasing ``t``, one per control period), and sets it back
   in :meth:`reset`, which every run calls first. A stateless law needs nothing more.
5. **Signals** (optional): name attributes the law updates in ``signal_names``; each
   (a number, or an array of fixed length) is recorded at every recorded sample, in
   ``Result.extras`` and the Result's DataFrame. A disturbance observer reports
   ``d_hat`` (the lumped-disturbance estimate [rad/s²], nv) and ``gamma_hat`` [1/s]:
   then ``has_observer = True``, the Result holds them as ``d_hat`` and ``gamma_hat``
   and the loop records beside them the true lumped disturbance ``d_true``.
6. **Continuous time** (optional, for ``mode="continuous"``): a controller with state
   gives its size (``state_size``), ``initial_state()`` and
   ``continuous_law(t, x, q, v, q_d, v_d, a_d) -> Evaluation(tau, dx, d_hat, gamma_hat,
   signals)`` at state ``x``, which must not change the sampled form's state. A stateless
   law has one already.

:func:`adsmc.testing.check_controller` runs the contract the bundled controllers pass
(shapes, finite outputs, determinism after reset, no state shared between runs,
pickling, the gains) on a user's.
"""

from __future__ import annotations

import warnings
from abc import ABC
from typing import NamedTuple

import numpy as np

from ..checks import FINITE, as_vector, instance, number, shown
from ..dynamics.base import Dynamics
from ..errors import AdsmcError, SimulationError
from .limits import saturate, torque_limits

__all__ = ["Controller", "Evaluation"]


class Evaluation(NamedTuple):
    """The continuous-time form of a controller evaluated at one instant."""

    tau: np.ndarray  #: applied (saturated) torque [N·m]
    dx: np.ndarray  #: derivative of the controller state (empty if it has none)
    d_hat: np.ndarray | None = None  #: lumped-disturbance estimate [rad/s^2], None without an observer
    gamma_hat: float | None = None  #: estimated bound of the lumped disturbance [1/s], None without an observer
    signals: dict | None = None  #: the other signals of ``signal_names`` at this instant, by name


class Controller(ABC):
    """A joint-torque controller for ``dynamics`` (its model of the robot): module doc, how
    to write one.

    Parameters
    ----------
    dynamics : Dynamics
        The controller's model of the robot.
    torque_limit : None, "urdf" or one per joint
        Output saturation [N·m] (:func:`adsmc.controllers.limits.torque_limits`).

    Raises
    ------
    InputError
        ``dynamics`` is not an :class:`adsmc.Dynamics`; GainError for a bad torque limit.
    """

    #: the keyword arguments of ``__init__`` that are gains or bounds (module doc, 2); None:
    #: those whose default is a number, and ``torque_limit``
    gain_names: tuple | None = None
    #: attributes the law updates that each run records (module doc, 5)
    signal_names: tuple = ()
    #: True for a controller with a disturbance observer: ``d_hat`` (the lumped-disturbance
    #: estimate [rad/s^2], length nv) and ``gamma_hat`` (the estimate of its bound [1/s])
    #: after each ``compute``, and from ``continuous_law``
    has_observer: bool = False
    #: per-joint torque bounds [N·m], or None
    torque_limit: np.ndarray | None = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "_control" in vars(cls) and "law" not in vars(cls):  # the protocol of release 0.1
            warnings.warn(f"{cls.__name__}._control is the old name of Controller.law: rename it law", DeprecationWarning,
                          stacklevel=3)  # the class statement (past ABCMeta.__new__)
            cls.law = vars(cls)["_control"]

    def __init__(self, dynamics: Dynamics, torque_limit=None):
        self.dynamics = instance("dynamics", dynamics, Dynamics, "an adsmc Dynamics object")
        self.torque_limit = torque_limits(dynamics, torque_limit)

    def law(self, t: float, q, v, q_d, v_d, a_d) -> np.ndarray:
        """The control law on checked arguments (module doc, 3): the joint torque [N·m],
        shape (nv,).

        Returns
        -------
        numpy.ndarray
        """
        raise NotImplementedError(f"{type(self).__name__} must implement law(t, q, v, q_d, v_d, a_d) -> tau "
                                  "(adsmc.Controller's doc: how to write a controller)")

    def saturate(self, tau: np.ndarray) -> np.ndarray:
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
        """Torque at time ``t`` [s] for measured (q, v) and reference (q_d, v_d, a_d): the
        arguments checked, :meth:`law`, the result clipped to ``torque_limit``.

        A stateful controller first advances its state to ``t``.

        Returns
        -------
        numpy.ndarray
            The (saturated) joint torque [N·m], shape (nv,).

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        SimulationError
            The law raised, or returned something other than nv real numbers (the
            message names the controller and the time).
        """
        args = self._checked(t, q, v, q_d, v_d, a_d)
        try:
            tau = self.law(*args)
        except AdsmcError:
            raise
        except (Exception, SystemExit) as error:  # the user's law: say whose, when and how it failed
            hint = " (a law must not change its arguments: they are the run's own)" if "read-only" in str(error) else ""
            raise SimulationError(f"{type(self).__name__}.law raised {type(error).__name__} at t = {args[0]:g} s: "
                                  f"{shown(str(error))}{hint}") from error
        if type(tau) is not np.ndarray or tau.shape != (self.dynamics.nv,) or tau.dtype != np.float64:
            tau = self._torque_of(tau, args[0])
        return self.saturate(tau)

    def _torque_of(self, tau, t: float) -> np.ndarray:
        """What the law returned as nv float64 torques, or a SimulationError saying what it
        was."""
        try:
            array = np.asarray(tau)
            if array.dtype.kind in "iuf" and array.shape == (self.dynamics.nv,):
                return array.astype(np.float64)
        except (TypeError, ValueError):
            pass
        got = f"shape {array.shape} of {array.dtype}" if isinstance(tau, np.ndarray) else shown(tau)
        raise SimulationError(f"{type(self).__name__}.law must return nv = {self.dynamics.nv} real torques [N·m], at t = "
                              f"{t:g} s it returned {got}")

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
        out = self.continuous_law(t, as_vector("x", x, self.state_size), q, v, q_d, v_d, a_d)
        return out._replace(tau=self.saturate(out.tau))

    def continuous_law(self, t, x, q, v, q_d, v_d, a_d) -> Evaluation:
        """The continuous-time form at state ``x`` (module doc, 6); a stateless law's is the
        law itself, no state, no estimate.

        Returns
        -------
        Evaluation
        """
        tau = self.law(t, q, v, q_d, v_d, a_d)
        signals = {name: getattr(self, name) for name in self.signal_names} if self.signal_names else None
        return Evaluation(tau, np.zeros(0), signals=signals)
