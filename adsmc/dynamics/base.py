"""The interface every dynamics model offers: rigid-body dynamics of eq. (1),

    M(q) a + C(q, v) v + G(q) = tau,

with configuration ``q`` (length ``nq``), velocity ``v`` and acceleration ``a`` (length
``nv``). Units: rad and m for q, rad/s and m/s for v, N·m and N for tau.

Controllers, the simulator and metrics see robots only through this interface, so a
Pinocchio model of any URDF and the paper's closed-form model are interchangeable.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..checks import as_vector, shown

__all__ = ["UNITS", "Dynamics"]

#: the units of a joint's position, velocity, acceleration and effort, by the unit of its
#: position: a revolute or continuous joint's (rad), a prismatic joint's (m)
UNITS = {
    "rad": {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s²", "effort": "N·m"},
    "m": {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "effort": "N"},
}


class Dynamics(ABC):
    """Rigid-body dynamics of a fixed-base robot.

    Attributes set by subclasses: ``name``, ``nq``, ``nv``, ``joint_names`` (one per
    movable joint), ``lower_position_limit`` and ``upper_position_limit`` (length nq),
    ``velocity_limit`` and ``effort_limit`` (length nv, ``inf`` where none), ``damping``
    [N·m·s/rad] and ``friction`` [N·m] (length nv, the URDF's ``<dynamics>``).
    """

    name: str
    nq: int
    nv: int
    joint_names: tuple[str, ...]
    lower_position_limit: np.ndarray
    upper_position_limit: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    damping: np.ndarray
    friction: np.ndarray

    @property
    def joint_units(self) -> tuple[str, ...]:
        """The unit of each joint's position, a key of :data:`UNITS`: "rad" (revolute and
        continuous joints; every joint of a model that says no otherwise) or "m"
        (prismatic)."""
        return ("rad",) * self.nv

    # -- argument checks shared by the subclasses ------------------------------------
    def _q(self, q, name: str = "q") -> np.ndarray:
        return as_vector(name, q, self.nq)

    def _v(self, v, name: str = "v") -> np.ndarray:
        return as_vector(name, v, self.nv)

    # -- dynamics ----------------------------------------------------------------------
    @abstractmethod
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix M(q).

        Returns
        -------
        numpy.ndarray
            Symmetric, shape (nv, nv) [kg·m^2, kg].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """

    @abstractmethod
    def nonlinear_effects(self, q, v) -> np.ndarray:
        """Nonlinear effects n(q, v) = C(q, v) v + G(q).

        Returns
        -------
        numpy.ndarray
            Shape (nv,) [N·m].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """

    @abstractmethod
    def gravity(self, q) -> np.ndarray:
        """Generalized gravity G(q).

        Returns
        -------
        numpy.ndarray
            Shape (nv,) [N·m].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """

    @abstractmethod
    def coriolis_matrix(self, q, v) -> np.ndarray:
        """A Coriolis matrix C(q, v), with C v = n(q, v) - G(q) and dM/dt - 2C skew-symmetric.

        Returns
        -------
        numpy.ndarray
            Shape (nv, nv) [N·m·s].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """Inverse dynamics, tau = M(q) a + n(q, v) (Pinocchio's RNEA for a URDF).

        Returns
        -------
        numpy.ndarray
            The joint torque, shape (nv,) [N·m].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """
        return self.inverse_dynamics_unchecked(self._q(q), self._v(v), self._v(a, "a"))

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """Forward dynamics, a = M(q)^-1 (tau - n(q, v)) (Pinocchio's ABA for a URDF).

        Returns
        -------
        numpy.ndarray
            The joint acceleration, shape (nv,) [rad/s^2, m/s^2].

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """
        return self.forward_dynamics_unchecked(self._q(q), self._v(v), self._v(tau, "tau"))

    # -- hot-loop variants: no argument checks (callers have checked) -----------------
    @abstractmethod
    def inverse_dynamics_unchecked(self, q, v, a) -> np.ndarray:
        """:meth:`inverse_dynamics` on float64 vectors of the right sizes, unchecked."""

    @abstractmethod
    def forward_dynamics_unchecked(self, q, v, tau) -> np.ndarray:
        """:meth:`forward_dynamics` on float64 vectors of the right sizes, unchecked."""

    @abstractmethod
    def difference_unchecked(self, q0, q1) -> np.ndarray:
        """:meth:`difference` on float64 vectors of the right sizes, unchecked."""

    # -- configuration space ---------------------------------------------------------
    @abstractmethod
    def neutral(self) -> np.ndarray:
        """The neutral configuration (all joint angles zero).

        Returns
        -------
        numpy.ndarray
            Shape (nq,).
        """

    def difference(self, q0, q1) -> np.ndarray:
        """The tangent vector that moves q0 to q1 in unit time, q1 (-) q0 (on the circle
        for a continuous joint).

        Returns
        -------
        numpy.ndarray
            Shape (nv,).

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """
        return self.difference_unchecked(self._q(q0, "q0"), self._q(q1, "q1"))

    def tangent_layout(self) -> np.ndarray | None:
        """How each tangent coordinate comes from q, for compiled hot loops.

        An int array of shape (nv, 2) whose row i is (index into q, kind): kind 0 for a
        coordinate whose difference is q1[index] - q0[index], kind 1 for a continuous joint
        stored as (cos, sin) at q[index], q[index + 1]. None for any other structure. This
        default covers models with nq == nv.
        """
        if self.nq != self.nv:
            return None
        return np.stack([np.arange(self.nv), np.zeros(self.nv, dtype=int)], axis=1)

    @abstractmethod
    def integrate(self, q, v) -> np.ndarray:
        """The configuration reached from q moving with velocity v for unit time, q (+) v.

        Returns
        -------
        numpy.ndarray
            Shape (nq,).

        Raises
        ------
        InputError
            An argument has the wrong shape or is not finite.
        """

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {shown(self.name)}: nq={self.nq}, nv={self.nv}>"
