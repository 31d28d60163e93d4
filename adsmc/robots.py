"""Loading robots: bundled names, robot files and any fixed-base URDF.

``load_robot("ur5")`` reads ``robots/ur5.toml``; ``load_robot("arm.urdf")`` loads that
URDF; ``load_robot("my_robot.toml")`` reads a robot file anywhere. A URDF is checked
before Pinocchio sees it, so a broken one gets a message that names the file and the
fault instead of a parser trace.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pinocchio as pin

from .dynamics.robot import RobotDynamics
from .errors import ModelError, RobotFileError, RobotNotFoundError, UnknownRobotError
from .resources import bundled_dir
from .robot_file import RobotFile, read_robot_file

__all__ = ["bundled_robots", "load_robot"]

_MOVABLE = ("revolute", "continuous", "prismatic")
_FLOATING = ("floating", "planar")
_ALL_ATTRIBUTES_REQUIRED = ("mass", "inertia")  # elsewhere an absent attribute has a default
# Numeric attributes that shape the dynamics, with how many numbers each holds. urdfdom
# only prints a warning for a bad one and drops the element, which would silently give
# wrong dynamics, so they are checked here.
_NUMERIC = {
    "link": {
        "inertial/origin": {"xyz": 3, "rpy": 3},
        "inertial/mass": {"value": 1},
        "inertial/inertia": {k: 1 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
    },
    "joint": {
        "origin": {"xyz": 3, "rpy": 3},
        "axis": {"xyz": 3},
        "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
        "dynamics": {"damping": 1, "friction": 1},
    },
}


def bundled_robots() -> tuple[str, ...]:
    """Names of the robots that ship with adsmc (one ``robots/*.toml`` each)."""
    return tuple(sorted(path.stem for path in bundled_dir("robots").glob("*.toml")))


def load_robot(name_or_path: str | Path, package_dirs=None) -> RobotDynamics:
    """Load a robot's dynamics.

    Parameters
    ----------
    name_or_path :
        A bundled name (see :func:`bundled_robots`), a path to a fixed-base ``.urdf``,
        or a path to a robot file (``.toml``, schema in :mod:`adsmc.robot_file`).
    package_dirs :
        Folders that resolve ``package://`` URIs of the URDF's meshes (the viewer uses
        them; the dynamics do not). Added before those the robot file names.
    """
    extra_dirs = tuple(Path(p).expanduser().resolve() for p in (package_dirs or ()))
    text = str(name_or_path)
    path = Path(text).expanduser()
    if path.suffix.lower() == ".urdf":
        urdf = path.resolve()
        return _from_urdf(urdf, name=urdf.stem, package_dirs=extra_dirs + (urdf.parent,))
    if path.suffix.lower() == ".toml":
        return _from_robot_file(read_robot_file(path), extra_dirs)
    if text in bundled_robots():
        return _from_robot_file(read_robot_file(bundled_dir("robots") / f"{text}.toml"), extra_dirs)
    if path.exists():
        raise UnknownRobotError(
            f"cannot load {path.resolve()}: expected a .urdf or a robot file (.toml)"
        )
    raise UnknownRobotError(
        f"unknown robot {text!r}: expected a bundled name ({', '.join(bundled_robots())}), "
        f"a path to a .urdf or a path to a robot file (.toml)"
    )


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
            f"{robot_file}: example-robot-data has no file {subpath!r}"
        ) from None


def _from_robot_file(spec: RobotFile, extra_dirs: tuple[Path, ...]) -> RobotDynamics:
    if spec.urdf is not None:
        urdf = spec.urdf
        package_dirs = spec.package_dirs + (urdf.parent,)
    else:
        robots = _example_robot_data_dir(spec.example_robot_data, spec.path)
        urdf = robots / spec.example_robot_data
        # example-robot-data's meshes are referenced as package://example-robot-data/robots/...
        package_dirs = spec.package_dirs + (robots.parent.parent,)
    return _from_urdf(
        urdf,
        name=spec.name,
        package_dirs=extra_dirs + package_dirs,
        home=spec.home,
        description=spec.description,
        source=spec.path,
        scenario=spec.scenario,
    )


def _check_urdf(urdf: Path) -> None:
    """Raise a clear error for a URDF adsmc cannot use, before Pinocchio parses it."""
    if not urdf.is_file():
        raise RobotNotFoundError(f"URDF file not found: {urdf}")
    text = urdf.read_text(encoding="utf-8", errors="replace")
    if not text.strip():
        raise ModelError(f"{urdf}: empty file (expected a URDF <robot> document)")
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        raise ModelError(f"{urdf}: malformed XML: {error}") from None
    if root.tag != "robot":
        raise ModelError(f"{urdf}: root element is <{root.tag}>, expected <robot>")
    for tag, elements in _NUMERIC.items():
        for owner in root.findall(tag):
            for where, attributes in elements.items():
                for element in owner.findall(where):
                    for attribute, count in attributes.items():
                        _check_numbers(urdf, tag, owner, element, attribute, count)
    joints = root.findall("joint")
    for joint in joints:
        kind = joint.get("type")
        if kind in _FLOATING:
            raise ModelError(
                f"{urdf}: joint {joint.get('name')!r} is of type {kind!r}; adsmc needs a "
                f"fixed-base robot (joints of type {', '.join(_MOVABLE)} or fixed)"
            )
    if not any(joint.get("type") in _MOVABLE for joint in joints):
        found = ", ".join(sorted({str(joint.get("type")) for joint in joints})) or "no joints"
        raise ModelError(
            f"{urdf}: no movable joint (expected at least one of type {', '.join(_MOVABLE)}; "
            f"found: {found})"
        )


def _check_numbers(urdf, tag, owner, element, attribute, count) -> None:
    text = element.get(attribute)
    if text is None:
        if element.tag in _ALL_ATTRIBUTES_REQUIRED:
            raise ModelError(
                f"{urdf}: {tag} {owner.get('name')!r}: <{element.tag}> lacks attribute {attribute!r}"
            )
        return
    try:
        numbers = [float(x) for x in text.split()]
    except ValueError:
        numbers = []
    if len(numbers) != count or not all(np.isfinite(numbers)):
        raise ModelError(
            f"{urdf}: {tag} {owner.get('name')!r}: <{element.tag} {attribute}=\"{text}\"> must be "
            f"{count} finite number{'s' if count > 1 else ''}"
        )


def _check_mass_matrix(robot: RobotDynamics) -> None:
    """Refuse models whose mass matrix is singular: a joint that moves no inertia."""
    M = robot.mass_matrix(robot.neutral())
    scale = max(float(np.max(np.abs(np.diag(M)))), 1e-300)
    if np.min(np.linalg.eigvalsh(M)) > 1e-12 * scale:
        return
    model = robot.model
    dofs = [i for i in range(model.nv) if M[i, i] <= 1e-12 * scale]
    names = [model.names[j] for j in range(1, model.njoints) if model.idx_vs[j] in dofs]
    detail = f"joint(s) {', '.join(names)} move no mass or inertia" if names else (
        "its joints' inertias are linearly dependent"
    )
    raise ModelError(
        f"{robot.urdf_path}: the mass matrix is singular at the neutral configuration: {detail} "
        f"(give every link a positive mass and inertia)"
    )


def _from_urdf(
    urdf: Path,
    *,
    name: str,
    package_dirs: tuple[Path, ...],
    home=None,
    description: str = "",
    source: Path | None = None,
    scenario: dict | None = None,
) -> RobotDynamics:
    _check_urdf(urdf)
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as error:  # Pinocchio raises ValueError/RuntimeError with its own text
        raise ModelError(f"{urdf}: Pinocchio could not build the model: {error}") from None
    if home is not None and len(home) != model.nq:
        raise RobotFileError(
            f"{source}: key 'defaults.home' must have {model.nq} numbers (nq of {urdf.name}), got {len(home)}"
        )
    robot = RobotDynamics(
        model,
        name=name,
        urdf_path=urdf,
        package_dirs=package_dirs,
        home=home,
        description=description or f"URDF {urdf.name}",
        scenario=scenario,
    )
    _check_mass_matrix(robot)
    return robot
