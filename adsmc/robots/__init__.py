"""Robots in: bundled names, robot files (one TOML data file per robot) and any
fixed-base URDF, loaded into :class:`adsmc.RobotDynamics`."""

from .load import bundled_robots, load_robot, source_files
from .resources import bundled_dir
from .robot_file import RobotFile, read_robot_file

__all__ = ["RobotFile", "bundled_dir", "bundled_robots", "load_robot", "read_robot_file", "source_files"]
