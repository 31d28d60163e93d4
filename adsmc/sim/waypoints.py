"""Time-optimal, jerk-limited motion through waypoints: :class:`Waypoints`, timed by
ruckig (https://ruckig.com) under each joint's velocity, acceleration and jerk limits.

Ruckig is used state to state only, one segment at a time: each segment goes from rest
at one waypoint to rest at the next, the time-optimal motion under the limits, with the
joints synchronised (ruckig's default: every joint arrives when the slowest can). Its
intermediate-waypoint mode, which would not stop at the waypoints, is never used: the
community version of ruckig sends such problems to a cloud service. Here ``Ruckig(nv)``
calculates offline, with no intermediate positions.

In a segment each joint's motion has up to 7 phases of constant jerk, so its position is
a cubic of time in each phase: p(τ) = p0 + v0 τ + a0 τ²/2 + j τ³/6 from the phase's
start, with ruckig's phase durations ``Profile.t``, its phase-start values ``Profile.p``,
``.v``, ``.a`` and its jerks ``Profile.j``. Those cubics are laid, once, into one scipy
``PPoly`` over every joint's phase boundaries, so that ``offset(times)`` is three
vectorised evaluations of the very motion ruckig's ``Trajectory.at_time`` gives.

The path through configurations that this is, :class:`PiecewiseReference` (rows of
configurations read and unwrapped into offsets, pieces of polynomial held at their
ends), is also what a planner's samples become (:class:`~adsmc.sim.sampled.Trajectory`).
"""

from __future__ import annotations

import itertools

import numpy as np

from ..checks import POSITIVE, instance, per_joint, shown
from ..dynamics.base import Dynamics
from ..errors import TrajectoryError
from .reference import OffsetReference, _joint_of
from .trajectories import _configuration

__all__ = ["PiecewiseReference", "Waypoints"]


class PiecewiseReference(OffsetReference):
    """An offset that is a piecewise polynomial of time from ``start`` to ``end`` =
    ``duration`` [s], held outside with v_d = a_d = 0. Subclasses call
    ``OffsetReference.__init__``, then :meth:`_follow` with the pieces."""

    def _follow(self, breakpoints: np.ndarray, pieces: np.ndarray, final: tuple) -> None:
        """Move along ``pieces`` (scipy ``PPoly`` coefficients, highest power first, of
        shape (degree + 1, M, nv)) on ``breakpoints`` (M + 1 increasing times [s]) and hold
        from the last one on. ``final`` is the (position, velocity, acceleration) there,
        kept as one more piece (its Taylor polynomial) so that the end too is evaluated
        from its own values, not as the far end of the piece before it."""
        from scipy.interpolate import PPoly  # here: scipy.interpolate takes 0.3 s to load

        taylor = np.zeros((pieces.shape[0], 1, pieces.shape[2]))
        taylor[-1, 0], taylor[-2, 0], taylor[-3, 0] = final[0], final[1], 0.5 * np.asarray(final[2])
        self._polynomial = PPoly(np.concatenate([pieces, taylor], axis=1), np.append(breakpoints, breakpoints[-1] + 1.0))
        self.start, self.end = float(breakpoints[0]), float(breakpoints[-1])
        self.duration = self.end

    def offset(self, times):
        clamped = np.clip(times, self.start, self.end)
        moving = ((times >= self.start) & (times <= self.end))[:, None]
        return (self._polynomial(clamped), np.where(moving, self._polynomial(clamped, 1), 0.0),
                np.where(moving, self._polynomial(clamped, 2), 0.0))


def _robot(robot) -> Dynamics:
    """``robot`` if it is a robot (a Dynamics), else a TrajectoryError."""
    return instance("robot", robot, Dynamics, "an adsmc Dynamics object (adsmc.load_robot)", TrajectoryError)


def _holds_bool(value) -> bool:
    """Whether a (nested) list or tuple ``value`` holds a boolean."""
    if isinstance(value, (list, tuple)):
        return any(isinstance(x, (bool, np.bool_)) or _holds_bool(x) for x in value)
    return False


def _table(name: str, value, count: int | None, widths, row: str, robot=None) -> np.ndarray:
    """``value`` as a finite float array of ``count`` rows (any number where None), one
    per ``row``, of one of ``widths`` numbers each (any number where None).

    Raises
    ------
    TrajectoryError
        Another shape or kind, or a number not finite (its row and joint named).
    """
    if _holds_bool(value):  # numpy would read true as 1.0 beside numbers
        raise TrajectoryError(f"{name} must hold numbers, got true or false in {shown(value)}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # rows of different lengths
        array = None
    numeric = array is not None and array.dtype.kind in "iuf"
    if not (numeric and array.ndim == 2 and array.shape[1] >= 1 and (count is None or array.shape[0] == count)
            and (widths is None or array.shape[1] in widths)):
        rows = f"one row per {row}" + ("" if count is None else f" ({count})")
        each = "numbers" if widths is None else " or ".join(map(str, dict.fromkeys(widths))) + " numbers"
        got = (f"shape {array.shape}" if numeric else "rows of different lengths" if array is None
               else f"{type(value).__name__} {shown(value)}")
        raise TrajectoryError(f"{name} must be an array of {rows}, each of {each}, got {got}")
    array = array.astype(float)
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        k, j = bad[0]
        where = (f"column {j}" if robot is None
                 else _joint_of(robot, j, "q_d" if array.shape[1] == robot.nq else "v_d"))
        raise TrajectoryError(f"{name} must be finite, got {shown(array[k, j])} at {row} {k}, {where}")
    return array


def _configurations(name: str, rows, robot, count: int | None = None, row: str = "sample") -> np.ndarray:
    """``rows`` as an (N, nq) array of configurations: each row a configuration or, for a
    ``robot`` with continuous joints, one position per joint, a continuous joint's its
    angle [rad] (:func:`adsmc.sim.trajectories._configuration`). A TrajectoryError for
    what :func:`_table` refuses and a continuous joint's (cos, sin) off the unit circle."""
    layout = None if robot is None else robot.tangent_layout()
    widths = None if robot is None else (robot.nq, robot.nv) if layout is not None else (robot.nq,)
    array = _table(name, rows, count, widths, row, robot)
    if robot is None or robot.nq == robot.nv or layout is None:
        return array
    if array.shape[1] == robot.nv:
        return np.array([_configuration(name, positions, robot) for positions in array])
    continuous = np.flatnonzero(layout[:, 1] == 1)
    starts = layout[continuous, 0]
    off = np.argwhere(np.abs(np.hypot(array[:, starts], array[:, starts + 1]) - 1.0) > 1e-6)
    if off.size:
        k, c = off[0]
        raise TrajectoryError(f"{name}: the (cos, sin) of continuous joint {shown(robot.joint_names[continuous[c]])} must be "
                              f"on the unit circle, got ({array[k, starts[c]]:g}, {array[k, starts[c] + 1]:g}) at {row} {k}")
    return array


def _unwrapped(robot, configurations: np.ndarray) -> np.ndarray:
    """The offsets (N, nv) of ``configurations`` (N, nq) from the first: a revolute or
    prismatic joint's its difference, a continuous joint's its angle unwrapped row to
    row (each step the shortest way round, ``robot.difference``)."""
    if robot is None or robot.nq == robot.nv:
        return configurations - configurations[0]
    steps = [robot.difference_unchecked(q0, q1) for q0, q1 in itertools.pairwise(configurations)]
    offsets = np.vstack([np.zeros(robot.nv), np.cumsum(steps, axis=0)])
    layout = robot.tangent_layout()
    plain = layout[:, 1] == 0
    offsets[:, plain] = configurations[:, layout[plain, 0]] - configurations[0, layout[plain, 0]]
    return offsets


class Waypoints(PiecewiseReference):
    """Through ``waypoints`` in turn, from rest at each to rest at the next, each segment
    the time-optimal jerk-limited motion ruckig finds (module doc); starts at rest at the
    first waypoint at t = 0 and holds the last after ``duration``.

    Parameters
    ----------
    robot : Dynamics
        The robot: its joints, position limits and default limits.
    waypoints : array of shape (N, nq) or (N, nv)
        At least 2 configurations [rad, m], one per row, within the joints' position
        limits; with continuous joints, one position per joint, a continuous joint's as
        its angle [rad] (it turns the shortest way from each waypoint to the next).
    max_velocity : number or one per joint, optional
        [rad/s, m/s], > 0; by default the model file's velocity limits (then required
        where the model gives a joint none: 0 or inf).
    max_acceleration, max_jerk : number or one per joint, optional
        [rad/s², m/s²] and [rad/s³, m/s³], > 0; by default the robot file's ``[limits]``
        ``acceleration`` and ``jerk``, else required.

    Attributes
    ----------
    waypoints : numpy.ndarray
        The waypoints as configurations, shape (N, nq).
    arrival_times : numpy.ndarray
        When each waypoint is reached [s], shape (N,): 0 for the first, ``duration`` for
        the last.
    segments : list of ruckig.Trajectory
        Ruckig's motion of each segment, in the time from the segment's start.
    max_velocity, max_acceleration, max_jerk : numpy.ndarray
        The limits the motion keeps, one per joint.
    duration : float
        The total time [s], the sum of the segments' durations.

    Raises
    ------
    TrajectoryError
        Fewer than 2 waypoints, a malformed one (the waypoint and joint named), one
        outside a joint's position limits, a limit missing or not > 0, or ruckig cannot
        time a segment (the segment and ruckig's answer).
    """

    def __init__(self, robot, waypoints, max_velocity=None, max_acceleration=None, max_jerk=None):
        robot = _robot(robot)
        configurations = _configurations("waypoints", waypoints, robot, row="waypoint")
        if configurations.shape[0] < 2:
            raise TrajectoryError(f"Waypoints needs at least 2 waypoints, got {configurations.shape[0]}")
        super().__init__(configurations[0], robot.nv, robot)
        _check_within_limits(robot, configurations)
        self.waypoints = configurations
        self.max_velocity, self.max_acceleration, self.max_jerk = _limits(robot, max_velocity, max_acceleration, max_jerk)
        offsets = _unwrapped(robot, configurations)
        self._time_segments()
        self.arrival_times = np.concatenate([[0.0], np.cumsum([segment.duration for segment in self.segments])])
        breakpoints, pieces = _pieces(robot, self.segments, self.arrival_times)
        self._follow(breakpoints, pieces, (offsets[-1], np.zeros(robot.nv), np.zeros(robot.nv)))

    def _time_segments(self) -> None:
        """:attr:`segments`, ruckig's motion between each waypoint and the next."""
        offsets = _unwrapped(self.robot, self.waypoints)
        self.segments = [self._time(self.robot, i, offsets[i], offsets[i + 1]) for i in range(len(offsets) - 1)]

    def __getstate__(self) -> dict:  # ruckig's trajectories do not pickle: they are timed again, alike
        return {name: value for name, value in vars(self).items() if name != "segments"}

    def __setstate__(self, state: dict) -> None:
        vars(self).update(state)
        self._time_segments()

    def _time(self, robot, index: int, start: np.ndarray, goal: np.ndarray):
        """Ruckig's time-optimal motion from rest at ``start`` to rest at ``goal`` (offsets),
        segment ``index``.

        Raises
        ------
        TrajectoryError
            Ruckig refuses the input or finds no motion (the segment and its answer).
        """
        import ruckig  # here: a Trajectory, which imports this module, needs none

        timing = ruckig.InputParameter(robot.nv)
        timing.current_position, timing.target_position = start.tolist(), goal.tolist()
        timing.max_velocity, timing.max_acceleration, timing.max_jerk = (
            limit.tolist() for limit in (self.max_velocity, self.max_acceleration, self.max_jerk))
        segment = ruckig.Trajectory(robot.nv)
        where = f"segment {index} (waypoint {index} to {index + 1})"
        try:
            result = ruckig.Ruckig(robot.nv).calculate(timing, segment)
        except ruckig.RuckigError as failure:
            answer = next((line.strip() for line in str(failure).splitlines() if line.strip()), type(failure).__name__)
            answer = answer.removeprefix("[ruckig] ").removesuffix(" input:")  # the input follows on the next lines
            raise TrajectoryError(f"ruckig cannot time {where}: it answers {shown(answer)}") from None
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise TrajectoryError(f"ruckig cannot time {where}: it answers {result.name}")
        for joint, profile in zip(robot.joint_names, segment.profiles[0]):
            if profile.brake.duration > 0 or profile.accel.duration > 0:
                raise TrajectoryError(f"ruckig's motion of joint {shown(joint)} in {where} starts with a brake phase, which "
                                      "a motion from rest never has")
        return segment


def _check_within_limits(robot, configurations: np.ndarray) -> None:
    """Refuse a waypoint that puts a revolute or prismatic joint outside its position
    limits (continuous joints have none), naming the first such waypoint and joint."""
    layout = robot.tangent_layout()
    limited = layout[:, 1] == 0
    names = np.array(robot.joint_names)[limited]
    columns = layout[limited, 0]
    low, high = robot.lower_position_limit[columns], robot.upper_position_limit[columns]
    outside = np.argwhere((configurations[:, columns] < low) | (configurations[:, columns] > high))
    if outside.size:
        k, j = outside[0]
        raise TrajectoryError(f"waypoint {k} puts joint {shown(str(names[j]))} at {configurations[k, columns[j]]:.6g}, "
                              f"outside its limits [{low[j]:g}, {high[j]:g}]")


def _limits(robot, max_velocity, max_acceleration, max_jerk) -> tuple:
    """The velocity, acceleration and jerk limits, one per joint: those given, else the
    model file's velocity limits and the robot file's ``[limits]``.

    Raises
    ------
    TrajectoryError
        One not > 0, or none given and none to default to (the message says where to
        give it).
    """
    if max_velocity is None:
        unlimited = np.flatnonzero(~((robot.velocity_limit > 0) & np.isfinite(robot.velocity_limit)))
        if unlimited.size:
            k = unlimited[0]
            raise TrajectoryError(f"Waypoints needs max_velocity [rad/s, m/s]: the model file gives joint "
                                  f"{shown(robot.joint_names[k])} no velocity limit ({robot.velocity_limit[k]:g}); give "
                                  "it (a number or one per joint: Waypoints(..., max_velocity=...), or `max_velocity = "
                                  "...` in a waypoints file)")
        max_velocity = robot.velocity_limit
    limits = [per_joint("max_velocity", max_velocity, robot.nv, POSITIVE, "rad/s, m/s", TrajectoryError)]
    file_limits = getattr(robot, "motion_limits", {})
    for name, value, key, unit in (("max_acceleration", max_acceleration, "acceleration", "rad/s^2, m/s^2"),
                                   ("max_jerk", max_jerk, "jerk", "rad/s^3, m/s^3")):
        if value is None:
            value = file_limits.get(key)
        if value is None:
            raise TrajectoryError(f"Waypoints needs {name} [{unit}]: the robot file of {shown(robot.name)} gives none; give "
                                  f"it (a number or one per joint: Waypoints(..., {name}=...), or `{name} = ...` in a "
                                  f"waypoints file) or add `[limits] {key} = ...` to the robot file")
        limits.append(per_joint(name, value, robot.nv, POSITIVE, unit, TrajectoryError))
    return tuple(limits)


def _pieces(robot, segments: list, arrival_times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The breakpoints (M + 1,) [s] and the cubic coefficients (4, M, nv), highest power
    first, of every joint's motion through ``segments`` (starting at ``arrival_times``):
    between each two of all the joints' phase boundaries, each joint's phase cubic
    written from that breakpoint on (for a joint whose own phase started earlier, its
    cubic moved there: p, v, a at the breakpoint, the same jerk)."""
    phases = []  # per joint: (start [s], p0, v0, a0, jerk) of each phase of positive length
    for joint in range(robot.nv):
        rows = []
        for begin, end, segment in zip(arrival_times, arrival_times[1:], segments):
            profile = segment.profiles[0][joint]
            durations = np.append(profile.t, np.inf)  # the 7 phases, then at rest until the segment ends
            starts = begin + np.concatenate([[0.0], np.cumsum(durations[:-1])])
            phase = np.stack([starts, profile.p, profile.v, profile.a, np.append(profile.j, 0.0)], axis=1)
            rows.append(phase[(durations > 0) & (starts < end)])
        phases.append(np.concatenate(rows))
    breakpoints = np.unique(np.concatenate([joint_phases[:, 0] for joint_phases in phases] + [arrival_times[-1:]]))
    left = breakpoints[:-1]
    pieces = np.empty((4, left.size, robot.nv))
    for joint, joint_phases in enumerate(phases):
        start, p0, v0, a0, jerk = joint_phases[np.searchsorted(joint_phases[:, 0], left, side="right") - 1].T
        tau = left - start
        pieces[:, :, joint] = (jerk / 6, 0.5 * (a0 + jerk * tau), v0 + tau * (a0 + 0.5 * jerk * tau),
                               p0 + tau * (v0 + tau * (0.5 * a0 + tau * jerk / 6)))
    return breakpoints, pieces
