"""What a run tracks: a joint-space reference ``t -> (q_d, v_d, a_d)``, and the one contract
every reference keeps, bundled or a user's.

How to write a reference (what a :class:`~adsmc.Scenario` asks of it):

1. **Say its sizes.** Call ``Reference.__init__(self, nq, nv)`` (or ``robot=...``, which
   gives both and lets a check name the joints): ``nq`` coordinates of q_d, ``nv`` of
   v_d and a_d, those of the robot it is for.
2. **Sample it.** Implement ``sample(times) -> (q_d, v_d, a_d)``: for a 1-D array of
   increasing times [s] (from 0), arrays of shapes (N, nq), (N, nv), (N, nv) [rad or m,
   rad/s or m/s, rad/s² or m/s²], finite, a continuous joint's q_d as (cos, sin). The
   closed loop asks for 4096 control periods at a time: compute them together (one
   numpy call per quantity, or a precomputed table), not one instant at a time.
3. **Optionally**, ``highest_frequency()`` [Hz] (the scenario refuses one at or above the
   Nyquist frequency of its control period), ``duration`` [s] (the length of a planned
   trajectory, after which it holds its end; None for one without an end) and
   ``extras(t, q)`` (what it says of the run's motion, recorded in ``Result.extras``).

``reference(t)`` gives one instant, ``check_limits(robot, times)`` refuses one that
leaves a joint's position limits. A reference that is a tangent offset ``dq(t)`` from an
origin configuration implements :class:`OffsetReference` instead (``offset(times)``),
as the bundled sinusoids and splines do.

Any callable ``f(t) -> (q_d, v_d, a_d)`` is a reference too: :func:`as_reference` wraps
it (:class:`FunctionReference`), checking what it returns at each instant and saying,
where it is wrong, the time and the joint.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..checks import as_vector, integer, shown
from ..errors import TrajectoryError

__all__ = ["FunctionReference", "OffsetReference", "Reference", "as_reference", "checked_sample"]


class Reference(ABC):
    """A joint-space reference (module doc: how to write one).

    Parameters
    ----------
    nq, nv : int, optional
        Its coordinates and velocities; given by ``robot`` where that is passed.
    robot : Dynamics, optional
        The robot it is for: it sets ``nq`` and ``nv`` and names the joints in messages.

    Raises
    ------
    TrajectoryError
        No sizes, or sizes that are not the robot's.
    """

    robot = None
    #: its length [s] where it has one (after it, it holds its end); None for one without
    duration: float | None = None

    def __init__(self, nq: int | None = None, nv: int | None = None, robot=None):
        if robot is not None:
            nq = robot.nq if nq is None else nq
            nv = robot.nv if nv is None else nv
            if (nq, nv) != (robot.nq, robot.nv):
                raise TrajectoryError(f"the reference has nq = {nq}, nv = {nv}; {shown(robot.name)} has nq = {robot.nq}, "
                                      f"nv = {robot.nv}")
        if nq is None or nv is None:
            raise TrajectoryError("a reference needs its sizes: Reference.__init__(self, nq, nv) or robot=")
        self.nq, self.nv = integer("reference nq", nq, 1, error=TrajectoryError), integer("reference nv", nv, 1,
                                                                                            error=TrajectoryError)
        self.robot = robot

    @abstractmethod
    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q_d, v_d, a_d) at every time in ``times`` [s] (module doc).

        Returns
        -------
        tuple of numpy.ndarray
            Shapes (N, nq), (N, nv), (N, nv) [rad, rad/s, rad/s^2; m, m/s, m/s^2 on a
            prismatic joint].
        """

    def highest_frequency(self) -> float | None:
        """The highest frequency the reference moves at [Hz], None for one without a
        frequency to state (the scenario checks it against its control period)."""
        return None

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, v, a = self.sample(np.array([float(t)]))
        return q[0], v[0], a[0]

    def extras(self, t: np.ndarray, q: np.ndarray) -> dict:
        """What the reference says of a run's motion ``q`` (one row per time in ``t``), by
        name, one row per sample: recorded in ``Result.extras`` (a task-space
        reference's frame error); none by default.

        Returns
        -------
        dict of str to numpy.ndarray
        """
        return {}

    def check_limits(self, robot, times) -> None:
        """Refuse the reference if q_d leaves a joint's position limits at any of ``times``
        (continuous joints have none).

        Raises
        ------
        TrajectoryError
            Naming the joint, its limits, the time and q_d there.
        """
        layout = robot.tangent_layout()
        times = np.atleast_1d(np.asarray(times, dtype=float))
        q_d = checked_sample(self, times, robot)[0]
        for i, name in enumerate(robot.joint_names):
            if layout is not None and layout[i, 1] == 1:
                continue
            index = i if layout is None else layout[i, 0]
            low, high = robot.lower_position_limit[index], robot.upper_position_limit[index]
            outside = np.flatnonzero((q_d[:, index] < low) | (q_d[:, index] > high))
            if outside.size:
                k = outside[0]
                raise TrajectoryError(
                    f"the reference leaves the limits [{low:g}, {high:g}] of joint {shown(name)} at t = {times[k]:g} s: "
                    f"q_d = {q_d[k, index]:.6g}"
                )


def checked_sample(reference: Reference, times: np.ndarray, robot) -> tuple:
    """``reference.sample(times)`` checked: three float arrays of the robot's shapes, finite;
    else a TrajectoryError naming the quantity, the time and the joint."""
    try:
        sampled = reference.sample(times)
    except TrajectoryError:
        raise
    except Exception as error:  # a user's reference: say whose call failed, and how
        raise TrajectoryError(f"{type(reference).__name__}.sample raised {type(error).__name__} for t in "
                              f"[{times[0]:g}, {times[-1]:g}] s: {shown(str(error))}") from error
    if not isinstance(sampled, tuple) or len(sampled) != 3:
        raise TrajectoryError(f"{type(reference).__name__}.sample must return (q_d, v_d, a_d), got {shown(sampled)}")
    shapes = ((len(times), robot.nq), (len(times), robot.nv), (len(times), robot.nv))
    checked = []
    for name, values, shape in zip(("q_d", "v_d", "a_d"), sampled, shapes):
        values = np.asarray(values, dtype=float) if _numeric(values) else values
        if not isinstance(values, np.ndarray) or values.shape != shape:
            got = f"shape {values.shape}" if isinstance(values, np.ndarray) else type(values).__name__
            raise TrajectoryError(f"{type(reference).__name__}.sample's {name} must have shape {shape} for {len(times)} "
                                  f"times, got {got}")
        bad = np.argwhere(~np.isfinite(values))
        if bad.size:
            k, j = bad[0]
            joint = _joint_of(robot, j, name)
            raise TrajectoryError(f"the reference's {name} is not finite at t = {times[k]:g} s on {joint}: "
                                  f"{shown(values[k, j])}")
        checked.append(values)
    return tuple(checked)


def _numeric(values) -> bool:
    try:
        return np.asarray(values).dtype.kind in "iuf"
    except (TypeError, ValueError):
        return False


def _joint_of(robot, column: int, quantity: str) -> str:
    """Which joint column ``column`` of ``quantity`` (q_d: of nq; else nv) belongs to."""
    names = robot.joint_names
    if quantity != "q_d" or robot.nq == robot.nv:
        return f"joint {shown(names[column])}"
    layout = robot.tangent_layout()
    for (start, continuous), name in zip(layout if layout is not None else (), names):
        if start <= column <= start + continuous:
            return f"joint {shown(name)}"
    return f"coordinate {column}"


class OffsetReference(Reference):
    """A reference given as a tangent offset ``dq(t)`` (length nv) from an ``origin``
    configuration (length nq): ``q_d = origin (+) dq(t)``, ``v_d = dq'(t)``, ``a_d =
    dq''(t)``. For robots with nq == nv that is plain addition; with continuous joints
    (``robot=`` given), a continuous joint's angle moves on the circle.

    How to write one: call ``OffsetReference.__init__(self, origin, nv, robot)`` and
    implement ``offset(times) -> (dq, dq', dq'')``, each of shape (N, nv).

    Raises
    ------
    TrajectoryError
        The origin is not a configuration of the robot (its size, or a continuous
        joint's (cos, sin) off the unit circle).
    """

    def __init__(self, origin, nv: int, robot=None):
        origin = as_vector("configuration", origin, robot.nq if robot is not None else np.size(origin))
        if robot is not None and nv != robot.nv:
            raise TrajectoryError(f"the reference moves {nv} joints, {shown(robot.name)} has {robot.nv}")
        super().__init__(origin.size, nv, robot)
        self.origin = origin
        layout = None if robot is None else robot.tangent_layout()
        self._circle = []  # (index of the (cos, sin) pair in q, index of the joint in v, its angle at the origin)
        for i, name in enumerate(() if robot is None else robot.joint_names):
            if layout is not None and layout[i, 1] == 1:  # a continuous joint: (cos, sin) on the unit circle
                start = layout[i, 0]
                pair = origin[start: start + 2]
                if abs(np.hypot(*pair) - 1.0) > 1e-6:
                    raise TrajectoryError(f"the configuration's (cos, sin) of continuous joint {shown(name)} must be on the "
                                          f"unit circle, got ({pair[0]:g}, {pair[1]:g})")
                self._circle.append((start, i, float(np.arctan2(pair[1], pair[0]))))
        self._plain = None if layout is None else np.array([(start, i) for i, (start, kind) in enumerate(layout) if not kind],
                                                           dtype=int).reshape(-1, 2)
        if robot is not None and robot.nq != robot.nv and layout is None:
            raise TrajectoryError(f"{shown(robot.name)} has joints other than revolute, prismatic and continuous ones; "
                                  "a reference of it cannot be an offset")

    @abstractmethod
    def offset(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dq, dq', dq'') at ``times`` (shape (N,)), each of shape (N, nv) [rad, rad/s,
        rad/s^2; m on a prismatic joint]."""

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        dq, v, a = self.offset(times)
        if self.nq == self.nv:  # a vector space
            return self.origin + dq, v, a
        q = np.empty((times.size, self.nq))
        q[:, self._plain[:, 0]] = self.origin[self._plain[:, 0]] + dq[:, self._plain[:, 1]]
        for start, joint, angle in self._circle:
            q[:, start], q[:, start + 1] = np.cos(angle + dq[:, joint]), np.sin(angle + dq[:, joint])
        return q, v, a


class FunctionReference(Reference):
    """Any callable ``function(t) -> (q_d, v_d, a_d)`` of ``robot`` as a reference: each
    instant asked for is one call, checked (:func:`checked_sample` names the time and the
    joint where it returns the wrong shape or a non-finite number).

    Raises
    ------
    TrajectoryError
        ``function`` is not callable.
    """

    def __init__(self, function, robot):
        if not callable(function):
            raise TrajectoryError(f"a reference must be an adsmc Reference or a callable t -> (q_d, v_d, a_d), got "
                                  f"{type(function).__name__}")
        super().__init__(robot=robot)
        self.function = function

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        rows = []
        for t in times.tolist():
            try:
                value = self.function(t)
            except Exception as error:  # the user's function: say when it failed, and how
                raise TrajectoryError(f"the reference function raised {type(error).__name__} at t = {t:g} s: "
                                      f"{shown(str(error))}") from error
            if not isinstance(value, (tuple, list)) or len(value) != 3:
                raise TrajectoryError(f"the reference function must return (q_d, v_d, a_d), at t = {t:g} s got {shown(value)}")
            row = [np.asarray(x, dtype=float) if _numeric(x) else None for x in value]
            for name, x, size in zip(("q_d", "v_d", "a_d"), row, (self.nq, self.nv, self.nv)):
                if x is None or x.shape != (size,):
                    raise TrajectoryError(f"the reference function's {name} at t = {t:g} s must have {size} values, got "
                                          + (f"shape {x.shape}" if x is not None else shown(value[("q_d", "v_d", "a_d").index(name)])))
            rows.append(row)
        return tuple(np.array([row[k] for row in rows]).reshape(times.size, -1) for k in range(3))


def as_reference(value, robot) -> Reference:
    """``value`` as a reference of ``robot``: a Reference as it is (its sizes checked), a
    callable wrapped (:class:`FunctionReference`).

    Raises
    ------
    InputError
        Neither, or a Reference of other sizes (the message says that a reference of a
        robot with continuous joints needs ``robot=``).
    """
    if isinstance(value, Reference):
        if not isinstance(getattr(value, "nq", None), int) or not isinstance(getattr(value, "nv", None), int):
            raise TrajectoryError(f"{type(value).__name__} must set its sizes nq and nv (Reference.__init__(self, nq, nv) "
                                  "or robot=), as adsmc.Reference's doc says")
        if (value.nq, value.nv) != (robot.nq, robot.nv):
            unbound = value.robot is None and robot.nq != robot.nv and value.nv == value.nq == robot.nq
            raise TrajectoryError(f"the reference has {value.nq} coordinates and {value.nv} velocities, the robot nq = "
                                  f"{robot.nq}, nv = {robot.nv}"
                                  + ("; a robot with continuous joints needs its reference built with robot=" if unbound else ""))
        return value
    return FunctionReference(value, robot)
