"""Robot files: one TOML data file per robot (``robots/*.toml``).

A robot file says where a robot's model comes from and holds its defaults. It is data
only: nothing in it is executed, and paths in it are resolved relative to the file.
The schema (documented for users in ``robots/README.md``):

``name`` (string, required)
    The robot's name: at most 100 letters, digits and _ . + - (it names output files);
    for a bundled robot it equals the file's stem.
``description`` (string, required)
    One line: what the robot is and where its model comes from.
``[model]`` (table, required) -- exactly one of:
    ``urdf`` (string): path of a URDF, relative to the robot file;
    ``mjcf`` (string): path of an MJCF (MuJoCo's format), relative to the robot file;
    ``example_robot_data`` (string): path of a URDF inside example-robot-data's
    ``robots`` folder, e.g. ``"ur_description/urdf/ur5_robot.urdf"``.
    Optional ``package_dirs`` (list of strings): folders that resolve ``package://``
    mesh URIs, relative to the robot file. Optional ``locked_joints``: joints held still
    (a gripper's fingers), a list of names (locked at ``home``) or a table of name =
    position [rad, m]. The per-joint lists below may then give every joint of the
    file (the locked ones' values are dropped) or only those that remain; ``home``
    covers every joint of the file.
``[defaults]`` (table, optional)
    ``home`` (list of numbers, length nq): a configuration to start from [rad, m].
``[scenario]`` (table, optional): the default study of ``adsmc run ROBOT``
    ``duration`` [s]; ``amplitude`` [rad, m] (default 0.3, or half the room between home
    and the nearer limit where that is less) and ``frequency`` [Hz] of the sinusoidal
    reference about ``home`` (a number or one per joint); and what the plant has that the
    controllers' model does not know: ``payload_mass`` [kg] at ``payload_frame`` (a frame
    name), ``viscous`` [N·m·s/rad] and ``coulomb`` [N·m] friction (a number or one per
    joint), ``torque_limit`` (``"urdf"`` or one number per joint [N·m]); ``trajectory``
    (a path, relative to the robot file, of a trajectory file the run follows instead of
    the sinusoid: :meth:`adsmc.Trajectory.from_file`).
``[limits]`` (table, optional): what the model file does not say of the joints' motion:
    ``acceleration`` [rad/s², m/s²] and ``jerk`` [rad/s³, m/s³] (a number or one per
    joint, > 0), which :class:`adsmc.Waypoints` times a path under (the velocity limits
    are the model file's).
``[mujoco]`` (table, optional): what a MuJoCo plant has beyond the model (the
    controllers do not know it): ``armature`` [kg·m², kg], ``damping`` [N·m·s/rad,
    N·s/m] and ``frictionloss`` [N·m, N] (a number or one per joint, >= 0), and
    ``limits`` (true: the position limits are MuJoCo constraints).
``[gains.<controller>]`` (tables, optional): gains that suit this robot, per controller
    (``adsmc``, ``smc``, ``ctc``), each a number or one per joint, in the units of the
    controller's parameter (see its class): they replace the paper's defaults wherever
    the robot file's scenario runs; ``--gain`` on the command line overrides them. The
    controller and gain names are checked when that scenario is built.
``[eq28]`` (table, optional; the paper's 2-DOF robot only)
    ``a_hat`` (8 numbers): the parameters of eq. (28), printed form of m11, realized by
    the robot's URDF, in SI units (written by ``python -m adsmc.paper.fixture``).

Any key not listed is an error that names the key; so is a value of the wrong type.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..checks import FINITE, NONNEGATIVE, POSITIVE, cut, flag, folder, gain_value, number, numbers, per_joint, shown, text
from ..checks import path as check_path
from ..errors import RobotFileError, RobotNotFoundError
from ..io import read_input, read_toml

__all__ = ["RobotFile", "read_robot_file"]


def _text(name, value):
    return text(name, value, RobotFileError)


def _texts(name, value):
    if not isinstance(value, list):
        raise RobotFileError(f"{name} must be a list of strings, got {shown(value)}")
    return [_text(f"{name}[{i}]", x) for i, x in enumerate(value)]


def _number(bound, unit=""):
    return lambda name, value: number(name, value, bound, unit, RobotFileError)


def _numbers(length=None, bound=FINITE, unit=""):
    return lambda name, value: numbers(name, value, length, bound, unit, RobotFileError)


def _per_joint(bound, unit):
    """A number, or a list of them (one per joint; its length is checked against the robot
    when the scenario is built)."""

    def check(name, value):
        per_joint(name, value, None, bound, unit, RobotFileError)
        return value

    return check


def _gains(name, tables):
    """``[gains.<controller>]``: tables of gains, each a number, a list of numbers (one
    per joint) or a word (``torque_limit = "urdf"``), by name; the controller checks them
    when the scenario is built, as the API does."""
    if not isinstance(tables, dict) or not all(isinstance(table, dict) for table in tables.values()):
        raise RobotFileError(f"{name} must hold one table per controller, [gains.<controller>], got {shown(tables)}")
    for controller, table in tables.items():
        for gain, value in table.items():
            gain_value(f"{name[:-1]}.{cut(controller)}.{cut(gain)}'", value, RobotFileError)
    return tables


def _locked_joints(name, value):
    """A list of joint names, or a table of joint name = position [rad, m]."""
    if isinstance(value, dict):
        for joint, position in value.items():
            number(f"{name[:-1]}.{cut(joint)}'", position, FINITE, "rad or m", RobotFileError)
        return value
    return _texts(name, value)


def _torque_limit(name, value):
    if isinstance(value, str) and value != "urdf":
        raise RobotFileError(f'{name} must be "urdf" or a list of numbers > 0 [N m], got {shown(value)}')
    return value if value == "urdf" else _numbers(bound=POSITIVE, unit="N m")(name, value)


# key -> (check(name, value) -> value, required); a nested dict is a table
_SCHEMA = {
    "name": (_text, True),
    "description": (_text, True),
    "model": {
        "urdf": (_text, False),
        "mjcf": (_text, False),
        "example_robot_data": (_text, False),
        "package_dirs": (_texts, False),
        "locked_joints": (_locked_joints, False),
    },
    "defaults": {
        "home": (_numbers(), False),
    },
    "scenario": {
        "duration": (_number(POSITIVE, "s"), False),
        "amplitude": (_per_joint(FINITE, "rad, m"), False),
        "frequency": (_per_joint(NONNEGATIVE, "Hz"), False),
        "payload_mass": (_number(POSITIVE, "kg"), False),
        "payload_frame": (_text, False),
        "viscous": (_per_joint(NONNEGATIVE, "N m s/rad"), False),
        "coulomb": (_per_joint(NONNEGATIVE, "N m"), False),
        "torque_limit": (_torque_limit, False),
        "trajectory": (_text, False),
        "file_friction": (lambda name, value: flag(name, value, RobotFileError), False),
    },
    "limits": {
        "acceleration": (_per_joint(POSITIVE, "rad/s^2, m/s^2"), False),
        "jerk": (_per_joint(POSITIVE, "rad/s^3, m/s^3"), False),
    },
    "mujoco": {
        "armature": (_per_joint(NONNEGATIVE, "kg m^2"), False),
        "damping": (_per_joint(NONNEGATIVE, "N m s/rad"), False),
        "frictionloss": (_per_joint(NONNEGATIVE, "N m"), False),
        "limits": (lambda name, value: flag(name, value, RobotFileError), False),
    },
    "gains": (_gains, False),
    "eq28": {
        "a_hat": (_numbers(8), True),
    },
}
_REQUIRED_TABLES = ("model",)


@dataclass(frozen=True)
class RobotFile:
    """The validated content of one robot file, its paths made absolute."""

    path: Path
    name: str
    description: str
    urdf: Path | None = None
    mjcf: Path | None = None
    example_robot_data: str | None = None
    package_dirs: tuple[Path, ...] = ()
    locked_joints: list | dict | None = None
    home: tuple[float, ...] | None = None
    scenario: dict = field(default_factory=dict)
    limits: dict = field(default_factory=dict)
    mujoco: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    eq28: dict = field(default_factory=dict)


def _check_table(path: Path, table: dict, schema: dict, prefix: str) -> None:
    for key, value in table.items():
        dotted = cut(prefix + key)  # a key of the user's file: its echo bounded
        if key not in schema:
            expected = ", ".join(schema)
            raise RobotFileError(f"{path}: unknown key '{dotted}' (expected one of: {expected})")
        rule = schema[key]
        if isinstance(rule, dict):
            if not isinstance(value, dict):
                raise RobotFileError(f"{path}: key '{dotted}' must be a table, got {shown(value)}")
            _check_table(path, value, rule, dotted + ".")
        else:
            rule[0](f"{path}: key '{dotted}'", value)
    for key, rule in schema.items():
        required = (key in _REQUIRED_TABLES) if isinstance(rule, dict) else rule[1]
        if required and key not in table:
            raise RobotFileError(f"{path}: missing required key '{cut(prefix + key)}'")


_NAME = re.compile(r"[A-Za-z0-9_.+-]+")
#: the longest robot name: it names output files, whose names a file system holds to 255 bytes
NAME_LENGTH = 100


def read_robot_file(path: str | Path) -> RobotFile:
    """Read and validate a robot file; raise :class:`RobotFileError` naming the bad key."""
    path = Path(os.path.realpath(check_path("robot file", path)))
    data = read_input(path, "robot file", RobotFileError, RobotNotFoundError)
    table = read_toml(path, data, RobotFileError)
    _check_table(path, table, _SCHEMA, "")
    model = table["model"]
    sources = [key for key in ("urdf", "mjcf", "example_robot_data") if key in model]
    if len(sources) != 1:
        raise RobotFileError(
            f"{path}: table 'model' must have exactly one of 'urdf', 'mjcf', 'example_robot_data', "
            f"got {sources or 'neither'}"
        )
    if not _NAME.fullmatch(table["name"]) or table["name"] in (".", "..") or len(table["name"]) > NAME_LENGTH:
        raise RobotFileError(f"{path}: key 'name' must be a name of at most {NAME_LENGTH} letters, digits and _ . + - (it "
                             f"names output files), got {shown(table['name'])}")
    here = path.parent

    def relative(key, value):  # a path in the file, relative to it
        return Path(os.path.realpath(here / check_path(f"{path}: key '{key}'", value, RobotFileError)))

    home = table.get("defaults", {}).get("home")
    scenario = dict(table.get("scenario", {}))
    if "trajectory" in scenario:  # a file, relative to the robot file
        scenario["trajectory"] = str(relative("scenario.trajectory", scenario["trajectory"]))
    if "example_robot_data" in model:
        check_path(f"{path}: key 'model.example_robot_data'", model["example_robot_data"], RobotFileError)
    return RobotFile(
        path=path,
        name=table["name"],
        description=table["description"],
        urdf=relative("model.urdf", model["urdf"]) if "urdf" in model else None,
        mjcf=relative("model.mjcf", model["mjcf"]) if "mjcf" in model else None,
        example_robot_data=model.get("example_robot_data"),
        package_dirs=tuple(folder(f"{path}: key 'model.package_dirs' entry", p, RobotFileError, here)
                           for p in model.get("package_dirs", [])),
        locked_joints=model.get("locked_joints"),
        home=tuple(float(x) for x in home) if home is not None else None,
        scenario=scenario,
        limits=dict(table.get("limits", {})),
        mujoco=dict(table.get("mujoco", {})),
        gains={controller: dict(values) for controller, values in table.get("gains", {}).items()},
        eq28={key: value for key, value in table.get("eq28", {}).items()},
    )
