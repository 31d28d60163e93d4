"""Plants: the simulated robot that :func:`adsmc.simulate` drives.

A :class:`Plant` holds the robot's true state and moves it under the torque the
actuators apply, held over each control period (zero-order hold), with the disturbances
and friction of plant (2):

    q' = v + d1(t, q, v),    v' = M_p^-1 (tau - n_p(q, v) + tau_friction(v)) + d2(t, q, v)

where M_p, n_p are the plant's own dynamics (which may differ from the controller's
model: parameter error, a payload). :class:`RigidBodyPlant` integrates these equations
by classic RK4 on any :class:`adsmc.Dynamics` (Pinocchio's ABA for a URDF); another
physics engine is another subclass (:class:`adsmc.MuJoCoPlant`).

How to write a plant (``examples/euler_plant.py`` is one):

1. **Subclass** :class:`Plant` and set ``self.dynamics``, an :class:`adsmc.Dynamics`: its
   names (``name``, ``joint_names``) and configuration space (``nq``, ``nv``,
   ``integrate``, ``difference``) are the run's, and the record's.
2. **Start**: :meth:`Plant.start` ``(q0, v0, disturbance, friction)`` holds the state in
   ``self.q``, ``self.v`` and what acts on the plant; override it to reset an engine of
   your own, calling ``super().start(...)`` first.
3. **Accelerate**: ``acceleration_at(t, q, v, tau) -> v'`` [rad/s², m/s²], shape (nv,),
   under the applied torque ``tau``: plant (2) with its friction
   (``self.friction.torque(v)`` where there is one) and d2 (:meth:`Plant.d2`); the
   record measures the lumped disturbance from it.
4. **Step**: ``step(t, tau, dt) -> v'(t)``: advance from t to t + ``dt`` [s] with ``tau``
   held, ``self.q``, ``self.v`` then *new* arrays (the record keeps the old ones, which
   must not change), returning the acceleration at the state it started from.
5. **Optionally**: ``continuous = True`` where ``velocity_at`` and ``acceleration_at`` may
   be integrated as one ODE with the controller (``mode="continuous"``); ``describe()``,
   plain JSON data naming its ``engine`` (recorded with every run); ``moves_as(model)``.
6. **Pickle**: a sweep's worker processes receive plants pickled.

:func:`adsmc.testing.check_plant` runs this contract on a plant of your own.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from ..checks import instance, integer
from ..errors import InputError
from ..dynamics.base import Dynamics
from .disturbances import Disturbance, Friction, evaluate_signal

__all__ = ["MAX_SUBSTEPS", "RK4_STABLE", "Plant", "RigidBodyPlant", "damping_rate", "plant_in_words", "stable_substeps"]

#: plant steps per control period at most: a step a thousandth of the period is finer than any use
MAX_SUBSTEPS = 1000
#: the largest h * rate an explicit RK4 step takes on a decay at ``rate`` [1/s]: its region
#: of stability reaches 2.785 on the real axis, and the rate is the one at the start
RK4_STABLE = 2.0


def damping_rate(dynamics: Dynamics, q: np.ndarray, viscous, armature=0.0) -> float:
    """The fastest decay viscous friction ``viscous`` [N·m·s/rad] gives ``dynamics`` at
    ``q`` [1/s]: the largest eigenvalue of (M(q) + diag(armature))^-1 diag(viscous). A
    file's joint damping on a light link (xArm7's 10 N·m·s/rad: 1.4e4 1/s) is far faster
    than the control period."""
    viscous = np.broadcast_to(np.asarray(viscous, dtype=float), (dynamics.nv,))
    if not viscous.any():
        return 0.0
    from scipy.linalg import eigh

    M = dynamics.mass_matrix(q) + np.diag(np.broadcast_to(armature, (dynamics.nv,)))
    return float(eigh(np.diag(viscous), M, eigvals_only=True).max())


def stable_substeps(rate: float, dt: float) -> int:
    """The fewest RK4 steps per control period ``dt`` [s] that keep a decay at ``rate``
    [1/s] stable (:data:`RK4_STABLE`).

    Raises
    ------
    InputError
        More than :data:`MAX_SUBSTEPS` would be needed.
    """
    steps = max(1, math.ceil(dt * rate / RK4_STABLE))
    if steps > MAX_SUBSTEPS:
        raise InputError(f"the plant's viscous friction decays at {rate:.3g} 1/s, which RK4 steps only {MAX_SUBSTEPS} per "
                         f"period of {dt:g} s cannot follow stably; lower the damping (file_friction=False, or "
                         "--no-file-friction, turns the file's off) or dt, or step the plant with MuJoCo's implicit "
                         "integrator, which takes damping as it is (--plant mujoco-implicitfast)")
    return steps


class Plant(ABC):
    """The interface :func:`adsmc.simulate` drives.

    At each control sample the loop reads the state (:attr:`q`, :attr:`v`), lets the
    controller compute a torque from its measurement, and calls :meth:`step` with the
    torque the actuators apply; :meth:`lumped_disturbance` tells what the controller's
    model failed to predict, for the record.

    ``dynamics`` is the plant's rigid-body model: its names (``name``,
    ``joint_names``) and configuration space (``nq``, ``nv``, ``neutral``,
    ``difference``, ``integrate``) are the run's.
    """

    dynamics: Dynamics
    #: True if :meth:`velocity_at` and :meth:`acceleration_at` may be integrated as an ODE
    #: together with the controller's state (``mode="continuous"``)
    continuous: bool = False

    def start(self, q0: np.ndarray, v0: np.ndarray, disturbance: Disturbance, friction: Friction | None) -> None:
        """Begin a run at state (q0, v0), under ``disturbance`` and ``friction``."""
        self.q, self.v = q0.copy(), v0.copy()
        self.disturbance, self.friction = disturbance, friction

    def d1(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """The mismatched disturbance [rad/s] at (t, q, v), checked; None without one."""
        signal = self.disturbance.d1
        return None if signal is None else evaluate_signal("d1", signal, t, q, v, self.dynamics.nv)

    def d2(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """The matched disturbance [rad/s^2] at (t, q, v), checked; None without one."""
        signal = self.disturbance.d2
        return None if signal is None else evaluate_signal("d2", signal, t, q, v, self.dynamics.nv)

    def velocity_at(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """q' at state (q, v), as a tangent vector: v + d1 (what a sensor of dq/dt sees)."""
        d1 = self.d1(t, q, v)
        return v if d1 is None else v + d1

    @abstractmethod
    def acceleration_at(self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """v' [rad/s^2] at state (q, v) under the applied torque ``tau`` [N·m]."""

    def velocity(self, t: float) -> np.ndarray:
        """:meth:`velocity_at` the current state."""
        return self.velocity_at(t, self.q, self.v)

    def acceleration(self, t: float, tau: np.ndarray) -> np.ndarray:
        """:meth:`acceleration_at` the current state."""
        return self.acceleration_at(t, self.q, self.v, tau)

    @abstractmethod
    def step(self, t: float, tau: np.ndarray, dt: float) -> np.ndarray:
        """Advance the state from t to t + ``dt`` [s] with ``tau`` held; return v' at t
        (the acceleration of the state it started from). :attr:`q`, :attr:`v` are then
        new arrays: the previous ones stay as they were."""

    def lumped_disturbance(self, model: Dynamics, t: float, q, v, tau, a, measured=None) -> np.ndarray:
        """What the controller's ``model`` fails to predict at state (q, v) under ``tau``,
        where the plant's acceleration is ``a``: d1 + a - M^-1 (tau - n) of the model at
        the ``measured`` state (default (q, v)) [rad/s^2]. It is the lumped disturbance
        ADSMC's observer estimates (docs/paper-notes.md, "The controller")."""
        lumped = self._unpredicted_acceleration(model, t, q, v, tau, a, measured)
        d1 = self.d1(t, q, v)
        return lumped if d1 is None else lumped + d1

    def _unpredicted_acceleration(self, model: Dynamics, t: float, q, v, tau, a, measured) -> np.ndarray:
        """a - M^-1 (tau - n) of ``model`` at the measured state."""
        if measured is None and self.friction is None and self.moves_as(model):
            # the plant moves as the model predicts, measured exactly, no friction: what
            # the model fails to predict is d2 (no forward dynamics needed)
            d2 = self.d2(t, q, v)
            return np.zeros(self.dynamics.nv) if d2 is None else d2
        q_m, v_m = (q, v) if measured is None else measured
        return a - model.forward_dynamics_unchecked(q_m, v_m, tau)

    def moves_as(self, model: Dynamics) -> bool:
        """Whether this plant moves as ``model`` predicts: its dynamics are the model's
        own, nothing added (then what the model fails to predict needs no forward
        dynamics)."""
        return False

    def describe(self) -> dict:
        """What steps the robot, as plain data for the record: ``engine`` (here the
        class's name), and where known its version, integrator and settings."""
        return {"engine": type(self).__name__}


class RigidBodyPlant(Plant):
    """The rigid-body dynamics ``dynamics`` (any :class:`adsmc.Dynamics`: Pinocchio for a
    URDF, the paper's eq. (28)) stepped by ``substeps`` classic RK4 steps per control
    period at least, on the configuration manifold (continuous joints included): more
    where the run's viscous friction would make fewer unstable (:func:`stable_substeps`
    at the start's :func:`damping_rate`; :meth:`describe` says how many).

    Raises
    ------
    InputError
        ``dynamics`` is not a Dynamics, or ``substeps`` is not an integer >= 1.
    """

    continuous = True

    def __init__(self, dynamics: Dynamics, substeps: int = 1):
        self.dynamics = instance("plant", dynamics, Dynamics, "an adsmc Dynamics object")
        self.substeps = integer("substeps", substeps, 1, MAX_SUBSTEPS)
        from . import rk4_kernel  # numba loads only when a simulation runs

        self._slopes = rk4_kernel.slopes  # numba's functions pickle, a module does not
        nq, nv = dynamics.nq, dynamics.nv
        self._q_stage, self._v_stage = np.empty((3, nq)), np.empty((3, nv))  # RK4's stages 2, 3, 4
        self._dq_mean, self._a_mean = np.empty(nv), np.empty(nv)
        self._advance = rk4_kernel.advance if nq == nv else self._advance_on_group

    def start(self, q0, v0, disturbance, friction) -> None:
        super().start(q0, v0, disturbance, friction)
        self._rate = 0.0 if friction is None else damping_rate(self.dynamics, self.q, friction.viscous)
        self._dt = self._steps = None  # worked out at the first step, which knows the period
        # the right-hand side of (2), specialised once: a step calls each part several times
        self._velocity = self._plain_velocity if disturbance.d1 is None else super().velocity_at
        plain = friction is None and disturbance.d2 is None
        self._acceleration = self._plain_acceleration if plain else self._full_acceleration

    def velocity_at(self, t, q, v) -> np.ndarray:
        return self._velocity(t, q, v)

    def acceleration_at(self, t, q, v, tau) -> np.ndarray:
        return self._acceleration(t, q, v, tau)

    def step(self, t, tau, dt) -> np.ndarray:
        if dt != self._dt:
            self._dt, self._steps = dt, max(self.substeps, stable_substeps(self._rate, dt))
        h = dt / self._steps
        q, v = self.q, self.v
        first = a = self._acceleration(t, q, v, tau)
        for j in range(self._steps):
            if j:
                a = self._acceleration(t + j * h, q, v, tau)
            q, v = self._rk4(t + j * h, q, v, tau, h, a)
        self.q, self.v = q, v
        return first

    def moves_as(self, model) -> bool:
        return model is self.dynamics

    def describe(self) -> dict:
        import pinocchio

        return {"engine": "pinocchio", "version": pinocchio.__version__, "integrator": "RK4 (adsmc)",
                "substeps": getattr(self, "_steps", None) or self.substeps}

    # -- the right-hand side of (2) ---------------------------------------------------
    def _full_acceleration(self, t, q, v, tau) -> np.ndarray:
        if self.friction is not None:
            tau = tau + self.friction.torque(v)
        a = self.dynamics.forward_dynamics_unchecked(q, v, tau)
        d2 = self.d2(t, q, v)
        return a if d2 is None else a + d2

    def _plain_acceleration(self, t, q, v, tau) -> np.ndarray:
        return self.dynamics.forward_dynamics_unchecked(q, v, tau)

    @staticmethod
    def _plain_velocity(t, q, v) -> np.ndarray:
        return v

    # -- RK4 ---------------------------------------------------------------------------
    def _advance_on_group(self, q, v, dq, a, step, q_out, v_out):
        """q_out = q (+) step dq, v_out = v + step a, with continuous or other Lie-group joints."""
        q_out[:] = self.dynamics.integrate(q, step * dq)
        v_out[:] = v + step * a

    def _rk4(self, t, q, v, tau, h, a1):
        """(q, v) at t + h from (q, v) at t, with a1 = v'(t); fresh arrays."""
        velocity, acceleration, advance, mid = self._velocity, self._acceleration, self._advance, t + 0.5 * h
        (q2, q3, q4), (v2, v3, v4) = self._q_stage, self._v_stage
        dq1 = velocity(t, q, v)
        advance(q, v, dq1, a1, 0.5 * h, q2, v2)
        dq2, a2 = velocity(mid, q2, v2), acceleration(mid, q2, v2, tau)
        advance(q, v, dq2, a2, 0.5 * h, q3, v3)
        dq3, a3 = velocity(mid, q3, v3), acceleration(mid, q3, v3, tau)
        advance(q, v, dq3, a3, h, q4, v4)
        dq4, a4 = velocity(t + h, q4, v4), acceleration(t + h, q4, v4, tau)
        self._slopes(dq1, dq2, dq3, dq4, a1, a2, a3, a4, self._dq_mean, self._a_mean)
        q_next, v_next = np.empty_like(q), np.empty_like(v)
        advance(q, v, self._dq_mean, self._a_mean, h, q_next, v_next)
        return q_next, v_next


def plant_in_words(described: dict) -> str:
    """A plant's :meth:`Plant.describe` in words, e.g. "MuJoCo 4.0.1 (RK4, armature
    [0.01, 0.01])" or "Pinocchio 4.1.0 (RK4, 1 step(s) per period)"."""
    if described["engine"] == "mujoco":
        extras = [f"{name} {described[name]}" for name in ("armature", "damping", "frictionloss") if name in described]
        extras += ["joint limits as constraints"] if described["limits"] else []
        return f"MuJoCo {described['version']} ({described['integrator']}" + "".join(f", {x}" for x in extras) + ")"
    if described["engine"] == "pinocchio":
        return f"Pinocchio {described['version']} (RK4, {described['substeps']} step(s) per period)"
    return str(described["engine"])  # a Plant of the user's
