"""Locked joints: a robot with some joints held still, as Pinocchio's reduced model.

A gripper's fingers, a tool changer or a joint a study leaves out are *locked*: their
bodies are fused rigidly with their parents' at a fixed position, and the robot that
remains has only the other joints (``pin.buildReducedModel``). ``locked_joints`` is a
list of joint names, locked at the robot's home, or a dict {name: position} [rad for a
revolute or continuous joint (an angle), m for a prismatic one], each position within
the joint's limits. A robot file's per-joint lists may give every joint of the file
(the locked ones' values are dropped) or only those the file's own locks leave free
(cut again to the joints a run locks on top). A mimic joint locks with its leader
(:func:`locked_positions`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..checks import FINITE, number, shown
from ..dynamics.robot import RobotDynamics
from ..errors import InputError

__all__ = ["free_joints_of", "locked_positions", "overridden", "reduced_model"]


def locked_positions(robot: RobotDynamics, locked, source: str = "locked_joints", error=InputError) -> dict:
    """``locked`` (names, or {name: position}) checked against ``robot``: {name: position}
    [rad or m], a name without a position taking its value in ``robot.home``.

    A mimic joint and its leader lock together (:mod:`adsmc.robots.mimic`): naming either
    locks both and every other follower of that leader, each at the position the
    relation gives from the one named (a follower named alone sets its leader's). The
    result holds every joint locked, followers included.

    Raises
    ------
    InputError (or ``error``)
        Not a list of names or a dict of numbers, an unknown or repeated name, a
        position outside the joint's limits, two positions a mimic relation cannot
        join, or every joint locked.
    """
    if isinstance(locked, dict):
        given = dict(locked)
    elif isinstance(locked, (list, tuple)):
        given = dict.fromkeys(locked)
        if len(given) != len(locked):
            raise error(f"{source} must name each joint once, got {shown(list(locked))}")
    else:
        raise error(f"{source} must be a list of joint names or a dict of joint name to position, got {shown(locked)}")
    known = robot.joint_names + tuple(robot.mimics)
    leaders = {}  # leader: (position, the name it was given by)
    for name, value in given.items():
        if not isinstance(name, str) or name not in known:
            raise error(f"{source} must name joints of {robot.name} ({', '.join(known)}), got {shown(name)}")
        if value is not None:
            value = number(f"{source}[{shown(name)}]", value, FINITE, "rad or m", error)
        leader, multiplier, offset = robot.mimics.get(name, (name, 1.0, 0.0))
        if value is None:
            value = None if name in robot.mimics and multiplier == 0 else _home_position(robot, leader)
        elif name in robot.mimics:
            if multiplier == 0:
                if value != offset:
                    raise error(f"{source}[{shown(name)}] must be {offset:g}, where its mimic relation holds it, got {value:g}")
                value = None
            else:
                value = (value - offset) / multiplier
        if value is None:  # a follower held still whatever its leader does: it alone is locked
            continue
        if leader in leaders and abs(leaders[leader][0] - value) > 1e-9 * max(1.0, abs(value)):
            first = leaders[leader][1]
            raise error(f"{source} locks {shown(first)} and {shown(name)}, which move together (mimic joints), at "
                        f"positions no position of {shown(leader)} gives both: {shown(first)} at {shown(given[first])} "
                        f"puts it at {leaders[leader][0]:g}, {shown(name)} at {shown(given[name])} at {value:g}")
        leaders.setdefault(leader, (value, name))
    positions = {}
    for leader, (value, name) in leaders.items():
        joint = robot.model.joints[robot.model.getJointId(leader)]
        span = slice(joint.idx_q, joint.idx_q + joint.nq)
        low, high = robot.lower_position_limit[span], robot.upper_position_limit[span]
        if joint.nq == 1 and not low[0] <= value <= high[0]:
            if name == leader:
                raise error(f"{source}[{shown(name)}] must be within the joint's limits [{low[0]:g}, {high[0]:g}], "
                            f"got {value:g}")
            raise error(f"{source}[{shown(name)}] must put its leader {shown(leader)} within the limits [{low[0]:g}, "
                        f"{high[0]:g}] (the mimic relation gives {value:g}), got {shown(given[name])}")
        positions[leader] = value
        for follower, (its_leader, multiplier, offset) in robot.mimics.items():
            if its_leader == leader:
                positions[follower] = multiplier * value + offset
    for name in given:
        if name in robot.mimics and name not in positions:
            positions[name] = robot.mimics[name][2]
    if sum(name in positions for name in robot.joint_names) == len(robot.joint_names):
        raise error(f"{source} must leave at least one joint of {robot.name} free, got all of them")
    return positions


def _home_position(robot: RobotDynamics, name: str) -> float:
    """The position of joint ``name`` in ``robot.home`` [rad, m] (a continuous joint's angle)."""
    joint = robot.model.joints[robot.model.getJointId(name)]
    home = robot.home[joint.idx_q: joint.idx_q + joint.nq]
    return float(home[0]) if joint.nq == 1 else math.atan2(home[1], home[0])


def overridden(robot: RobotDynamics, positions: dict, later: dict) -> dict:
    """``positions`` (of :func:`locked_positions`) with ``later``'s set over them: a joint
    ``later`` locks takes its position there, and so do the joints that move with it."""
    def group(name):  # a joint and those that move with it: a leader's followers, but not one held still
        leader, multiplier, _ = robot.mimics.get(name, (name, 1.0, 0.0))
        return name if multiplier == 0 else leader

    moved = {group(name) for name in later}
    return {**{name: x for name, x in positions.items() if group(name) not in moved}, **later}


def reduced_model(robot: RobotDynamics, positions: dict) -> tuple[pin.Model, np.ndarray]:
    """Pinocchio's model of ``robot`` with the joints of ``positions`` (see
    :func:`locked_positions`: followers of locked leaders included) locked there, and the
    home of the joints that remain."""
    q = robot.home.copy()
    for name, value in positions.items():
        joint = robot.model.joints[robot.model.getJointId(name)]
        if joint.nq:  # a follower has no coordinate: Pinocchio places it from its leader
            q[joint.idx_q:joint.idx_q + joint.nq] = value if joint.nq == 1 else (math.cos(value), math.sin(value))
    ids = sorted(robot.model.getJointId(name) for name in positions)
    unique, renamed = _unique_frame_names(robot.model)
    model = _renamed_back(pin.buildReducedModel(unique, ids, q), renamed)
    home = np.concatenate([q[robot.model.joints[robot.model.getJointId(name)].idx_q:][:joint.nq]
                           for name, joint in zip(model.names[1:], model.joints[1:])])  # a follower: nq = 0
    return model, home


def _unique_frame_names(model: pin.Model) -> tuple[pin.Model, dict]:
    """A copy of ``model`` whose frames that share a name with another (a joint and its
    link both named "gripper", as example-robot-data's so100 has) are renamed apart, and
    the new names to the old: Pinocchio's buildReducedModel finds frames by name alone,
    and stops at a name found twice."""
    model, names, renamed = pin.Model(model), [frame.name for frame in model.frames], {}
    for i, frame in enumerate(model.frames):
        if names.count(frame.name) > 1 and frame.type != pin.FrameType.JOINT:
            renamed[f"{frame.name}#{i}"] = frame.name
            frame.name = f"{frame.name}#{i}"
            model.frames[i] = frame
    return model, renamed


def _renamed_back(model: pin.Model, renamed: dict) -> pin.Model:
    """``model`` with the frame names :func:`_unique_frame_names` changed given back."""
    for i, frame in enumerate(model.frames):
        if frame.name in renamed:
            frame.name = renamed[frame.name]
            model.frames[i] = frame
    return model


def free_joints_of(table: dict | None, free: list, joints: int, free_in_file: list | None = None) -> dict:
    """``table`` (a robot file's table) with each list of one value per joint of the file
    (``joints`` long) cut to the ``free`` joints' values, and each list of one value per
    joint the file leaves free (``free_in_file``, indices of the file's joints, a superset
    of ``free``: the lists of a file that locks joints itself) cut to those ``free`` too;
    other values as they are."""
    kept = [free_in_file.index(j) for j in free] if free_in_file is not None else None

    def cut(value):
        if not isinstance(value, list):
            return value
        if len(value) == joints:
            return [value[j] for j in free]
        if kept is not None and len(value) == len(free_in_file):
            return [value[j] for j in kept]
        return value

    return {key: cut(value) for key, value in (table or {}).items()}
