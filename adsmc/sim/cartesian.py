"""A task-space reference: a frame's path in the world (its positions, optionally its
orientations, at given times) turned into the joint reference ``(q_d, v_d, a_d)`` that
every controller tracks, by Pinocchio's closed-loop inverse kinematics (CLIK).

Why here, once: the controllers act in joint space; a path given where the tool goes
must become a joint motion that puts the tool on it, with the velocity and the
acceleration of that motion (the controllers' feed-forward). Solving it once, at
construction, on the run's control grid, keeps the closed loop as fast as with any
joint reference, and refuses a path the robot cannot follow -- out of reach, through a
singularity, past a joint's limits -- before a run starts, naming the time and why.

The method (:class:`CartesianReference`):

- the task path is interpolated C2 between its samples: positions by a clamped cubic
  spline (at rest at both ends, as the reference holds its ends before and after),
  orientations by ``scipy.spatial.transform.RotationSpline`` (continuous angular rate
  and acceleration); without orientations the task is the 3 position rows;
- first-order CLIK with damped least squares on a grid of step ``dt``: at each grid
  time, J (``LOCAL_WORLD_ALIGNED``), e = [p_d - p; log3(R_d R^T)] (world),
  ``q' = J+ (x_d' + K e)`` with ``J+ = J^T (J J^T + lambda^2 I)^-1``, and
  ``q'' = d/dt q'``: ``J+ (x_d'' + K (x_d' - J q') - J' q') + (I - J+ J) J'^T y`` with
  ``y = (J J^T + lambda^2 I)^-1 (x_d' + K e)``. J' is Pinocchio's
  ``getFrameJacobianTimeVariation`` (``LOCAL_WORLD_ALIGNED``): J' q' is the frame's
  classical acceleration at (q, q', 0), and the last term is the rate of the
  pseudo-inverse, which moves a redundant robot's null space (a position task of a
  6-joint arm: without it q'' is off dv/dt by 1 % on UR5's circle) and is of order
  lambda^2 where J is square;
- q steps by ``q (+) (q' dt + q'' dt^2 / 2)``: the Euler step ``q' dt`` leaves a lag
  ``e ~ x'' dt / (2 K)`` that the CLIK's q'' reads as a correction it never makes,
  off dv/dt by ``K^2 e`` (5 % of q'' on UR5's circle); the second-order step keeps the
  grid's q, q' and q'' each the derivative of the one before to O(dt^2).

Between grid points :meth:`CartesianReference.sample` interpolates by quintic Hermite
polynomials (q, q', q'' matched at both ends of each step); :meth:`~CartesianReference.extras`
measures a run's frame error, recorded in ``Result.extras``; :func:`frame_error` sums it up.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..checks import POSITIVE, as_vector, instance, number, numbers, shown, text
from ..dynamics.robot import RobotDynamics
from ..errors import InputError, TrajectoryError
from ..resources import check_fits
from .reference import OffsetReference

__all__ = ["CartesianReference", "frame_error"]

#: the pose error [m, rad] the inverse kinematics at the path's start must fall below
START_TOLERANCE = 1e-9
#: the damped Newton steps it may take, each at most STEP_LIMIT [rad, m] long
START_STEPS, STEP_LIMIT = 50, 0.5
#: how far a rotation matrix may be from orthonormal (max |R^T R - I|)
ORTHONORMAL = 1e-6

_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: quintic Hermite basis on s in [0, 1], one row per weight of (p0, h v0, h^2 a0, p1, h v1,
#: h^2 a1), one column per power s^0 ... s^5
_HERMITE = np.array([[1, 0, 0, -10, 15, -6], [0, 1, 0, -6, 8, -3], [0, 0, 0.5, -1.5, 1.5, -0.5],
                     [0, 0, 0, 10, -15, 6], [0, 0, 0, -4, 7, -3], [0, 0, 0, 0.5, -1, 0.5]])


class CartesianReference(OffsetReference):
    """The joint reference that moves ``frame`` of ``robot`` along a path in the world
    (module doc: the method).

    Parameters
    ----------
    robot : RobotDynamics
        The robot (:func:`adsmc.load_robot`).
    frame : str
        A frame of ``robot.model`` (UR5's ``"tool0"``).
    times : sequence of numbers
        The path's sample times [s], strictly increasing, at least 2.
    positions : array (N, 3)
        The frame's origin at each time, in the world [m].
    rotations : array (N, 3, 3), optional
        Its orientation at each time (rotation matrices, in the world); None: only the
        position is a task, and a redundant robot's other joints take the least motion.
    q0 : vector, optional
        Where the inverse kinematics at ``times[0]`` starts (default ``robot.home``): of
        the configurations that put the frame on the path's start, the one it converges to.
    dt : number
        The grid step [s], > 0: the run's control period (then the run samples the grid
        itself; any other times are interpolated).
    gain : number
        K [1/s], > 0 with ``gain * dt <= 1``: how fast the CLIK closes a task error.
        100/s closes one in 10 ms and, with the second-order step, keeps the frame within
        1e-7 m of a 0.1 m circle in 4 s (UR5); the grid's dv/dt - q'' grows as K.
    damping : number
        lambda, > 0 [the units of J: m/rad, 1]: the damped least squares'
        regularization; 1e-3 shifts J's singular values of UR5 (0.2-1) by at most 2.5e-5
        relatively.
    tolerance : number
        The largest task error [m; rad for the orientation] at a grid time, > 0: a path
        the CLIK leaves further is refused as unreachable (UR5's circle stays within
        6e-8 m at dt = 1 ms, 1.4e-6 m at 10 ms: 1e-4 is a wide margin).
    singular : number
        The smallest singular value of J allowed [m/rad, 1], > 0: a path where J's is
        below is refused as passing through a singularity (there the joints would move
        100 times faster than the task, in rad/s per m/s).

    Attributes
    ----------
    grid : numpy.ndarray
        The grid times [s], shape (M,), from times[0] to times[-1] in steps of ``step``
        (``dt``, or a little less where ``dt`` does not divide the path's length).
    q_grid, v_grid, a_grid : numpy.ndarray
        q_d, v_d, a_d on the grid, shapes (M, nq), (M, nv), (M, nv).
    task_error : float
        The largest task error on the grid [m, rad].

    Raises
    ------
    TrajectoryError
        A path of the wrong shape, with a number that is not finite or a rotation that is
        not one, a frame the model does not have, a bad gain, damping, tolerance or
        threshold; a path the robot cannot follow: unreachable (the inverse kinematics
        does not converge at the start, or leaves the path beyond ``tolerance``),
        through a singularity, or taking a joint past its limits -- naming the time.
    InputError
        ``robot`` is not a RobotDynamics, or ``q0`` not one of its configurations.
    """

    def __init__(self, robot, frame: str, times, positions, rotations=None, q0=None, dt: float = 1e-3, *,
                 gain: float = 100.0, damping: float = 1e-3, tolerance: float = 1e-4, singular: float = 1e-2):
        robot = instance("robot", robot, RobotDynamics, "an adsmc RobotDynamics (adsmc.load_robot)")
        self.frame = _frame(robot, frame)
        times = np.array(numbers("times [s]", times, error=TrajectoryError))
        if times.size < 2 or not np.all(np.diff(times) > 0):
            raise TrajectoryError(f"times must be at least 2 strictly increasing times [s], got {shown(times)}")
        positions = _array("positions", positions, (times.size, 3))
        if rotations is not None:
            rotations = _rotations(_array("rotations", rotations, (times.size, 3, 3)), times)
        q0 = robot.home if q0 is None else as_vector("q0", q0, robot.nq)
        self.dt = number("dt", dt, POSITIVE, "s", TrajectoryError)
        self.gain = number("gain", gain, POSITIVE, "1/s", TrajectoryError)
        if self.gain * self.dt > 1:
            raise TrajectoryError(f"gain * dt must be <= 1 (the CLIK error decays by 1 - gain dt per step), got "
                                  f"{self.gain:g} 1/s * {self.dt:g} s = {self.gain * self.dt:g}")
        self.damping = number("damping", damping, POSITIVE, "", TrajectoryError)
        self.tolerance = number("tolerance", tolerance, POSITIVE, "m, rad", TrajectoryError)
        self.singular = number("singular", singular, POSITIVE, "", TrajectoryError)
        self._limited = _limited(robot)
        from scipy.interpolate import CubicSpline  # here: scipy.interpolate and scipy.spatial take 0.4 s each to load
        from scipy.spatial.transform import Rotation, RotationSpline

        self._model, self._data = robot.model, pin.Data(robot.model)  # its own Data: a run's computations keep theirs
        self._frame_id = robot.model.getFrameId(self.frame)
        self.start, self.end = float(times[0]), float(times[-1])
        self._positions = CubicSpline(times, positions, bc_type="clamped")
        self._rotations = None if rotations is None else RotationSpline(times, Rotation.from_matrix(rotations))
        self._rows = 3 if rotations is None else 6
        self._solve(self._start_on_path(q0))
        super().__init__(self.q_grid[0], robot.nv, robot)
        self.duration = self.end

    # -- the task -----------------------------------------------------------------------
    def task(self, times: np.ndarray) -> tuple:
        """The path at ``times`` [s] (each within [times[0], times[-1]]): positions (N, 3)
        [m], rotations (N, 3, 3) (None without), and the task's rate (N, rows) [m/s;
        rad/s] and acceleration [m/s^2; rad/s^2], the angular rows in the world."""
        p, dp, ddp = self._positions(times), self._positions(times, 1), self._positions(times, 2)
        if self._rotations is None:
            return p, None, dp, ddp
        R = self._rotations(times)
        # RotationSpline's rate and acceleration are the body's; R takes both to the world
        # (d/dt (R w) = R (w x w) + R w' = R w')
        w, dw = R.apply(self._rotations(times, 1)), R.apply(self._rotations(times, 2))
        return p, R.as_matrix(), np.hstack([dp, w]), np.hstack([ddp, dw])

    def _error(self, q, p_d, R_d) -> tuple[np.ndarray, np.ndarray]:
        """J at ``q`` (the task's rows, world) and the task error e = [p_d - p; log3(R_d R^T)]."""
        J = pin.computeFrameJacobian(self._model, self._data, q, self._frame_id, _WORLD)[:self._rows]
        placed = self._data.oMf[self._frame_id]
        e = p_d - placed.translation
        return J, e if R_d is None else np.concatenate([e, pin.log3(R_d @ placed.rotation.T)])

    def _start_on_path(self, q: np.ndarray) -> np.ndarray:
        """The configuration, from ``q``, that puts the frame on the path at its start:
        damped Newton steps until the pose error is below :data:`START_TOLERANCE`."""
        p_d, R_d, _, _ = self.task(np.array([self.start]))
        for _ in range(START_STEPS):
            J, e = self._error(q, p_d[0], None if R_d is None else R_d[0])
            if np.abs(e).max() < START_TOLERANCE:
                return q
            step = J.T @ _solved(J @ J.T + self.damping**2 * np.eye(self._rows), e, self.start)
            q = pin.integrate(self._model, q, step * min(1.0, STEP_LIMIT / np.abs(step).max()))
        raise TrajectoryError(f"the frame's path is unreachable at t = {self.start:g} s: the inverse kinematics from q0 "
                              f"ends {_said(e)} from the path's start after {START_STEPS} steps (it must come within "
                              f"{START_TOLERANCE:g} m, rad)")

    def _solve(self, q: np.ndarray) -> None:
        """The CLIK on the grid from ``q`` (module doc), refusing the path where it cannot
        be followed."""
        count = max(1, math.ceil((self.end - self.start) / self.dt - 1e-9))
        model = self._model
        check_fits(8.0 * (count + 1) * (model.nq + 3 * model.nv + 36), f"the CLIK's grid of {count + 1} steps",
                   "shorten the path or raise dt")
        self.grid = np.linspace(self.start, self.end, count + 1)
        self.step = h = (self.end - self.start) / count
        p_d, R_d, dx_d, ddx_d = self.task(self.grid)
        data, frame, K = self._data, self._frame_id, self.gain
        damping = self.damping**2 * np.eye(self._rows)
        self.q_grid, self._offsets = np.empty((count + 1, model.nq)), np.zeros((count + 1, model.nv))
        self.v_grid, self.a_grid = np.empty((count + 1, model.nv)), np.empty((count + 1, model.nv))
        self.task_error = 0.0
        for k, t in enumerate(self.grid):
            self._check_limits(q, t)
            J, e = self._error(q, p_d[k], None if R_d is None else R_d[k])
            size = max(_sizes(e))
            if size > self.tolerance:
                raise TrajectoryError(f"the frame's path is unreachable at t = {t:g} s: the inverse kinematics leaves the "
                                      f"frame {_said(e)} from it (tolerance {self.tolerance:g})")
            smallest = np.linalg.svd(J, compute_uv=False)[-1]
            if smallest < self.singular:
                raise TrajectoryError(f"the frame's path passes through a singularity at t = {t:g} s: the smallest "
                                      f"singular value of J is {smallest:.3g}, below {self.singular:g}")
            A = J @ J.T + damping
            y = _solved(A, dx_d[k] + K * e, t)
            v = J.T @ y
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
            J_dot = pin.getFrameJacobianTimeVariation(model, data, frame, _WORLD)[:self._rows]
            w = J_dot.T @ y  # w - J+ J w: the rate of J+, applied to x_d' + K e
            a = w + J.T @ _solved(A, ddx_d[k] + K * (dx_d[k] - J @ v) - J_dot @ v - J @ w, t)
            self.q_grid[k], self.v_grid[k], self.a_grid[k] = q, v, a
            self.task_error = max(self.task_error, size)
            if k < count:
                move = v * h + 0.5 * a * h * h
                q, self._offsets[k + 1] = pin.integrate(model, q, move), self._offsets[k] + move

    def _check_limits(self, q: np.ndarray, t: float) -> None:
        names, index, low, high = self._limited
        outside = (q[index] < low) | (q[index] > high)
        if outside.any():
            i = int(np.argmax(outside))
            raise TrajectoryError(f"the frame's path takes joint {shown(names[i])} past its limits [{low[i]:g}, {high[i]:g}] "
                                  f"at t = {t:g} s: q_d = {q[index[i]]:.6g}")

    # -- the reference --------------------------------------------------------------------
    def offset(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The grid's tangent offsets from its first q, and v_d, a_d, by quintic Hermite
        interpolation between grid points; the ends held outside [times[0], times[-1]]."""
        h, count, powers = self.step, self.grid.size - 1, np.arange(6)
        x = np.clip((times - self.start) / h, 0.0, count)
        k = np.minimum(x.astype(int), count - 1)
        s = (x - k)[:, None] ** powers  # s^0 ... s^5 and their derivatives in s
        ds = np.hstack([np.zeros((times.size, 1)), powers[1:] * s[:, :5]])
        dds = np.hstack([np.zeros((times.size, 2)), (powers[2:] * (powers[2:] - 1)) * s[:, :4]])
        ends = np.stack([self._offsets[k], h * self.v_grid[k], h * h * self.a_grid[k],
                         self._offsets[k + 1], h * self.v_grid[k + 1], h * h * self.a_grid[k + 1]])  # (6, N, nv)
        dq, v, a = (np.einsum("ni,inj->nj", basis @ _HERMITE.T, ends) for basis in (s, ds, dds))
        inside = ((times >= self.start) & (times <= self.end))[:, None]
        return dq, np.where(inside, v / h, 0.0), np.where(inside, a / (h * h), 0.0)

    def extras(self, t: np.ndarray, q: np.ndarray) -> dict:
        """The frame's tracking error of the motion ``q`` (one row per time in ``t`` [s]):
        ``frame_position_error`` p_d(t) - p(q) [m], ``frame_rotation_error`` log3(R_d
        R^T) [rad] (world; with rotations only) and ``frame_target`` p_d(t) [m], each (N, 3).

        Returns
        -------
        dict of str to numpy.ndarray
        """
        held = np.clip(np.asarray(t, dtype=float), self.start, self.end)
        p_d, R_d, _, _ = self.task(held)
        p, R = np.empty((held.size, 3)), np.empty((held.size, 3, 3))
        for i, row in enumerate(q):
            pin.forwardKinematics(self._model, self._data, row)
            placed = pin.updateFramePlacement(self._model, self._data, self._frame_id)
            p[i], R[i] = placed.translation, placed.rotation
        extras = {"frame_position_error": p_d - p, "frame_target": p_d}
        if R_d is not None:
            from scipy.spatial.transform import Rotation

            extras["frame_rotation_error"] = Rotation.from_matrix(R_d @ R.transpose(0, 2, 1)).as_rotvec()
        return extras


def frame_error(result) -> dict:
    """The frame error of a run that tracked a :class:`CartesianReference`, from its
    ``result.extras``: ``position_rms`` and ``position_max`` of |p_d - p| [m] and, where
    the path had orientations, ``rotation_rms`` and ``rotation_max`` of the rotation
    error's angle [rad], over every recorded sample.

    Returns
    -------
    dict of str to float

    Raises
    ------
    InputError
        ``result`` has no frame error (it tracked a joint reference).
    """
    extras = getattr(result, "extras", None)
    if not isinstance(extras, dict) or "frame_position_error" not in extras:
        held = ", ".join(map(shown, extras)) if isinstance(extras, dict) and extras else "nothing"
        raise InputError(f"frame_error needs a run that tracked a CartesianReference (its extras hold "
                         f"frame_position_error), got a {type(result).__name__} whose extras hold {held}")
    summary = {}
    for name, key in (("position", "frame_position_error"), ("rotation", "frame_rotation_error")):
        if key in extras:
            size = np.linalg.norm(extras[key], axis=1)
            summary.update({f"{name}_rms": float(np.sqrt(np.mean(size**2))), f"{name}_max": float(size.max())})
    return summary


def _frame(robot: RobotDynamics, frame) -> str:
    """``frame`` if ``robot.model`` has exactly one frame of that name."""
    frame = text("frame", frame, TrajectoryError)
    named = [f for f in robot.model.frames if f.name == frame]
    if not named:
        known = [f.name for f in robot.model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]
        listed = ", ".join(known[-8:])
        raise TrajectoryError(f"frame must be a frame of {shown(robot.name)}, got {shown(frame)} (its frames include "
                              f"{'..., ' if len(known) > 8 else ''}{listed})")
    if len(named) > 1:  # e.g. an MJCF joint and site of one name
        raise TrajectoryError(f"frame {shown(frame)} names {len(named)} frames of {shown(robot.name)}; rename one in the "
                              "model file")
    return frame


def _array(name: str, value, shape: tuple) -> np.ndarray:
    """``value`` as a finite float array of ``shape``."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # ragged nested lists
        array = None
    if array is None or array.dtype.kind not in "iuf":
        raise TrajectoryError(f"{name} must be an array of numbers of shape {shape} (one row per time), got {shown(value)}")
    if array.shape != shape:
        raise TrajectoryError(f"{name} must have shape {shape} (one row per time), got shape {array.shape}")
    array = array.astype(float)
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        raise TrajectoryError(f"{name} must be finite, got {float(array[tuple(bad[0])])!r} at row {bad[0][0]}")
    return array


def _rotations(rotations: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``rotations`` if each is a rotation matrix (orthonormal, determinant +1)."""
    off = np.abs(rotations.transpose(0, 2, 1) @ rotations - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(rotations)
    bad = np.flatnonzero((off > ORTHONORMAL) | (det < 0))
    if bad.size:
        k = bad[0]
        raise TrajectoryError(f"rotations[{k}] (t = {times[k]:g} s) must be a rotation matrix (orthonormal, determinant "
                              f"+1), got one with max |R^T R - I| = {off[k]:.3g} and determinant {det[k]:.3g}")
    return rotations


def _sizes(e: np.ndarray) -> tuple[float, float]:
    """The task error's distance [m] and rotation angle [rad] (0 without rotation rows)."""
    return math.sqrt(e[:3] @ e[:3]), math.sqrt(e[3:] @ e[3:])


def _solved(A: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    """A^-1 b for A = J J^T + lambda^2 I at time ``t`` [s] (LAPACK's ``dposv``: a Cholesky
    solve, twice as fast as numpy's for a 6 x 6).

    Raises
    ------
    TrajectoryError
        A is not positive definite in floating point (J singular, lambda too small).
    """
    _, x, info = lapack.dposv(A, b)
    if info:
        raise TrajectoryError(f"the frame's path passes through a singularity at t = {t:g} s: J J^T + damping^2 I is not "
                              "positive definite (raise damping)")
    return x


def _said(e: np.ndarray) -> str:
    """The task error in words: "0.1 m" or "0.1 m and 0.2 rad"."""
    distance, angle = _sizes(e)
    return f"{distance:.3g} m" + (f" and {angle:.3g} rad" if e.size > 3 else "")


def _limited(robot: RobotDynamics) -> tuple:
    """The joints with position limits (every one but a continuous joint), their
    coordinates in q and their limits.

    Raises
    ------
    TrajectoryError
        The robot has a joint other than revolute, prismatic and continuous ones.
    """
    layout = robot.tangent_layout()
    if layout is None:
        raise TrajectoryError(f"{shown(robot.name)} has joints other than revolute, prismatic and continuous ones; a "
                              "CartesianReference of it cannot be an offset")
    limited = [(name, start) for name, (start, continuous) in zip(robot.joint_names, layout) if not continuous]
    index = np.array([start for _, start in limited], dtype=int)
    return [name for name, _ in limited], index, robot.lower_position_limit[index], robot.upper_position_limit[index]
