"""Robot files: one TOML data file per robot (``robots/*.toml``).

A robot file says where a robot's model comes from and holds its defaults. It is data
only: nothing in it is executed, and paths in it are resolved relative to the file.
The schema (documented for users in ``robots/README.md``):

``name`` (string, required)
    The robot's name; for a bundled robot it equals the file's stem.
``description`` (string, required)
    One line: what the robot is and where its model comes from.
``[model]`` (table, required) -- exactly one of:
    ``urdf`` (string): path of a URDF, relative to the robot file;
    ``example_robot_data`` (string): path of a URDF inside example-robot-data's
    ``robots`` folder, e.g. ``"ur_description/urdf/ur5_robot.urdf"``.
    Optional ``package_dirs`` (list of strings): folders that resolve ``package://``
    mesh URIs, relative to the robot file.
``[defaults]`` (table, optional)
    ``home`` (list of numbers, length nq): a configuration to start from [rad, m].
``[scenario]`` (table, optional): the default study of ``adsmc run ROBOT``
    ``duration`` [s]; ``amplitude`` [rad] and ``frequency`` [Hz] of the sinusoidal
    reference about ``home`` (a number or one per joint); and what the plant has that the
    controllers' model does not know: ``payload_mass`` [kg] at ``payload_frame`` (a frame
    name), ``viscous`` [N·m·s/rad] and ``coulomb`` [N·m] friction (a number or one per
    joint), ``torque_limit`` (``"urdf"`` or one number per joint [N·m]).
``[eq28]`` (table, optional; the paper's 2-DOF robot only)
    ``table1``, ``table1_range`` (8 numbers each): Table 1's a1..a8 and their ± column,
    in SI units (the paper prints them in units of 1e-3); ``a_hat`` (8 numbers): the
    parameters of eq. (28), printed form of m11, realized by the robot's URDF;
    ``gravity`` (number): the gravity constant used for a7, a8 [m/s^2].

Any key not listed is an error that names the key; so is a value of the wrong type.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .errors import RobotFileError, RobotNotFoundError

__all__ = ["RobotFile", "read_robot_file"]


def _string(value) -> bool:
    return isinstance(value, str)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _numbers(length: int | None = None):
    def check(value) -> bool:
        return (
            isinstance(value, list)
            and all(_number(x) for x in value)
            and (length is None or len(value) == length)
        )

    return check


def _number_or_numbers(value) -> bool:
    return _number(value) or _numbers()(value)


def _urdf_or_numbers(value) -> bool:
    return value == "urdf" or _numbers()(value)


def _strings(value) -> bool:
    return isinstance(value, list) and all(_string(x) for x in value)


# key -> (check, description of the expected value, required)
_SCHEMA = {
    "name": (_string, "a string", True),
    "description": (_string, "a string", True),
    "model": {
        "urdf": (_string, "a string (a path relative to the robot file)", False),
        "example_robot_data": (_string, "a string (a path inside example-robot-data)", False),
        "package_dirs": (_strings, "a list of strings", False),
    },
    "defaults": {
        "home": (_numbers(), "a list of finite numbers", False),
    },
    "scenario": {
        "duration": (_number, "a finite number [s]", False),
        "amplitude": (_number_or_numbers, "a number or a list of numbers [rad]", False),
        "frequency": (_number_or_numbers, "a number or a list of numbers [Hz]", False),
        "payload_mass": (_number, "a finite number [kg]", False),
        "payload_frame": (_string, "a string (a frame name)", False),
        "viscous": (_number_or_numbers, "a number or a list of numbers [N m s/rad]", False),
        "coulomb": (_number_or_numbers, "a number or a list of numbers [N m]", False),
        "torque_limit": (_urdf_or_numbers, "\"urdf\" or a list of numbers [N m]", False),
    },
    "eq28": {
        "table1": (_numbers(8), "a list of 8 finite numbers", True),
        "table1_range": (_numbers(8), "a list of 8 finite numbers", True),
        "a_hat": (_numbers(8), "a list of 8 finite numbers", True),
        "gravity": (_number, "a finite number", True),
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
    example_robot_data: str | None = None
    package_dirs: tuple[Path, ...] = ()
    home: tuple[float, ...] | None = None
    scenario: dict = field(default_factory=dict)
    eq28: dict = field(default_factory=dict)


def _type_name(value) -> str:
    return type(value).__name__


def _check_table(path: Path, table: dict, schema: dict, prefix: str) -> None:
    for key, value in table.items():
        dotted = prefix + key
        if key not in schema:
            expected = ", ".join(schema)
            raise RobotFileError(f"{path}: unknown key '{dotted}' (expected one of: {expected})")
        rule = schema[key]
        if isinstance(rule, dict):
            if not isinstance(value, dict):
                raise RobotFileError(
                    f"{path}: key '{dotted}' must be a table, got {_type_name(value)} {value!r}"
                )
            _check_table(path, value, rule, dotted + ".")
        else:
            check, expected, _ = rule
            if not check(value):
                raise RobotFileError(
                    f"{path}: key '{dotted}' must be {expected}, got {_type_name(value)} {value!r}"
                )
    for key, rule in schema.items():
        required = (key in _REQUIRED_TABLES) if isinstance(rule, dict) else rule[2]
        if required and key not in table:
            raise RobotFileError(f"{path}: missing required key '{prefix + key}'")


def read_robot_file(path: str | Path) -> RobotFile:
    """Read and validate a robot file; raise :class:`RobotFileError` naming the bad key."""
    path = Path(path).expanduser().resolve()
    if not path.is_file():
        raise RobotNotFoundError(f"robot file not found: {path}")
    try:
        with path.open("rb") as stream:
            table = tomllib.load(stream)
    except tomllib.TOMLDecodeError as error:
        raise RobotFileError(f"{path}: not valid TOML: {error}") from None
    _check_table(path, table, _SCHEMA, "")
    model = table["model"]
    sources = [key for key in ("urdf", "example_robot_data") if key in model]
    if len(sources) != 1:
        raise RobotFileError(
            f"{path}: table 'model' must have exactly one of 'urdf', 'example_robot_data', "
            f"got {sources or 'neither'}"
        )
    here = path.parent
    home = table.get("defaults", {}).get("home")
    return RobotFile(
        path=path,
        name=table["name"],
        description=table["description"],
        urdf=(here / model["urdf"]).resolve() if "urdf" in model else None,
        example_robot_data=model.get("example_robot_data"),
        package_dirs=tuple((here / p).resolve() for p in model.get("package_dirs", [])),
        home=tuple(float(x) for x in home) if home is not None else None,
        scenario=dict(table.get("scenario", {})),
        eq28={key: value for key, value in table.get("eq28", {}).items()},
    )
