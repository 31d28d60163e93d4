"""The bundled analytic references ``ref(t) -> (q_d, v_d, a_d)``, with exact derivatives:
sinusoids, sums of them, a minimum-jerk point-to-point and a cubic spline.

Each is an :class:`~adsmc.sim.reference.OffsetReference`, a tangent-space offset
``dq(t)`` (length nv) from an origin configuration (length nq): ``q_d = origin (+) dq(t)``,
``v_d = dq'(t)``, ``a_d = dq''(t)``.
For robots with nq == nv that is plain addition; for continuous joints pass ``robot=`` so
the offset is applied with the robot's ``integrate`` (on the circle), and a centre,
start, goal or waypoint may then be given as one position per joint (length nv), a
continuous joint's as its angle [rad], instead of a configuration with its (cos, sin). Units: rad (m for
prismatic joints), rad/s, rad/s^2; frequencies in Hz.

``sample(times)`` evaluates many instants at once (one numpy call per quantity);
``check_limits(robot, times)`` refuses a reference that leaves a joint's position limits
(:mod:`adsmc.sim.reference`: the contract every reference keeps).
"""

from __future__ import annotations

import numpy as np

from ..checks import FINITE, NONNEGATIVE, POSITIVE, as_vector, number, numbers, per_joint, shown
from ..errors import TrajectoryError
from .reference import OffsetReference, Reference

__all__ = ["MultiSine", "Quintic", "Reference", "Sinusoid", "Spline"]


def _configuration(name: str, value, robot=None) -> np.ndarray:
    """A configuration of any length (its robot, when one is given, checks the length).
    For a ``robot`` with continuous joints, one value per joint (length nv) is read as
    joint positions, a continuous joint's as its angle [rad], and made a configuration."""
    try:
        size = None if isinstance(value, (str, bytes)) else np.size(value)
    except ValueError:  # a ragged nested list
        size = None
    if size is None:
        raise TrajectoryError(f"{name} must be a configuration (a vector of numbers), got {shown(value)}")
    vector = as_vector(name, value, size)
    if robot is None or robot.nq == robot.nv or size != robot.nv:
        return vector
    q, layout = np.empty(robot.nq), robot.tangent_layout()
    for (start, continuous), position in zip(layout, vector):
        q[start:start + 1 + continuous] = (np.cos(position), np.sin(position)) if continuous else position
    return q


def _per_joint(name: str, value, size: int, bound, unit: str, robot) -> np.ndarray:
    """``value``, a number or ``size`` of them (:func:`adsmc.checks.per_joint`). Without
    ``robot``, ``size`` counts the centre's coordinates: where fewer values are given, the
    message says that a centre holding continuous joints' (cos, sin) needs ``robot=``."""
    try:
        return per_joint(name, value, size, bound, unit, TrajectoryError)
    except TrajectoryError as error:
        fewer = robot is None and isinstance(value, (list, tuple, np.ndarray)) and 0 < len(value) < size
        if not fewer:
            raise
        raise TrajectoryError(f"{error} -- without robot= each of the centre's {size} coordinates is a joint; a robot "
                              f"with continuous joints, whose centre holds each one's (cos, sin), needs robot= to count "
                              "its joints") from None


class Sinusoid(OffsetReference):
    """``q_d(t) = center (+) amplitude sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    center : vector
        Configuration [rad, m] (length nq).
    amplitude, frequency, phase : number or one per joint
        [rad, m], [Hz] (>= 0) and [rad].
    robot : Dynamics, optional
        Needed for continuous joints (nq != nv): the offset is applied on the circle.

    Raises
    ------
    InputError
        An argument is malformed (the message names it; a TrajectoryError, which is an
        InputError, for the reference's own parameters), or, with ``robot``, the
        reference's size is not the robot's.
    """

    def __init__(self, center, amplitude, frequency, phase=0.0, robot=None):
        origin = _configuration("center", center, robot)
        nv = robot.nv if robot is not None else origin.size
        self.amplitude = _per_joint("amplitude", amplitude, nv, FINITE, "rad", robot)
        self.frequency = _per_joint("frequency", frequency, nv, NONNEGATIVE, "Hz", robot)
        self.phase = _per_joint("phase", phase, nv, FINITE, "rad", robot)
        super().__init__(origin, nv, robot)

    def highest_frequency(self) -> float:
        moving = self.frequency[self.amplitude != 0]
        return float(moving.max()) if moving.size else 0.0

    def offset(self, t):
        omega = 2 * np.pi * self.frequency
        angle = np.outer(t, omega) + self.phase
        return self.amplitude * np.sin(angle), self.amplitude * omega * np.cos(angle), -self.amplitude * omega**2 * np.sin(angle)


class MultiSine(OffsetReference):
    """A sum of sinusoids about ``center``: ``components`` is a list of
    ``(amplitude, frequency, phase)`` triples, each entry a number or one per joint.

    Raises
    ------
    InputError
        An argument is malformed (the message names it; a TrajectoryError, which is an
        InputError, for the reference's own parameters), or, with ``robot``, the
        reference's size is not the robot's.
    """

    def __init__(self, center, components, robot=None):
        origin = _configuration("center", center, robot)
        if not components:
            raise TrajectoryError("MultiSine needs at least one (amplitude, frequency, phase) component")
        self.parts = [Sinusoid(np.zeros(robot.nv if robot is not None else origin.size), *part) for part in components]
        super().__init__(origin, self.parts[0].nv, robot)

    def highest_frequency(self) -> float:
        return max(part.highest_frequency() for part in self.parts)

    def offset(self, t):
        offsets = [part.offset(t) for part in self.parts]
        return tuple(sum(values) for values in zip(*offsets))


class Quintic(OffsetReference):
    """Point to point from ``start`` to ``goal`` (configurations) in ``duration`` [s] with
    zero velocity and acceleration at both ends (the minimum-jerk quintic); holds ``goal``
    afterwards and ``start`` before t = 0.

    Raises
    ------
    InputError
        An argument is malformed (the message names it; a TrajectoryError, which is an
        InputError, for the reference's own parameters), or, with ``robot``, the
        reference's size is not the robot's.
    """

    def __init__(self, start, goal, duration, robot=None):
        origin = _configuration("start", start, robot)
        goal = as_vector("goal", _configuration("goal", goal, robot), origin.size)
        self.duration = number("duration", duration, POSITIVE, "s", TrajectoryError)
        self.distance = goal - origin if robot is None else robot.difference(origin, goal)
        super().__init__(origin, self.distance.size, robot)

    def offset(self, t):
        T = self.duration
        x = np.clip(t / T, 0.0, 1.0)[:, None]
        moving = ((t > 0) & (t < T))[:, None]
        s = x**3 * (10 - 15 * x + 6 * x**2)
        ds = np.where(moving, 30 * x**2 * (1 - x) ** 2 / T, 0.0)
        dds = np.where(moving, 60 * x * (1 - x) * (1 - 2 * x) / T**2, 0.0)
        return s * self.distance, ds * self.distance, dds * self.distance


class Spline(OffsetReference):
    """A C2 cubic spline (scipy ``CubicSpline``, clamped: zero velocity at both ends)
    through ``waypoints`` (configurations, one row each) at increasing ``times`` [s];
    holds the end points outside [times[0], times[-1]].

    Raises
    ------
    InputError
        An argument is malformed (the message names it; a TrajectoryError, which is an
        InputError, for the reference's own parameters), or, with ``robot``, the
        reference's size is not the robot's.
    """

    def __init__(self, times, waypoints, robot=None):
        times = np.array(numbers("Spline times [s]", times, error=TrajectoryError))
        rows = list(waypoints) if isinstance(waypoints, (list, tuple, np.ndarray)) else [waypoints]
        first = _configuration("Spline waypoint 0", rows[0], robot) if rows else np.zeros(0)
        waypoints = np.array([first] + [as_vector(f"Spline waypoint {i}", _configuration(f"Spline waypoint {i}", row, robot),
                                                  first.size) for i, row in enumerate(rows[1:], 1)])
        if times.ndim != 1 or times.size < 2 or times.size != waypoints.shape[0]:
            raise TrajectoryError(
                f"Spline needs at least 2 times and one waypoint per time, got {times.size} times and {waypoints.shape[0]} waypoints"
            )
        if not np.all(np.diff(times) > 0):
            raise TrajectoryError(f"Spline times must be strictly increasing, got {times.tolist()}")
        origin = waypoints[0].copy()
        offsets = waypoints - origin if robot is None else np.array([robot.difference(origin, w) for w in waypoints])
        self.start, self.end = times[0], times[-1]
        from scipy.interpolate import CubicSpline  # here: scipy.interpolate takes 0.3 s to load
        self._spline = CubicSpline(times, offsets, bc_type="clamped")
        super().__init__(origin, offsets.shape[1], robot)

    def offset(self, t):
        inside = ((t > self.start) & (t < self.end))[:, None]
        clamped = np.clip(t, self.start, self.end)
        return self._spline(clamped), np.where(inside, self._spline(clamped, 1), 0.0), np.where(inside, self._spline(clamped, 2), 0.0)
