"""A planner's samples as a reference: :class:`Trajectory`, from arrays, a CSV file or an
npz archive, twice continuously differentiable and exact at the samples.

The closed loop needs q_d, v_d and a_d at every control period, and a_d continuous (the
model-based controllers feed it forward: a step in it is a step in torque). Each segment
between two samples is a polynomial that takes the position, velocity and acceleration
of both of its knots, which neighbouring segments share, so the whole is C2:

==========  ========================================================================
given       the segments
==========  ========================================================================
q, v, a     the quintic Hermite polynomials matching q, v and a at both ends (what
            scipy's ``BPoly.from_derivatives`` builds)
q, v        the same, a at each knot the slope there of the C2 cubic spline through
            the velocities (scipy ``CubicSpline``, not-a-knot ends): dv/dt as the
            neighbouring velocities give it, exact where v is a cubic of time
q           the C2 cubic spline through the positions (``CubicSpline``, clamped: zero
            velocity at t[0] and t[-1], as :class:`~adsmc.Spline`)
==========  ========================================================================

It is an :class:`~adsmc.sim.reference.OffsetReference`, the offset from the first
sample, in which a continuous joint's angle is unwrapped sample to sample (each step the
shortest way round, ``robot.difference``: a joint whose angles a planner wrapped into
(-pi, pi] moves on through ±pi; the samples cannot tell a turn of pi or more from the
shorter one the other way, so such a turn needs samples in between); it holds the first
sample before t[0] and the
last after t[-1], with v_d = a_d = 0. The pieces are one scipy ``PPoly`` holding every
joint (:class:`~adsmc.sim.waypoints.PiecewiseReference`, which :class:`~adsmc.Waypoints`
are too), so ``offset(times)`` is three vectorised evaluations; each piece starts from
its knot's own values, so the samples come back as given.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..checks import float_text, numbers, shown
from ..checks import path as check_path
from ..errors import TrajectoryError
from ..io import read_input
from ..resources import check_fits
from .waypoints import PiecewiseReference, _configurations, _robot, _table, _unwrapped

__all__ = ["Samples", "Trajectory"]

#: a number as a CSV file may write it: plain decimal text (``-1.5``, ``.5``, ``2e-3``)
_PLAIN_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: the suffix after a joint's name of the CSV column of its position, velocity, acceleration
_SUFFIXES = {"q": "", "v": ".velocity", "a": ".acceleration"}
_ARRAYS = ("t", "q", "v", "a", "joint_names")


class Samples(NamedTuple):
    """What a :class:`Trajectory` was made from (read-only arrays): ``t`` [s] (N,), ``q``
    the configurations (N, nq), ``v`` [rad/s, m/s] and ``a`` [rad/s², m/s²] (N, nv), each
    None where it was not given."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray | None
    a: np.ndarray | None


class Trajectory(PiecewiseReference):
    """A planner's samples ``(t, q[, v[, a]])`` as a C2 reference, exact at the samples
    (module doc: how the segments are made); holds the first sample before t[0] and the
    last after t[-1]. It has no frequency to state (``highest_frequency()`` is None).

    Parameters
    ----------
    t : sequence of numbers
        The sample times [s]: >= 0, strictly increasing, at least 2.
    q : array of shape (N, nq), or (N, nv) with ``robot``
        One configuration per time [rad, m]; with a ``robot`` that has continuous
        joints, one position per joint, a continuous joint's as its angle [rad].
    v, a : array of shape (N, nv), optional
        The velocities [rad/s, m/s] and accelerations [rad/s², m/s²] at those times
        (``a`` only with ``v``).
    robot : Dynamics, optional
        Needed for continuous joints (nq != nv); names the joints in messages.

    Attributes
    ----------
    samples : Samples
        What was given, q as configurations.
    duration : float
        t[-1] [s], the end, after which it holds.

    Raises
    ------
    TrajectoryError
        A malformed argument (the message names it, and the sample and joint).
    """

    def __init__(self, t, q, v=None, a=None, robot=None):
        robot = None if robot is None else _robot(robot)
        t = np.array(numbers("Trajectory times t", t, unit="s", error=TrajectoryError))
        if t.size < 2:
            raise TrajectoryError(f"a Trajectory needs at least 2 samples, got {t.size}")
        _check_times(t, lambda k: f"Trajectory times t[{k}]")
        configurations = _configurations("q", q, robot, t.size)
        nv = robot.nv if robot is not None else configurations.shape[1]
        if a is not None and v is None:
            raise TrajectoryError("a Trajectory given accelerations a needs the velocities v too")
        v, a = (None if x is None else _table(name, x, t.size, (nv,), "sample", robot) for name, x in (("v", v), ("a", a)))
        super().__init__(configurations[0], nv, robot)
        self.samples = Samples(*(None if x is None else _frozen(x) for x in (t, configurations, v, a)))
        offsets = _unwrapped(robot, configurations)
        from scipy.interpolate import CubicSpline  # here: scipy.interpolate takes 0.3 s to load

        if v is None:
            spline = CubicSpline(t, offsets, bc_type="clamped")
            self._follow(t, spline.c, (offsets[-1], spline(t[-1], 1), spline(t[-1], 2)))
        else:
            a = CubicSpline(t, v)(t, 1) if a is None else a
            self._follow(t, _quintic_pieces(t, offsets, v, a), (offsets[-1], v[-1], a[-1]))

    @classmethod
    def from_samples(cls, t, q, v=None, a=None, robot=None) -> "Trajectory":
        """``Trajectory(t, q, v, a, robot)`` (its Parameters and Raises), named as the
        readers of files are.

        Returns
        -------
        Trajectory
        """
        return cls(t, q, v, a, robot)

    @classmethod
    def from_csv(cls, path, robot) -> "Trajectory":
        """The trajectory of a CSV file: a header line naming the columns ``t`` [s] and one
        per joint of ``robot`` by joint name, in any order (its position [rad, m], a
        continuous joint's angle), optionally ``<joint>.velocity`` and
        ``<joint>.acceleration`` (for all joints or none; accelerations with velocities),
        then a line of plain decimal numbers per sample, read as Python's float reads them.

        Returns
        -------
        Trajectory

        Raises
        ------
        TrajectoryError
            The file cannot be read or is malformed (the file, line and column named).
        """
        robot = _robot(robot)
        path = check_path("trajectory file", path, TrajectoryError)
        return cls(*_read_csv(path, robot), robot=robot)

    @classmethod
    def from_npz(cls, path, robot) -> "Trajectory":
        """The trajectory of an npz archive (``numpy.savez``, read without pickles): arrays
        ``t`` [s] (N,), ``q`` (N, nv) joint positions as in the CSV file, optionally ``v``,
        ``a`` (N, nv) and ``joint_names`` (the robot's, in order).

        Returns
        -------
        Trajectory

        Raises
        ------
        TrajectoryError
            The file cannot be read or is malformed (the file, array, row and joint named).
        """
        robot = _robot(robot)
        path = check_path("trajectory file", path, TrajectoryError)
        return cls(*_read_npz(path, robot), robot=robot)

    @classmethod
    def from_file(cls, path, robot) -> "Trajectory":
        """The trajectory in a ``.csv`` file (:meth:`from_csv`) or an ``.npz`` archive
        (:meth:`from_npz`), by the suffix of its name.

        Returns
        -------
        Trajectory

        Raises
        ------
        TrajectoryError
            Another suffix, or what the reader raises.
        """
        path = check_path("trajectory file", path, TrajectoryError)
        readers = {".csv": cls.from_csv, ".npz": cls.from_npz}
        if path.suffix.lower() not in readers:
            raise TrajectoryError(f"trajectory file {path}: expected a name ending in .csv or .npz, got "
                                  f"{shown(path.suffix) if path.suffix else 'none'}")
        return readers[path.suffix.lower()](path, robot)


def _quintic_pieces(t: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The coefficients (6, N - 1, nv), highest power first, in the time from each knot,
    of the quintic on each [t_k, t_k+1] that takes q, v and a of both of its knots: the
    Hermite quintic (scipy's ``BPoly.from_derivatives``), in closed form for all segments
    at once."""
    h = np.diff(t)[:, None]
    p0, p1, v0, v1, a0, a1 = q[:-1], q[1:], v[:-1], v[1:], a[:-1], a[1:]
    rise = p1 - p0
    c3 = (20 * rise - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3)
    c4 = (-30 * rise + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2) / (2 * h**4)
    c5 = (12 * rise - 6 * (v1 + v0) * h + (a1 - a0) * h**2) / (2 * h**5)
    return np.stack([c5, c4, c3, 0.5 * a0, v0, p0])


def _check_times(t: np.ndarray, place) -> None:
    """Refuse sample times ``t`` [s] (a float array) of which one is not finite, negative
    or not after the one before it; the message starts with ``place(k)`` of the first."""
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0) | (np.diff(t, prepend=-np.inf) <= 0))
    if bad.size:
        k = bad[0]
        expected = ("a finite time" if not np.isfinite(t[k]) else "a time >= 0 s" if t[k] < 0
                    else f"a time after {shown(t[k - 1])} s (the one before it)")
        raise TrajectoryError(f"{place(k)}: expected {expected}, got {shown(t[k])}")


def _frozen(array: np.ndarray) -> np.ndarray:
    """A copy of ``array`` that cannot be written to."""
    array = np.array(array)
    array.setflags(write=False)
    return array


# -- files ---------------------------------------------------------------------------
def _read_csv(path: Path, robot) -> tuple:
    """(t, q, v, a) of the CSV file ``path`` (:meth:`Trajectory.from_csv`), q one position
    per joint, v and a None where the file has no such columns."""
    data = read_input(path, "trajectory file", TrajectoryError)
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as failure:
        line = 1 + data[: failure.start].count(b"\n")
        raise TrajectoryError(f"{path}, line {line}: expected UTF-8 text, got bytes that are not") from None
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    try:
        header = next(reader, None)
        rows = [(reader.line_num, fields) for fields in reader if fields]  # blank lines skipped
    except csv.Error as failure:
        raise TrajectoryError(f"{path}, line {reader.line_num}: expected CSV, got {shown(str(failure))}") from None
    if header is None:
        raise TrajectoryError(f"{path}: empty; expected a header line ('t' and one column per joint of "
                              f"{shown(robot.name)}) and at least 2 lines of samples")
    names = [name.strip() for name in header]
    columns = _columns(path, names, robot)
    if len(rows) < 2:
        raise TrajectoryError(f"{path}: expected at least 2 lines of samples below the header, got {len(rows)}")
    values = np.empty((len(rows), len(names)))
    for r, (line, fields) in enumerate(rows):
        if len(fields) != len(names):
            raise TrajectoryError(f"{path}, line {line}: expected {len(names)} values (one per column of line 1), "
                                  f"got {len(fields)}")
        for k, field in enumerate(fields):
            try:
                values[r, k] = _decimal(field)
            except ValueError as failure:
                why = "" if str(failure) == field else f" ({failure})"
                raise TrajectoryError(f"{path}, line {line}, column {k + 1} ({shown(names[k])}): expected a finite "
                                      f"number in plain decimal text, got {shown(field)}{why}") from None
    t = values[:, columns["t"]]
    _check_times(t, lambda k: f"{path}, line {rows[k][0]}, column {columns['t'] + 1} ('t')")
    return t, *(values[:, columns[quantity]] if quantity in columns else None for quantity in _SUFFIXES)


def _columns(path: Path, names: list, robot) -> dict:
    """Where a CSV file's header ``names`` has ``"t"`` and, for ``"q"``, ``"v"`` and
    ``"a"`` where given, each joint's column in the robot's order; a TrajectoryError for a
    column that is none of these or is there twice, and for one missing."""
    joints = robot.joint_names
    meaning = {"t": ("t", 0)} | {joint + suffix: (quantity, i) for quantity, suffix in _SUFFIXES.items()
                                 for i, joint in enumerate(joints)}
    found = {}
    for k, name in enumerate(names):
        if name not in meaning:
            raise TrajectoryError(f"{path}, line 1, column {k + 1}: expected 't' or a joint of {shown(robot.name)} "
                                  f"({shown(list(joints))}), as is or with '.velocity' or '.acceleration', got {shown(name)}")
        if meaning[name] in found:
            raise TrajectoryError(f"{path}, line 1, column {k + 1}: expected each column once, got {shown(name)} again "
                                  f"(column {found[meaning[name]] + 1})")
        found[meaning[name]] = k
    if ("t", 0) not in found:
        raise TrajectoryError(f"{path}, line 1: expected a column 't' (the sample times [s]), got none")
    columns = {"t": found["t", 0]}
    for quantity, suffix in _SUFFIXES.items():
        absent = [joint for i, joint in enumerate(joints) if (quantity, i) not in found]
        if quantity == "q" and absent:
            raise TrajectoryError(f"{path}, line 1: expected a column for each joint of {shown(robot.name)}, got none for "
                                  f"joint {shown(absent[0])}")
        if 0 < len(absent) < len(joints):
            raise TrajectoryError(f"{path}, line 1: expected a '<joint>{suffix}' column for every joint or for none, got "
                                  f"{len(joints) - len(absent)} of {len(joints)}: none for joint {shown(absent[0])}")
        if not absent:
            columns[quantity] = [found[quantity, i] for i in range(len(joints))]
    if "a" in columns and "v" not in columns:
        raise TrajectoryError(f"{path}, line 1: expected '<joint>.velocity' columns with the '<joint>.acceleration' ones, "
                              "got none")
    return columns


def _decimal(text: str) -> float:
    """The number plain decimal ``text`` spells (white space around it allowed) as
    Python's float reads it; a ValueError for anything else (``inf``, ``nan``, ``1_0``,
    ``0x1``) and for a number no double holds (:func:`adsmc.checks.float_text`)."""
    stripped = text.strip()
    if not _PLAIN_DECIMAL.fullmatch(stripped):
        raise ValueError(text)
    return float_text(stripped)


def _check_npz_headers(path: Path, data: bytes, robot) -> None:
    """Refuse, from the headers alone, an npz archive that is no zip of ``.npy`` arrays,
    holds Python objects (read only by unpickling, which adsmc never does), has an array
    q, v or a many times larger than one row of ``robot``'s per time of t, or whose arrays would not
    fit in memory (an archive compresses them: a small file may hold a huge array)."""
    import zipfile

    expected = f"{path}: expected an npz archive (numpy.savez) of arrays t, q and optionally v, a, joint_names"
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            needed, shapes = 0.0, {}
            for member in archive.infolist():
                with archive.open(member) as stream:
                    version = np.lib.format.read_magic(stream)
                    header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                    shape, _, dtype = header(stream)
                if dtype.hasobject:
                    raise TrajectoryError(f"{expected}, got an array {shown(member.filename)} of Python objects, which "
                                          "only unpickling reads (adsmc never unpickles a file)")
                needed += float(np.prod(shape, dtype=float)) * dtype.itemsize
                shapes[member.filename.removesuffix(".npy")] = shape
    except TrajectoryError:
        raise
    except Exception as failure:  # not a zip, or a member that is no .npy array
        raise TrajectoryError(f"{expected}, got a file numpy cannot read as one: {shown(' '.join(str(failure).split()))}"
                              ) from None
    rows = shapes.get("t", (0,))[0] if len(shapes.get("t", ())) == 1 else None
    for name in ("q", "v", "a"):
        if rows is not None and name in shapes and np.prod(shapes[name], dtype=float) > 16 * max(rows, 1) * robot.nq:
            raise TrajectoryError(f"{path}: array {name!r} must have one row per sample ({rows}) of {robot.nv} joints, got "
                                  f"shape {shapes[name]}")
    check_fits(2 * needed, f"reading the trajectory file {path}", "give a smaller file")


def _read_npz(path: Path, robot) -> tuple:
    """(t, q, v, a) of the npz archive ``path`` (:meth:`Trajectory.from_npz`), v and a None
    where it has no such arrays."""
    data = read_input(path, "trajectory file", TrajectoryError)
    _check_npz_headers(path, data, robot)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except Exception as failure:  # whatever a damaged or foreign file makes numpy, zipfile or zlib raise
        raise TrajectoryError(f"{path}: expected an npz archive (numpy.savez) of arrays t, q and optionally v, a, "
                              f"joint_names, got a file numpy cannot read as one: "
                              f"{shown(' '.join(str(failure).split()) or type(failure).__name__)}") from None
    unknown = next((name for name in arrays if name not in _ARRAYS), None)
    if unknown is not None:
        raise TrajectoryError(f"{path}: expected arrays t, q and optionally v, a, joint_names, got an array {shown(unknown)}")
    missing = next((name for name in ("t", "q") if name not in arrays), "v" if "a" in arrays and "v" not in arrays else None)
    if missing is not None:
        raise TrajectoryError(f"{path}: expected an array {missing!r}" + (" with the accelerations 'a'" if missing == "v" else "")
                              + f", got none (arrays: {shown(sorted(arrays))})")
    names = arrays.get("joint_names", np.array(robot.joint_names))
    if names.dtype.kind != "U" or names.ndim != 1 or tuple(names.tolist()) != robot.joint_names:
        given = shown(names.tolist()) if names.dtype.kind == "U" else f"an array of dtype {names.dtype}"
        raise TrajectoryError(f"{path}: expected joint_names {shown(list(robot.joint_names))} (the joints of "
                              f"{shown(robot.name)}, in order), got {given}")
    t = arrays["t"]
    if t.dtype.kind not in "iuf" or t.ndim != 1 or t.size < 2:
        got = f"dtype {t.dtype}" if t.dtype.kind not in "iuf" else f"shape {t.shape}"
        raise TrajectoryError(f"{path}: expected an array 't' of at least 2 sample times [s], got {got}")
    _check_times(t.astype(float), lambda k: f"{path}: array 't', row {k}")
    return t, *(None if name not in arrays else _table(f"{path}: array {name!r}", arrays[name], t.size, (robot.nv,),
                                                       "sample", robot) for name in ("q", "v", "a"))
