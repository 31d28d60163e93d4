"""A reference read from a file: what ``adsmc run --trajectory``, a robot file's
``[scenario] trajectory`` and a study's ``trajectory`` name, by the suffix of its name.

- ``.csv`` or ``.npz``: a planner's samples, interpolated C2 (:class:`~adsmc.Trajectory`:
  :meth:`~adsmc.Trajectory.from_csv` and :meth:`~adsmc.Trajectory.from_npz` give the
  columns and arrays they read);
- ``.toml``: waypoints, timed by ruckig under the joints' limits (:class:`~adsmc.Waypoints`),
  data only::

      waypoints = [[0.0, -1.2, 1.4], [0.5, -1.0, 1.2]]  # one configuration per row [rad, m]
      max_velocity = 1.0        # optional: a number or one per joint [rad/s, m/s]
      max_acceleration = 4.0    # optional [rad/s², m/s²]; default: the robot file's [limits]
      max_jerk = 40.0           # optional [rad/s³, m/s³]; default: the robot file's [limits]
"""

from __future__ import annotations

from ..checks import path as check_path
from ..checks import shown
from ..errors import TrajectoryError
from ..io import read_input, read_toml
from .reference import Reference
from .sampled import Trajectory
from .waypoints import Waypoints

__all__ = ["SUFFIXES", "WAYPOINT_KEYS", "read_trajectory"]

#: the suffixes of the files :func:`read_trajectory` reads
SUFFIXES = (".csv", ".npz", ".toml")
#: the keys of a waypoints file, ``waypoints`` required
WAYPOINT_KEYS = ("waypoints", "max_velocity", "max_acceleration", "max_jerk")


def read_trajectory(path, robot) -> Reference:
    """The reference of the file ``path`` (module doc) for ``robot``.

    Returns
    -------
    Trajectory or Waypoints

    Raises
    ------
    TrajectoryError
        Another suffix, a file that cannot be read, a waypoints file with an unknown or
        missing key, or what :class:`~adsmc.Trajectory` or :class:`~adsmc.Waypoints`
        refuses (the file named).
    """
    path = check_path("trajectory file", path, TrajectoryError)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise TrajectoryError(f"trajectory file {path}: expected a name ending in {', '.join(SUFFIXES)}, got "
                              f"{shown(path.suffix) if path.suffix else 'none'}")
    if suffix != ".toml":
        return Trajectory.from_file(path, robot)
    data = read_input(path, "trajectory file", TrajectoryError)
    try:
        table = read_toml(path, data, TrajectoryError)
    except TrajectoryError as error:  # "PATH: not valid TOML ...", said as the other refusals are
        raise TrajectoryError(f"trajectory file {error}") from None
    unknown = sorted(set(table) - set(WAYPOINT_KEYS))
    if unknown:
        raise TrajectoryError(f"trajectory file {path}: unknown key {shown(unknown[0])} (expected: {', '.join(WAYPOINT_KEYS)})")
    if "waypoints" not in table:
        raise TrajectoryError(f"trajectory file {path}: missing key 'waypoints' (one configuration per row)")
    try:
        return Waypoints(robot, **table)
    except TrajectoryError as error:
        raise TrajectoryError(f"trajectory file {path}: {error}") from None
