"""Checks of a URDF before and after Pinocchio reads it, so that a broken or unusable
one gets a message that names the file and the fault instead of a parser trace or,
worse, silently wrong dynamics.

Numbers are read by urdfdom's own grammar (:func:`urdfdom_numbers`): where urdfdom cannot
read a number it only logs an error and drops the element (a link then loads without
its mass), so any number it would not read exactly is refused here. Bodies that move
(a movable joint between them and the root; a link welded to the world takes no part in
the dynamics) must be physical: mass >= 0, the rotational inertia positive semi-definite with principal
moments satisfying the triangle inequality (each at most the sum of the other two),
both within :data:`INERTIA_TOLERANCE` of the trace; a body without mass has none; joint
limits with lower <= upper and effort, velocity >= 0. ``<mimic>`` joints are read as
mimic relations (:mod:`adsmc.robots.mimic`), refused where adsmc cannot model them.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from ..checks import shown
from ..dynamics.robot import RobotDynamics
from ..errors import ModelError, RobotNotFoundError
from ..io import read_input
from .mimic import read_mimics

__all__ = ["INERTIA_TOLERANCE", "check_mass_matrix", "check_urdf", "mimics_of", "moving_links", "urdfdom_numbers"]

#: relative tolerance of the inertia checks, of the tensor's trace (plus 1e-12 kg·m^2)
INERTIA_TOLERANCE = 1e-6
#: a number as urdfdom reads it: C++'s ``istream >> double`` in the classic locale, which
#: skips leading white space, and then nothing may follow
_NUMBER = re.compile(r"[ \t\n\v\f\r]*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)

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
        "mimic": {"multiplier": 1, "offset": 1},
    },
}


def check_urdf(urdf: Path):
    """Raise a clear error for a URDF adsmc cannot use, before Pinocchio parses it.

    Returns
    -------
    xml.etree.ElementTree.Element
        The URDF's tree, checked (:func:`mimics_of` reads its mimic relations).
    """
    data = read_input(urdf, "URDF file", ModelError, RobotNotFoundError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:  # the names would reach Python from Pinocchio undecodable
        line = 1 + data[: error.start].count(b"\n")
        raise ModelError(f"{urdf}: line {line} is not UTF-8 text (adsmc reads URDFs in UTF-8)") from None
    if not text.strip():
        raise ModelError(f"{urdf}: empty file (expected a URDF <robot> document)")
    if "<!ENTITY" in text:  # a Python XML parser expands them, urdfdom's does not and drops what uses them
        raise ModelError(f"{urdf}: declares XML entities, which urdfdom does not expand (it would read the values that "
                         "use them as missing); write the values out")
    try:
        root = ElementTree.fromstring(_keeping_attribute_whitespace(text))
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
    _check_joints(urdf, joints)
    _check_tree(urdf, root, joints)
    _check_bodies(urdf, root, moving_links(root, joints))
    for joint in joints:
        kind = joint.get("type")
        if kind in _FLOATING:
            raise ModelError(
                f"{urdf}: joint {shown(joint.get('name'))} is of type {shown(kind)}; adsmc needs a "
                f"fixed-base robot (joints of type {', '.join(_MOVABLE)} or fixed)"
            )
    if not any(joint.get("type") in _MOVABLE for joint in joints):
        found = ", ".join(sorted({str(joint.get("type")) for joint in joints})) or "no joints"
        raise ModelError(
            f"{urdf}: no movable joint (expected at least one of type {', '.join(_MOVABLE)}; "
            f"found: {found})"
        )
    return root


def mimics_of(urdf: Path, root, order=None) -> dict:
    """The mimic relations of the checked URDF tree ``root`` (:func:`adsmc.robots.mimic.read_mimics`;
    ``order``: each joint's index in Pinocchio's model)."""
    return read_mimics(urdf, root.findall("joint"), _number, order)


_TAG, _QUOTED = re.compile(r"<[^>]*>"), re.compile(r"\"[^\"]*\"|'[^']*'")
_ESCAPED = {"\t": "&#9;", "\n": "&#10;", "\r": "&#13;"}


def _keeping_attribute_whitespace(text: str) -> str:
    """``text`` with tabs and line breaks inside attribute values written as character
    references: an XML parser turns literal ones into spaces, urdfdom's parser keeps them
    (and then refuses a number with a tab inside), so the checks must see them."""

    def quoted(match):
        return re.sub(r"[\t\n\r]", lambda c: _ESCAPED[c.group()], match.group())

    return _TAG.sub(lambda tag: _QUOTED.sub(quoted, tag.group()), text)


def urdfdom_numbers(text: str, count: int) -> list[float] | None:
    """The ``count`` numbers urdfdom reads from an attribute's ``text``, or None where it
    would read none and drop the element. One number is the whole text; a vector is split
    at spaces (only: a tab inside is an error), empty pieces skipped. A number too large
    for a double is refused, as C++ refuses it."""
    pieces = [text] if count == 1 else [piece for piece in text.split(" ") if piece]
    if len(pieces) != count or not all(_NUMBER.fullmatch(piece) for piece in pieces):
        return None
    values = [float(piece) for piece in pieces]
    return values if all(math.isfinite(x) for x in values) else None


def _check_numbers(urdf, tag, owner, element, attribute, count) -> None:
    text = element.get(attribute)
    if text is None:
        if element.tag in _ALL_ATTRIBUTES_REQUIRED:
            raise ModelError(
                f"{urdf}: {tag} {shown(owner.get('name'))}: <{element.tag}> lacks attribute {shown(attribute)}"
            )
        return
    if urdfdom_numbers(text, count) is None:
        raise ModelError(
            f"{urdf}: {tag} {shown(owner.get('name'))}: <{element.tag} {attribute}={shown(text)}> must be {count} finite "
            f"number{'s' if count > 1 else ''} as urdfdom reads them ([+-]digits[.digits][e[+-]digits]"
            f"{', separated by spaces' if count > 1 else ''})"
        )


def _number(element, attribute, default=0.0) -> float:
    text = element.get(attribute) if element is not None else None
    return default if text is None else urdfdom_numbers(text, 1)[0]


def moving_links(root, joints) -> set:
    """The links of the (checked) tree that move: those with a movable joint between them
    and the root link."""
    joints = [joint for joint in joints if joint.find("parent") is not None and joint.find("child") is not None]
    children = {}
    for joint in joints:
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    child_links = {joint.find("child").get("link") for joint in joints}
    frontier = [(link.get("name"), False) for link in root.findall("link") if link.get("name") not in child_links]
    moving = set()
    while frontier:
        link, moves = frontier.pop()
        if moves:
            moving.add(link)
        for joint in children.get(link, []):
            frontier.append((joint.find("child").get("link"), moves or joint.get("type") in _MOVABLE))
    return moving


def _check_bodies(urdf, root, moving: set) -> None:
    """Every moving link's mass and inertia physical (module doc); a link welded to the
    world takes no part in the dynamics."""
    for link in root.findall("link"):
        inertial, name = link.find("inertial"), link.get("name")
        if name not in moving or inertial is None or inertial.find("mass") is None or inertial.find("inertia") is None:
            continue
        mass, inertia = _number(inertial.find("mass"), "value"), inertial.find("inertia")
        ixx, ixy, ixz, iyy, iyz, izz = (_number(inertia, key) for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        scale = max(float(np.abs(matrix).max()), 1e-300)  # compared at unit scale: entries near 1e308 do not overflow
        moments = np.linalg.eigvalsh(matrix / scale) * scale
        tolerance = INERTIA_TOLERANCE * abs(ixx / 3 + iyy / 3 + izz / 3) * 3 + 1e-12
        principal = "[" + ", ".join(f"{x:.6g}" for x in moments) + "] kg·m²"
        if mass < 0:
            raise ModelError(f"{urdf}: link {shown(name)}: mass {mass:g} kg is negative (a body's mass is >= 0)")
        if mass == 0 and np.abs(moments).max() > 1e-12:
            raise ModelError(f"{urdf}: link {shown(name)}: mass 0 with a rotational inertia {principal} (a body without mass has none)")
        if moments[0] < -tolerance:
            raise ModelError(f"{urdf}: link {shown(name)}: the inertia is not positive semi-definite: principal moments {principal} "
                             f"(tolerance {tolerance:.2g})")
        if moments[2] / 2 > moments[0] / 2 + moments[1] / 2 + tolerance / 2:
            raise ModelError(f"{urdf}: link {shown(name)}: the principal moments {principal} break the triangle inequality "
                             f"({moments[2]:.6g} > {moments[0]:.6g} + {moments[1]:.6g}): no rigid body has this inertia")


def _check_tree(urdf, root, joints) -> None:
    """The links form one tree: each link the child of one joint at most, one root."""
    links = [link.get("name") for link in root.findall("link")]
    for joint in joints:
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is not None and element.get("link") not in links:
                raise ModelError(f"{urdf}: joint {shown(joint.get('name'))} names the {end} link {shown(element.get('link'))}, "
                                 "which the URDF does not have")
    parents = {}
    for joint in joints:
        child = joint.find("child")
        name = None if child is None else child.get("link")
        if name in parents:
            raise ModelError(f"{urdf}: link {shown(name)} is the child of joints {shown(parents[name])} and {shown(joint.get('name'))} "
                             "(a URDF is a tree: one parent joint per link)")
        parents[name] = joint.get("name")
    roots = [name for name in links if name not in parents]
    if len(roots) != 1:
        found = f"{len(roots)}: {', '.join(map(repr, roots))}" if roots else "none: every link is a joint's child"
        raise ModelError(f"{urdf}: a URDF is a tree with one root link, this one has {found}")
    children = {}
    for joint in joints:
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link"), []).append(child.get("link"))
    reached, frontier = {roots[0]}, [roots[0]]
    while frontier:
        for child in children.get(frontier.pop(), []):
            if child not in reached:
                reached.add(child)
                frontier.append(child)
    cut_off = [name for name in links if name not in reached]
    if cut_off:
        raise ModelError(f"{urdf}: link(s) {', '.join(map(repr, cut_off))} are not reached from the root link "
                         f"{shown(roots[0])}: their joints form a loop (a URDF is a tree)")


def _check_joints(urdf, joints) -> None:
    """Joint limits that mean something, no joint named as the world."""
    for joint in joints:
        name, limit = joint.get("name"), joint.find("limit")
        if name == "universe":
            raise ModelError(f"{urdf}: joint 'universe' has the name Pinocchio gives the world; rename it")
        if limit is None:
            continue
        for attribute in ("effort", "velocity"):
            if _number(limit, attribute) < 0:
                raise ModelError(f"{urdf}: joint {shown(name)}: <limit {attribute}={shown(limit.get(attribute))}> must be >= 0")
        lower, upper = _number(limit, "lower"), _number(limit, "upper")
        if joint.get("type") in ("revolute", "prismatic") and lower > upper:
            raise ModelError(f"{urdf}: joint {shown(name)}: its lower limit {lower:g} is above its upper limit {upper:g}")


def check_mass_matrix(robot: RobotDynamics) -> None:
    """Refuse models whose mass matrix is singular: a joint that moves no inertia."""
    M = robot.mass_matrix(robot.neutral())
    if not np.isfinite(M).all():
        raise ModelError(f"{robot.urdf_path or robot.mjcf_path}: the mass matrix at the neutral configuration is not finite "
                         "(masses or inertias beyond what floating point holds)")
    scale = max(float(np.max(np.abs(np.diag(M)))), 1e-300)
    if np.min(np.linalg.eigvalsh(M)) > 1e-12 * scale:
        return
    dofs = [i for i in range(robot.nv) if M[i, i] <= 1e-12 * scale]
    names = [name for name, j in zip(robot.joint_names, robot.joint_ids) if robot.model.idx_vs[j] in dofs]
    detail = f"joint(s) {', '.join(names)} move no mass or inertia" if names else (
        "its joints' inertias are linearly dependent"
    )
    remedy = f", or lock them: locked_joints={shown(names)}" if names and len(names) < robot.nv else ""
    raise ModelError(
        f"{robot.urdf_path or robot.mjcf_path}: the mass matrix is singular at the neutral configuration: {detail} "
        f"(give every link a positive mass and inertia{remedy})"
    )
