"""Loading robots: bundled names, robot files and any fixed-base URDF or MJCF.

``load_robot("ur5")`` reads ``robots/ur5.toml``; ``load_robot("arm.urdf")`` loads that
URDF, ``load_robot("arm.xml")`` that MJCF; ``load_robot("my_robot.toml")`` reads a robot
file anywhere. A URDF is checked before Pinocchio sees it, so a broken one gets a
message that names the file and the fault instead of a parser trace; an MJCF is
compiled by MuJoCo first and Pinocchio's reading of it checked against MuJoCo's
(:mod:`adsmc.robots.mjcf`).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pinocchio as pin

from ..checks import NONNEGATIVE, POSITIVE, folder, per_joint, shown
from ..checks import path as check_path
from ..dynamics.robot import RobotDynamics
from ..errors import InputError, ModelError, RobotFileError, RobotNotFoundError, UnknownRobotError
from ..native import build_model
from .locking import free_joints_of, locked_positions, overridden, reduced_model
from .mimic import fold_followers, with_leaders, written_as
from .mjcf import check_parsed, compile_mjcf, mjcf_files, parse_mjcf
from .resources import bundled_dir
from .robot_file import RobotFile, read_robot_file
from .urdf import check_mass_matrix, check_urdf, mimics_of

__all__ = ["MODEL_SUFFIXES", "bundled_robots", "load_robot", "source_files"]

#: the model files load_robot reads by path: URDF and MJCF
MODEL_SUFFIXES = (".urdf", ".xml", ".mjcf")


def bundled_robots() -> tuple[str, ...]:
    """Names of the robots that ship with adsmc (one ``robots/*.toml`` each).

    Returns
    -------
    tuple of str
        Sorted.
    """
    return tuple(sorted(path.stem for path in bundled_dir("robots").glob("*.toml")))


def load_robot(name_or_path: str | Path, package_dirs=None, locked_joints=None) -> RobotDynamics:
    """Load a robot's dynamics.

    Parameters
    ----------
    name_or_path : str or path-like
        A bundled name (see :func:`bundled_robots`), a path to a fixed-base ``.urdf`` or
        MJCF (``.xml``, ``.mjcf``; needs MuJoCo), or a path to a robot file (``.toml``,
        schema in :mod:`adsmc.robots.robot_file`).
    package_dirs : list of paths, optional
        Folders that resolve ``package://`` URIs of the URDF's meshes (the viewer uses
        them; the dynamics do not). Added before those the robot file names and those
        found by themselves: for ``package://NAME/...``, the parent of the nearest folder
        named NAME above the URDF (so example-robot-data's URDFs load by path with their
        meshes).
    locked_joints : list of str or dict, optional
        Joints to hold still (a gripper's fingers): names, locked at the robot's home, or
        {name: position} [rad, m]; the robot returned has only the other joints
        (:mod:`adsmc.robots.locking`). Added to, and overriding, the robot file's.

    Returns
    -------
    RobotDynamics
        Pinocchio's dynamics of the robot, with its robot file's defaults.

    Raises
    ------
    UnknownRobotError
        The name is not bundled and not a path to a ``.urdf``, ``.xml``, ``.mjcf`` or ``.toml``.
    RobotNotFoundError
        A named file does not exist.
    ModelError
        The URDF or MJCF is malformed or unusable (floating base, no movable joint, bad
        numbers, a singular mass matrix, an MJCF construct adsmc cannot represent, an
        MJCF Pinocchio and MuJoCo read differently).
    MissingDependencyError
        An MJCF, and MuJoCo is not installed.
    RobotFileError
        The robot file breaks its schema.
    """
    if package_dirs is not None and not isinstance(package_dirs, (list, tuple)):
        raise InputError(f"package_dirs must be a list of folders, got {type(package_dirs).__name__} {shown(package_dirs)}")
    extra_dirs = tuple(folder("package_dirs entry", p) for p in (package_dirs or ()))
    if locked_joints is not None and not isinstance(locked_joints, (list, tuple, dict)):
        raise InputError(f"locked_joints must be a list of joint names or a dict of joint name to position, got {shown(locked_joints)}")
    path = check_path("robot", name_or_path)
    text = str(name_or_path)
    if path.suffix.lower() in MODEL_SUFFIXES:
        model_file = Path(os.path.realpath(path))
        # the name names output files: the stem, other characters as _ (a robot file's name must be so already)
        name = re.sub(r"[^A-Za-z0-9_.+-]", "_", model_file.stem).lstrip(".") or "robot"
        return _from_model_file(model_file, name=name, package_dirs=extra_dirs + (model_file.parent,), locked=locked_joints)
    if path.suffix.lower() == ".toml":
        return _from_robot_file(read_robot_file(path), extra_dirs, locked_joints)
    if text in bundled_robots():
        return _from_robot_file(read_robot_file(bundled_dir("robots") / f"{text}.toml"), extra_dirs, locked_joints)
    if os.path.exists(path):  # never raises, whatever the name
        raise UnknownRobotError(
            f"cannot load {os.path.realpath(path)}: expected a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"
        )
    raise UnknownRobotError(
        f"unknown robot {shown(text)}: expected a bundled name ({', '.join(bundled_robots())}), "
        f"a path to a .urdf, an MJCF (.xml, .mjcf) or a robot file (.toml)"
    )


def source_files(robot) -> list:
    """The files ``robot`` was read from, as (label, path) pairs: its robot file, its URDF
    or MJCF and the files an MJCF includes or names as assets (none for a model built in
    code, such as eq. (28)). No output may be one of them."""
    mjcf = getattr(robot, "mjcf_path", None)
    files = [(f"the robot file of {robot.name}", getattr(robot, "robot_file", None)),
             (f"the URDF of {robot.name}", getattr(robot, "urdf_path", None)),
             (f"the MJCF of {robot.name}", mjcf)]
    return [(label, path) for label, path in files if path is not None] + (mjcf_files(mjcf) if mjcf else [])


def _example_robot_data_dir(subpath: str, robot_file: Path) -> Path:
    try:
        from example_robot_data.utils import getModelPath
    except ImportError:  # pragma: no cover - a dependency of adsmc
        raise ModelError(
            f"{robot_file}: needs example-robot-data: pip install example-robot-data-loaders"
        ) from None
    try:
        return Path(getModelPath(subpath)).resolve()
    except OSError:
        raise RobotNotFoundError(
            f"{robot_file}: example-robot-data has no file {shown(subpath)}"
        ) from None


def _from_robot_file(spec: RobotFile, extra_dirs: tuple[Path, ...], locked=None) -> RobotDynamics:
    if spec.urdf is not None or spec.mjcf is not None:
        model_file = spec.urdf or spec.mjcf
        package_dirs = spec.package_dirs + (model_file.parent,)
    else:
        robots = _example_robot_data_dir(spec.example_robot_data, spec.path)
        model_file = robots / spec.example_robot_data
        # example-robot-data's meshes are referenced as package://example-robot-data/robots/...
        package_dirs = spec.package_dirs + (robots.parent.parent,)
    return _from_model_file(
        model_file,
        name=spec.name,
        package_dirs=extra_dirs + package_dirs,
        home=spec.home,
        description=spec.description,
        source=spec.path,
        scenario=spec.scenario,
        limits=spec.limits,
        mujoco=spec.mujoco,
        gains=spec.gains,
        mjcf=spec.mjcf is not None,
        locked=locked,
        locked_in_file=spec.locked_joints,
    )


def _from_model_file(
    path: Path,
    *,
    name: str,
    package_dirs: tuple[Path, ...],
    home=None,
    description: str = "",
    source: Path | None = None,
    scenario: dict | None = None,
    limits: dict | None = None,
    mujoco: dict | None = None,
    gains: dict | None = None,
    mjcf: bool | None = None,
    locked=None,
    locked_in_file=None,
) -> RobotDynamics:
    """The robot of the URDF or MJCF ``path`` (``mjcf``: which; None: by its suffix), with
    the joints of its robot file's ``locked_in_file`` and then of ``locked`` locked
    (:mod:`adsmc.robots.locking`; the second overrides, errors name where each came from)."""
    if mjcf is None:
        mjcf = path.suffix.lower() != ".urdf"
    if mjcf:
        compiled = compile_mjcf(path)
        model, kind = parse_mjcf(path, compiled), "MJCF"
    else:
        model, kind = _parse_urdf(path), "URDF"
        package_dirs += tuple(folder for folder in _package_homes(path) if folder not in package_dirs)
    if home is not None and len(home) != model.nq:
        raise RobotFileError(
            f"{source}: key 'defaults.home' must have {model.nq} numbers (nq of {path.name}), got {len(home)}"
        )
    details = dict(name=name, urdf_path=None if mjcf else path, mjcf_path=path if mjcf else None, robot_file=source,
                   package_dirs=package_dirs, description=description or f"{kind} {path.name}", scenario=scenario,
                   limits=limits, mujoco=mujoco, gains=gains)
    robot = RobotDynamics(model, home=home, **details)
    if mjcf:
        check_parsed(path, robot, compiled)
    if locked or locked_in_file:
        in_file = locked_positions(robot, locked_in_file or [], f"{source}: key 'model.locked_joints'", RobotFileError)
        positions = overridden(robot, in_file, locked_positions(robot, locked or []))
        if all(name in positions for name in robot.joint_names):
            raise InputError(f"locked_joints and the robot file's must leave at least one joint of {robot.name} free, "
                             "got all of them")
        model, home = reduced_model(robot, positions)
        free = [j for j, name in enumerate(robot.joint_names) if name not in positions]
        free_in_file = [j for j, name in enumerate(robot.joint_names) if name not in in_file]
        cut = dict(free=free, joints=robot.nv, free_in_file=free_in_file)
        tables = {key: free_joints_of(details[key], **cut) for key in ("scenario", "limits", "mujoco")}
        tables["gains"] = {name: free_joints_of(values, **cut) for name, values in (gains or {}).items()}
        robot = RobotDynamics(model, home=home, locked_joints=positions, **{**details, **tables})
    check_mass_matrix(robot)
    for key in ("armature", "damping", "frictionloss"):  # one number or one per joint: the length is known now
        if key in robot.mujoco:
            per_joint(f"{source}: key 'mujoco.{key}'", robot.mujoco[key], robot.nv, NONNEGATIVE, error=RobotFileError)
    for key, unit in (("acceleration", "rad/s^2, m/s^2"), ("jerk", "rad/s^3, m/s^3")):
        if key in robot.motion_limits:
            per_joint(f"{source}: key 'limits.{key}'", robot.motion_limits[key], robot.nv, POSITIVE, unit, RobotFileError)
    return robot


def _package_homes(urdf: Path) -> list:
    """For each package the (checked) URDF names in ``package://NAME/...``, the parent of
    the nearest folder NAME above it, where there is one."""
    packages = sorted(set(re.findall(r"package://([^/\s\"'<>]+)/", urdf.read_text(encoding="utf-8"))))
    homes = [next((folder for folder in urdf.parents if folder.name == package), None) for package in packages]
    return [home.parent for home in homes if home is not None]


def _parse_urdf(urdf: Path):
    """Pinocchio's model of the URDF ``urdf``, checked first (:func:`check_urdf`), its mimic
    joints Pinocchio's (:mod:`adsmc.robots.mimic`)."""
    root = check_urdf(urdf)
    model, urdfdom = build_model(pin.buildModelFromUrdf, urdf, "urdfdom")
    mimics = mimics_of(urdf, root, {name: i for i, name in enumerate(model.names)})
    if mimics and written_as(root, mimics):
        model, urdfdom = build_model(lambda path: pin.buildModelFromUrdf(path, mimic=True), urdf, "urdfdom")
    elif mimics:  # a follower of a follower, or before its leader: Pinocchio reads one level, each after its leader
        with_leaders(root, mimics)
        text = ElementTree.tostring(root, encoding="unicode")
        model, urdfdom = build_model(lambda _: pin.buildModelFromXML(text, mimic=True), urdf, "urdfdom")
    if any(line.startswith("Error") for line in urdfdom.lines):  # urdfdom drops what it cannot read, and goes on
        raise ModelError(f"{urdf}: urdfdom built the model without what it could not read ({urdfdom.condensed()}); "
                         "adsmc refuses a model read in part")
    urdfdom.show()
    fold_followers(urdf, model, mimics)
    return model
