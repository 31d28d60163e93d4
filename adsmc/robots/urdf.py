"""Checks of a URDF before and after Pinocchio reads it, so that a broken or unusable
one gets a message that names the file and the fault instead of a parser trace or,
worse, silently wrong dynamics."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from ..dynamics.robot import RobotDynamics
from ..errors import ModelError, RobotNotFoundError

__all__ = ["check_mass_matrix", "check_urdf"]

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


def check_urdf(urdf: Path) -> None:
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


def check_mass_matrix(robot: RobotDynamics) -> None:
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
